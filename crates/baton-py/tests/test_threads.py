"""Long calls release the GIL (other Python threads run meanwhile) and Ctrl-C interrupts them."""

import subprocess
import sys
import textwrap
import threading

import baton


def test_other_threads_run_while_a_solve_does():
    sc = baton.generate_grid(120, robots=40, seed=3)
    inside = threading.Event()
    result = {}

    def work():
        inside.set()
        result["plan"] = baton.solve(sc, parallel=False)

    t = threading.Thread(target=work)
    t.start()
    inside.wait()
    ticks = 0
    while t.is_alive():
        ticks += 1
    t.join()
    # With the GIL held for the whole solve this loop could not run at all while the solve
    # did; released, it spins all the way through.
    assert ticks > 10_000
    assert result["plan"].summary["delivered"] == 120


def test_threads_solving_together_get_the_results_of_solving_alone():
    scenarios = [baton.generate_grid(30, robots=10, seed=s) for s in range(4)]
    alone = [baton.solve(sc).to_json() for sc in scenarios]
    together = [None] * 4

    def work(k):
        together[k] = baton.solve(scenarios[k]).to_json()

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert together == alone


def test_ctrl_c_interrupts_a_long_solve():
    script = textwrap.dedent(
        """
        import os, signal, threading, baton
        sc = baton.generate_grid(600, robots=80, seed=1)
        threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        try:
            baton.solve(sc, improve=60)
        except KeyboardInterrupt:
            print("interrupted")
        else:
            print("finished")
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert proc.stdout.strip() == "interrupted", proc.stderr
