"""Faults: a user's exception, a KeyboardInterrupt during step and a dropped env leave no
worker thread (each holds its env's EGL context) behind. (Fork: test_fork.py.)"""

import gc
import os
import signal
import time

import gymnasium as gym
import numpy as np
import pytest

import promptnav  # noqa: F401  (registers the ids)
from conftest import SIZE


def threads() -> int:
    return len(os.listdir("/proc/self/task"))


def baseline(quiet: float = 0.3, timeout: float = 10.0) -> int:
    """The thread count once it has not changed for `quiet` seconds: threads of a closed env
    may still be winding down when a test starts."""
    end = time.time() + timeout
    count, since = threads(), time.time()
    while time.time() - since < quiet and time.time() < end:
        time.sleep(0.02)
        now = threads()
        if now != count:
            count, since = now, time.time()
    return count


@pytest.fixture(autouse=True)
def warm(splits):
    """Plays and closes one env first, so that the threads that live as long as the process
    (Mesa's rasteriser and disk-cache threads, made with the first EGL context) exist before a
    test counts threads."""
    env = gym.make("promptnav/ObjectNav-v0", size=SIZE, splits_dir=splits)
    env.reset(seed=0)
    env.step(0)
    env.close()


def settle(expected: int, timeout: float = 10.0) -> int:
    """The thread count once it is at most `expected` (or after `timeout`): a thread that was
    already winding down when the baseline was counted may be gone, but none may be added."""
    end = time.time() + timeout
    while threads() > expected and time.time() < end:
        time.sleep(0.05)
    return threads()


def make_vec(splits, n):
    return gym.make_vec("promptnav/ObjectNav-v0", num_envs=n, size=SIZE, splits_dir=splits)


def test_a_dropped_or_closed_env_leaves_no_thread(splits):
    base = baseline()
    envs = make_vec(splits, 3)
    envs.reset(seed=0)
    # one worker per env (and the renderer's own threads, if it has any)
    assert threads() >= base + 3
    del envs
    gc.collect()
    assert settle(base) <= base
    env = gym.make("promptnav/ObjectNav-v0", size=SIZE, splits_dir=splits)
    env.reset(seed=0)
    assert threads() >= base + 1
    env.close()
    assert settle(base) <= base
    with pytest.raises(RuntimeError, match="closed"):
        env.unwrapped._env.reset()


class Boom(Exception):
    pass


class Callback(gym.Wrapper):
    """A user's wrapper whose reward callback fails on the third step."""

    def __init__(self, env):
        super().__init__(env)
        self.n = 0

    def step(self, action):
        out = self.env.step(action)
        self.n += 1
        if self.n == 3:
            raise Boom("user callback failed")
        return out


def test_an_exception_in_a_user_callback_leaves_the_env_whole(splits):
    base = baseline()
    env = Callback(gym.make("promptnav/ObjectNav-v0", size=SIZE, splits_dir=splits))
    env.reset(seed=1)
    with pytest.raises(Boom):
        for _ in range(5):
            env.step(1)
    # the env is still usable, then closes cleanly
    env.step(1)
    env.close()
    assert settle(base) <= base


def test_keyboard_interrupt_during_step(splits):
    base = baseline()
    envs = make_vec(splits, 2)
    envs.reset(seed=2)
    previous = signal.signal(signal.SIGALRM, signal.default_int_handler)
    signal.setitimer(signal.ITIMER_REAL, 0.2)
    steps = 0
    try:
        with pytest.raises(KeyboardInterrupt):
            for _ in range(100_000):
                envs.step(np.array([1, 2]))
                steps += 1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert steps > 0
    # the step in flight finished in Rust: the env goes on, then closes cleanly
    obs, *_ = envs.step(np.array([0, 0]))
    assert obs["rgb"].shape == (2, SIZE, SIZE, 3)
    envs.close()
    assert settle(base) <= base
