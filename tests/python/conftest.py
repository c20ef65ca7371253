"""Shared fixtures: one folder per test session where the built-in splits are generated (the
command line generates them under the folder of its --out, so both sides read the same files),
and the promptnav binary the README's test command built."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SIZE = 64


@pytest.fixture(scope="session")
def work(tmp_path_factory) -> pathlib.Path:
    return tmp_path_factory.mktemp("promptnav")


@pytest.fixture(scope="session")
def splits(work) -> str:
    return str(work / "splits")


@pytest.fixture(scope="session")
def binary() -> pathlib.Path:
    exe = ROOT / "target" / "release" / "promptnav"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: build it with `cargo build --release` (scripts/test.sh does)")
    return exe


def cli(binary, *args, cwd=None):
    """Runs the command line; returns (exit code, stdout, stderr)."""
    p = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True,
                       cwd=cwd or ROOT, env={**os.environ, "NO_COLOR": "1"})
    return p.returncode, p.stdout, p.stderr


def cli_error(binary, *args) -> str:
    """The message the command line prints after `promptnav: error: ` (it must fail)."""
    code, _, err = cli(binary, *args)
    assert code != 0, f"promptnav {' '.join(map(str, args))} succeeded"
    line = [l for l in err.splitlines() if l.startswith("promptnav: error: ")]
    assert line, err
    return line[-1][len("promptnav: error: "):]
