"""A Python rollout gives the records `promptnav rollout` writes: the same episodes played with
the same actions and seed end with the same metrics, sub-reward sums and scalar return."""

import json

import gymnasium as gym
import numpy as np
import pytest

import promptnav  # noqa: F401  (registers the ids)

from conftest import SIZE, cli


@pytest.mark.parametrize("task", ["objectnav", "fleenav"])
def test_python_rollouts_match_the_cli_records(binary, work, task):
    out = work / f"rollout-{task}"
    out.mkdir()
    records = out / "records.jsonl"
    code, _, err = cli(binary, "rollout", "--agent", "random", "--task", task, "--episodes",
                       "val-mini", "--out", records, "--size", f"{SIZE}x{SIZE}", "--seed", "4",
                       "--quiet")
    assert code == 0, err
    rows = [json.loads(l) for l in records.read_text().splitlines()]
    assert len(rows) >= 10
    name = {"objectnav": "ObjectNav", "fleenav": "FleeNav"}[task]
    env = gym.make(f"promptnav/{name}-v0", size=SIZE, split="val-mini",
                   splits_dir=str(out / "splits")).unwrapped
    assert env.split == rows[0]["split"]
    for rec in rows:
        _, info = env.reset(options={"episode": rec["episode_id"], "weights": rec["weights"]})
        assert info["house"] == rec["house"]
        sums = {o: 0.0 for o in env.objectives}
        total = 0.0
        for t, a in enumerate(rec["actions"]):
            _, r, term, trunc, info = env.step(a)
            for o in env.objectives:
                sums[o] += info["sub_rewards"][o]
            total += info["reward"]
            assert (term or trunc) == (t == len(rec["actions"]) - 1)
        assert info["episode_length"] == rec["episode_length"]
        assert info["success"] == rec["success"]
        assert info["path_length"] == pytest.approx(rec["path_length"], abs=1e-9)
        assert info["collisions"] == rec["collisions"]
        assert info["failed_moves"] == rec["failed_moves"]
        assert total == pytest.approx(rec["total_reward"], abs=1e-9)
        for o in env.objectives:
            assert sums[o] == pytest.approx(rec["sub_rewards"][o], abs=1e-9), o
        if task == "objectnav":
            assert info["spl"] == pytest.approx(rec["spl"], abs=1e-12)
            for k in ("goal_seen", "goal_reached", "stopped_wrong", "timed_out"):
                assert info[k] == rec[k], k
        else:
            assert info["plopl"] == pytest.approx(rec["plopl"], abs=1e-12)
            assert info["distance_to_furthest"] == pytest.approx(rec["distance_to_furthest"],
                                                                 abs=1e-9)
    env.close()
