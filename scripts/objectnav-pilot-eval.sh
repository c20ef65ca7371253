#!/usr/bin/env bash
# Evaluates ObjectNav recipe pilots (runs/objectnav-pilots/README.md, docs/metrics.md for the
# figures): 200 `val` episodes, physics (reference profile), the paper's six
# configurations, each pilot beside the shipped Prioritized EmbCLIP set, whose records are
# played once into EVAL_ROOT/prioritized and reused by every pilot (`eval --reuse`), so the gap
# report (hypervolume ratio, each ×10 against the dedicated policy) is on the same episodes and
# seeds. Then prints the pilot table (scripts/pilot-table.py) of every pilot evaluated so far.
#
# Usage: scripts/objectnav-pilot-eval.sh RUN_DIR [RUN_DIR …]
# Environment: BIN (default target/release/promptnav), EVAL_ROOT (default runs/objectnav-pilots/
# eval: each pilot's evaluation folder, named after its run folder), THREADS (eval workers,
# default all cores), ROOT (the repository, default the script's parent folder).
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: objectnav-pilot-eval.sh RUN_DIR [RUN_DIR …]" >&2; exit 2; }
cd "${ROOT:-$(dirname "$0")/..}"
bin=${BIN:-target/release/promptnav}
root=${EVAL_ROOT:-runs/objectnav-pilots/eval}
threads=()
if [ -n "${THREADS:-}" ]; then threads=(--threads "$THREADS"); fi
baseline=baseline:models/prioritized-embclip
common=(--task objectnav --episodes val --configs paper --pictures 0 --quiet "${threads[@]}")
mkdir -p "$root"
"$bin" eval --policy "$baseline" "${common[@]}" --out "$root/prioritized" >/dev/null
for run in "$@"; do
  name=$(basename "$run")
  "$bin" eval --policy "$run" --policy "$baseline" "${common[@]}" \
    --reuse "$root/prioritized" --out "$root/$name" >/dev/null
done
python3 scripts/pilot-table.py "$root"/*/gap.json
