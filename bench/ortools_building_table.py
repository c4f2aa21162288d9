#!/usr/bin/env python3
"""The Markdown table of docs/building.md's OR-Tools comparison, from the CSV files that
bench/ortools_building_compare.sh writes (any number; rows are matched by scenario name).

    python3 bench/ortools_building_table.py cmp*.csv

A cell is the scenario name without its trial number (`tower-one-soft-0` → `tower-one-soft`);
only scenarios every solver ran count. Paired ratios are taken per scenario, then averaged.
"""

import csv
import statistics
import sys
from collections import defaultdict

SOLVERS = ["baton-with", "baton-without", "ortools"]


def load(paths):
    runs = defaultdict(dict)
    for p in paths:
        for r in csv.DictReader(open(p)):
            runs[r["scenario"]][r["solver"]] = r
    return {s: v for s, v in runs.items() if all(k in v for k in SOLVERS)}


def mean_ci(xs):
    m = statistics.mean(xs)
    ci = 1.96 * statistics.stdev(xs) / len(xs) ** 0.5 if len(xs) > 1 else 0.0
    return m, ci


def main():
    runs = load(sys.argv[1:])
    cells = defaultdict(list)
    for name, v in sorted(runs.items()):
        cells[name.rsplit("-", 1)[0]].append(v)
    print("| cell | scenarios | cross-zone items | delivered: Baton with / without / OR-Tools "
          "| cost: Baton with / without / OR-Tools | OR-Tools / Baton without (paired) "
          "| Baton with / OR-Tools (paired) | seconds: Baton with / OR-Tools |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for cell, vs in cells.items():
        f = lambda s, k: [float(v[s][k]) for v in vs]
        d = [statistics.mean(f(s, "delivered")) for s in SOLVERS]
        c = [statistics.mean(f(s, "cost")) for s in SOLVERS]
        r1 = mean_ci([o / b for o, b in zip(f("ortools", "cost"), f("baton-without", "cost"))])
        r2 = mean_ci([w / o for w, o in zip(f("baton-with", "cost"), f("ortools", "cost"))])
        cross = statistics.mean(f("ortools", "cross_zone"))
        secs = (statistics.mean(f("baton-with", "seconds")), statistics.mean(f("ortools", "seconds")))
        print(f"| {cell} | {len(vs)} | {cross:.1f} | {d[0]:.1f} / {d[1]:.1f} / {d[2]:.1f} "
              f"| {c[0]:.0f} / {c[1]:.0f} / {c[2]:.0f} | {r1[0]:.3f} ± {r1[1]:.3f} "
              f"| {r2[0]:.3f} ± {r2[1]:.3f} | {secs[0]:.1f} / {secs[1]:.0f} |")
    bad = [(n, s) for n, v in runs.items() for s in SOLVERS if v[s]["valid"] != "true"]
    print(f"\nPlans checked by `baton check`: {3 * len(runs)}, invalid or unchecked: {len(bad)} {bad}")


if __name__ == "__main__":
    main()
