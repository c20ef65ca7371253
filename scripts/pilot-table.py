#!/usr/bin/env python3
"""Prints the pilot table of evaluations of a promptable policy beside the Prioritized set.

Usage: scripts/pilot-table.py EVAL_DIR/gap.json [EVAL_DIR/gap.json ...]

Each EVAL_DIR is one `promptnav eval` of a promptable policy and `baseline:…` together (the
gap report, gap.json, and the table, table.json, beside it). One Markdown row per promptable
method: its uniform configuration's success, SPL, oracle-stop success, stopped-wrong and give-up
shares and safety per step (with the Prioritized uniform policy's in brackets), how many of its
×10 configurations are best on their own sub-reward or inside the interval of the best, and
the hypervolume ratio of its configuration means against the Prioritized set's.
"""
import json
import os
import sys


def cell(row, column):
    for c in row["cells"]:
        if c["column"] == column:
            return c["mean"]
    return float("nan")


def share(row, mode):
    for s in row.get("failures", {}).get("shares", []):
        if s["mode"] == mode:
            return s["mean"]
    return float("nan")


def uniform(rows, method):
    return next(r for r in rows if r["method"] == method and r["prioritized"] is None)


def main(paths):
    print("| pilot | success | SPL | oracle-stop | stopped wrong | give-ups | safety / step "
          "(Prioritized) | ×10 best or tied | hypervolume ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for path in paths:
        gap = json.load(open(path))
        table = json.load(open(os.path.join(os.path.dirname(path), "table.json")))
        rows = table["rows"]
        base = uniform(rows, gap["prioritized"])
        for g in gap["gaps"]:
            u = uniform(rows, g["promptable"])
            best = next((c for c in table.get("prompt_counts", [])
                         if c["method"] == g["promptable"] and c["factor"] == 10), None)
            tied = f"{best['best_or_tied']} of {best['configs']}" if best else "–"
            give_up = u.get("failures", {}).get("give_up", {}).get("mean", float("nan"))
            name = os.path.basename(os.path.dirname(path))
            print(f"| {name} | {cell(u, 'success'):.3f} | {cell(u, 'spl'):.3f} "
                  f"| {u['failures']['oracle_stop_success']['mean']:.3f} "
                  f"| {share(u, 'stopped_wrong'):.3f} | {give_up:.3f} "
                  f"| {u['safety_per_step']['mean']:.4f} ({base['safety_per_step']['mean']:.4f}) "
                  f"| {tied} | {g['hypervolume_ratio']:.2f} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
