//! `promptnav bench`: the speed benchmarks, printed and optionally written as one flat JSON
//! object.

use crate::bench::{run as run_bench, BenchOptions};
use std::path::PathBuf;

/// Arguments of `bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Write the results as one flat JSON object to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// A shorter run (fewer houses, frames and steps), for a quick look.
    #[arg(long)]
    quick: bool,
    /// Skip the Python mujoco.Renderer peer.
    #[arg(long)]
    no_python: bool,
}

/// Runs `bench`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let mut opts = BenchOptions::default();
    if a.quick {
        opts.houses = 60;
        opts.frames = 120;
        opts.physics_steps = 20_000;
    }
    opts.python = !a.no_python;
    let results = run_bench(&opts, &|line| eprintln!("bench: {line}"));
    let text = serde_json::to_string_pretty(&results)? + "\n";
    if let Some(path) = &a.json {
        crate::io::write_atomic(path, text.as_bytes())?;
        eprintln!("bench: wrote {}", path.display());
    }
    print!("{text}");
    Ok(())
}
