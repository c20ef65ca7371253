"""promptnav from Python: the Promptable Behaviors navigation benchmark (ObjectNav and
FleeNav in MuJoCo, procedural houses, EGL rendering) as MO-Gymnasium environments.

Importing the package registers ``promptnav/ObjectNav-v0`` and ``promptnav/FleeNav-v0``::

    import gymnasium as gym, mo_gymnasium as mo_gym, promptnav
    env = mo_gym.make("promptnav/ObjectNav-v0", split="val-mini", size=64)
    envs = gym.make_vec("promptnav/ObjectNav-v0", num_envs=8, size=64)  # native, batched

Also: :func:`generate` (a house and its MJCF), :func:`render` (a frame of a house),
:class:`Policy` (a shipped checkpoint), :func:`scalarize` (the library's scalar reward).
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Tuple

# Mesa's llvmpipe rasterises each frame on the thread that renders it, as in the `promptnav`
# binary (`render::camera::rasterise_on_rendering_thread`: the same pixels, small frames about
# twice as fast); a value the caller set is kept. Mesa reads it when the first context opens.
os.environ.setdefault("LP_NUM_THREADS", "0")

from . import _native
from ._native import Policy, emit, episode_seed, scalarize
from .envs import (
    FleeNavEnv,
    FleeNavVectorEnv,
    NavEnv,
    NavVectorEnv,
    ObjectNavEnv,
    ObjectNavVectorEnv,
    default_splits_dir,
    register,
)

__version__: str = _native.__version__

__all__ = [
    "FleeNavEnv",
    "FleeNavVectorEnv",
    "NavEnv",
    "NavVectorEnv",
    "ObjectNavEnv",
    "ObjectNavVectorEnv",
    "Policy",
    "default_splits_dir",
    "emit",
    "episode_seed",
    "generate",
    "register",
    "render",
    "scalarize",
    "task_info",
]


def generate(seed: int, rooms: Tuple[int, int] = (1, 3), split: str = "train",
             layout: str = "procthor", index: int = 0) -> Tuple[Dict[str, Any], str]:
    """House ``index`` of the set ``promptnav generate --seed SEED --rooms A..B --split SPLIT
    --layout LAYOUT`` writes, as ``(house, mjcf)``: the house spec as a dict and the MJCF text
    (``mujoco.MjModel.from_xml_string(mjcf)`` loads it)."""
    return _native.generate(seed, rooms=rooms, split=split, layout=layout, index=index)


def render(house: Any, pose: Any = None, size: Any = 224, kind: str = "rgb") -> Any:
    """One frame of ``house`` (a house dict or a house file) from ``pose`` (``[x, y, yaw_deg]``
    or ``[x, y, yaw_deg, pitch_deg]``; default its start pose) at ``size`` (one side,
    ``(width, height)`` or ``"WxH"``): ``rgb`` → uint8 (H, W, 3); ``depth`` → float32 (H, W) in
    metres; ``seg`` → ``(labels, legend)``, int32 (H, W) indices into ``legend`` (−1 for
    nothing), each entry ``{"id", "category", "rgb", "pixels"}``."""
    from .envs import size_text

    return _native.render(house, pose=None if pose is None else [float(v) for v in pose],
                          size=size_text(size), kind=kind)


def task_info(task: str) -> Dict[str, List[str]]:
    """A task's ``objectives`` (weight order), ``actions`` (official order) and target
    ``categories``."""
    return _native.task_info(task)


register()
