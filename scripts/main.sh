#!/usr/bin/env bash
# The main job on the built-in defaults: installs what it needs (idempotent), builds, then runs
# the most complete end-to-end job that exists: a benchmark evaluation on the built-in
# `val-mini` split (12 validation houses with held-out asset variants, 24 ObjectNav episodes)
# under the paper's weight configurations (uniform and each objective x10), for the shipped
# promptable policy (models/objectnav-codebook), the shipped Prioritized EmbCLIP set
# (models/prioritized-embclip: each configuration played by the policy trained for it) and
# the reference agents (shortest-path oracle, uniform random), printing the Table-1-style
# comparison. Then the same on val-mini's 24 FleeNav episodes for the shipped promptable FleeNav
# policy (models/fleenav-codebook), the shipped FleeNav Prioritized EmbCLIP set
# (models/prioritized-embclip-fleenav) and the reference agents (the flee expert as the
# oracle), the Table-2-style comparison. It also generates a few
# houses with their top-down maps. Output goes to out/ (override with OUT=...). A rerun
# resumes an interrupted evaluation; once the shipped models have changed, out/eval holds
# another run (the checkpoints' fingerprints differ) and is refused: remove it or set OUT.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --quiet
OUT=${OUT:-out}
bin=target/release/promptnav
"$bin" generate --count 4 --seed 0 --rooms 1..3 --split val --out "$OUT/houses" --quiet
"$bin" inspect "$OUT/houses/house-00000.json"
"$bin" eval --policy models/objectnav-codebook \
  --policy baseline:models/prioritized-embclip --policy oracle --policy random --task objectnav \
  --episodes val-mini --configs paper --out "$OUT/eval" --quiet
"$bin" eval --policy models/fleenav-codebook --policy baseline:models/prioritized-embclip-fleenav \
  --policy oracle --policy random --task fleenav --episodes val-mini --configs paper --out "$OUT/eval-fleenav" --quiet
echo "main job done: tables, MORL metrics, Pareto plots and trajectory pictures in $OUT/eval and $OUT/eval-fleenav"
