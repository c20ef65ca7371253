#!/usr/bin/env bash
# Idempotent set-up for a fresh Debian 12 machine (run as root). Quick when already done.
# - Debian packages for headless EGL rendering (Mesa on CPU; NVIDIA EGL works too), and
#   chromium for the headless-browser test of the preference web page
# - MuJoCo 3.17.0's shared library, taken from the PyPI wheel mujoco==3.17.0,
#   into .deps/mujoco/lib (see .cargo/config.toml and build.rs)
# - libtorch 1.13 (Debian `libtorch-dev`, about 170 packages, a few minutes) and OpenBLAS for
#   the `tch` feature (policy and trainer); .cargo/config.toml sets LIBTORCH=/usr for torch-sys
# - a Rust toolchain is expected (cargo); crates come through cargo itself.
set -euo pipefail
cd "$(dirname "$0")/.."

need_pkgs=()
# chromium: the end-to-end test of `infer --ui web` drives the page in headless Chromium
for p in libegl1 libegl-mesa0 libgl1-mesa-dri chromium; do
  dpkg -s "$p" >/dev/null 2>&1 || need_pkgs+=("$p")
done
# pip fetches the MuJoCo wheel; Debian's python3-pip only where python3 has no pip module
python3 -m pip --version >/dev/null 2>&1 || need_pkgs+=(python3 python3-pip)
if [ ${#need_pkgs[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${need_pkgs[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need_pkgs[@]}"
fi

# libtorch-dev is large: install it only when its C++ API header is missing. Debian's libtorch
# links whatever libblas.so.3 provides, the slow reference BLAS unless an optimised one is
# installed; OpenBLAS (its OpenMP build, matching libtorch's threads) made matrix products
# about 8x faster on the development VM.
tch_pkgs=()
[ -f /usr/include/torch/csrc/api/include/torch/torch.h ] || tch_pkgs+=(libtorch-dev)
dpkg -s libopenblas0-openmp >/dev/null 2>&1 || tch_pkgs+=(libopenblas0-openmp)
if [ ${#tch_pkgs[@]} -gt 0 ]; then
  echo "setup: installing ${tch_pkgs[*]} (libtorch 1.13, CPU)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${tch_pkgs[@]}"
fi

lib=.deps/mujoco/lib
if [ ! -f "$lib/libmujoco.so.3.17.0" ]; then
  echo "setup: fetching MuJoCo 3.17.0 from the PyPI wheel"
  tmp=$(mktemp -d)
  python3 -m pip download --quiet --no-deps --only-binary=:all: \
    --python-version 3.11 --platform manylinux_2_28_x86_64 \
    mujoco==3.17.0 -d "$tmp"
  mkdir -p "$lib.part"
  python3 - "$tmp" "$lib.part" <<'PY'
import sys, zipfile, glob, os
whl = glob.glob(os.path.join(sys.argv[1], "mujoco-3.17.0-*.whl"))[0]
with zipfile.ZipFile(whl) as z:
    data = z.read("mujoco/libmujoco.so.3.17.0")
with open(os.path.join(sys.argv[2], "libmujoco.so.3.17.0"), "wb") as f:
    f.write(data)
PY
  ln -sf libmujoco.so.3.17.0 "$lib.part/libmujoco.so"
  rm -rf "$lib" && mv "$lib.part" "$lib"
  rm -rf "$tmp"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found; install a Rust toolchain (rustup) first" >&2
  exit 1
fi
