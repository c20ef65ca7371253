#!/usr/bin/env bash
# Trains the seven Prioritized EmbCLIP FleeNav baselines (one fixed-weight policy per
# configuration of `eval --task fleenav --configs all`: uniform, and TE, HE and S x3 and x10)
# into RUNS_DIR/<configuration name>, one after another, with the promptable FleeNav policy's
# recipe (runs/issue17-fleenav/README.md) and weights fixed instead of sampled:
#   1. uniform, the recipe itself (scripts/train-recipe.sh with TASK=fleenav, its critic
#      warm-up of 25 000 + 50 000 steps): imitation of the flee expert into
#      RUNS_DIR/uniform-imitation for IL_STEPS (300 000), then PPO from it into RUNS_DIR/uniform
#      for PPO_STEPS (2 699 808), the promptable policy's whole budget;
#   2. each x10 policy, then each x3 policy, fine-tuned with PPO from uniform's final
#      checkpoint (`train --init-from`) for TUNE_STEPS more steps with its own weights.
# Deviation from the paper, which trains each from scratch on the full budget: as for the
# ObjectNav set (scripts/train-baselines.sh), seven budgets do not fit a 2-core machine;
# fine-tuning gives each prioritised policy more experience than the promptable one, not less.
# Rerunning resumes an interrupted run and skips finished ones, so a committed RUNS_DIR
# continues in the next session. `eval --task fleenav --policy baseline:RUNS_DIR` evaluates
# the set.
# Usage: scripts/train-baselines-fleenav.sh RUNS_DIR [IL_STEPS] [PPO_STEPS] [TUNE_STEPS]
# (defaults 300000, 2699808 and 100000).
set -euo pipefail
runs=${1:?usage: train-baselines-fleenav.sh RUNS_DIR [IL_STEPS] [PPO_STEPS] [TUNE_STEPS]}
cd "$(dirname "$0")/.."
bin=${BIN:-target/release/promptnav}
il_steps=${2:-300000}
ppo_steps=${3:-2699808}
tune_steps=${4:-100000}
IL_OUT="$runs/uniform-imitation" PPO_OUT="$runs/uniform" TASK=fleenav WARM=25000 RAMP=50000 \
  BIN="$bin" bash scripts/train-recipe.sh "$runs" "$il_steps" "$ppo_steps" --fixed-weights 1,1,1,1
# weights in the task's order [flee, TE, HE, S]
for f in 10 3; do
  for c in "TE:1,$f,1,1" "HE:1,1,$f,1" "S:1,1,1,$f"; do
    dir="$runs/${c%%:*} x$f"
    resume=()
    if [ -d "$dir/checkpoints" ]; then resume=(--resume); fi
    echo "== $dir"
    "$bin" train --task fleenav --trunk models/encoder-cpu-v2 --envs 16 --set threads=2 \
      --set checkpoint_interval=25 --set checkpoint_keep=1 --episodes train-easy \
      --fixed-weights "${c#*:}" --steps "$tune_steps" --init-from "$runs/uniform" \
      --out "$dir" "${resume[@]}"
  done
done
