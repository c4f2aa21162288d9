//! The paper's Fig. 6 experiment, one run at a time, for `baton.sweep.fig6`.
//!
//! [`fig6_runs`] lists the runs of `baton experiment fig6` (the library's [`Fig6::runs`], with
//! its seeds), and [`fig6_run`] performs one ([`run_one`]) and returns its `results.csv` row as
//! a dict. The sweep hands each run to a Ray task, so the rows are those of the command line
//! whatever the number of workers: a run's result depends only on its spec.

use crate::detach;
use baton_sim::experiment::{csv_row, run_one, Fig6, Mode, RunResult, RunSpec, CSV_HEADER};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The columns of `results.csv`, in order.
#[pyfunction]
pub fn fig6_columns() -> Vec<&'static str> {
    CSV_HEADER.split(',').collect()
}

/// The runs of `baton experiment fig6 --trials T --items N,… --robots R --seed S`, in the
/// command's order (sizes as given, then trials, then with transfers before without), each a
/// dict `{items, trial, seed, transfers}`.
#[pyfunction]
#[pyo3(signature = (trials = 50, items = None, robots = 80, seed = 1))]
pub fn fig6_runs<'py>(
    py: Python<'py>,
    trials: usize,
    items: Option<Vec<usize>>,
    robots: usize,
    seed: u64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let mut exp = Fig6::paper();
    exp.trials = trials;
    exp.robots = robots;
    exp.base_seed = seed;
    if let Some(sizes) = items {
        exp.sizes = sizes;
    }
    if exp.trials == 0 || exp.robots == 0 || exp.sizes.contains(&0) {
        return Err(PyValueError::new_err(
            "trials, robots and every number of items must be at least 1",
        ));
    }
    for (i, n) in exp.sizes.iter().enumerate() {
        if exp.sizes[..i].contains(n) {
            return Err(PyValueError::new_err(format!("items lists {n} twice")));
        }
    }
    exp.runs()
        .into_iter()
        .map(|r| {
            let d = PyDict::new(py);
            d.set_item("items", r.items)?;
            d.set_item("trial", r.trial)?;
            d.set_item("seed", r.seed)?;
            d.set_item("transfers", r.transfers)?;
            Ok(d)
        })
        .collect()
}

/// Simulates one run of the experiment on the paper's grid with `robots` robots and checks its
/// history; returns its `results.csv` row as a dict (columns of [`fig6_columns`]; `transfers`
/// is "on" or "off" as in the file). `parallel=False` keeps the planner's bids on one thread,
/// as the command does when it runs several simulations at once (results are the same).
#[pyfunction]
#[pyo3(signature = (items, trial, seed, transfers, robots = 80, *, improve_per_minute = 0.0,
                    parallel = false))]
#[allow(clippy::too_many_arguments)]
pub fn fig6_run<'py>(
    py: Python<'py>,
    items: usize,
    trial: usize,
    seed: u64,
    transfers: bool,
    robots: usize,
    improve_per_minute: f64,
    parallel: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if items == 0 || robots == 0 {
        return Err(PyValueError::new_err("items and robots must be at least 1"));
    }
    let spec = RunSpec {
        items,
        trial,
        seed,
        transfers,
        mode: Mode::Online,
        reading: Default::default(),
    };
    let mut exp = Fig6 {
        robots,
        ..Fig6::paper()
    };
    exp.sim.improve_per_minute = improve_per_minute;
    exp.sim.planner.auction.parallel = parallel;
    let r = detach::run(py, move || run_one(spec, &exp))?;
    row(py, &r)
}

/// Columns of whole numbers in `results.csv`; [`TEXT`] columns are text, `valid` and
/// `timed_out` booleans, the rest floats.
const WHOLE: [&str; 7] = [
    "items",
    "trial",
    "seed",
    "late_items",
    "transfers_made",
    "delivered",
    "improve_iterations",
];

/// Columns of text in `results.csv`.
const TEXT: [&str; 3] = ["transfers", "mode", "window"];

/// The run's `results.csv` row, from the library's own CSV writer ([`csv_row`]), so the columns
/// and their values are exactly the file's.
fn row<'py>(py: Python<'py>, r: &RunResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let line = csv_row(r);
    for (name, text) in CSV_HEADER.split(',').zip(line.split(',')) {
        let bad = || PyValueError::new_err(format!("results.csv column {name}: {text:?}"));
        match name {
            _ if TEXT.contains(&name) => d.set_item(name, text)?,
            "valid" | "timed_out" => d.set_item(name, text == "true")?,
            _ if WHOLE.contains(&name) => {
                d.set_item(name, text.parse::<u64>().map_err(|_| bad())?)?
            }
            _ => d.set_item(name, text.parse::<f64>().map_err(|_| bad())?)?,
        }
    }
    Ok(d)
}
