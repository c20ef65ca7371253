#!/usr/bin/env bash
# Makes .deps/venv with Python mujoco==3.17.0 for the peer benchmark (idempotent), then runs
# bench_python.py with the given arguments. Exits non-zero if the venv cannot be made.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.deps/venv
if ! "$venv/bin/python" -c "import mujoco; assert mujoco.__version__ == '3.17.0'" 2>/dev/null; then
  python3 -m venv "$venv" >&2 || { apt-get install -y -qq python3-venv >&2 && python3 -m venv "$venv" >&2; }
  "$venv/bin/python" -m pip install --quiet mujoco==3.17.0 >&2
fi
MUJOCO_GL=egl PYOPENGL_PLATFORM=egl exec "$venv/bin/python" scripts/bench_python.py "$@"
