"""The single envs: registration, spaces, the Gymnasium checker, determinism, and the
scalarisation contract with MO-Gymnasium's LinearReward."""

import gymnasium as gym
import mo_gymnasium as mo_gym
import numpy as np
import pytest
from mo_gymnasium.wrappers import LinearReward

import promptnav
from conftest import SIZE


def make(splits, task="ObjectNav", **kw):
    return gym.make(f"promptnav/{task}-v0", size=SIZE, splits_dir=splits, **kw)


def test_both_ids_make_with_gymnasium_and_mo_gymnasium(splits):
    for task, k in (("ObjectNav", 5), ("FleeNav", 4)):
        env = mo_gym.make(f"promptnav/{task}-v0", size=SIZE, splits_dir=splits)
        u = env.unwrapped
        assert isinstance(u, promptnav.NavEnv)
        assert u.reward_dim == k and u.reward_space.shape == (k,)
        assert env.action_space == gym.spaces.Discrete(6)
        rgb = env.observation_space["rgb"]
        assert rgb.shape == (SIZE, SIZE, 3) and rgb.dtype == np.uint8
        if task == "ObjectNav":
            assert env.observation_space["goal"] == gym.spaces.Discrete(16)
        else:
            assert "goal" not in env.observation_space.spaces
        obs, info = env.reset(seed=3)
        assert env.observation_space.contains(obs)
        obs, r, term, trunc, info = env.step(0)
        assert r.shape == (k,) and r.dtype == np.float64
        assert set(info["sub_rewards"]) == set(u.objectives)
        env.close()
        gym_env = make(splits, task)
        assert isinstance(gym_env.unwrapped, promptnav.NavEnv)
        gym_env.close()


def test_the_same_seed_gives_the_same_episode_step_for_step(splits):
    def run(seed):
        env = make(splits)
        obs, info = env.reset(seed=seed)
        frames, rewards = [obs["rgb"]], []
        rng = np.random.default_rng(7)
        for _ in range(40):
            obs, r, term, trunc, info = env.step(int(rng.integers(0, 6)))
            frames.append(obs["rgb"])
            rewards.append(r)
            if term or trunc:
                obs, info = env.reset()
                frames.append(obs["rgb"])
        env.close()
        return info["episode_index"], np.stack(frames), np.stack(rewards)

    a, b, c = run(11), run(11), run(12)
    assert a[0] == b[0]
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    # another seed picks other episodes (or at least other frames)
    assert a[0] != c[0] or not np.array_equal(a[1][:1], c[1][:1])


@pytest.mark.parametrize("task, weights", [("ObjectNav", [0.1, 0.2, 0.3, 0.15, 0.25]),
                                           ("FleeNav", [0.1, 0.4, 0.3, 0.2])])
def test_linear_reward_gives_the_rust_scalar(splits, task, weights):
    weights = np.array(weights)
    env = LinearReward(make(splits, task).unwrapped, weight=weights)
    env.reset(seed=5, options={"weights": weights})
    rng = np.random.default_rng(0)
    for _ in range(120):
        _, scalar, term, trunc, info = env.step(int(rng.integers(0, 6)))
        subs = [info["sub_rewards"][o] for o in env.unwrapped.objectives]
        rust = promptnav.scalarize(task.lower(), list(weights), subs, info["success_reward"])
        # the env's own scalar (the library's, for the episode's weights) and LinearReward's
        assert scalar == pytest.approx(rust, abs=1e-12)
        assert info["reward"] == pytest.approx(rust, abs=1e-12)
        if term or trunc:
            env.reset(options={"weights": weights})
    env.close()


def test_reset_options_pick_the_episode_and_weights(splits):
    env = make(splits).unwrapped
    _, info = env.reset(options={"episode": 3, "weights": [0.0, 0.0, 1.0, 0.0, 0.0]})
    assert info["episode_index"] == 3
    np.testing.assert_array_equal(info["weights"], [0, 0, 1, 0, 0])
    episode_id = info["episode_id"]
    _, info = env.reset(options={"episode": episode_id})
    assert info["episode_index"] == 3
    # weights stay until changed
    np.testing.assert_array_equal(info["weights"], [0, 0, 1, 0, 0])
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"epsiode": 1})
    with pytest.raises(ValueError, match="out of range"):
        env.reset(options={"episode": 10_000})
    env.close()


def test_render_returns_the_observation_frame(splits):
    env = make(splits, render_mode="rgb_array")
    obs, _ = env.reset(seed=1)
    np.testing.assert_array_equal(env.render(), obs["rgb"])
    obs, *_ = env.step(1)
    np.testing.assert_array_equal(env.render(), obs["rgb"])
    env.close()


def test_the_episode_end_carries_the_metrics_and_failure_mode(splits):
    env = make(splits).unwrapped
    env.reset(seed=2)
    _, r, term, trunc, info = env.step(3)  # End at the start: stops wrong (or succeeds)
    assert term and not trunc
    assert info["episode_length"] == 1
    for k in ("spl", "spl_geodesic", "distance_to_goal", "path_length", "goal_seen",
              "goal_reached", "stopped_wrong", "timed_out"):
        assert k in info, k
    assert info["stopped_wrong"] == (info["success"] == 0.0)
    with pytest.raises(RuntimeError, match="needs reset"):
        env.step(0)
    env.close()


def test_kinematic_mode_and_quality_are_options(splits):
    env = make(splits, action_mode="kinematic", quality="pretty").unwrapped
    env.reset(seed=4)
    _, _, _, _, info = env.step(0)
    assert "sub_rewards" in info
    env.close()
    with pytest.raises(ValueError, match="action mode"):
        make(splits, action_mode="teleport")
    with pytest.raises(ValueError, match="quality"):
        make(splits, quality="ultra")


def test_the_fast_physics_is_an_option_that_changes_only_how_actions_play_out(splits):
    def play(physics):
        env = make(splits, physics=physics).unwrapped
        obs, _ = env.reset(seed=5)
        infos = [env.step(a)[4] for a in (0, 1, 0, 2, 0, 3)]
        env.close()
        return obs["rgb"], infos

    (rgb_ref, ref), (rgb_fast, fast) = play("reference"), play("fast")
    # the same episode from the same first frame, played out by another integration
    assert np.array_equal(rgb_ref, rgb_fast)
    assert [i["action_success"] for i in ref] == [i["action_success"] for i in fast]
    assert ref[-1]["path_length"] != fast[-1]["path_length"]
    if all(i["action_success"] and not i["collided"] for i in ref + fast):
        assert abs(ref[-1]["path_length"] - fast[-1]["path_length"]) < 0.02
    with pytest.raises(ValueError, match="physics"):
        make(splits, physics="coarse")


def test_depth_is_observed_from_the_same_render_as_rgb(splits):
    import json
    import os

    env = make(splits, depth=True).unwrapped
    assert env.observation_space["depth"].shape == (SIZE, SIZE)
    obs, info = env.reset(seed=6)
    assert env.observation_space.contains(obs)
    episode = json.loads(env._env.episodes_json()[info["episode_index"]])
    start = episode["start"]
    pose = [start["x"], start["y"], start["yaw_deg"], start["pitch_deg"]]
    house = os.path.join(splits, "val-mini", "houses", f"{info['house']}.json")
    # the env's first frame is the frame `promptnav.render` draws from the episode's start
    np.testing.assert_array_equal(obs["rgb"], promptnav.render(house, pose=pose, size=SIZE))
    np.testing.assert_allclose(obs["depth"], promptnav.render(house, pose=pose, size=SIZE,
                                                              kind="depth"), rtol=1e-6)
    obs, *_ = env.step(1)
    assert obs["depth"].dtype == np.float32 and obs["depth"].min() > 0
    env.close()
    plain = make(splits).unwrapped
    assert "depth" not in plain.observation_space.spaces
    assert "depth" not in plain.reset(seed=6)[0]
    plain.close()
