"""Experiment sweeps as Ray tasks: the paper's Fig. 6, or any grid of planner runs.

``run(configs, fn)`` calls ``fn(config)`` for every config as one Ray task and gathers the
rows into a pandas DataFrame, in the order of ``configs``. ``fig6(...)`` is the paper's
experiment on top of it, one task per simulated run, with the columns of ``results.csv``
that ``baton experiment fig6`` writes.

Where it runs:

- ``address=None`` (the default): a Ray runtime already started in this process (by
  ``ray.init``), or else a local one on this machine's cores, started on first use and kept
  for the next sweep (``shutdown()`` stops it). When this module imports Ray for a local
  runtime, the runtime listens on the loopback address only.
- ``address="auto"`` or ``"ray://host:10001"``: an existing cluster; every node needs this
  package installed (``pip install './crates/baton-py[ray]'``), or pass a Ray
  ``runtime_env`` to ``ray.init`` yourself before the sweep.

A sweep is reproducible: a run's result depends only on its config (the scenario generator
and planner are seeded, and the planner's result does not depend on threads), and rows come
back in config order, so the same configs give the same table whatever the number of workers
(``workers=1`` runs one task at a time). Only wall-clock columns (planning time, latency)
differ between runs.

Ray (and pandas) are an optional extra: ``pip install './crates/baton-py[ray]'``.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Union

from . import _baton

__all__ = ["run", "fig6", "shutdown", "INSTALL"]

#: How to install what the sweeps need.
INSTALL = "pip install './crates/baton-py[ray]'  (from the repository's root)"

Row = Dict[str, Any]


#: Ray reads this when it is imported; "0" makes a runtime it starts live on the loopback
#: address (127.0.0.1) instead of the machine's network address.
LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _ray(local: bool = False):
    import os
    import sys

    if local and "ray" not in sys.modules:
        # A local runtime only talks to itself: keep its traffic on the loopback interface.
        os.environ.setdefault(LOOPBACK_ENV, "0")
    try:
        import ray
    except ImportError as e:
        raise ImportError(
            "baton.sweep runs its tasks on Ray, which is not installed; install the optional "
            f"extra with: {INSTALL}"
        ) from e
    return ray


def _pandas():
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            f"baton.sweep returns pandas DataFrames; install pandas (or: {INSTALL})"
        ) from e
    return pandas


def _connect(ray, address: Optional[str], num_cpus: Optional[int]) -> None:
    """Joins the Ray runtime the sweep should use (see the module's docs)."""
    if ray.is_initialized():
        return
    if address is None:
        ray.init(
            num_cpus=num_cpus,
            include_dashboard=False,
            log_to_driver=False,
            logging_level="warning",
        )
    else:
        ray.init(address=address, logging_level="warning")


def shutdown() -> None:
    """Stops the Ray runtime a sweep started (or joined) in this process."""
    ray = _ray()
    if ray.is_initialized():
        ray.shutdown()


def _ship_by_value(ray, fn) -> None:
    """Ships the module that defines ``fn`` with it, unless it is baton's own or ``__main__``
    (which cloudpickle already ships): a function from a test file or a notebook helper then
    runs on workers that cannot import that module."""
    import sys

    name = getattr(fn, "__module__", None)
    if not name or name == "__main__" or name == "baton" or name.startswith("baton."):
        return
    module = sys.modules.get(name)
    if module is not None:
        ray.cloudpickle.register_pickle_by_value(module)


def _call(fn: Callable[[Any], Union[Row, List[Row]]], config: Any) -> List[Row]:
    out = fn(config)
    if isinstance(out, dict):
        return [out]
    rows = list(out)
    if not all(isinstance(r, dict) for r in rows):
        raise TypeError("a sweep function returns a dict (one row) or a list of dicts")
    return rows


def run(
    configs: Iterable[Any],
    fn: Callable[[Any], Union[Row, List[Row]]],
    address: Optional[str] = None,
    *,
    workers: Optional[int] = None,
    num_cpus: Optional[int] = None,
    columns: Optional[Sequence[str]] = None,
    progress: Optional[Callable[[int, int], None]] = None,
):
    """Runs ``fn(config)`` for every config as a Ray task; returns a pandas DataFrame.

    ``fn`` returns one row (a dict) or a list of rows; put in them the parameters you want as
    columns (``{**config, "cost": ...}``). Rows come in the order of ``configs``, whatever order
    the tasks finish in. ``fn`` is shipped to the workers with the module that defines it (by
    value, so workers need only ``baton`` installed), and must be deterministic for the table
    to be reproducible.

    - ``address``: ``None`` for the local (or already started) runtime, ``"auto"`` or
      ``"ray://host:port"`` for a cluster.
    - ``workers``: at most this many tasks at once (default: as many as Ray schedules, one per
      CPU); the table is the same for any value.
    - ``num_cpus``: CPUs of a local runtime started here (default: all cores).
    - ``columns``: the DataFrame's column order (default: the rows' keys, first seen first).
    - ``progress(done, total)``: called as tasks finish.
    """
    ray = _ray(local=address is None)
    pd = _pandas()
    configs = list(configs)
    if workers is not None and workers < 1:
        raise ValueError("workers must be at least 1")
    _connect(ray, address, num_cpus)
    _ship_by_value(ray, fn)
    task = ray.remote(num_cpus=1, max_retries=0)(_call)
    fn_ref = ray.put(fn)
    results: List[Optional[List[Row]]] = [None] * len(configs)
    pending: Dict[Any, int] = {}
    limit = workers or len(configs) or 1
    next_config = 0
    done = 0
    try:
        while next_config < len(configs) or pending:
            while next_config < len(configs) and len(pending) < limit:
                pending[task.remote(fn_ref, configs[next_config])] = next_config
                next_config += 1
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                results[pending.pop(ref)] = ray.get(ref)
                done += 1
                if progress is not None:
                    progress(done, len(configs))
    except BaseException:
        # Ctrl-C or a failed task: do not leave the rest of the sweep running.
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    rows = [row for rs in results for row in (rs or [])]
    frame = pd.DataFrame(rows)
    if columns is not None:
        frame = frame.reindex(columns=list(columns))
    return frame


def _fig6_task(config: Dict[str, Any]) -> Row:
    """One run of the paper's Fig. 6 (a module-level function, so Ray ships it by name)."""
    return _baton.fig6_run(
        config["items"],
        config["trial"],
        config["seed"],
        config["transfers"],
        config["robots"],
        improve_per_minute=config.get("improve_per_minute", 0.0),
    )


def fig6(
    trials: int = 50,
    items: Iterable[int] = range(20, 241, 20),
    address: Optional[str] = None,
    *,
    robots: int = 80,
    seed: int = 1,
    improve_per_minute: float = 0.0,
    workers: Optional[int] = None,
    num_cpus: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
):
    """The paper's Fig. 6 experiment (``baton experiment fig6``) as Ray tasks.

    Every size × trial is simulated online with and without transfers on the same seeded
    scenario and its history re-checked, one Ray task per run. Returns a DataFrame with the
    columns of ``results.csv`` (``baton.fig6_columns()``), one row per run in the command's
    order: sizes as given, then trials, then transfers ``"on"`` before ``"off"``. The same
    arguments give the rows of ``baton experiment fig6 --trials T --items N,… --robots R
    --seed S`` (costs identical; planning time and latency are wall-clock measurements).
    """
    specs = _baton.fig6_runs(trials, list(items), robots, seed)
    configs = [
        dict(spec, robots=robots, improve_per_minute=improve_per_minute) for spec in specs
    ]
    return run(
        configs,
        _fig6_task,
        address,
        workers=workers,
        num_cpus=num_cpus,
        columns=_baton.fig6_columns(),
        progress=progress,
    )
