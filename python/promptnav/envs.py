"""The promptnav navigation tasks as MO-Gymnasium environments.

``ObjectNavEnv`` / ``FleeNavEnv`` are single environments (``gymnasium.make`` /
``mo_gymnasium.make``); ``ObjectNavVectorEnv`` / ``FleeNavVectorEnv`` are the native batched
environments ``gymnasium.make_vec`` builds through ``vector_entry_point``. Both drive the same
Rust vector env (``promptnav._native.VecEnv``; the single env is one with N = 1), so a single
env and env ``i`` of a batch play the same episodes and return the same values.

The reward is a vector, one entry per objective in the task's weight order
(``reward_space``, ``reward_dim``): entry k is objective k's sub-reward plus the success reward,
which every objective shares, so that ``w @ r`` for weights ``w`` on the simplex is the scalar
reward of the Rust library (``promptnav.scalarize``). The info carries the raw sub-rewards
(``sub_rewards``), the success reward, the library's scalar (``reward``) for the episode's
weights, and the episode's metrics on its last step.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native

Size = Union[int, Tuple[int, int], str]
Obs = Dict[str, Any]
Info = Dict[str, Any]
Array = np.ndarray[Any, Any]

#: Option keys ``reset`` understands.
RESET_OPTIONS = ("episode", "weights")
VECTOR_RESET_OPTIONS = ("episodes", "weights", "reset_mask")


def default_splits_dir() -> str:
    """Where built-in splits are generated: ``$PROMPTNAV_SPLITS``, else
    ``~/.cache/promptnav/splits``."""
    return os.environ.get(
        "PROMPTNAV_SPLITS",
        os.path.join(os.path.expanduser("~"), ".cache", "promptnav", "splits"),
    )


def size_text(size: Size) -> str:
    """``WxH`` (the command line's ``--size``) from one side, ``(width, height)`` or ``WxH``."""
    if isinstance(size, str):
        return size
    if isinstance(size, (int, np.integer)):
        return f"{int(size)}x{int(size)}"
    w, h = size
    return f"{int(w)}x{int(h)}"


def _spaces(native: "_native.VecEnv") -> Tuple[spaces.Dict, spaces.Discrete, spaces.Box]:
    task = native.task
    height, width = native.size
    info = _native.task_info(task)
    obs: Dict[str, spaces.Space[Any]] = {"rgb": spaces.Box(0, 255, (height, width, 3), np.uint8)}
    if task == "objectnav":
        obs["goal"] = spaces.Discrete(len(info["categories"]))
    if native.depth:
        obs["depth"] = spaces.Box(0.0, np.inf, (height, width), np.float32)
    k = len(info["objectives"])
    reward = spaces.Box(-np.inf, np.inf, (k,), np.float64)
    return spaces.Dict(obs), spaces.Discrete(len(info["actions"])), reward


def _objectives(task: str) -> Tuple[str, ...]:
    """The task's objective names, in weight (and reward-vector) order."""
    return tuple(_native.task_info(task)["objectives"])


def _check_options(options: Optional[Dict[str, Any]], allowed: Sequence[str]) -> Dict[str, Any]:
    options = dict(options or {})
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {', '.join(unknown)}: expected {', '.join(allowed)}"
        )
    return options


def _actions(actions: Any) -> Array:
    """A batch's actions as the native env takes them (int64, one per env; their count and
    range are checked there): integers only, so no float, bool or NaN is cast, and one
    dimension, so nothing is flattened."""
    a = np.asarray(actions)
    if a.dtype.kind not in "iu" or not np.can_cast(a.dtype, np.int64):
        raise TypeError(f"actions must be integers (int64 or narrower), not {a.dtype}")
    if a.ndim != 1:
        raise ValueError(f"actions has shape {a.shape}: expected one action per env")
    return a.astype(np.int64)


def _native_env(task: str, num_envs: int, split: Optional[str], episodes: Optional[str],
                houses: Optional[str], size: Size, action_mode: str, quality: str,
                seed: int, weights: Any, splits_dir: Optional[str],
                depth: bool, render_mode: Optional[str], physics: str) -> "_native.VecEnv":
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode '{render_mode}': expected None or rgb_array")
    if split is not None and episodes is not None:
        raise ValueError("give split (a built-in split name) or episodes (a file), not both")
    source = os.fspath(episodes) if episodes is not None else (split or "val-mini")
    if split is not None and os.path.exists(split):
        raise ValueError(f"split '{split}' names a file: pass it as episodes=")
    return _native.VecEnv(
        task, source, num_envs=num_envs, size=size_text(size), mode=action_mode,
        quality=quality, seed=seed, houses=None if houses is None else os.fspath(houses),
        splits_dir=splits_dir or default_splits_dir(), weights=weights,
        depth=bool(depth), physics=physics)


class NavEnv(gym.Env[Obs, Any]):
    """One promptnav navigation env (see the module doc).

    Args:
        task: ``objectnav`` or ``fleenav``.
        split: a built-in episode split (``val-mini``, ``val``, ``test``, ``robothor-like``,
            ``train-easy``; ``name@version`` insists on a version). Default ``val-mini``.
        episodes: an episodes JSONL file instead of a split (houses beside it unless
            ``houses`` is given).
        houses: the folder of the episodes' house files.
        size: observation side, ``(width, height)`` or ``"WxH"``, in pixels.
        action_mode: ``physics`` (MuJoCo dynamics) or ``kinematic`` (AI2-THOR-like teleport
            with a swept collision check).
        quality: render preset: ``fast``, ``default`` (MuJoCo's) or ``pretty``.
        seed: seeds the episode stream until ``reset(seed=...)`` restarts it.
        weights: the episode weights (on the simplex) until ``reset`` gets others; they set
            ``info["reward"]`` and are what a weight-conditioned policy is fed.
        render_mode: ``None`` or ``rgb_array`` (the current observation frame).
        splits_dir: where built-in splits are generated (default ``default_splits_dir()``).
        depth: also observe ``depth``, float32 (H, W) in metres, from the same render.
        physics: ``reference`` (a 0.01 s MuJoCo step, the published tables' physics) or
            ``fast`` (a 0.02 s step with the wheels' rotor inertia: about 2.3x fewer MuJoCo
            steps per action; ``docs/decisions.md#physics-profiles``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, task: str = "objectnav", split: Optional[str] = None,
                 episodes: Optional[str] = None, houses: Optional[str] = None,
                 size: Size = 224, action_mode: str = "physics", quality: str = "fast",
                 seed: int = 0, weights: Any = None, render_mode: Optional[str] = None,
                 splits_dir: Optional[str] = None, depth: bool = False,
                 physics: str = "reference"):
        self._env = _native_env(task, 1, split, episodes, houses, size, action_mode, quality,
                                seed, weights, splits_dir, depth, render_mode, physics)
        self.task, self.render_mode = task, render_mode
        self.observation_space, self.action_space, self.reward_space = _spaces(self._env)
        self.reward_dim = self.reward_space.shape[0]
        self.objectives = _objectives(task)
        self._rgb: Optional[np.ndarray] = None

    @property
    def split(self) -> str:
        """The episode list's label (``val-mini@1``, ``custom:<hash>``)."""
        return self._env.split

    @property
    def num_episodes(self) -> int:
        """Number of episodes in the list."""
        return self._env.num_episodes

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[Obs, Info]:
        """Starts an episode: ``options["episode"]`` (index or id; default: the next of the
        env's seeded stream) with ``options["weights"]`` (default: the previous ones)."""
        opts = _check_options(options, RESET_OPTIONS)
        obs, info = self._env.reset_one(seed=seed, episode=opts.get("episode"),
                                        weights=opts.get("weights"))
        # after the native reset, which checks the seed (a ValueError or TypeError naming it)
        super().reset(seed=None if seed is None else int(seed))
        self._rgb = obs["rgb"]
        return obs, info

    def step(self, action: Any) -> Tuple[Obs, Array, bool, bool, Info]:
        """One action; the reward is the vector (see the module doc)."""
        obs, reward, term, trunc, info = self._env.step_one(action)
        self._rgb = obs["rgb"]
        return obs, reward, term, trunc, info

    def render(self) -> Optional[Array]:
        """The current observation frame (``render_mode="rgb_array"``)."""
        if self.render_mode == "rgb_array":
            return None if self._rgb is None else self._rgb.copy()
        return None

    def close(self) -> None:
        self._env.close()
        super().close()


class ObjectNavEnv(NavEnv):
    """``promptnav/ObjectNav-v0``: find an object of the goal category and call End near it."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="objectnav", **kwargs)


class FleeNavEnv(NavEnv):
    """``promptnav/FleeNav-v0``: get as far from the start as possible, then call End."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="fleenav", **kwargs)


class NavVectorEnv(VectorEnv[Obs, Array, Array]):
    """N promptnav envs stepped together in Rust threads, the GIL released (see the module
    doc). Autoreset: Gymnasium's next-step mode. Observations, rewards ``(N, K)`` and
    info arrays come straight from the Rust buffers. Arguments as :class:`NavEnv`, plus
    ``num_envs``; env ``i``'s episode stream starts from ``seed + i``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, task: str = "objectnav", split: Optional[str] = None,
                 episodes: Optional[str] = None, houses: Optional[str] = None,
                 size: Size = 224, action_mode: str = "physics", quality: str = "fast",
                 seed: int = 0, weights: Any = None, render_mode: Optional[str] = None,
                 splits_dir: Optional[str] = None, depth: bool = False,
                 physics: str = "reference"):
        self._env = _native_env(task, num_envs, split, episodes, houses, size, action_mode,
                                quality, seed, weights, splits_dir, depth, render_mode, physics)
        self.task, self.num_envs, self.render_mode = task, num_envs, render_mode
        self.single_observation_space, self.single_action_space, self.reward_space = _spaces(
            self._env)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.reward_dim = self.reward_space.shape[0]
        self.objectives = _objectives(task)
        self._rgb: Optional[np.ndarray] = None

    def _obs(self, batch: Obs) -> Obs:
        self._rgb = batch["rgb"]
        if self.task != "objectnav":
            del batch["goal"]
        return batch

    def reset(self, *, seed: Union[int, List[Optional[int]], None] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[Obs, Info]:
        """Resets every env (or those ``options["reset_mask"]`` selects): env ``i`` with seed
        ``seed + i`` (or ``seed[i]``), episode ``options["episodes"][i]`` and weights
        ``options["weights"]`` (one vector for all, or one per env)."""
        opts = _check_options(options, VECTOR_RESET_OPTIONS)
        n = self.num_envs
        mask = opts.get("reset_mask")
        episodes = opts.get("episodes")
        w = opts.get("weights")
        seeds = seed if seed is None or isinstance(seed, (int, np.integer)) else list(seed)
        # one vector for every env, or one per env (the native env refuses deeper nesting)
        weights = None if w is None else list(w) if np.ndim(w) == 2 else [w] * n
        # the native env checks the seeds (env i: seed + i) and every other option
        batch, info = self._env.reset(
            mask=None if mask is None else [bool(m) for m in np.asarray(mask).reshape(-1)],
            seed=seeds, episodes=None if episodes is None else list(episodes), weights=weights)
        if not isinstance(seeds, list):
            super().reset(seed=None if seeds is None else int(seeds))
        return self._obs(batch), info

    def step(self, actions: Any) -> Tuple[Obs, Array, Array, Array, Info]:
        """One action per env (next-step autoreset)."""
        batch, rewards, term, trunc, info = self._env.step(_actions(actions), autoreset=True)
        return self._obs(batch), rewards, term, trunc, info

    def render(self) -> Optional[Tuple[Array, ...]]:
        """Each env's current frame (``render_mode="rgb_array"``)."""
        if self.render_mode == "rgb_array" and self._rgb is not None:
            return tuple(self._rgb.copy())
        return None

    def close_extras(self, **kwargs: Any) -> None:
        self._env.close()


class ObjectNavVectorEnv(NavVectorEnv):
    """The native batched ``promptnav/ObjectNav-v0``."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, task="objectnav", **kwargs)


class FleeNavVectorEnv(NavVectorEnv):
    """The native batched ``promptnav/FleeNav-v0``."""

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, task="fleenav", **kwargs)


def register() -> None:
    """Registers ``promptnav/ObjectNav-v0`` and ``promptnav/FleeNav-v0`` (idempotent)."""
    for name, single, vector in (
        ("ObjectNav", "ObjectNavEnv", "ObjectNavVectorEnv"),
        ("FleeNav", "FleeNavEnv", "FleeNavVectorEnv"),
    ):
        env_id = f"promptnav/{name}-v0"
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"promptnav.envs:{single}",
            vector_entry_point=f"promptnav.envs:{vector}",
            # the task cuts its own episodes (the step limit), reported as truncation
            max_episode_steps=None,
            # Gymnasium's passive checker wants a scalar reward; this is a vector (MO) env
            disable_env_checker=True,
        )
