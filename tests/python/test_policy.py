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
    # the shipped model has goal heads, so each stop rule plays on its "End would succeed"
    # head. With a threshold that every output passes, the head's stop is End (3) in the first
    # step, and the gate is open everywhere, which leaves the policy's own actions.
    for rule in ("end_head", "end_override"):
        stopper = promptnav.Policy(MODEL, **{rule: 1e-6})
        stopper.reset(seed=1)
        assert stopper.act(rgb, goal=2) == 3, rule
    gated = promptnav.Policy(MODEL, end_gate=1e-6)
    gated.reset(seed=1)
    assert [gated.act(rgb, goal=2) for _ in range(5)] == a
    for rule in ("end_head", "end_gate", "end_override"):
        name = rule.replace("_", " ")
        with pytest.raises(ValueError, match=rf"{name} 1.5: the threshold must lie in \(0, 1\)"):
            promptnav.Policy(MODEL, **{rule: 1.5})
    with pytest.raises(ValueError, match="not several"):
        promptnav.Policy(MODEL, end_gate=0.5, end_head=0.5)
    with pytest.raises(ValueError, match="not several"):
        promptnav.Policy(MODEL, end_head=0.5, end_override=0.5)
