# The promptable ObjectNav policy's two-phase recipe (issue 13; models/objectnav-codebook/
# TRAINING.md), sourced by scripts/train-baselines.sh and scripts/train-ablation.sh so that
# every policy they train gets the same phases, arguments and budget:
#   1. PPO with the goal heads and the frozen goal detector on models/encoder-cpu-v2, 16 envs,
#      train-easy, to RECIPE_PHASE1_STEPS (2 726 400, where the promptable policy's stop-rule
#      fine-tune branches off);
#   2. the stop-rule fine-tune: two ways to End (`--end-override 0.7`), the head trained on a
#      0.75 m label margin (recipe_stop), after a critic warm-up (recipe_warmup), for
#      RECIPE_STOP_STEPS (273 408), 2 999 808 steps in all.
# Needs `bin` (the promptnav binary) set by the caller.
RECIPE_PHASE1_STEPS=2726400
RECIPE_STOP_STEPS=273408
recipe_common=(--task objectnav --trunk models/encoder-cpu-v2 --aux-heads --goal-detector --envs 16
  --set threads=2 --set checkpoint_interval=25 --set checkpoint_keep=1 --episodes train-easy)
recipe_stop=(--end-override 0.7 --set end_label_radius_m=0.75)
recipe_warmup=(--set seed=1 --set critic_warmup.critic_only_steps=25000
  --set critic_warmup.ramp_steps=50000)

# recipe_run DIR ARGS...: trains DIR with the common arguments and ARGS, or resumes it when it
# has a checkpoint (a finished run is then left as it is)
recipe_run() {
  local dir=$1
  shift
  local resume=()
  if [ -d "$dir/checkpoints" ]; then resume=(--resume); fi
  echo "== $dir"
  "$bin" train "${recipe_common[@]}" "$@" --out "$dir" "${resume[@]}"
}
