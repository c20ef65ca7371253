#!/usr/bin/env bash
# Trains the six Prioritized EmbCLIP ObjectNav baselines (one fixed-weight policy per paper
# configuration: uniform and each objective x10) into RUNS_DIR/<configuration name>, one
# after another, keeping only the newest checkpoint of each, with the promptable policy's recipe
# (scripts/recipe.sh; models/objectnav-codebook/TRAINING.md) and weights fixed instead of
# sampled:
#   1. RUNS_DIR/uniform-phase1: PPO with the goal heads and the frozen goal detector on
#      models/encoder-cpu-v2, uniform weights, to PHASE1_STEPS (the promptable policy's
#      branch point, 2 726 400 steps);
#   2. RUNS_DIR/uniform: the stop-rule fine-tune from phase 1's final checkpoint, the
#      promptable policy's (two ways to End: `--end-override 0.7`, the 0.75 m label margin,
#      a critic warm-up), for STOP_STEPS (273 408), so uniform gets the promptable policy's
#      whole budget (2 999 808 steps);
#   3. each x10 policy fine-tuned from uniform's final checkpoint (`train --init-from`) for
#      TUNE_STEPS more steps with its own weights and the same stop rule.
# Deviation from the paper, which trains all six from scratch on the full budget: that is six
# promptable-policy budgets, about 50 h on a 2-core machine; fine-tuning costs 1.2 budgets, and
# gives each x10 policy more experience than the promptable one, not less.
# Rerunning resumes an interrupted run and skips finished ones. With RUNS_DIR =
# models/prioritized-embclip (the README's command) the runs are the shipped models themselves,
# so a committed folder continues in the next session; for another RUNS_DIR,
# `scripts/ship-run.sh RUNS_DIR/NAME models/prioritized-embclip/NAME` ships each.
# `eval --policy baseline:models/prioritized-embclip` evaluates the set.
# Usage: scripts/train-baselines.sh RUNS_DIR [PHASE1_STEPS] [STOP_STEPS] [TUNE_STEPS]
# (defaults 2726400, 273408 and 100000).
set -euo pipefail
runs=${1:?usage: train-baselines.sh RUNS_DIR [PHASE1_STEPS] [STOP_STEPS] [TUNE_STEPS]}
cd "$(dirname "$0")/.."
bin=target/release/promptnav
# shellcheck source=scripts/recipe.sh
source scripts/recipe.sh
phase1_steps=${2:-$RECIPE_PHASE1_STEPS}
stop_steps=${3:-$RECIPE_STOP_STEPS}
tune_steps=${4:-100000}
recipe_run "$runs/uniform-phase1" --fixed-weights 1,1,1,1,1 --steps "$phase1_steps"
recipe_run "$runs/uniform" --fixed-weights 1,1,1,1,1 "${recipe_stop[@]}" "${recipe_warmup[@]}" \
  --steps "$stop_steps" --init-from "$runs/uniform-phase1"
# name:weights in the task's weight order [TE, PE, HE, S, OE]
for c in "TE x10:10,1,1,1,1" "PE x10:1,10,1,1,1" "HE x10:1,1,10,1,1" "S x10:1,1,1,10,1" \
  "OE x10:1,1,1,1,10"; do
  recipe_run "$runs/${c%%:*}" --fixed-weights "${c#*:}" "${recipe_stop[@]}" --steps "$tune_steps" \
    --init-from "$runs/uniform"
done
