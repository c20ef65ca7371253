#!/usr/bin/env python3
"""Prints the figures table of a shipped model's TRAINING.md from its run folder.

Usage: scripts/training-record.py RUN_DIR [LAST_UPDATES]

Reads RUN_DIR/metrics.jsonl (one row per PPO update, cleanrl names) and prints a Markdown table:
env steps, updates, training wall time (sum of rollout and update seconds), the machine it
runs on (this one: models are shipped where they were trained), and episode-weighted means of
success, SPL, return and episode length over the last LAST_UPDATES updates (default 40).
"""
import json
import os
import platform
import sys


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


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    run = sys.argv[1]
    last_n = int(sys.argv[2]) if len(sys.argv) == 3 else 40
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

    print("| | |")
    print("|---|---|")
    print(f"| env steps | {int(rows[-1]['global_step'])} |")
    print(f"| updates | {int(rows[-1]['update'])} |")
    print(f"| training wall time (rollouts + updates) | {wall / 3600:.2f} h |")
    print(f"| machine | {machine()} |")
    print(f"| training success, last {len(last)} updates (episode-weighted) | {mean('charts/success'):.3f} |")
    print(f"| training SPL, last {len(last)} updates | {mean('charts/spl'):.3f} |")
    print(f"| mean episodic return, last {len(last)} updates | {mean('charts/episodic_return'):.3f} |")
    print(f"| mean episode length, last {len(last)} updates | {mean('charts/episodic_length'):.1f} |")


if __name__ == "__main__":
    main()
