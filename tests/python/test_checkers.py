"""Gymnasium's and MO-Gymnasium's own tools on the envs: Gymnasium's env checker on both
envs and its passive checker through gym.make, MO-Gymnasium's reward and statistics
wrappers, and its MOSyncVectorEnv against the native vector env, step for step."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import SyncVectorEnv
from mo_gymnasium.wrappers import (
    LinearReward,
    MOClipReward,
    MONormalizeReward,
    MORecordEpisodeStatistics,
)
from mo_gymnasium.wrappers.vector import MOSyncVectorEnv

import promptnav  # noqa: F401  (registers the ids)
from conftest import SIZE

TASKS = [("ObjectNav", 5), ("FleeNav", 4)]
#: the passive checker's one complaint about an MO env: its reward is a vector
VECTOR_REWARD = "The reward returned by `step()` must be a float"
#: check_env's note on a wrapped env
WRAPPED = "is different from the unwrapped version"
#: actions that end env 0's episode with End at the second step
ACTIONS = np.array([[0, 1], [3, 2], [1, 0], [2, 3], [0, 1], [1, 1], [4, 5], [5, 4]])


def make(splits, task="ObjectNav", **kw):
    return gym.make(f"promptnav/{task}-v0", size=SIZE, splits_dir=splits, **kw)


def warned(call):
    """The messages of the warnings `call` raised."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call()
    return [str(w.message) for w in caught]


@pytest.mark.parametrize("task, k", TASKS)
def test_check_env_passes_on_both_envs(splits, task, k):
    env = make(splits, task, render_mode="rgb_array").unwrapped
    said = warned(lambda: check_env(env))
    # the vector reward, and nothing else
    assert said and all(VECTOR_REWARD in m for m in said), said
    env.close()
    scalar = LinearReward(make(splits, task, render_mode="rgb_array").unwrapped,
                          weight=np.full(k, 1 / k))
    said = warned(lambda: check_env(scalar))
    assert all(WRAPPED in m for m in said), said
    scalar.close()


@pytest.mark.parametrize("task, k", TASKS)
def test_the_passive_checker_of_gym_make(splits, task, k):
    env = make(splits, task, render_mode="rgb_array", disable_env_checker=False)
    assert any(type(w).__name__ == "PassiveEnvChecker" for w in _wrappers(env))

    def play():
        env.reset(seed=1)
        for a in (0, 1, 2):
            env.step(a)
        env.render()

    said = warned(play)
    assert all(VECTOR_REWARD in m for m in said), said
    env.close()


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


def play(env, actions, seed=4):
    """(reward, terminated, truncated, info) of each action, from a reset with `seed`; after
    an episode's end the env resets (its next episode)."""
    env.reset(seed=seed)
    out = []
    for a in actions:
        _, r, term, trunc, info = env.step(int(a))
        out.append((np.array(r, dtype=np.float64), term, trunc, info))
        if term or trunc:
            env.reset()
    return out


def test_mo_normalize_and_clip_rewards_work_on_the_reward_vector(splits):
    actions = ACTIONS[:, 1].tolist() * 3
    raw = play(make(splits), actions)
    norm = MONormalizeReward(make(splits), idx=1)
    norm.reset(seed=4)
    for a, (want, *_) in zip(actions, raw):
        _, r, term, trunc, _ = norm.step(int(a))
        scale = np.sqrt(norm.return_rms.var + norm.epsilon)
        assert r[1] == pytest.approx(want[1] / scale, rel=1e-12)
        np.testing.assert_array_equal(np.delete(r, 1), np.delete(want, 1))
        if term or trunc:
            norm.reset()
    norm.close()
    clip = MOClipReward(make(splits), idx=0, min_r=-0.001, max_r=0.001)
    for (got, *_), (want, *_) in zip(play(clip, actions), raw):
        assert got[0] == np.clip(want[0], -0.001, 0.001)
        np.testing.assert_array_equal(got[1:], want[1:])
    clip.close()


def test_mo_record_episode_statistics_sums_the_reward_vector(splits):
    env = MORecordEpisodeStatistics(make(splits), gamma=0.99)
    env.reset(seed=6)
    total, length = np.zeros(5), 0
    for a in (0, 1, 2, 0, 3):  # the episode ends with End
        _, r, term, trunc, info = env.step(a)
        total += r
        length += 1
    assert term
    np.testing.assert_allclose(info["episode"]["r"], total, rtol=1e-6, atol=1e-6)
    assert info["episode"]["l"] == length
    env.close()


def test_mo_sync_vector_env_gives_the_native_steps(splits):
    native = gym.make_vec("promptnav/ObjectNav-v0", num_envs=2, size=SIZE, splits_dir=splits)
    sync = MOSyncVectorEnv([lambda: make(splits), lambda: make(splits)])
    assert sync.reward_space.shape == (5,)
    got = [e.reset(seed=8) for e in (native, sync)]
    ended = False
    for a in ACTIONS:
        steps = [e.step(a) for e in (native, sync)]
        (o1, r1, t1, u1, _), (o2, r2, t2, u2, _) = steps
        np.testing.assert_array_equal(o1["rgb"], o2["rgb"])
        np.testing.assert_array_equal(o1["goal"], o2["goal"])
        # MOSyncVectorEnv keeps its rewards in float32
        assert r2.dtype == np.float32
        np.testing.assert_array_equal(r1.astype(np.float32), r2)
        np.testing.assert_array_equal(t1, t2)
        np.testing.assert_array_equal(u1, u2)
        ended |= bool(t1.any())
    assert ended, "an episode ended, so the autoreset was compared too"
    assert got[0][0]["rgb"].shape == got[1][0]["rgb"].shape
    native.close()
    sync.close()


def test_gymnasiums_sync_vector_env_cannot_hold_a_vector_reward(splits):
    envs = SyncVectorEnv([lambda: make(splits)])
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="setting an array element with a sequence"):
        envs.step(np.array([0]))
    envs.close()
