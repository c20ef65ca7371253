#!/usr/bin/env bash
# The whole test suite, on a fresh Debian 12 machine or an existing checkout: installs what it
# needs (idempotent, quick when done), then runs every test (rendering included: Mesa's EGL
# works on a CPU; the web-page tests need the chromium that setup installs), checks formatting,
# lints, the feature combinations ARCHITECTURE.md promises, the API docs, one quick pass of the
# speed benchmark, the training-record script on a shipped run, and the Python package (its
# venv, extension module, lints and pytest suite).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --release --all-targets -- -D warnings
# the pure parts without MuJoCo or libtorch, and with the policy and trainer only
cargo clippy --release --no-default-features --all-targets -- -D warnings
cargo clippy --release --no-default-features --features tch --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps
# every target with the test profile's features, so the binary below is the one `cargo test`
# then runs (a plain `cargo run` would build the library a second time with other features)
cargo build --release --all-targets

# the speed benchmark runs once, quickly, so its code cannot rot; its output goes to a
# temporary file, never results/bench.json
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
target/release/promptnav bench --quick --no-python --json "$tmp/bench.json" >/dev/null
python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); assert d, "no figures"' \
  "$tmp/bench.json"

# scripts/training-record.py on a shipped run: every figure it prints (but the machine, which is
# this one) is the one the run's TRAINING.md records
record=models/objectnav-codebook
python3 scripts/training-record.py "$record" >"$tmp/record.md"
awk -F' [|] ' 'NR > 2 && $1 !~ /machine|fine-tuned from/ { sub(/ [|]$/, "", $2); print $2 }' \
  "$tmp/record.md" | while read -r v; do
  grep -qF "| $v |" "$record/TRAINING.md" || {
    echo "test.sh: $record/TRAINING.md does not record '$v' (scripts/training-record.py)" >&2
    exit 1
  }
done
# the Python package: .venv with its pinned dependencies and the extension module (maturin),
# the extension's lints, then pytest (its summary line names the tests that ran)
bash scripts/python-setup.sh
PYO3_PYTHON="$PWD/.venv/bin/python" cargo clippy --release -p promptnav-py -- -D warnings
.venv/bin/python -m pytest -q -p no:cacheprovider tests/python

# the tests last, so the closing line is cargo test's count of the tests that ran
cargo test --release
