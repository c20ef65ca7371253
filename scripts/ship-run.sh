#!/usr/bin/env bash
# Copies a `promptnav train` run into the repository as a shipped model: its config, network,
# metrics and curves, and only its newest checkpoint (enough for `eval --policy DEST` and for
# `promptnav train ... --out DEST --resume`). Usage: scripts/ship-run.sh RUN_DIR DEST
set -euo pipefail
run=${1:?usage: ship-run.sh RUN_DIR DEST}
dest=${2:?usage: ship-run.sh RUN_DIR DEST}
newest=$(ls -d "$run"/checkpoints/update-* | sort | tail -n 1)
mkdir -p "$dest/checkpoints"
for f in config.toml network.json metrics.csv metrics.jsonl curves.png; do
  if [ -f "$run/$f" ]; then cp "$run/$f" "$dest/$f"; fi
done
find "$dest/checkpoints" -mindepth 1 -maxdepth 1 -name 'update-*' ! -name "$(basename "$newest")" -exec rm -rf {} +
cp -r "$newest" "$dest/checkpoints/"
echo "shipped $(basename "$newest") of $run into $dest"
