#!/usr/bin/env bash
# Trains the weight-encoder ablation of supplement Table 4 on ObjectNav: the lookup-table and
# raw-weight encoders with the promptable policy's recipe (scripts/recipe.sh), seed and
# budget, so they differ from the shipped codebook policy (models/objectnav-codebook, the
# codebook row) in the weight encoder alone. For each ENCODER in lookup, raw:
#   1. RUNS_DIR/ENCODER-phase1: PPO with the goal heads to PHASE1_STEPS (2 726 400);
#   2. RUNS_DIR/ENCODER: the stop-rule fine-tune from phase 1's final checkpoint for
#      STOP_STEPS (273 408), 2 999 808 steps in all.
# Rerunning resumes an interrupted run and skips finished ones; a run folder whose config or
# network does not match (another encoder, say) is refused by `train --resume`, naming the field.
# Table 4 then comes from one evaluation on the paper's 11 configurations:
#   promptnav eval --policy models/objectnav-codebook --policy RUNS_DIR/lookup \
#     --policy RUNS_DIR/raw --task objectnav --episodes val --configs all --out DIR
# (DIR/summary.md: success and SPL as mean ± std over the configurations; DIR/table.md: each
# configuration with its 95 % interval).
# Usage: scripts/train-ablation.sh RUNS_DIR [PHASE1_STEPS] [STOP_STEPS]
set -euo pipefail
runs=${1:?usage: train-ablation.sh RUNS_DIR [PHASE1_STEPS] [STOP_STEPS]}
cd "$(dirname "$0")/.."
bin=target/release/promptnav
# shellcheck source=scripts/recipe.sh
source scripts/recipe.sh
phase1_steps=${2:-$RECIPE_PHASE1_STEPS}
stop_steps=${3:-$RECIPE_STOP_STEPS}
for encoder in lookup raw; do
  recipe_run "$runs/$encoder-phase1" --encoder "$encoder" --steps "$phase1_steps"
  recipe_run "$runs/$encoder" --encoder "$encoder" "${recipe_stop[@]}" "${recipe_warmup[@]}" \
    --steps "$stop_steps" --init-from "$runs/$encoder-phase1"
done
