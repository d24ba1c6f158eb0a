#!/usr/bin/env python3
"""Counts the seeds on which variants come out in a given order.

Usage:
    coop sweep SCENARIO --seeds 0..30 --json | \
        python3 scripts/order_counts.py METRIC VARIANT_LOW VARIANT_MID ... [--descending]

With the default (ascending) order the first variant must have the smallest
value of METRIC on a seed (uncertainty: lower is better); with --descending
the largest (target gain: higher is better). Prints the mean and sample
standard deviation of METRIC per variant and the count of seeds in order.
Standard library only.
"""
import json
import statistics
import sys


def main(argv: list[str]) -> int:
    descending = "--descending" in argv
    args = [a for a in argv if a != "--descending"]
    if len(args) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    metric, order = args[0], args[1:]
    data = json.load(sys.stdin)
    by: dict[str, dict[int, float]] = {}
    for row in data["rows"]:
        by.setdefault(row["variant"], {})[row["seed"]] = row[metric]
    for v in order:
        if v not in by:
            print(f"unknown variant {v!r}; have {sorted(by)}", file=sys.stderr)
            return 2
    seeds = sorted(by[order[0]])
    ok = 0
    for s in seeds:
        vals = [by[v][s] for v in order]
        pairs = zip(vals, vals[1:])
        if all((a > b) if descending else (a < b) for a, b in pairs):
            ok += 1
    for v in order:
        xs = [by[v][s] for s in seeds]
        print(f"{v:20s} {metric} mean {statistics.mean(xs):.2f}  sd {statistics.stdev(xs):.2f}")
    rel = " > " if descending else " < "
    print(f"{rel.join(order)} on {ok} of {len(seeds)} seeds")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
