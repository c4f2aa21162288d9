//! `baton.Plan`, `baton.History` and `baton.Report`: what solving, simulating and checking
//! return, as Python objects over the library's `baton-plan/1` wire types.
//!
//! A plan's JSON is the library's own writer ([`baton::format::write_plan`]), so `to_json()` is
//! byte for byte what `baton solve --out` writes (less the final newline, which `save` adds).

use crate::convert::serialized;
use crate::errors::plan_error;
use baton::check::Report as LibReport;
use baton::format::{read_plan, write_plan, ActionKindWire, PlanFile};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::PathBuf;

/// A schedule (`baton-plan/1`): each robot's actions with times, rejected items, totals.
#[pyclass(module = "baton", subclass, frozen)]
pub struct Plan {
    pub(crate) file: PlanFile,
    /// Why each rejected item was rejected, `(item id, reason)`, when the planner said.
    pub(crate) reasons: Vec<(String, String)>,
    /// Auction counters of the run that made it (`None` for a plan read from a file).
    pub(crate) stats: Option<baton::auction::AuctionStats>,
}

impl Plan {
    /// A plan without planner details (read from a file).
    pub fn of_file(file: PlanFile) -> Plan {
        Plan {
            file,
            reasons: Vec::new(),
            stats: None,
        }
    }
}

fn kind_name(k: ActionKindWire) -> &'static str {
    match k {
        ActionKindWire::Start => "start",
        ActionKindWire::Retrieve => "retrieve",
        ActionKindWire::Deliver => "deliver",
        ActionKindWire::TransferSend => "transfer_send",
        ActionKindWire::TransferReceive => "transfer_receive",
        ActionKindWire::Visit => "visit",
        ActionKindWire::Return => "return",
        ActionKindWire::End => "end",
    }
}

/// A plan's totals as a dict, in the file's order.
pub fn summary_dict<'py>(
    py: Python<'py>,
    s: &baton::format::Summary,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("cost", s.cost)?;
    d.set_item("distance", s.distance)?;
    d.set_item("lateness", s.lateness)?;
    d.set_item("late_items", s.late_items)?;
    d.set_item("transfers", s.transfers)?;
    d.set_item("delivered", s.delivered)?;
    d.set_item("rejected", s.rejected)?;
    d.set_item("robots_used", s.robots_used)?;
    Ok(d)
}

/// A boolean as Python writes it, for reprs.
pub fn py_bool(b: bool) -> &'static str {
    if b {
        "True"
    } else {
        "False"
    }
}

/// The column order of `Plan.actions()` rows and `Plan.to_pandas()`.
pub const ACTION_COLUMNS: [&str; 10] = [
    "robot", "index", "id", "kind", "item", "partner", "location", "time", "duration", "carried",
];

#[pymethods]
impl Plan {
    /// Reads a `baton-plan/1` plan or history from JSON text or a dict (structure only; use
    /// `baton.check` for correctness). Raises `PlanError` with every problem.
    #[staticmethod]
    fn from_json(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Plan> {
        let text = match source.cast::<PyString>() {
            Ok(s) => s.extract::<String>()?,
            Err(_) => crate::convert::to_value(source, "")?.to_string(),
        };
        let file =
            crate::detach::quiet(py, || read_plan(&text))?.map_err(|e| plan_error(py, &e))?;
        Ok(Plan::of_file(file))
    }

    /// Reads a `baton-plan/1` file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Plan> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "cannot read the plan file `{}`: {e}",
                path.display()
            ))
        })?;
        Plan::from_json(py, PyString::new(py, &text).as_any())
    }

    /// Total cost (distance, lateness, transfers and robots used, priced by the parameters).
    #[getter]
    fn cost(&self) -> f64 {
        self.file.summary.cost
    }

    /// The totals: cost, distance, lateness, late_items, transfers, delivered, rejected,
    /// robots_used.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(py, &self.file.summary)
    }

    /// Rejected items, each `{"item": id, "reason": text}` (reason `None` when unknown).
    #[getter]
    fn rejected<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let rows = self.file.rejected.iter().map(|id| {
            let reason = self
                .reasons
                .iter()
                .find(|(m, _)| m == id)
                .map(|(_, r)| r.clone());
            let d = PyDict::new(py);
            d.set_item("item", id)?;
            d.set_item("reason", reason)?;
            Ok(d)
        });
        PyList::new(py, rows.collect::<PyResult<Vec<_>>>()?)
    }

    /// Robot ids, in order.
    #[getter]
    fn robot_ids(&self) -> Vec<String> {
        self.file.robots.iter().map(|r| r.id.clone()).collect()
    }

    /// Auction counters of the run that made the plan (rounds, evaluations, cache_hits,
    /// cache_misses), or `None` for a plan read from a file.
    #[getter]
    fn auction<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(s) = self.stats else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("rounds", s.rounds)?;
        d.set_item("evaluations", s.evaluations)?;
        d.set_item("cache_hits", s.cache_hits)?;
        d.set_item("cache_misses", s.cache_misses)?;
        Ok(Some(d))
    }

    /// The plan as `baton-plan/1` JSON text: what `baton solve --out` writes, less its final
    /// newline.
    fn to_json(&self) -> String {
        write_plan(&self.file)
    }

    /// The plan as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialized(py, &self.file)
    }

    /// Writes the plan to `path` exactly as `baton solve --out` does (JSON and a newline).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let mut body = write_plan(&self.file);
        body.push('\n');
        std::fs::write(&path, body).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "cannot write the plan to `{}`: {e}",
                path.display()
            ))
        })
    }

    /// Every action of every robot, one dict each: robot, index (in that robot's actions),
    /// id, kind, item, partner, location, time, duration, carried.
    fn actions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let mut rows = Vec::new();
        for r in &self.file.robots {
            for (i, a) in r.actions.iter().enumerate() {
                let d = PyDict::new(py);
                d.set_item("robot", &r.id)?;
                d.set_item("index", i)?;
                d.set_item("id", a.id)?;
                d.set_item("kind", kind_name(a.kind))?;
                d.set_item("item", &a.item)?;
                d.set_item("partner", &a.partner)?;
                d.set_item("location", &a.location)?;
                d.set_item("time", a.time)?;
                d.set_item("duration", a.duration)?;
                d.set_item("carried", a.carried)?;
                rows.push(d);
            }
        }
        PyList::new(py, rows)
    }

    /// `actions()` as a pandas DataFrame (needs pandas: `pip install './crates/baton-py[pandas]'`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = crate::optional::import(py, "pandas", "pandas")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("columns", ACTION_COLUMNS.to_vec())?;
        pd.getattr("DataFrame")?
            .call((self.actions(py)?,), Some(&kwargs))
    }

    fn __repr__(&self) -> String {
        let s = &self.file.summary;
        format!(
            "Plan(cost={}, robots={}, delivered={}, transfers={}, rejected={})",
            s.cost,
            self.file.robots.len(),
            s.delivered,
            s.transfers,
            s.rejected
        )
    }
}

/// An executed history from `baton.simulate`: a `Plan` in the history form (visits, returns,
/// dead robots, lost and cancelled items) with the planner's latency per request and the
/// checker's verdict.
#[pyclass(module = "baton", extends = Plan, frozen)]
pub struct History {
    pub(crate) latencies: Vec<f64>,
    pub(crate) end_time: f64,
    pub(crate) timed_out: bool,
    pub(crate) accepted: usize,
    pub(crate) report: LibReport,
    pub(crate) wall_seconds: f64,
}

#[pymethods]
impl History {
    /// Wall-clock seconds the planner took to answer each request, in request order.
    #[getter]
    fn latencies(&self) -> Vec<f64> {
        self.latencies.clone()
    }

    /// Per-request latency as `baton simulate` prints it, in microseconds: mean, p50, p99, max.
    #[getter]
    fn latency<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        use baton_sim::experiment::{mean, percentile};
        let us: Vec<f64> = self.latencies.iter().map(|s| s * 1e6).collect();
        let d = PyDict::new(py);
        d.set_item("mean_us", mean(&us))?;
        d.set_item("p50_us", percentile(&us, 0.5))?;
        d.set_item("p99_us", percentile(&us, 0.99))?;
        d.set_item("max_us", us.iter().copied().fold(0.0, f64::max))?;
        Ok(d)
    }

    /// Simulated time at which the run ended.
    #[getter]
    fn end_time(&self) -> f64 {
        self.end_time
    }

    /// True when the run stopped at the simulator's time limit with work left.
    #[getter]
    fn timed_out(&self) -> bool {
        self.timed_out
    }

    /// Requests accepted.
    #[getter]
    fn accepted(&self) -> usize {
        self.accepted
    }

    /// Wall-clock seconds of the whole simulation.
    #[getter]
    fn wall_seconds(&self) -> f64 {
        self.wall_seconds
    }

    /// The checker's verdict on the history (`baton check --history`).
    #[getter]
    fn report(&self) -> Report {
        Report::of(&self.report)
    }

    /// True when the checker found the history valid.
    #[getter]
    fn valid(&self) -> bool {
        self.report.is_valid()
    }

    /// Items lost with a dead robot.
    #[getter]
    fn lost(self_: PyRef<'_, Self>) -> Vec<String> {
        self_.as_super().file.lost.clone()
    }

    /// Items cancelled by their requester.
    #[getter]
    fn cancelled(self_: PyRef<'_, Self>) -> Vec<String> {
        self_.as_super().file.cancelled.clone()
    }

    fn __repr__(self_: PyRef<'_, Self>) -> String {
        let s = &self_.as_super().file.summary;
        format!(
            "History(cost={}, delivered={}, transfers={}, valid={}, end_time={})",
            s.cost,
            s.delivered,
            s.transfers,
            py_bool(self_.report.is_valid()),
            self_.end_time
        )
    }
}

/// One broken rule found by the checker.
#[pyclass(module = "baton", frozen, get_all)]
#[derive(Clone)]
pub struct Violation {
    /// The rule's name: format, framing, carried, route, travel, transfer_match, capacity,
    /// window, duration, location, accounting or cost.
    pub rule: String,
    /// The robot whose plan is at fault, when there is one.
    pub robot: Option<String>,
    /// The item concerned, when there is one.
    pub item: Option<String>,
    /// Index of the action in the robot's actions (0-based), when one action is at fault.
    pub action: Option<usize>,
    /// What is wrong.
    pub message: String,
}

#[pymethods]
impl Violation {
    fn __repr__(&self) -> String {
        format!(
            "Violation(rule={:?}, robot={:?}, item={:?}, action={:?}, message={:?})",
            self.rule, self.robot, self.item, self.action, self.message
        )
    }
    fn __str__(&self) -> String {
        format!("[{}] {}", self.rule, self.message)
    }
}

/// The checker's verdict: `valid`, every `violation`, and the `totals` recomputed from the
/// actions alone (never copied from the file).
#[pyclass(module = "baton", frozen)]
pub struct Report {
    violations: Vec<Violation>,
    totals: baton::format::Summary,
}

impl Report {
    /// The Python report of a library report.
    pub fn of(r: &LibReport) -> Report {
        Report {
            violations: r
                .violations
                .iter()
                .map(|v| Violation {
                    rule: v.rule.name().to_string(),
                    robot: v.robot.clone(),
                    item: v.item.clone(),
                    action: v.action,
                    message: v.message.clone(),
                })
                .collect(),
            totals: r.summary.clone(),
        }
    }
}

#[pymethods]
impl Report {
    /// True when no rule is violated.
    #[getter]
    fn valid(&self) -> bool {
        self.violations.is_empty()
    }

    /// Every violation, in the order the rules ran.
    #[getter]
    fn violations(&self) -> Vec<Violation> {
        self.violations.clone()
    }

    /// The totals recomputed from the actions (same keys as `Plan.summary`).
    #[getter]
    fn totals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(py, &self.totals)
    }

    /// The names of the rules broken, each once, in order of first violation.
    fn rules(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for v in &self.violations {
            if !out.contains(&v.rule) {
                out.push(v.rule.clone());
            }
        }
        out
    }

    fn __bool__(&self) -> bool {
        self.valid()
    }

    fn __repr__(&self) -> String {
        format!(
            "Report(valid={}, violations={})",
            py_bool(self.valid()),
            self.violations.len()
        )
    }
}

/// A plan argument: a `Plan` (or `History`), a dict or JSON text.
pub fn plan_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PlanFile> {
    if let Ok(p) = obj.cast::<Plan>() {
        return Ok(p.get().file.clone());
    }
    Ok(Plan::from_json(py, obj)?.file)
}
