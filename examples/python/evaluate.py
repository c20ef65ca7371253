#!/usr/bin/env python3
"""Evaluate a promptnav policy from Python, cleanrl-style: one file, flags for everything, a
native batched env, MO-Gymnasium's episode statistics, a CSV of finished episodes.

    .venv/bin/python examples/python/evaluate.py --total-steps 4000 --num-envs 4
    .venv/bin/python examples/python/evaluate.py --policy random --weights 0,0,1,0,0

The policy is a shipped checkpoint (default models/objectnav-codebook) stepped through
``promptnav.Policy``, or ``random``. Each episode is played under ``--weights`` (the reward
weights the promptable policy is conditioned on); the scalar return is MO-Gymnasium's linear
scalarisation of the vector return with the same weights.
"""

import argparse
import csv
import os
import time

import gymnasium as gym
import numpy as np
from mo_gymnasium.wrappers.vector import MORecordEpisodeStatistics

import promptnav


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", default="models/objectnav-codebook",
                   help="a checkpoint folder, or 'random'")
    p.add_argument("--split", default="val-mini", help="built-in episode split")
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--total-steps", type=int, default=4000, help="env steps over all envs")
    p.add_argument("--weights", default="0.2,0.2,0.2,0.2,0.2",
                   help="reward weights in objective order, on the simplex")
    p.add_argument("--size", type=int, default=None,
                   help="frame side (default: the policy's input size, else 64)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--csv", default=None, help="write finished episodes here")
    return p.parse_args()


def main() -> None:
    args = parse_args()
    weights = np.array([float(w) for w in args.weights.split(",")])
    n = args.num_envs
    policies = None
    if args.policy != "random":
        policies = [promptnav.Policy(args.policy) for _ in range(n)]
    size = args.size or (policies[0].input_size if policies else 64)
    envs = MORecordEpisodeStatistics(
        gym.make_vec("promptnav/ObjectNav-v0", num_envs=n, split=args.split, size=size,
                     seed=args.seed))
    obs, _ = envs.reset(seed=args.seed, options={"weights": weights})
    rng = np.random.default_rng(args.seed)
    if policies:
        for i, p in enumerate(policies):
            p.reset(seed=args.seed + i)
    starting = np.zeros(n, bool)
    episodes = []
    t0 = time.perf_counter()
    for _ in range(max(args.total_steps // n, 1)):
        if policies:
            for i in np.flatnonzero(starting):  # next-step autoreset: a new episode begins
                policies[i].reset(seed=int(rng.integers(1 << 62)))
            actions = np.array([
                p.act(obs["rgb"][i], goal=int(obs["goal"][i]), weights=weights)
                for i, p in enumerate(policies)
            ])
        else:
            actions = rng.integers(0, 6, size=n)
        obs, rewards, term, trunc, info = envs.step(actions)
        starting = term | trunc
        for i in np.flatnonzero(info.get("_episode", np.zeros(n, bool))):
            vector_return = info["episode"]["r"][i]
            episodes.append({
                "success": float(info["success"][i]),
                "spl": float(info["spl"][i]),
                "length": int(info["episode"]["l"][i]),
                "collisions": int(info["collisions"][i]),
                "scalar_return": float(vector_return @ weights),
                **{o: float(v) for o, v in zip(envs.unwrapped.objectives, vector_return)},
            })
    elapsed = time.perf_counter() - t0
    envs.close()
    steps = max(args.total_steps // n, 1) * n
    print(f"{steps} env steps in {elapsed:.1f} s ({steps / elapsed:.0f} steps/s), "
          f"{len(episodes)} episodes finished")
    if episodes:
        for k in ("success", "spl", "length", "collisions", "scalar_return"):
            print(f"  mean {k}: {np.mean([e[k] for e in episodes]):.3f}")
    if args.csv:
        os.makedirs(os.path.dirname(os.path.abspath(args.csv)), exist_ok=True)
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(episodes[0]) if episodes else ["success"])
            w.writeheader()
            w.writerows(episodes)


if __name__ == "__main__":
    main()
