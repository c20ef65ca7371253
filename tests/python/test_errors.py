"""Bad input raises ValueError / FileNotFoundError carrying the command line's message (what
`promptnav` prints after `promptnav: error: `), never a panic or an abort."""

import json

import gymnasium as gym
import numpy as np
import pytest

import promptnav
from conftest import SIZE, cli_error


def make(splits, **kw):
    kw.setdefault("size", SIZE)
    return gym.make("promptnav/ObjectNav-v0", splits_dir=splits, **kw)


def rollout_error(binary, work, *args):
    return cli_error(binary, "rollout", "--agent", "random", "--out", work / "bad" / "r.jsonl",
                     *args)


def test_an_unknown_split(binary, work, splits):
    with pytest.raises(ValueError) as e:
        make(splits, split="vall")
    assert str(e.value) == rollout_error(binary, work, "--episodes", "vall")
    assert "val-mini" in str(e.value)
    with pytest.raises(ValueError, match="version"):
        make(splits, split="val-mini@7")


def test_a_missing_episodes_file(binary, work, splits):
    path = str(work / "nowhere" / "episodes.jsonl")
    with pytest.raises(FileNotFoundError) as e:
        make(splits, episodes=path)
    assert str(e.value) == rollout_error(binary, work, "--episodes", path)


def test_weights_of_the_wrong_length_off_the_simplex_or_nan(binary, work, splits):
    env = make(splits).unwrapped
    with pytest.raises(ValueError) as e:
        env.reset(options={"weights": [0.5, 0.5]})
    cli = rollout_error(binary, work, "--episodes", "val-mini", "--weights", "0.5,0.5")
    assert cli == f"--weights: {e.value}"
    with pytest.raises(ValueError) as e:
        env.reset(options={"weights": [0.5] * 5})
    configs = work / "off-simplex.json"
    configs.write_text(json.dumps([{"name": "x", "weights": [0.5] * 5}]))
    cli = cli_error(binary, "eval", "--policy", "random", "--episodes", "val-mini", "--configs",
                    configs, "--out", work / "bad-eval")
    assert cli == f"{configs}: entry 0 ('x'): {e.value}"
    assert "off the simplex" in str(e.value)
    with pytest.raises(ValueError) as e:
        env.reset(options={"weights": [float("nan"), 0.25, 0.25, 0.25, 0.25]})
    cli = rollout_error(binary, work, "--episodes", "val-mini", "--weights", "NaN,0.25,0.25,0.25,0.25")
    assert cli == f"--weights: {e.value}"
    # a failed reset leaves the env usable
    env.reset(seed=0)
    env.step(0)
    env.close()
    with pytest.raises(ValueError, match="off the simplex"):
        make(splits, weights=[1, 1, 1, 1, 1])


def test_a_malformed_house(binary, work):
    bad = {"schema_version": 1, "id": 7}
    with pytest.raises(ValueError) as e:
        promptnav.render(bad)
    path = work / "bad-house.json"
    path.write_text(json.dumps(bad))
    cli = cli_error(binary, "render", "--house", path, "--out", work / "bad.png")
    # the same words, each naming where the house came from
    assert str(e.value).startswith("house: ")
    assert cli == f"{path}: " + str(e.value)[len("house: "):]
    with pytest.raises(ValueError) as e:
        promptnav.render(str(path))
    assert str(e.value) == cli
    with pytest.raises(FileNotFoundError):
        promptnav.render(str(work / "no-house.json"))
    assert not (work / "bad.png").exists()


def test_a_size_of_zero(binary, work, splits):
    with pytest.raises(ValueError) as e:
        make(splits, size=0)
    assert str(e.value) == rollout_error(binary, work, "--episodes", "val-mini", "--size", "0x0")
    house, _ = promptnav.generate(1)
    with pytest.raises(ValueError) as e2:
        promptnav.render(house, size=(0, 10))
    assert "'0' is not a whole number" in str(e2.value)


def test_other_bad_arguments_are_value_errors(splits):
    with pytest.raises(ValueError, match="unknown task"):
        promptnav.task_info("pointnav")
    with pytest.raises(ValueError, match="kind"):
        promptnav.render(promptnav.generate(1)[0], kind="normals")
    with pytest.raises(ValueError, match="outside the house"):
        promptnav.render(promptnav.generate(1)[0], pose=[-50, -50, 0])
    with pytest.raises(ValueError, match="split"):
        promptnav.generate(1, split="holdout")
    with pytest.raises(ValueError, match="rooms"):
        promptnav.generate(1, rooms=(5, 2))
    with pytest.raises(ValueError, match="give split"):
        make(splits, split="val-mini", episodes="e.jsonl")
    with pytest.raises(FileNotFoundError):
        promptnav.Policy("models/no-such-model")
