#!/usr/bin/env bash
# One ObjectNav recipe pilot: a PPO fine-tune of the shipped promptable policy
# (models/objectnav-codebook, 3 M steps) for PILOT_STEPS env steps (default 1 000 000) with
# today's recipe and the arguments given, kinematic actions (AI2-THOR semantics; evaluation is
# always with physics), seed 1, a critic warm-up (25 k critic-only steps, then a 50 k ramp) so
# that a pilot that starts its critic afresh (--critic vector --reinit-critic) and the control
# share one schedule. Rerunning resumes an interrupted pilot and leaves a finished one as it is.
#
# Usage: scripts/objectnav-pilot.sh RUN_DIR [extra `train` arguments…]
#   e.g. scripts/objectnav-pilot.sh runs/objectnav-pilots/vector --critic vector --reinit-critic
# Environment: BIN (default target/release/promptnav), THREADS (libtorch threads, default 1,
# so that two pilots share the two cores), PILOT_STEPS, EPISODES (the training pool, default
# train-easy; the curriculum pilot's is train), ROOT (the repository, default the
# script's parent folder: set it when running a copy of this script, as long jobs should).
set -euo pipefail
run=${1:?usage: objectnav-pilot.sh RUN_DIR [train args…]}
shift
cd "${ROOT:-$(dirname "$0")/..}"
bin=${BIN:-target/release/promptnav}
resume=()
if [ -d "$run/checkpoints" ]; then resume=(--resume); fi
"$bin" train --task objectnav --trunk models/encoder-cpu-v2 --aux-heads --goal-detector \
  --end-override 0.7 --envs 16 --steps "${PILOT_STEPS:-1000000}" --action-mode kinematic \
  --set seed=1 --set "threads=${THREADS:-1}" --set checkpoint_interval=25 \
  --set checkpoint_keep=1 --set end_label_radius_m=0.75 \
  --set critic_warmup.critic_only_steps=25000 --set critic_warmup.ramp_steps=50000 \
  --episodes "${EPISODES:-train-easy}" --init-from models/objectnav-codebook --quiet "$@" \
  --out "$run" "${resume[@]}"
