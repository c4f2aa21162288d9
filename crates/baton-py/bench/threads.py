"""Measures what releasing the GIL buys: four solves on four threads against one solve alone.

    python crates/baton-py/bench/threads.py [ITEMS] [ROBOTS]

Each solve runs with parallel=False (its bids on its own thread), so the only parallelism is
the threads'. Prints the wall time of one solve (best of three), of four solved one after
another, and of four on four threads at once, and the ratio four-threaded / one. With the GIL
held the threads would take turns (ratio about 4); on n free cores it is about 4 / n.
"""

import os
import sys
import threading
import time

import baton


def main():
    items = int(sys.argv[1]) if len(sys.argv) > 1 else 160
    robots = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    scenarios = [baton.generate_grid(items, robots=robots, seed=s) for s in range(4)]

    def one(sc):
        return baton.solve(sc, parallel=False)

    alone = []
    for _ in range(3):
        t0 = time.perf_counter()
        one(scenarios[0])
        alone.append(time.perf_counter() - t0)
    single = min(alone)

    t0 = time.perf_counter()
    for sc in scenarios:
        one(sc)
    serial = time.perf_counter() - t0

    threads = [threading.Thread(target=one, args=(sc,)) for sc in scenarios]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    four = time.perf_counter() - t0

    print(f"{items} items, {robots} robots, {os.cpu_count()} cores")
    print(f"one solve:               {single:.3f} s")
    print(f"four, one after another: {serial:.3f} s ({serial / single:.2f} x one)")
    print(f"four on four threads:    {four:.3f} s ({four / single:.2f} x one)")


if __name__ == "__main__":
    main()
