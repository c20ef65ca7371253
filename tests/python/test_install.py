"""`pip install .` from a fresh clone, and `pip wheel .`: with only the Debian packages the
README names (no .deps/: MuJoCo comes from the mujoco wheel, a build requirement), the package
builds, imports and renders with the library of the mujoco package installed beside it; its
wheel installs and does the same in a second fresh venv. A missing system package stops the
build with one line naming it."""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "build-backend"))
import promptnav_build  # noqa: E402

#: the clone and cargo's artefacts for it stay under target/ (which git ignores) between runs,
#: so a later run rebuilds only what changed
WORK = ROOT / "target" / "pip-test"
#: a hang guard: a first build compiles the library and the extension
TIMEOUT = 3600

CHECK = """
import promptnav

house, _ = promptnav.generate(1)
assert promptnav.render(house, size=16).shape == (16, 16, 3)
maps = open("/proc/self/maps").read().splitlines()
print(promptnav.__file__)
print(sorted({line.split()[-1] for line in maps if "libmujoco.so" in line}))
"""


def mirror(dest):
    """Makes `dest` hold the files a clone of this working tree holds (tracked files and
    untracked ones git does not ignore, as they are now: no .deps/, target/ or .venv/),
    copying only what changed, so that cargo finds the rest unchanged."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                            cwd=ROOT, capture_output=True, check=True).stdout.decode()
    files = {f for f in listed.split("\0") if f and (ROOT / f).is_file()}
    for f in files:
        src, dst = ROOT / f, dest / f
        if dst.is_file() and dst.stat().st_size == src.stat().st_size \
                and dst.stat().st_mtime == src.stat().st_mtime:
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dst)
    for path in sorted(dest.rglob("*"), reverse=True):
        rel = str(path.relative_to(dest))
        if path.is_dir():
            if not any(path.iterdir()):
                path.rmdir()
        elif rel not in files:
            path.unlink()
    assert not (dest / ".deps").exists()


def run(*cmd, env, cwd):
    try:
        p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env,
                           cwd=cwd, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{cmd} hung for {TIMEOUT} s")
    assert p.returncode == 0, f"{cmd}:\n{p.stdout[-5000:]}\n{p.stderr[-5000:]}"
    return p.stdout


def venv(path, env):
    run(sys.executable, "-m", "venv", path, env=env, cwd=path.parent)
    return path / "bin" / "python"


def check(python, env, cwd):
    """Imports and renders; returns the module's file and the libmujoco files it mapped."""
    module, libs = run(python, "-c", CHECK, env=env, cwd=cwd).strip().splitlines()[-2:]
    return module, libs


def test_pip_install_from_a_fresh_clone_then_its_wheel_in_a_second_venv(tmp_path):
    clone = WORK / "clone"
    mirror(clone)
    cargo = WORK / "cargo"
    built = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release"
    if not cargo.exists() and built.is_dir():
        # the dependencies compiled for the development build, as a start (the crates of the
        # clone and what links MuJoCo are built again: their path and link folder differ)
        shutil.copytree(built, cargo / "release", symlinks=True)
    env = {k: v for k, v in os.environ.items()
           if k not in ("MUJOCO_DYNAMIC_LINK_DIR", "VIRTUAL_ENV", "PYTHONPATH")}
    env["CARGO_TARGET_DIR"] = str(cargo)
    a = venv(tmp_path / "a", env)
    run(a, "-m", "pip", "install", "--quiet", clone, env=env, cwd=tmp_path)
    module, libs = check(a, env, tmp_path)
    assert module.startswith(str(tmp_path / "a")), module
    assert "/site-packages/mujoco/libmujoco.so.3.17.0" in libs and str(tmp_path / "a") in libs
    dist = tmp_path / "dist"
    run(a, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", dist, clone, env=env, cwd=tmp_path)
    (wheel,) = dist.glob("promptnav-*.whl")
    b = venv(tmp_path / "b", env)
    run(b, "-m", "pip", "install", "--quiet", wheel, env=env, cwd=tmp_path)
    module, libs = check(b, env, tmp_path)
    assert module.startswith(str(tmp_path / "b")), module
    assert "/site-packages/mujoco/libmujoco.so.3.17.0" in libs and str(tmp_path / "b") in libs


def test_a_missing_libtorch_stops_the_build_with_one_line(tmp_path):
    # the development venv's maturin builds (no isolation), as far as the check lets it
    env = {**os.environ, "LIBTORCH": str(tmp_path / "no-libtorch"),
           "PATH": f"{os.path.dirname(sys.executable)}:{os.environ['PATH']}"}
    p = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-w", tmp_path, ROOT], capture_output=True, text=True, env=env,
                       timeout=600)
    assert p.returncode != 0
    said = [line for line in (p.stdout + p.stderr).splitlines() if "promptnav:" in line]
    assert len(said) == 1 and "libtorch-dev" in said[0], p.stdout + p.stderr
    assert not list(tmp_path.glob("*.whl"))


def test_a_missing_egl_stops_the_build_with_one_line(monkeypatch):
    monkeypatch.setattr(promptnav_build, "find_library", lambda name: None)
    with pytest.raises(SystemExit) as e:
        promptnav_build.check_system({"LIBTORCH": os.environ.get("LIBTORCH", "/usr")})
    said = str(e.value)
    assert "\n" not in said and "libegl1" in said and "EGL" in said, said
