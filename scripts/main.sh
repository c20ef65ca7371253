#!/usr/bin/env bash
# The main job on the built-in defaults: installs what it needs (idempotent), builds, then runs
# the most complete end-to-end job that exists. Output goes to out/ (override with OUT=...).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --quiet
OUT=${OUT:-out}
bin=target/release/promptnav
"$bin" generate --count 8 --seed 0 --rooms 1..5 --split val --out "$OUT/houses"
"$bin" inspect "$OUT/houses/house-00000.json"
for i in 00000 00001 00002 00003; do
  "$bin" render --house "$OUT/houses/house-$i.json" --size 224x224 --out "$OUT/frames/house-$i-rgb.png"
  "$bin" render --house "$OUT/houses/house-$i.json" --size 224x224 --kind seg --out "$OUT/frames/house-$i-seg.png"
done
echo "main job done: houses in $OUT/houses, frames in $OUT/frames"
