//! The package's functions: `solve`, `check`, `simulate`, `generate_grid`, `lower_bound`.
//!
//! Each is the library call the command line makes for the same command, with the same option
//! mapping (`baton solve`, `baton check`, `baton simulate`, `baton generate grid`), so the same
//! scenario and options give the same plan, history and totals. Long calls run through
//! [`crate::detach::run`]: without the GIL, and interruptible by Ctrl-C.

use crate::convert::to_value;
use crate::detach;
use crate::errors::{with_problems, Problem, ScenarioError};
use crate::plan::{plan_arg, History, Plan, Report};
use crate::scenario::{scenario_arg, Scenario};
use baton::auction::{solve as auction_solve, AuctionOptions, TransferScope};
use baton::check::{check as check_plan, check_history};
use baton::format::plan_file;
use baton::improve::{improve as run_improver, Budget, ImproveOptions};
use baton::model::{TransferChooser, WindowKind};
use baton::units::Time;
use baton_sim::faults::parse_faults;
use baton_sim::generate::{lower_bound as grid_lower_bound, paper_grid, GridSpec};
use baton_sim::sim::{simulate as run_sim, SimConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::time::{Duration, Instant};

/// The improver's budget, as `baton solve --improve SECONDS | --improve-iterations N`.
fn budget(seconds: Option<f64>, iterations: Option<u64>) -> PyResult<Option<Budget>> {
    match (seconds, iterations) {
        (Some(_), Some(_)) => Err(PyValueError::new_err(
            "give `improve` (seconds) or `improve_iterations`, not both",
        )),
        (Some(s), None) if !(s.is_finite() && s >= 0.0) => Err(PyValueError::new_err(format!(
            "`improve` takes a number of seconds ≥ 0, not {s}"
        ))),
        (Some(s), None) => Ok(Some(Budget::Time(Duration::from_secs_f64(s)))),
        (None, Some(n)) => Ok(Some(Budget::Iterations(n))),
        (None, None) => Ok(None),
    }
}

/// Plans every item of `scenario` offline with the auction (as `baton solve`); `improve`
/// seconds (or `improve_iterations`) of the schedule improver follow when given.
#[pyfunction]
#[pyo3(signature = (scenario, transfers = true, improve = None, seed = 1, *,
                    improve_iterations = None, parallel = true))]
pub fn solve(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    transfers: bool,
    improve: Option<f64>,
    seed: u64,
    improve_iterations: Option<u64>,
    parallel: bool,
) -> PyResult<Plan> {
    let sc = scenario_arg(py, scenario)?;
    let opts = AuctionOptions {
        transfers,
        joint: transfers,
        cache: true,
        parallel,
    };
    let budget = budget(improve, improve_iterations)?;
    let (file, reasons, stats) = detach::run(py, move || {
        let (mut sched, stats) = auction_solve(&sc, opts);
        if let Some(b) = budget {
            let io = ImproveOptions { transfers, seed };
            run_improver(&sc, &mut sched, b, io);
        }
        let reasons: Vec<(String, String)> = sched
            .rejected
            .iter()
            .map(|r| {
                let id = sc.items.get(r.item).map_or("?", |it| it.id.as_str());
                (id.to_string(), r.reason.clone())
            })
            .collect();
        (plan_file(&sc, &sched), reasons, stats)
    })?;
    Ok(Plan {
        file,
        reasons,
        stats: Some(stats),
    })
}

/// Checks a plan (or, with `history=True`, an executed history) against its scenario with the
/// independent checker, as `baton check [--history]`.
#[pyfunction]
#[pyo3(signature = (scenario, plan, history = false))]
pub fn check(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    plan: &Bound<'_, PyAny>,
    history: bool,
) -> PyResult<Report> {
    let sc = scenario_arg(py, scenario)?;
    let file = plan_arg(py, plan)?;
    let report = detach::run(py, move || {
        if history {
            check_history(&sc, &file)
        } else {
            check_plan(&sc, &file)
        }
    })?;
    Ok(Report::of(&report))
}

fn scope(name: &str) -> PyResult<TransferScope> {
    match name {
        "all" => Ok(TransferScope::All),
        "touched" => Ok(TransferScope::Touched),
        _ => Err(PyValueError::new_err(format!(
            "transfer_scope is \"all\" or \"touched\", not {name:?}"
        ))),
    }
}

fn positive(name: &str, v: f64) -> PyResult<Time> {
    if v.is_finite() && v > 0.0 {
        Ok(Time(v))
    } else {
        Err(PyValueError::new_err(format!(
            "`{name}` must be a finite time > 0, got {v}"
        )))
    }
}

/// Runs `scenario` online in simulated time, as `baton simulate`: each item requested at its
/// `release`, robots driving the plans, `faults` injected (a dict or JSON text as in
/// `--faults`), the history re-checked. `seed` seeds the random fault draws.
#[pyfunction]
#[pyo3(signature = (scenario, transfers = true, faults = None, seed = 0, *,
                    report_interval = 1.0, delay_threshold = 5.0, dead_timeout = 10.0,
                    improve_per_minute = 0.0, transfer_scope = "all"))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    transfers: bool,
    faults: Option<&Bound<'_, PyAny>>,
    seed: u64,
    report_interval: f64,
    delay_threshold: f64,
    dead_timeout: f64,
    improve_per_minute: f64,
    transfer_scope: &str,
) -> PyResult<Py<History>> {
    let mut sc = (*scenario_arg(py, scenario)?).clone();
    if !sc.stations.is_empty() {
        let warnings = PyModule::import(py, "warnings")?;
        warnings.call_method1(
            "warn",
            ("`stations` are not simulated yet: hand-overs there are simultaneous",),
        )?;
        sc.stations.clear();
    }
    let interval = positive("report_interval", report_interval)?;
    // The simulator reports every interval, busy or idle (see baton::format::bounds).
    if let Some(why) = baton::format::bounds::too_long_to_simulate(&sc, report_interval) {
        return Err(PyValueError::new_err(why));
    }
    let mut cfg = SimConfig {
        report_interval: interval,
        seed,
        improve_per_minute,
        ..SimConfig::default()
    };
    cfg.planner.auction.transfers = transfers;
    cfg.planner.auction.joint = transfers;
    cfg.planner.transfer_scope = scope(transfer_scope)?;
    cfg.planner.delay_threshold = positive("delay_threshold", delay_threshold)?;
    cfg.planner.dead_timeout = positive("dead_timeout", dead_timeout)?;
    if let Some(f) = faults.filter(|f| !f.is_none()) {
        let text = match f.cast::<PyString>() {
            Ok(s) => s.extract::<String>()?,
            Err(_) => to_value(f, "faults")?.to_string(),
        };
        cfg.faults = parse_faults(&text, &sc).map_err(|e| fault_error(py, &e.to_string()))?;
    }
    let (out, report, wall) = detach::run(py, move || {
        let started = Instant::now();
        let out = run_sim(&sc, &cfg);
        let wall = started.elapsed().as_secs_f64();
        let report = check_history(&sc, &out.history);
        (out, report, wall)
    })?;
    let history = History {
        latencies: out.latencies,
        end_time: out.end_time.0,
        timed_out: out.timed_out,
        accepted: out.accepted,
        report,
        wall_seconds: wall,
    };
    let base = Plan {
        file: out.history,
        reasons: Vec::new(),
        stats: Some(out.auction),
    };
    Py::new(py, PyClassInitializer::from(base).add_subclass(history))
}

fn fault_error(py: Python<'_>, message: &str) -> PyErr {
    with_problems::<ScenarioError>(
        py,
        "the fault spec cannot be used",
        vec![Problem {
            code: "invalid_faults".into(),
            path: "faults".into(),
            message: message.to_string(),
            hint: "see `baton simulate --help` for the fault spec".into(),
        }],
    )
}

/// The paper's grid scenario (as `baton generate grid`): a 30×30-block grid, `robots` robots
/// with stations, capacity 3, budget 5, soft 10-minute windows (`hard=True`: hard ones),
/// K_late = 50. The same seed gives the same scenario.
#[pyfunction]
#[pyo3(signature = (items, robots = 80, seed = 1, hard = false, chooser = "paper"))]
pub fn generate_grid(
    py: Python<'_>,
    items: usize,
    robots: usize,
    seed: u64,
    hard: bool,
    chooser: &str,
) -> PyResult<Scenario> {
    if robots == 0 {
        return Err(PyValueError::new_err("`robots` must be at least 1"));
    }
    if items > baton::format::bounds::MAX_ITEMS {
        return Err(PyValueError::new_err(format!(
            "`items` is at most {}",
            baton::format::bounds::MAX_ITEMS
        )));
    }
    let mut spec = GridSpec::paper(items, robots);
    if hard {
        spec.windows = WindowKind::Hard;
    }
    spec.chooser = match chooser {
        "paper" => TransferChooser::Paper,
        "meeting" => TransferChooser::Meeting,
        _ => {
            return Err(PyValueError::new_err(format!(
                "chooser is \"paper\" or \"meeting\", not {chooser:?}"
            )))
        }
    };
    let sc = detach::quiet(py, || paper_grid(&spec, seed))?;
    Ok(Scenario::from_model(sc))
}

/// A cost no schedule of `scenario` can beat (the bound `baton solve` prints): every robot
/// drives from its start to its station, and every soft-window item is at least as late as its
/// direct trip at the fleet's top speed makes it.
#[pyfunction]
pub fn lower_bound(py: Python<'_>, scenario: &Bound<'_, PyAny>) -> PyResult<f64> {
    let sc = scenario_arg(py, scenario)?;
    detach::quiet(py, || grid_lower_bound(&sc))
}

/// `plan` (a `Plan`, a dict or JSON text; a dict may leave `summary` out) with its `summary`
/// recomputed from its entries under `scenario`'s parameters, as the simulator totals an
/// executed history.
#[pyfunction]
pub fn summarize(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    plan: &Bound<'_, PyAny>,
) -> PyResult<Plan> {
    let sc = scenario_arg(py, scenario)?;
    let mut file = if plan.cast::<Plan>().is_ok() || plan.is_instance_of::<PyString>() {
        plan_arg(py, plan)?
    } else {
        let mut v = to_value(plan, "plan")?;
        if let Some(obj) = v.as_object_mut() {
            obj.entry("summary")
                .or_insert_with(|| serde_json::json!(baton::format::Summary::default()));
        }
        let text = PyString::new(py, &v.to_string());
        plan_arg(py, text.as_any())?
    };
    file.summary = baton::format::summary::summarize(&sc, &file);
    Ok(Plan::of_file(file))
}
