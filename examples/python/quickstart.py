"""Baton from Python, start to finish: solve the office example, check the plan, simulate it
online, then run a small Fig. 6 sweep on Ray and plot it with matplotlib.

    pip install './crates/baton-py[ray]' matplotlib
    python examples/python/quickstart.py [--trials 3] [--items 20,40,60] [--out out/python]

Writes fig6.csv and fig6.png into --out. See docs/python.md.
"""

import argparse
from pathlib import Path

import baton
from baton import sweep

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--items", default="20,40,60")
    ap.add_argument("--robots", type=int, default=80)
    ap.add_argument("--address", default=None, help='Ray cluster ("auto", "ray://host:port")')
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "python")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    # 1. Solve a scenario file offline, with and without transfers, and check the plans.
    sc = baton.Scenario.from_file(ROOT / "examples" / "office.json")
    for transfers in (True, False):
        plan = baton.solve(sc, transfers=transfers)
        report = baton.check(sc, plan)
        print(f"transfers {'on ' if transfers else 'off'}: cost {plan.cost:.1f}, "
              f"{plan.summary['transfers']} transfers, valid: {report.valid}")
    print(f"lower bound: {baton.lower_bound(sc):.1f}")

    # 2. The same scenario online: items requested at their release times.
    history = baton.simulate(sc)
    print(f"online: cost {history.cost:.1f}, delivered {history.summary['delivered']}, "
          f"mean latency {history.latency['mean_us']:.0f} µs, valid: {history.valid}")

    # 3. A scenario built in Python, and the error a bad one gets.
    built = baton.Scenario(map={"kind": "grid", "width": 6, "height": 6})
    built.add_robot("r1", "0,0", 2, end="0,0")
    built.add_item("box", "2,3", "6,6", earliest=0, latest=20)
    print(f"built: {baton.solve(built)}")
    built.add_item("bad", "7,7", "1,1", earliest=5, latest=1)
    try:
        built.validate()
    except baton.ScenarioError as e:
        for p in e.problems:
            print(f"  [{p.code}] {p.path}: {p.message}")

    # 4. The paper's Fig. 6, small, as Ray tasks (a local runtime unless --address).
    items = [int(n) for n in args.items.split(",")]
    frame = sweep.fig6(trials=args.trials, items=items, robots=args.robots,
                       address=args.address)
    frame.to_csv(args.out / "fig6.csv", index=False)
    means = frame.groupby(["items", "transfers"])["cost"].mean().unstack()
    print(means)
    plot(means, args.out / "fig6.png")
    sweep.shutdown()


def plot(means, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(means.index, means["on"], marker="o", label="with transfers")
    ax.plot(means.index, means["off"], marker="s", label="without transfers")
    ax.set_xlabel("items")
    ax.set_ylabel("mean cost (online)")
    ax.set_title("Fig. 6, online, from baton.sweep")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
