#!/usr/bin/env python3
"""Prints the figures table of a shipped model's TRAINING.md from its run folder(s).

Usage: scripts/training-record.py [--last N] RUN_DIR [RUN_DIR ...]

Reads RUN_DIR/metrics.jsonl (one row per PPO update, cleanrl names) and prints Markdown: env
steps, updates, training wall time (sum of rollout and update seconds), the checkpoint the run
was fine-tuned from (`init_from` in its config.toml, if any), the machine it runs on (this one:
models are shipped where they were trained), and episode-weighted means of success, SPL (PLOPL
for a FleeNav run, after `task` in its network.json), return and episode length over the last N
updates (default 40). One run gives a two-column table;
several give one row per run.
"""
import json
import os
import platform
import sys
import tomllib


def machine():
    model = platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem_gib = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return f"{os.cpu_count()} cores ({model}), {mem_gib:.0f} GiB, no GPU"


def init_from(run):
    try:
        with open(os.path.join(run, "config.toml"), "rb") as f:
            return tomllib.load(f).get("init_from", "-")
    except (OSError, tomllib.TOMLDecodeError):
        return "-"


def path_metric(run):
    """The name of the `charts/spl` figure: PLOPL for FleeNav, which has no goal to reach."""
    try:
        with open(os.path.join(run, "network.json")) as f:
            task = json.load(f).get("task")
    except (OSError, ValueError):
        task = None
    return "PLOPL" if task == "fleenav" else "SPL"


def figures(run, last_n):
    path = os.path.join(run, "metrics.jsonl")
    try:
        with open(path) as f:
            rows = [json.loads(line) for line in f if line.strip()]
    except (OSError, ValueError) as e:
        sys.exit(f"training-record: cannot read {path}: {e}")
    if not rows:
        sys.exit(f"training-record: {path} has no rows")
    wall = sum(r.get("timing/rollout_s", 0) + r.get("timing/update_s", 0) for r in rows)
    last = rows[-last_n:]

    def mean(key):
        eps = sum(r.get("charts/episodes", 0) for r in last if key in r)
        tot = sum(r[key] * r.get("charts/episodes", 0) for r in last if key in r)
        return tot / eps if eps else float("nan")

    return len(last), [
        ("env steps", f"{int(rows[-1]['global_step'])}"),
        ("updates", f"{int(rows[-1]['update'])}"),
        ("training wall time (rollouts + updates)", f"{wall / 3600:.2f} h"),
        ("fine-tuned from", init_from(run)),
        ("training success", f"{mean('charts/success'):.3f}"),
        (f"training {path_metric(run)}", f"{mean('charts/spl'):.3f}"),
        ("mean episodic return", f"{mean('charts/episodic_return'):.3f}"),
        ("mean episode length", f"{mean('charts/episodic_length'):.1f}"),
    ]


def main():
    args = sys.argv[1:]
    last_n = 40
    if args[:1] == ["--last"] and len(args) >= 2:
        last_n = int(args[1])
        args = args[2:]
    if not args or any(a.startswith("-") for a in args):
        sys.exit(__doc__)
    runs = [(run, *figures(run, last_n)) for run in args]
    if len(runs) == 1:
        _, n, items = runs[0]
        print("| | |")
        print("|---|---|")
        for i, (name, value) in enumerate(items):
            if i == 3:
                print(f"| machine | {machine()} |")
            suffix = f", last {n} updates (episode-weighted)" if i >= 4 else ""
            print(f"| {name}{suffix} | {value} |")
        return
    names = [name for name, _ in runs[0][2]]
    print(f"| run | {' | '.join(names)} |")
    print("|---" * (len(names) + 1) + "|")
    for run, _, items in runs:
        print(f"| `{os.path.basename(run.rstrip('/'))}` | {' | '.join(v for _, v in items)} |")
    print(f"\n(episode-weighted means over each run's last {last_n} updates; machine: {machine()})")


if __name__ == "__main__":
    main()
