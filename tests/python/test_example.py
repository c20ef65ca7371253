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


def test_the_readme_python_snippet_runs(splits):
    text = (ROOT / "README.md").read_text()
    start = text.index("```python\n") + len("```python\n")
    code = text[start:text.index("```", start)]
    p = subprocess.run(
        [sys.executable, "-c", code + "\nenv.reset(seed=0); env.step(0)\n"
         "envs.reset(seed=0); envs.step(np.zeros(8, np.int64))\n"
         "assert rgb.shape == (224, 224, 3)\n"
         "assert 0 <= policy.act(rgb[:64, :64], goal=0) < 6\n"],
        capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PROMPTNAV_SPLITS": splits})
    assert p.returncode == 0, p.stderr
