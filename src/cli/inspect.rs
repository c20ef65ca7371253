//! `promptnav inspect FILE`: a readable summary of a house.

use crate::house::{io::load_spec, navgrid::NavGrid, summary::summarize};
use std::path::PathBuf;

/// Arguments of `inspect`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// House spec JSON (house-XXXXX.json).
    file: PathBuf,
}

/// Prints the summary.
pub fn run(a: Args) -> crate::cli::Result<()> {
    let spec = load_spec(&a.file)?;
    let nav = NavGrid::build(&spec);
    print!("{}", summarize(&spec, &nav));
    Ok(())
}
