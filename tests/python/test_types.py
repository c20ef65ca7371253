"""The shipped type information holds: the stubs of the extension module match it at runtime
(mypy's stubtest), and the package type-checks strictly against them."""

import subprocess
import sys

from conftest import ROOT


def run(*args):
    p = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, cwd=ROOT)
    return p.returncode, p.stdout + p.stderr


def test_the_stubs_match_the_extension_module():
    code, out = run("mypy.stubtest", "promptnav._native")
    assert code == 0, out


def test_the_package_type_checks_strictly():
    code, out = run("mypy", "--strict", "--no-incremental", str(ROOT / "python" / "promptnav"))
    assert code == 0, out
