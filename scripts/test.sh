#!/usr/bin/env bash
# The whole test suite, on a fresh Debian 12 machine or an existing checkout: installs what it
# needs (idempotent, quick when done), then runs every test (rendering included: Mesa's EGL
# works on a CPU), and checks formatting and lints.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --release --all-targets -- -D warnings
cargo test --release
