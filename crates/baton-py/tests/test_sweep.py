"""`baton.sweep` on a local Ray runtime: Fig. 6 gives the command line's rows, and a sweep's
table does not depend on the number of workers."""

import os
import subprocess
import sys
import textwrap

import pytest

import baton

# The local runtime lives on 127.0.0.1 (see baton.sweep.LOOPBACK_ENV), set before Ray loads.
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
pd = pytest.importorskip("pandas")
ray = pytest.importorskip("ray")

from baton import sweep  # noqa: E402

# Measured on the wall clock, so never equal between two runs.
WALL = ["planning_seconds_total", "latency_mean_us", "latency_p99_us", "latency_max_us"]


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    assert all(n["NodeManagerAddress"] == "127.0.0.1" for n in ray.nodes())
    yield
    ray.shutdown()


def test_fig6_gives_the_rows_of_baton_experiment_fig6(cli, tmp_path):
    cli("experiment", "fig6", "--trials", "2", "--items", "20,40", "--out", tmp_path)
    expected = pd.read_csv(tmp_path / "results.csv")
    got = sweep.fig6(trials=2, items=[20, 40])
    assert list(got.columns) == list(expected.columns) == baton.fig6_columns()
    assert len(got) == 8
    same = [c for c in expected.columns if c not in WALL]
    for c in same:
        assert list(got[c]) == list(expected[c]), c
    assert got["valid"].all()


def square(config):
    sc = baton.generate_grid(config["items"], robots=config["robots"], seed=config["seed"])
    plan = baton.solve(sc, transfers=config["transfers"], parallel=False)
    return {**config, "cost": plan.cost, "transfers_made": plan.summary["transfers"]}


def test_a_sweep_gives_the_same_table_on_one_worker_and_on_two():
    configs = [
        {"items": n, "robots": 6, "seed": s, "transfers": t}
        for n in (8, 16) for s in (1, 2) for t in (True, False)
    ]
    one = sweep.run(configs, square, workers=1)
    two = sweep.run(configs, square, workers=2)
    pd.testing.assert_frame_equal(one, two)
    assert list(one.columns) == ["items", "robots", "seed", "transfers", "cost", "transfers_made"]
    assert list(one["seed"]) == [c["seed"] for c in configs]
    direct = [square(c)["cost"] for c in configs]
    assert list(one["cost"]) == direct


def test_a_local_runtime_started_by_the_sweep_stays_on_loopback():
    script = textwrap.dedent(
        """
        from baton import sweep
        frame = sweep.run([1, 2, 3], lambda c: {"c": c, "sq": c * c}, num_cpus=1)
        import ray
        print(list(frame["sq"]), {n["NodeManagerAddress"] for n in ray.nodes()})
        sweep.shutdown()
        """
    )
    env = {k: v for k, v in os.environ.items() if k != "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env=env, check=True, timeout=300).stdout
    assert out.strip() == "[1, 4, 9] {'127.0.0.1'}"


def test_without_ray_the_sweep_says_how_to_install_it():
    script = textwrap.dedent(
        """
        import sys
        sys.modules["ray"] = None  # as if Ray were not installed
        from baton import sweep
        try:
            sweep.run([1], lambda c: {"c": c})
        except ImportError as e:
            print(e)
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout
    assert "pip install './crates/baton-py[ray]'" in out
