"""The build backend of ``pip install .`` and ``pip wheel .``: maturin's, after two steps it
cannot take itself (pyproject.toml names this module; docs/python.md#install).

1. MuJoCo to link with. mujoco-rs links ``libmujoco.so`` from ``$MUJOCO_DYNAMIC_LINK_DIR``,
   which ``.cargo/config.toml`` points at ``.deps/mujoco/lib`` (``scripts/setup.sh`` fills it).
   Where neither the variable nor that folder is there (a fresh clone), the ``mujoco`` wheel,
   a build requirement of the same version, provides the library: its package folder holds
   ``libmujoco.so.<version>``, which a build-local folder under cargo's target dir links as
   ``libmujoco.so`` (a stable path, so a second build does not rebuild what links it).
   At run time the extension finds the ``mujoco`` package installed beside it (its rpath
   ``$ORIGIN/../mujoco``, crates/promptnav-py/build.rs; ``mujoco`` is a dependency).
2. The system packages the extension needs: libtorch's C++ headers (under ``$LIBTORCH``,
   ``/usr`` by default, as ``.cargo/config.toml`` sets it) and EGL. A missing one stops the
   build at once with one line naming the Debian package, instead of a compiler's pages.
"""

from __future__ import annotations

import glob
import os
import pathlib
from ctypes.util import find_library
from importlib.util import find_spec
from typing import Any, Dict, Optional

import maturin
from maturin import (  # noqa: F401  (the hooks this backend leaves to maturin)
    build_sdist,
    get_requires_for_build_editable,
    get_requires_for_build_sdist,
    get_requires_for_build_wheel,
    prepare_metadata_for_build_editable,
    prepare_metadata_for_build_wheel,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: where scripts/setup.sh puts MuJoCo's library (.cargo/config.toml)
DEPS_LIB = ROOT / ".deps" / "mujoco" / "lib"
LINK_VAR = "MUJOCO_DYNAMIC_LINK_DIR"
#: the header torch-sys compiles against, under $LIBTORCH
TORCH_HEADER = "include/torch/csrc/api/include/torch/torch.h"


class MissingPackage(SystemExit):
    """A system package the build needs is missing: its one-line message is all pip shows."""

    def __init__(self, what: str, debian: str, otherwise: str) -> None:
        super().__init__(f"promptnav: {what} is missing: on Debian install {debian} "
                         f"(scripts/setup.sh does), or {otherwise}")


def check_system(env: Optional[Dict[str, str]] = None) -> None:
    """Stops with :class:`MissingPackage` where libtorch's headers or EGL are missing."""
    env = dict(os.environ) if env is None else env
    libtorch = pathlib.Path(env.get("LIBTORCH", "/usr"))
    if not (libtorch / TORCH_HEADER).is_file():
        raise MissingPackage(f"libtorch 1.13 ({libtorch / TORCH_HEADER})", "libtorch-dev",
                             "set LIBTORCH to a libtorch 1.13")
    if find_library("EGL") is None:
        raise MissingPackage("EGL (libEGL.so.1)", "libegl1 libegl-mesa0 libgl1-mesa-dri",
                             "the NVIDIA driver's EGL library")


def mujoco_link_dir(target: pathlib.Path) -> pathlib.Path:
    """A folder under ``target`` whose ``libmujoco.so`` is the ``mujoco`` package's library."""
    spec = find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("promptnav: the mujoco package, a build requirement in pyproject.toml, "
                         "is not importable")
    package = pathlib.Path(list(spec.submodule_search_locations)[0])
    libs = sorted(glob.glob(str(package / "libmujoco.so.*")))
    if len(libs) != 1:
        raise SystemExit(f"promptnav: expected one libmujoco.so.* in {package}, found {libs}")
    folder = target / "mujoco-link"
    folder.mkdir(parents=True, exist_ok=True)
    link = folder / "libmujoco.so"
    fresh = folder / "libmujoco.so.tmp"
    fresh.unlink(missing_ok=True)
    fresh.symlink_to(libs[0])
    fresh.replace(link)
    return folder


def prepare() -> None:
    """Checks the system, then points mujoco-rs at a MuJoCo library where none is set."""
    check_system()
    if LINK_VAR in os.environ or (DEPS_LIB / "libmujoco.so").is_file():
        return
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    os.environ[LINK_VAR] = str(mujoco_link_dir(target.resolve()))


def build_wheel(wheel_directory: str, config_settings: Optional[Dict[str, Any]] = None,
                metadata_directory: Optional[str] = None) -> str:
    prepare()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory: str, config_settings: Optional[Dict[str, Any]] = None,
                   metadata_directory: Optional[str] = None) -> str:
    prepare()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)
