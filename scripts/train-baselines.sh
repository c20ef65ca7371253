#!/usr/bin/env bash
# Trains the six Prioritized EmbCLIP ObjectNav baselines (one fixed-weight policy per paper
# configuration: uniform and each objective x10) into RUNS_DIR/<configuration name>, one
# after another, keeping only each run's newest checkpoint: `uniform` from scratch with the
# promptable policy's recipe and budget, then each x10 policy fine-tuned from uniform's final
# checkpoint (`train --init-from`) for TUNE_STEPS more steps with its own weights.
# Deviation from the paper, which trains all six from scratch on the full budget: that is six
# promptable-policy budgets, about 20 h on a 2-core machine; fine-tuning costs 1.5 budgets, and
# gives each x10 policy more experience than the promptable one, not less.
# Rerunning resumes an interrupted run and skips finished ones. With RUNS_DIR =
# models/prioritized-embclip (the README's command) the runs are the shipped models themselves,
# so a committed folder continues in the next session; for another RUNS_DIR,
# `scripts/ship-run.sh RUNS_DIR/NAME models/prioritized-embclip/NAME` ships each.
# `eval --policy baseline:models/prioritized-embclip` evaluates the set.
# Usage: scripts/train-baselines.sh RUNS_DIR [STEPS] [TUNE_STEPS] (defaults 1000000, the
# shipped promptable policy's budget, and 100000).
set -euo pipefail
runs=${1:?usage: train-baselines.sh RUNS_DIR [STEPS] [TUNE_STEPS]}
steps=${2:-1000000}
tune_steps=${3:-100000}
cd "$(dirname "$0")/.."
bin=target/release/promptnav
# name:weights in the task's weight order [TE, PE, HE, S, OE]
for c in "uniform:1,1,1,1,1" "TE x10:10,1,1,1,1" "PE x10:1,10,1,1,1" "HE x10:1,1,10,1,1" \
  "S x10:1,1,1,10,1" "OE x10:1,1,1,1,10"; do
  name=${c%%:*}
  weights=${c#*:}
  resume=()
  if [ -d "$runs/$name/checkpoints" ]; then resume=(--resume); fi
  budget=(--steps "$steps")
  if [ "$name" != uniform ]; then budget=(--steps "$tune_steps" --init-from "$runs/uniform"); fi
  echo "== $name ($weights)"
  "$bin" train --task objectnav --fixed-weights "$weights" --envs 16 "${budget[@]}" \
    --set threads=2 --set checkpoint_interval=25 --set checkpoint_keep=1 \
    --episodes train-easy --out "$runs/$name" "${resume[@]}"
done
