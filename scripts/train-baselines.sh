#!/usr/bin/env bash
# Trains the eleven Prioritized EmbCLIP ObjectNav baselines (one fixed-weight policy per
# configuration of `eval --configs all`: uniform and each objective x10 and x4) into
# RUNS_DIR/<configuration name>, one after another, keeping only the newest checkpoint of each, with the promptable policy's recipe
# (scripts/recipe.sh; models/objectnav-codebook/TRAINING.md) and weights fixed instead of
# sampled:
#   1. RUNS_DIR/uniform-phase1: PPO with the goal heads and the frozen goal detector on
#      models/encoder-cpu-v2, uniform weights, to PHASE1_STEPS (the promptable policy's
#      branch point, 2 726 400 steps);
#   2. RUNS_DIR/uniform: the stop-rule fine-tune from phase 1's final checkpoint, the
#      promptable policy's (two ways to End: `--end-override 0.7`, the 0.75 m label margin,
#      a critic warm-up), for STOP_STEPS (273 408), so uniform gets the promptable policy's
#      whole budget (2 999 808 steps);
#   3. each x10 policy, then each x4 policy, fine-tuned from uniform's final checkpoint
#      (`train --init-from`) for TUNE_STEPS more steps with its own weights and the same stop
#      rule.
# Deviation from the paper, which trains each from scratch on the full budget: that is eleven
# promptable-policy budgets, 23-34 h on a 2-core machine (3 M steps take 2.1-3.1 h at 270-400
# env steps/s); fine-tuning costs 1.33 budgets, and gives each prioritised policy more
# experience than the promptable one, not less.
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
# the x10 policies (the paper's tables), then the x4 ones (its ObjectNav Pareto figure and the
# ablation's 11 configurations); weights in the task's order [TE, PE, HE, S, OE]
for f in 10 4; do
  for c in "TE:$f,1,1,1,1" "PE:1,$f,1,1,1" "HE:1,1,$f,1,1" "S:1,1,1,$f,1" "OE:1,1,1,1,$f"; do
    recipe_run "$runs/${c%%:*} x$f" --fixed-weights "${c#*:}" "${recipe_stop[@]}" \
      --steps "$tune_steps" --init-from "$runs/uniform"
  done
done
