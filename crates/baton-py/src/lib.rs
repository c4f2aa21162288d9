//! # baton-py: Baton from Python
//!
//! The `baton` Python package: a PyO3 extension (`baton._baton`, an abi3 wheel for CPython
//! 3.9 and later, built by maturin) under the pure-Python package in `python/baton/`, which
//! re-exports it and adds `baton.sweep` (experiment sweeps as Ray tasks). Every call is the
//! library's own function, the one the command line calls for the same command, so results
//! match `baton solve`, `baton check`, `baton simulate` and `baton experiment fig6`.
//!
//! ```text
//! import baton
//! sc = baton.Scenario.from_file("examples/tiny-grid.json")
//! plan = baton.solve(sc, transfers=True)
//! assert baton.check(sc, plan).valid
//! print(plan.cost, plan.summary)
//! ```
//!
//! (Python, so not a doctest: see `tests/` for the package's pytest suite and docs/python.md.)
//!
//! ## Why the crate has no Rust tests
//! A Python extension leaves the Python symbols to the interpreter that loads it: maturin
//! builds it with PyO3's `extension-module` feature (set in `pyproject.toml`, not in
//! `Cargo.toml`), and a Rust test binary of it would have to link libpython instead. So the
//! crate is a workspace member (one lock file, `cargo clippy -p baton-py`, and `cargo test
//! --workspace` compiles it) with `test = false` and `doctest = false`: nothing to link, nothing
//! to run. Its tests are the Python tests in `tests/`, run by `scripts/test` against the wheel
//! that `pip install ./crates/baton-py` builds.
//!
//! ## Layout
//! - [`errors`]: the exceptions (`ScenarioError`, `PlanError`, `RequestError`,
//!   `InternalError`) and `Problem`.
//! - [`detach`]: long calls on a worker thread without the GIL, interruptible by Ctrl-C, panics
//!   caught.
//! - [`convert`]: JSON values between Python objects and `serde_json`.
//! - [`scenario`]: `Scenario` (read, build, validate, write).
//! - [`plan`]: `Plan`, `History`, `Report`, `Violation`.
//! - [`calls`]: `solve`, `check`, `simulate`, `generate_grid`, `lower_bound`.
//! - [`online`]: `OnlinePlanner` and its `Answer`.
//! - [`experiment`]: one run of the paper's Fig. 6 at a time, for `baton.sweep`.
//! - [`optional`]: importing pandas and Ray with an install hint.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod calls;
pub mod convert;
pub mod detach;
pub mod errors;
pub mod experiment;
pub mod online;
pub mod optional;
pub mod plan;
pub mod scenario;

use pyo3::prelude::*;

/// The extension module `baton._baton`; the `baton` package re-exports every name.
#[pymodule]
fn _baton(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("FormatError", py.get_type::<errors::FormatError>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("PlanError", py.get_type::<errors::PlanError>())?;
    m.add("RequestError", py.get_type::<errors::RequestError>())?;
    m.add("InternalError", py.get_type::<errors::InternalError>())?;
    m.add_class::<errors::Problem>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<plan::History>()?;
    m.add_class::<plan::Report>()?;
    m.add_class::<plan::Violation>()?;
    m.add_class::<online::OnlinePlanner>()?;
    m.add_class::<online::Answer>()?;
    m.add_function(wrap_pyfunction!(calls::solve, m)?)?;
    m.add_function(wrap_pyfunction!(calls::check, m)?)?;
    m.add_function(wrap_pyfunction!(calls::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(calls::generate_grid, m)?)?;
    m.add_function(wrap_pyfunction!(calls::lower_bound, m)?)?;
    m.add_function(wrap_pyfunction!(calls::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::fig6_columns, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::fig6_runs, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::fig6_run, m)?)?;
    Ok(())
}
