#!/usr/bin/env bash
# Trains the six Prioritized EmbCLIP ObjectNav baselines (one fixed-weight policy per paper
# configuration: uniform and each objective x10) with the promptable policy's recipe and budget,
# one after another, into RUNS_DIR/<configuration name>, keeping only each run's newest
# checkpoint. Rerunning resumes an interrupted run and skips finished ones. With RUNS_DIR =
# models/prioritized-embclip (the README's command) the runs are the shipped models themselves,
# so a committed folder continues in the next session; for another RUNS_DIR,
# `scripts/ship-run.sh RUNS_DIR/NAME models/prioritized-embclip/NAME` ships each.
# `eval --policy baseline:models/prioritized-embclip` evaluates the set.
# Usage: scripts/train-baselines.sh RUNS_DIR [STEPS] (default 1000000, the shipped promptable
# policy's budget).
set -euo pipefail
runs=${1:?usage: train-baselines.sh RUNS_DIR [STEPS]}
steps=${2:-1000000}
cd "$(dirname "$0")/.."
bin=target/release/promptnav
# name:weights in the task's weight order [TE, PE, HE, S, OE]
for c in "uniform:1,1,1,1,1" "TE x10:10,1,1,1,1" "PE x10:1,10,1,1,1" "HE x10:1,1,10,1,1" \
  "S x10:1,1,1,10,1" "OE x10:1,1,1,1,10"; do
  name=${c%%:*}
  weights=${c#*:}
  resume=()
  if [ -d "$runs/$name/checkpoints" ]; then resume=(--resume); fi
  echo "== $name ($weights)"
  "$bin" train --task objectnav --fixed-weights "$weights" --envs 16 --steps "$steps" \
    --set threads=2 --set checkpoint_interval=25 --set checkpoint_keep=1 \
    --episodes train-easy --out "$runs/$name" "${resume[@]}"
done
