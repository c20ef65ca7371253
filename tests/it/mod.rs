//! Integration test modules.

mod actions;
mod agents;
mod cli_dataset;
mod cli_eval;
mod cli_infer;
mod cli_paths;
mod cli_pretrain;
mod cli_render;
mod cli_train;
mod dataset;
mod docs_links;
mod env;
mod generate;
mod infer_session;
mod layering;
mod mjcf;
mod physics;
mod rendering;
mod shipped;

use std::path::{Path, PathBuf};

/// The built binary.
pub fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_promptnav"))
}

/// Runs the binary with `args`; returns (exit code, stdout, stderr).
pub fn run(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = std::process::Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run promptnav");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The two-room fixture with a red vase in the far corner of room 2 (6.8, 2.4).
pub fn two_rooms_with_vase() -> promptnav::house::HouseSpec {
    let mut h = promptnav::house::fixture::two_rooms();
    promptnav::house::fixture::with_box(
        &mut h,
        "Vase",
        2,
        6.8,
        2.4,
        0.0,
        [0.1, 0.1, 0.5],
        [0.9, 0.1, 0.1, 1.0],
    );
    h
}
