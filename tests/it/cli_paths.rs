//! Shipped files (models, scripts) are found from the working directory, `PROMPTNAV_HOME`,
//! then the executable's location — never from where the binary was built.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `rollout` of the shipped policy (whose checkpoint names its trunk as the relative
/// `models/encoder-cpu-v2/trunk.pt`) on the fixture's first episode, run by `bin` from `cwd`.
fn rollout(bin: &Path, cwd: &Path, home: Option<&Path>) -> (i32, String) {
    let policy = repo().join("models/objectnav-codebook");
    let mut cmd = Command::new(bin);
    cmd.args(["rollout", "--agent", policy.to_str().unwrap()])
        .args([
            "--episodes",
            "one.jsonl",
            "--out",
            "rec.jsonl",
            "--threads",
            "1",
        ])
        .args(["--quiet"])
        .current_dir(cwd)
        .env_remove(promptnav::io::HOME_VAR);
    if let Some(h) = home {
        cmd.env(promptnav::io::HOME_VAR, h);
    }
    let out = cmd.output().expect("run promptnav");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A folder outside the checkout with the fixture house and its first episode.
fn elsewhere() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    super::cli_eval::setup(dir.path());
    let eps = std::fs::read_to_string(dir.path().join("episodes.jsonl")).unwrap();
    let first = eps.lines().next().unwrap();
    std::fs::write(dir.path().join("one.jsonl"), format!("{first}\n")).unwrap();
    dir
}

fn records(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("rec.jsonl"))
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

#[test]
fn the_built_binary_finds_the_shipped_trunk_from_another_directory() {
    let dir = elsewhere();
    let (code, err) = rollout(&super::bin(), dir.path(), None);
    assert_eq!(code, 0, "{err}");
    assert_eq!(records(dir.path()), 1);
}

#[test]
fn a_copied_binary_finds_shipped_files_through_promptnav_home_or_says_where_it_looked() {
    let dir = elsewhere();
    let bin_dir = tempfile::tempdir().unwrap();
    let copied = bin_dir.path().join("promptnav");
    std::fs::copy(super::bin(), &copied).unwrap();

    let (code, err) = rollout(&copied, dir.path(), None);
    assert_ne!(code, 0, "nothing tells the copy where models/ is");
    assert!(err.contains("models/encoder-cpu-v2/trunk.pt"), "{err}");
    assert!(err.contains("PROMPTNAV_HOME"), "{err}");
    assert!(
        err.contains(&bin_dir.path().display().to_string()),
        "the error lists the executable's folder among the places looked: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(records(dir.path()), 0);

    let (code, err) = rollout(&copied, dir.path(), Some(&repo()));
    assert_eq!(code, 0, "{err}");
    assert_eq!(records(dir.path()), 1);
}
