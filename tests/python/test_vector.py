"""The native batched env: make_vec reaches it, it matches single envs value for value,
autoresets on the next step, and MO-Gymnasium's episode statistics work on it."""

import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from mo_gymnasium.wrappers.vector import MORecordEpisodeStatistics

import promptnav
from conftest import SIZE

N = 3


def make_vec(splits, n=N, **kw):
    return gym.make_vec("promptnav/ObjectNav-v0", num_envs=n, size=SIZE, splits_dir=splits, **kw)


def test_make_vec_builds_the_native_vector_env(splits):
    envs = make_vec(splits)
    assert isinstance(envs, promptnav.ObjectNavVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=0)
    assert obs["rgb"].shape == (N, SIZE, SIZE, 3) and obs["rgb"].dtype == np.uint8
    assert obs["goal"].shape == (N,)
    assert envs.observation_space.contains(obs)
    obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
    assert rew.shape == (N, 5) and term.shape == (N,) and trunc.shape == (N,)
    assert info["sub_rewards"]["time_efficiency"].shape == (N,)
    assert info["weights"].shape == (N, 5)
    envs.close()
    fv = gym.make_vec("promptnav/FleeNav-v0", num_envs=2, size=SIZE, splits_dir=splits)
    assert isinstance(fv, promptnav.FleeNavVectorEnv)
    fv.reset(seed=1)
    _, rew, *_ = fv.step(np.zeros(2, np.int64))
    assert rew.shape == (2, 4)
    fv.close()


def test_env_i_of_a_batch_is_a_single_env_with_seed_plus_i(splits):
    steps = 60
    rng = np.random.default_rng(3)
    actions = rng.integers(0, 6, size=(steps, N))
    envs = make_vec(splits)
    obs, _ = envs.reset(seed=20)
    batch = [[obs["rgb"][i]] for i in range(N)]
    batch_r = [[] for _ in range(N)]
    for t in range(steps):
        obs, rew, term, trunc, info = envs.step(actions[t])
        for i in range(N):
            batch[i].append(obs["rgb"][i])
            batch_r[i].append((rew[i], term[i], trunc[i]))
    envs.close()
    for i in range(N):
        env = gym.make("promptnav/ObjectNav-v0", size=SIZE, splits_dir=splits).unwrapped
        obs, _ = env.reset(seed=20 + i)
        single, single_r = [obs["rgb"]], []
        done = False
        for t in range(steps):
            if done:  # the batch autoresets on the next step, ignoring the action
                obs, _ = env.reset()
                r, term, trunc = np.zeros(5), False, False
            else:
                obs, r, term, trunc, _ = env.step(int(actions[t, i]))
            done = term or trunc
            single.append(obs["rgb"])
            single_r.append((r, term, trunc))
        env.close()
        np.testing.assert_array_equal(np.stack(single), np.stack(batch[i]))
        for (a, ta, ua), (b, tb, ub) in zip(single_r, batch_r[i]):
            np.testing.assert_array_equal(a, b)
            assert (ta, ua) == (tb, ub)


def test_next_step_autoreset_resets_the_ended_env_only(splits):
    envs = make_vec(splits, n=2)
    envs.reset(seed=1)
    _, rew, term, _, info = envs.step(np.array([3, 0]))  # env 0 calls End
    assert term[0] and not term[1]
    assert info["_spl"].tolist() == [True, False]
    obs, rew, term, trunc, info = envs.step(np.array([0, 0]))
    # env 0 was reset: zero reward, not done, a new episode's info; env 1 stepped
    np.testing.assert_array_equal(rew[0], np.zeros(5))
    assert not term[0] and not trunc[0]
    assert info["_episode_id"].tolist() == [True, False]
    assert info["elapsed_steps"].tolist()[0] == 0 and info["elapsed_steps"].tolist()[1] == 2
    envs.close()


def test_mo_record_episode_statistics_sums_vector_returns(splits):
    envs = MORecordEpisodeStatistics(make_vec(splits, n=2), gamma=0.99)
    envs.reset(seed=9)
    rng = np.random.default_rng(1)
    sums = np.zeros((2, 5))
    lengths = np.zeros(2, int)
    finished = 0
    prev_done = np.zeros(2, bool)
    for _ in range(200):
        _, rew, term, trunc, info = envs.step(rng.integers(0, 6, size=2))
        sums[~prev_done] += rew[~prev_done]
        lengths[~prev_done] += 1
        done = term | trunc
        if done.any():
            for i in np.flatnonzero(done):
                assert info["_episode"][i]
                np.testing.assert_allclose(info["episode"]["r"][i], sums[i], rtol=1e-5,
                                           atol=1e-6)
                assert info["episode"]["l"][i] == lengths[i]
                finished += 1
            sums[done] = 0
            lengths[done] = 0
        prev_done = done
    assert finished >= 2
    envs.close()


def test_reset_mask_and_per_env_options(splits):
    envs = make_vec(splits, n=2)
    obs0, info = envs.reset(seed=0, options={"episodes": [5, 6], "weights": [1, 0, 0, 0, 0]})
    assert info["episode_index"].tolist() == [5, 6]
    np.testing.assert_array_equal(info["weights"][1], [1, 0, 0, 0, 0])
    envs.step(np.array([1, 1]))
    obs, info = envs.reset(options={"reset_mask": np.array([False, True]), "episodes": [None, 7]})
    assert info["_episode_index"].tolist() == [False, True]
    assert info["episode_index"][1] == 7
    with pytest.raises(ValueError, match="2 envs"):
        envs.step(np.zeros(3, np.int64))
    with pytest.raises(ValueError, match="not one of the 6 actions"):
        envs.step(np.array([0, 9]))
    envs.close()


def test_stepping_releases_the_gil(splits):
    import threading

    envs = promptnav.NavVectorEnv(num_envs=2, size=SIZE, splits_dir=splits)
    envs.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 6, size=(400, 2))
    worker = threading.Thread(target=envs._env.run_actions, args=(actions,))
    worker.start()
    time.sleep(0.05)
    # while Rust steps (seconds of work), this thread runs Python; a held GIL would stop it
    spins = 0
    end = time.perf_counter() + 0.3
    while time.perf_counter() < end and worker.is_alive():
        spins += 1
    alive = worker.is_alive()
    worker.join()
    envs.close()
    assert alive, "the Rust loop ended too soon to tell"
    assert spins > 10_000, spins
