#!/usr/bin/env python3
"""The Python layer's speed against the Rust env's on the same work, in one run.

`python_env_steps_per_s`: one env (64x64) through `gymnasium.make` (its wrappers included),
a Python loop calling `reset` when an episode ends; `python_vec_env_steps_per_s`: 8 envs
through `gymnasium.make_vec` (the native VectorEnv, next-step autoreset). Each is set beside
the same action sequence played by the same Rust vector env without Python
(`VecEnv.run_actions`), as `*_rust` and the ratio `*_ratio` (target >= 0.9). The figures are
merged into the JSON file given (default results/bench.json), written atomically.

    .venv/bin/python scripts/python-bench.py [--steps 3000] [--json results/bench.json]
"""

import argparse
import json
import os
import platform
import tempfile
import time

import gymnasium as gym
import numpy as np

import promptnav

SIZE = 64


def actions(steps: int, n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 6, size=(steps, n), dtype=np.int64)


def rust_seconds(n: int, acts: np.ndarray, splits: str) -> float:
    env = promptnav.NavVectorEnv(num_envs=n, size=SIZE, splits_dir=splits, seed=0)
    try:
        env._env.run_actions(acts[:50])  # warm-up: houses compiled, contexts made
        return env._env.run_actions(acts[50:])
    finally:
        env.close()


def python_single_seconds(acts: np.ndarray, splits: str) -> float:
    env = gym.make("promptnav/ObjectNav-v0", size=SIZE, splits_dir=splits, seed=0)
    done = True
    try:
        def play(rows):
            nonlocal done
            for a in rows[:, 0]:
                if done:
                    env.reset()
                    done = False
                else:
                    _, _, term, trunc, _ = env.step(int(a))
                    done = term or trunc
        play(acts[:50])
        t = time.perf_counter()
        play(acts[50:])
        return time.perf_counter() - t
    finally:
        env.close()


def python_vec_seconds(n: int, acts: np.ndarray, splits: str) -> float:
    envs = gym.make_vec("promptnav/ObjectNav-v0", num_envs=n, size=SIZE, splits_dir=splits,
                        seed=0)
    try:
        envs.reset()
        for row in acts[:50]:
            envs.step(row)
        t = time.perf_counter()
        for row in acts[50:]:
            envs.step(row)
        return time.perf_counter() - t
    finally:
        envs.close()


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="batched steps per measurement")
    ap.add_argument("--json", default="results/bench.json")
    ap.add_argument("--splits", default=promptnav.default_splits_dir())
    a = ap.parse_args()
    figures = {}
    for key, n in (("python_env_steps_per_s", 1), ("python_vec_env_steps_per_s", 8)):
        steps = a.steps if n == 1 else max(a.steps // n, 100)
        acts = actions(steps + 50, n, seed=n)
        py_s = python_single_seconds(acts, a.splits) if n == 1 else python_vec_seconds(
            n, acts, a.splits)
        rust_s = rust_seconds(n, acts, a.splits)
        work = steps * n
        figures[key] = round(work / py_s, 1)
        figures[f"{key}_rust"] = round(work / rust_s, 1)
        figures[f"{key}_ratio"] = round(rust_s / py_s, 3)
        print(f"{key}: {work / py_s:.1f} (Rust, same work: {work / rust_s:.1f}; "
              f"ratio {rust_s / py_s:.3f})", flush=True)
    figures["python_vec_env_envs"] = 8
    # the same key `promptnav bench` writes: a results file names the machine it came from
    figures["cpu"] = cpu_model()
    out = {}
    if os.path.exists(a.json):
        with open(a.json) as f:
            out = json.load(f)
    out.update(figures)
    folder = os.path.dirname(os.path.abspath(a.json))
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(out, f, indent=2, sort_keys=True)
        f.write("\n")
    os.replace(tmp, a.json)
    print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
