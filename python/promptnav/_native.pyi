"""Type stubs of the extension module built from crates/promptnav-py (PyO3)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "VecEnv",
    "Policy",
    "generate",
    "render",
    "emit",
    "task_info",
    "scalarize",
    "episode_seed",
    "__version__",
]

__version__: str

_Info = Dict[str, Any]
_House = Union[Dict[str, Any], str, PathLike[str]]

@final
class VecEnv:
    """N navigation envs on Rust worker threads (the single env is N = 1)."""

    def __new__(
        cls,
        task: str,
        episodes: str,
        num_envs: int = 1,
        size: str = "224x224",
        mode: str = "physics",
        quality: str = "fast",
        seed: int = 0,
        houses: Optional[str] = None,
        splits_dir: str = ".promptnav/splits",
        weights: Optional[Sequence[float]] = None,
        depth: bool = False,
        physics: str = "reference",
    ) -> "VecEnv": ...
    @property
    def num_envs(self) -> int: ...
    @property
    def depth(self) -> bool: ...
    @property
    def task(self) -> str: ...
    @property
    def size(self) -> Tuple[int, int]:
        """(height, width)."""
    @property
    def split(self) -> str: ...
    @property
    def num_episodes(self) -> int: ...
    @property
    def closed(self) -> bool: ...
    def episodes_json(self) -> List[str]: ...
    def reset(
        self,
        mask: Optional[Sequence[bool]] = None,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        episodes: Optional[Sequence[Optional[Union[int, str]]]] = None,
        weights: Optional[Sequence[Optional[Sequence[float]]]] = None,
    ) -> Tuple[Dict[str, npt.NDArray[Any]], _Info]:
        """(obs, info); obs: rgb (N, H, W, 3) uint8, goal (N,) int64, depth (N, H, W)."""
    def step(
        self, actions: npt.NDArray[np.int64], autoreset: bool = True
    ) -> Tuple[
        Dict[str, npt.NDArray[Any]],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        _Info,
    ]:
        """(obs, rewards (N, K), terminated, truncated, info)."""
    def reset_one(
        self,
        seed: Optional[int] = None,
        episode: Optional[Union[int, str]] = None,
        weights: Optional[Sequence[float]] = None,
    ) -> Tuple[Dict[str, Any], _Info]:
        """A single env's reset: obs (rgb (H, W, 3), goal int, depth) and plain info."""
    def step_one(
        self, action: int
    ) -> Tuple[Dict[str, Any], npt.NDArray[np.float64], bool, bool, _Info]:
        """A single env's step: (obs, reward (K,), terminated, truncated, info)."""
    def run_actions(self, actions: npt.NDArray[np.int64]) -> float:
        """Plays (T, N) actions in Rust with next-step autoreset; returns the seconds."""
    def close(self) -> None: ...

@final
class Policy:
    """A trained checkpoint stepped one observation at a time."""

    def __new__(
        cls,
        path: Union[str, PathLike[str]],
        task: str = "objectnav",
        end_gate: Optional[float] = None,
        end_head: Optional[float] = None,
        end_override: Optional[float] = None,
    ) -> "Policy": ...
    @property
    def input_size(self) -> int: ...
    @property
    def task(self) -> str: ...
    def reset(self, seed: int = 0) -> None: ...
    def act(
        self,
        rgb: npt.NDArray[np.uint8],
        goal: Optional[int] = None,
        weights: Optional[Sequence[float]] = None,
    ) -> int: ...

def generate(
    seed: int,
    rooms: Tuple[int, int] = ...,
    split: str = "train",
    layout: str = "procthor",
    index: int = 0,
) -> Tuple[Dict[str, Any], str]: ...
def emit(house: _House, quality: str = "fast") -> str: ...
def render(
    house: _House,
    pose: Optional[Sequence[float]] = None,
    size: str = "224x224",
    kind: str = "rgb",
) -> Union[
    npt.NDArray[np.uint8],
    npt.NDArray[np.float32],
    Tuple[npt.NDArray[np.int32], List[Dict[str, Any]]],
]:
    """rgb: uint8 (H, W, 3); depth: float32 (H, W) metres; seg: (labels, legend)."""
def task_info(task: str) -> Dict[str, List[str]]: ...
def scalarize(
    task: str, weights: Sequence[float], sub_rewards: Sequence[float], success_reward: float
) -> float: ...
def episode_seed(run_seed: int, episode_id: str) -> int:
    """The seed `promptnav eval --seed RUN_SEED` plays the episode with."""
