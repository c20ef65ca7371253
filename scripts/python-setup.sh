#!/usr/bin/env bash
# The Python package in a project-local venv (.venv), idempotent and quick when done:
# - the venv itself (Debian's python3-venv where python3 lacks venv/ensurepip)
# - python/requirements-dev.txt (pinned: gymnasium, mo-gymnasium, numpy, maturin, pytest, and
#   the test helpers), installed only when the file changed since the last install
# - the extension module promptnav._native, built by maturin from crates/promptnav-py and
#   installed editable (it links MuJoCo from .deps/mujoco/lib by rpath: run scripts/setup.sh
#   first, as scripts/test.sh does)
# Afterwards `.venv/bin/python -c 'import promptnav'` works, with no LD_LIBRARY_PATH.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
  echo "python-setup: installing python3-venv"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends python3-venv
fi
venv=.venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
req=python/requirements-dev.txt
stamp="$venv/.requirements.sha"
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "python-setup: installing $req"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  echo "$want" >"$stamp"
fi
# cargo decides what to rebuild; with nothing changed this takes seconds
VIRTUAL_ENV="$PWD/$venv" PATH="$PWD/$venv/bin:$PATH" \
  "$venv/bin/maturin" develop --release --quiet
