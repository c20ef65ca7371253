"""A shipped policy stepped from Python plays an episode exactly as `promptnav rollout` does."""

import json

import gymnasium as gym
import numpy as np
import pytest

import promptnav
from conftest import ROOT, cli

MODEL = ROOT / "models" / "objectnav-codebook"


def test_a_shipped_policy_plays_as_the_cli_does(binary, work):
    out = work / "policy-rollout"
    out.mkdir()
    records = out / "records.jsonl"
    weights = [0.1, 0.1, 0.6, 0.1, 0.1]
    code, _, err = cli(binary, "rollout", "--agent", MODEL, "--episodes", "val-mini", "--out",
                       records, "--seed", "3", "--weights", ",".join(map(str, weights)),
                       "--threads", "2", "--quiet")
    assert code == 0, err
    rows = {r["episode_id"]: r for r in map(json.loads, records.read_text().splitlines())}
    policy = promptnav.Policy(MODEL)
    assert policy.task == "objectnav" and policy.input_size == 64
    env = gym.make("promptnav/ObjectNav-v0", size=policy.input_size, split="val-mini",
                   splits_dir=str(out / "splits")).unwrapped
    for episode_id in sorted(rows)[:6]:
        rec = rows[episode_id]
        obs, info = env.reset(options={"episode": episode_id, "weights": rec["weights"]})
        policy.reset(seed=promptnav.episode_seed(3, episode_id))
        actions = []
        done = False
        while not done:
            a = policy.act(obs["rgb"], goal=int(obs["goal"]), weights=rec["weights"])
            actions.append(a)
            obs, _, term, trunc, info = env.step(a)
            done = term or trunc
        assert actions == rec["actions"], episode_id
        assert info["success"] == rec["success"]
    env.close()


def test_policy_inputs_are_checked():
    policy = promptnav.Policy(MODEL)
    rgb = np.zeros((64, 64, 3), np.uint8)
    policy.reset(seed=1)
    a = [policy.act(rgb, goal=2) for _ in range(5)]
    policy.reset(seed=1)
    assert [policy.act(rgb, goal=2) for _ in range(5)] == a
    assert all(0 <= x < 6 for x in a)
    with pytest.raises(ValueError, match="goal"):
        policy.act(rgb)
    with pytest.raises(ValueError, match="category"):
        policy.act(rgb, goal=16)
    with pytest.raises(ValueError, match="simplex"):
        policy.act(rgb, goal=0, weights=[1, 1, 1, 1, 1])
    with pytest.raises(ValueError, match="H, W, 3"):
        policy.act(np.zeros((64, 64, 4), np.uint8), goal=0)
    # another size is resized to the network's input, as in the library
    assert 0 <= policy.act(np.zeros((32, 48, 3), np.uint8), goal=0) < 6
    with pytest.raises(ValueError, match="fleenav"):
        promptnav.Policy(MODEL, task="fleenav")
    # the stop rules need goal heads, which the shipped model does not have
    with pytest.raises(ValueError, match="end head 0.5: the checkpoint has no goal heads"):
        promptnav.Policy(MODEL, end_head=0.5)
    with pytest.raises(ValueError, match="end gate 0.5: the checkpoint has no goal heads"):
        promptnav.Policy(MODEL, end_gate=0.5)
    with pytest.raises(ValueError, match="end override 0.5: the checkpoint has no goal heads"):
        promptnav.Policy(MODEL, end_override=0.5)
    with pytest.raises(ValueError, match="not several"):
        promptnav.Policy(MODEL, end_gate=0.5, end_head=0.5)
    with pytest.raises(ValueError, match="not several"):
        promptnav.Policy(MODEL, end_head=0.5, end_override=0.5)
