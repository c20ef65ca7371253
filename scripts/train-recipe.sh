#!/usr/bin/env bash
# The training recipe of issue 13: imitation of the map-aware explorer (DAgger with annealed
# teacher forcing, goal-perception heads, the pretrained encoder's goal detector), then PPO
# fine-tuning from its checkpoint with PIRLNav's critic warm-up. Two runs: RUN_DIR/imitation and
# RUN_DIR/ppo; the total env-step budget is IL_STEPS + PPO_STEPS. Rerunning resumes an
# interrupted phase and skips a finished one, so a committed RUN_DIR continues in the next
# session.
#
# Usage: scripts/train-recipe.sh RUN_DIR IL_STEPS PPO_STEPS [extra `train` arguments…]
#   e.g. --fixed-weights 1,1,1,1,1 for the uniform Prioritized EmbCLIP baseline (both phases
#   then train a network without a weight encoder on those weights).
# Environment: TASK (objectnav, the default, or fleenav, whose expert flees: the oracle's path to
# the reachable point furthest from the start, then End), BIN (default
# target/release/promptnav), TRUNK (default models/encoder-cpu-v2), ENVS (16), THREADS (2), FORCED (teacher
# forcing steps, default IL_STEPS / 5), ANNEAL (default IL_STEPS * 2 / 5), WARM (critic-only
# steps, default 50000), RAMP (default 100000), KEEP (checkpoints kept, default 2), HEADS (1: goal
# heads and the trunk's goal detector, the ObjectNav default; 0: neither, for the ablation and
# the FleeNav default, as FleeNav has no goal to perceive), AGGREGATE
# (rollouts the imitation update trains on, the newest and the ones before it: default 8),
# IL_EPOCHS (passes over them per update, default 2), SCAN (FleeNav: the expert's 30° turns in
# place at the start, `imitation.expert.flee_scan_turns`, default 0), PPO_ARGS (more `train`
# arguments for the PPO phase alone, split on spaces: e.g. `--set bc.coef=1 --set
# bc.advisor_alpha=4` for ADVISOR's weighting, with `--advisor` among the arguments of both
# phases), IL_OUT and PPO_OUT (the phases' folders, default RUN_DIR/imitation and RUN_DIR/ppo).
set -euo pipefail
run=${1:?usage: train-recipe.sh RUN_DIR IL_STEPS PPO_STEPS [train args…]}
il_steps=${2:?IL_STEPS}
ppo_steps=${3:?PPO_STEPS}
shift 3
cd "$(dirname "$0")/.."
bin=${BIN:-target/release/promptnav}
trunk=${TRUNK:-models/encoder-cpu-v2}
envs=${ENVS:-16}
threads=${THREADS:-2}
forced=${FORCED:-$((il_steps / 5))}
anneal=${ANNEAL:-$((il_steps * 2 / 5))}
warm=${WARM:-50000}
ramp=${RAMP:-100000}
keep=${KEEP:-2}
task=${TASK:-objectnav}
heads=()
default_heads=1
if [ "$task" = fleenav ]; then default_heads=0; fi
if [ "${HEADS:-$default_heads}" = 1 ]; then heads=(--aux-heads --goal-detector); fi
common=(--task "$task" --trunk "$trunk" "${heads[@]}" --envs "$envs"
  --set "threads=$threads" --set checkpoint_interval=25 --set "checkpoint_keep=$keep"
  --episodes train-easy "$@")
resume() { if [ -d "$1/checkpoints" ]; then echo --resume; fi; }
il_out=${IL_OUT:-$run/imitation}
ppo_out=${PPO_OUT:-$run/ppo}

echo "== imitation ($il_steps steps) into $il_out"
# shellcheck disable=SC2046
"$bin" train "${common[@]}" --imitation --steps "$il_steps" \
  --set "imitation.teacher_forcing_steps=$forced" --set "imitation.anneal_steps=$anneal" \
  --set "imitation.aggregate=${AGGREGATE:-8}" --set "imitation.epochs=${IL_EPOCHS:-2}" \
  --set "imitation.expert.flee_scan_turns=${SCAN:-0}" --out "$il_out" $(resume "$il_out")

echo "== PPO ($ppo_steps steps) from the imitation run into $ppo_out"
read -r -a ppo_args <<< "${PPO_ARGS:-}"
# shellcheck disable=SC2046
"$bin" train "${common[@]}" --init-from "$il_out" --steps "$ppo_steps" \
  --set "critic_warmup.critic_only_steps=$warm" --set "critic_warmup.ramp_steps=$ramp" \
  "${ppo_args[@]}" --out "$ppo_out" $(resume "$ppo_out")
