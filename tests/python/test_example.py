"""The README's Python example runs and reports what it played."""

import csv
import os
import subprocess
import sys

import pytest

from conftest import ROOT


@pytest.mark.parametrize("policy", ["random", "models/objectnav-codebook"])
def test_the_evaluation_example_runs(work, splits, policy):
    out = work / f"example-{policy.replace('/', '-')}.csv"
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "evaluate.py"), "--policy", policy,
         "--num-envs", "2", "--total-steps", "300", "--csv", str(out)],
        capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PROMPTNAV_SPLITS": splits})
    assert p.returncode == 0, p.stderr
    assert "300 env steps" in p.stdout
    rows = list(csv.DictReader(out.open()))
    assert f"{len(rows)} episodes finished" in p.stdout
    for r in rows:
        assert float(r["success"]) in (0.0, 1.0)
        assert int(r["length"]) >= 1
        assert 0.0 <= float(r["spl"]) <= 1.0
