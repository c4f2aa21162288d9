"""Baton: online pickup-and-delivery planning with transfers for robot fleets.

The auction of Coltin & Veloso, *Online Pickup and Delivery Planning with Transfers for Mobile
Robots*, from Python. Every function calls the Rust library's own code, the code the ``baton``
command line runs, so the same scenario and options give the same plans and totals.

>>> import baton
>>> sc = baton.Scenario.from_file("examples/tiny-grid.json")   # doctest: +SKIP
>>> plan = baton.solve(sc)                                      # doctest: +SKIP
>>> baton.check(sc, plan).valid                                 # doctest: +SKIP
True

Names:

- ``Scenario``: read (``from_json``, ``from_file``), build (``Scenario(map=...)``,
  ``add_robot``, ``add_item``), validate and write (``to_json``) ``baton-scenario/1``.
- ``solve``, ``check``, ``simulate``, ``generate_grid``, ``lower_bound``, ``summarize``.
- ``Plan``, ``History``, ``Report``, ``Violation``: what they return.
- ``OnlinePlanner`` and ``Answer``: the online planner, request by request.
- ``ScenarioError``, ``PlanError`` (both ``FormatError``, carrying ``problems``, a list of
  ``Problem``), ``RequestError`` and ``InternalError``.
- ``baton.sweep``: experiment sweeps as Ray tasks (``pip install './crates/baton-py[ray]'``).
"""

from ._baton import (
    Answer,
    FormatError,
    History,
    InternalError,
    OnlinePlanner,
    Plan,
    PlanError,
    Problem,
    Report,
    RequestError,
    Scenario,
    ScenarioError,
    Violation,
    __version__,
    check,
    fig6_columns,
    fig6_run,
    fig6_runs,
    generate_grid,
    lower_bound,
    simulate,
    solve,
    summarize,
)

__all__ = [
    "Answer",
    "FormatError",
    "History",
    "InternalError",
    "OnlinePlanner",
    "Plan",
    "PlanError",
    "Problem",
    "Report",
    "RequestError",
    "Scenario",
    "ScenarioError",
    "Violation",
    "__version__",
    "check",
    "fig6_columns",
    "fig6_run",
    "fig6_runs",
    "generate_grid",
    "lower_bound",
    "simulate",
    "solve",
    "summarize",
]
