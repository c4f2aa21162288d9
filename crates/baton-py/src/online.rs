//! `baton.OnlinePlanner`: the library's online planner ([`baton::online::Planner`]), one call
//! for one call, with string ids in and out.
//!
//! Requests and robots arrive as dicts in the scenario file's own shape (`items[]`,
//! `robots[]`) and are read by the scenario reader against the planner's map and parameters,
//! so they are judged by the same rules and codes as a file before the planner judges them
//! against the clock.

use crate::convert::to_value;
use crate::detach;
use crate::errors::{problems, request_error, with_problems, ScenarioError};
use crate::plan::Plan;
use crate::scenario::scenario_arg;
use baton::format::{plan_file, read_scenario, write_scenario};
use baton::map::{leg, without_edges, NodeId};
use baton::model::{Item, ItemIdx, Robot, RobotIdx, Scenario as Model};
use baton::online::{Decision, Event, ItemState, Planner, PlannerConfig, RobotState};
use baton::schedule::ActionKind;
use baton::units::Time;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::{json, Value};
use std::sync::Arc;

/// The answer to a request.
#[pyclass(module = "baton", frozen, get_all)]
#[derive(Clone)]
pub struct Answer {
    /// The item's id.
    pub item: String,
    /// Accepted or not.
    pub accepted: bool,
    /// Why not, when rejected.
    pub reason: Option<String>,
    /// Robots that will move it, in custody order (more than one with transfers).
    pub robots: Vec<String>,
    /// Planned pickup time.
    pub pickup_time: Option<f64>,
    /// Planned delivery time.
    pub delivery_time: Option<f64>,
    /// Robots whose plans changed.
    pub revised: Vec<String>,
}

#[pymethods]
impl Answer {
    fn __repr__(&self) -> String {
        format!(
            "Answer(item={:?}, accepted={}, robots={:?}, pickup_time={:?}, delivery_time={:?})",
            self.item,
            crate::plan::py_bool(self.accepted),
            self.robots,
            self.pickup_time,
            self.delivery_time
        )
    }
}

/// The online planner: requests arrive while robots move, each answered at once by the
/// auction on the current schedule; reports, delays, deaths, cancellations and map changes are
/// absorbed as they happen. Times are absolute, in the scenario's unit.
#[pyclass(module = "baton")]
pub struct OnlinePlanner {
    planner: Planner,
    /// The scenario file with no items and no carried items: requests and new robots are read
    /// by the scenario reader inside it, so node names resolve on the planner's map.
    probe: Value,
    /// Edges closed with `map_changed`, on the planner's original map.
    closed: Vec<(NodeId, NodeId)>,
    original_map: Arc<dyn baton::map::Map>,
}

impl OnlinePlanner {
    fn robot(&self, id: &str) -> PyResult<RobotIdx> {
        self.planner
            .scenario()
            .robot_index(id)
            .ok_or_else(|| PyKeyError::new_err(format!("no robot has the id {id:?}")))
    }

    fn item(&self, id: &str) -> PyResult<ItemIdx> {
        self.planner
            .scenario()
            .items
            .iter()
            .position(|it| it.id == id)
            .ok_or_else(|| PyKeyError::new_err(format!("no item has the id {id:?}")))
    }

    fn node(&self, name: &str) -> PyResult<NodeId> {
        self.planner
            .scenario()
            .map
            .node(name)
            .ok_or_else(|| PyKeyError::new_err(format!("{name:?} is not a node of the map")))
    }

    fn names_of(&self, rs: &[RobotIdx]) -> Vec<String> {
        let sc = self.planner.scenario();
        rs.iter().map(|&r| sc.robots[r].id.clone()).collect()
    }

    fn answer(&self, d: &Decision) -> Answer {
        Answer {
            item: self.planner.scenario().items[d.item].id.clone(),
            accepted: d.accepted,
            reason: d.reason.clone(),
            robots: self.names_of(&d.robots),
            pickup_time: d.pickup_time.map(|t| t.0),
            delivery_time: d.delivery_time.map(|t| t.0),
            revised: self.names_of(&d.revised),
        }
    }

    fn events<'py>(&self, py: Python<'py>, events: &[Event]) -> PyResult<Bound<'py, PyList>> {
        let sc = self.planner.scenario();
        let item = |m: &ItemIdx| sc.items[*m].id.clone();
        let robot = |r: &RobotIdx| sc.robots[*r].id.clone();
        let rows = events.iter().map(|e| {
            let d = PyDict::new(py);
            match e {
                Event::PickedUp { item: m, robot: r } => {
                    d.set_item("event", "picked_up")?;
                    d.set_item("item", item(m))?;
                    d.set_item("robot", robot(r))?;
                }
                Event::Transferred { item: m, from, to } => {
                    d.set_item("event", "transferred")?;
                    d.set_item("item", item(m))?;
                    d.set_item("from", robot(from))?;
                    d.set_item("to", robot(to))?;
                }
                Event::Delivered {
                    item: m,
                    robot: r,
                    lateness,
                } => {
                    d.set_item("event", "delivered")?;
                    d.set_item("item", item(m))?;
                    d.set_item("robot", robot(r))?;
                    d.set_item("lateness", lateness.0)?;
                }
                Event::Returned { item: m, robot: r } => {
                    d.set_item("event", "returned")?;
                    d.set_item("item", item(m))?;
                    d.set_item("robot", robot(r))?;
                }
                Event::Delayed { robot: r } => {
                    d.set_item("event", "delayed")?;
                    d.set_item("robot", robot(r))?;
                }
                Event::Dead { robot: r } => {
                    d.set_item("event", "dead")?;
                    d.set_item("robot", robot(r))?;
                }
                Event::Lost { item: m, robot: r } => {
                    d.set_item("event", "lost")?;
                    d.set_item("item", item(m))?;
                    d.set_item("robot", robot(r))?;
                }
                Event::Back { robot: r } => {
                    d.set_item("event", "back")?;
                    d.set_item("robot", robot(r))?;
                }
                Event::Revised { robots } => {
                    d.set_item("event", "revised")?;
                    d.set_item("robots", self.names_of(robots))?;
                }
            }
            Ok(d)
        });
        PyList::new(py, rows.collect::<PyResult<Vec<_>>>()?)
    }

    /// Reads one `robots[]` or `items[]` entry in the probe scenario; problems are reported
    /// at `name` (`item.pickup`) instead of `items[0].pickup`.
    fn read_entry(&self, py: Python<'_>, key: &str, name: &str, entry: Value) -> PyResult<Model> {
        let mut doc = self.probe.clone();
        doc[key] = Value::Array(vec![entry]);
        let text = doc.to_string();
        let read = detach::quiet(py, || read_scenario(&text))?;
        read.map_err(|e| {
            let prefix = format!("{key}[0]");
            let list = problems(&e)
                .into_iter()
                .map(|mut p| {
                    if let Some(rest) = p.path.strip_prefix(&prefix) {
                        p.path = format!("{name}{rest}");
                    }
                    p
                })
                .collect();
            with_problems::<ScenarioError>(py, &format!("not a valid {name}"), list)
        })
    }
}

/// The probe document: the scenario's map and parameters, its robots carrying nothing, no items.
fn probe_of(sc: &Model) -> Value {
    let mut doc: Value = serde_json::from_str(&write_scenario(sc)).unwrap_or(Value::Null);
    doc["items"] = json!([]);
    if let Some(robots) = doc.get_mut("robots").and_then(Value::as_array_mut) {
        for r in robots {
            r["carrying"] = json!([]);
        }
    }
    doc
}

fn kind_name(k: ActionKind) -> &'static str {
    match k {
        ActionKind::Start => "start",
        ActionKind::Retrieve => "retrieve",
        ActionKind::Deliver => "deliver",
        ActionKind::TransferSend => "transfer_send",
        ActionKind::TransferReceive => "transfer_receive",
        ActionKind::Return => "return",
        ActionKind::End => "end",
    }
}

#[pymethods]
impl OnlinePlanner {
    /// A planner for `scenario`'s map, parameters and robots at time `now`. With
    /// `plan_items=True` the scenario's items are planned at once, as if requested together;
    /// with `False` the planner knows only the items aboard robots at the start (the others are
    /// to be requested), which is how `baton simulate` starts.
    #[new]
    #[pyo3(signature = (scenario, transfers = true, *, now = 0.0, plan_items = true,
                        delay_threshold = 5.0, dead_timeout = 10.0, transfer_scope = "all",
                        parallel = true, max_waiting_per_robot = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        transfers: bool,
        now: f64,
        plan_items: bool,
        delay_threshold: f64,
        dead_timeout: f64,
        transfer_scope: &str,
        parallel: bool,
        max_waiting_per_robot: Option<usize>,
    ) -> PyResult<OnlinePlanner> {
        let sc = scenario_arg(py, scenario)?;
        if !now.is_finite() {
            return Err(PyValueError::new_err("`now` must be a finite time"));
        }
        let mut cfg = PlannerConfig::default();
        cfg.auction.transfers = transfers;
        cfg.auction.joint = transfers;
        cfg.auction.parallel = parallel;
        cfg.transfer_scope = match transfer_scope {
            "all" => baton::auction::TransferScope::All,
            "touched" => baton::auction::TransferScope::Touched,
            other => {
                return Err(PyValueError::new_err(format!(
                    "transfer_scope is \"all\" or \"touched\", not {other:?}"
                )))
            }
        };
        for (name, v) in [
            ("delay_threshold", delay_threshold),
            ("dead_timeout", dead_timeout),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "`{name}` must be a finite time > 0, got {v}"
                )));
            }
        }
        cfg.delay_threshold = Time(delay_threshold);
        cfg.dead_timeout = Time(dead_timeout);
        if max_waiting_per_robot == Some(0) {
            return Err(PyValueError::new_err(
                "`max_waiting_per_robot` must be at least 1 (None: no limit)",
            ));
        }
        cfg.max_waiting_per_robot = max_waiting_per_robot;
        let probe = probe_of(&sc);
        let known = if plan_items {
            (*sc).clone()
        } else {
            baton_sim::sim::known_at_start(&sc).0
        };
        let original_map = Arc::clone(&sc.map);
        let planner = detach::run(py, move || Planner::new(known, cfg, Time(now)))?;
        Ok(OnlinePlanner {
            planner,
            probe,
            closed: Vec::new(),
            original_map,
        })
    }

    /// A new request: `item` is a dict as in a scenario's `items[]` (id, pickup, dropoff,
    /// earliest, latest, and the optional fields). Raises `ScenarioError` when it breaks the
    /// format and `RequestError` when the planner refuses it (a passed hard window, a known
    /// id); nothing changes then. Otherwise answers accepted or rejected (with the reason).
    fn request(&mut self, py: Python<'_>, item: &Bound<'_, PyAny>) -> PyResult<Answer> {
        let entry = to_value(item, "item")?;
        let one: Item = self.read_entry(py, "items", "item", entry)?.items.remove(0);
        let planner = &mut self.planner;
        let d = detach::quiet(py, || planner.request(one))?;
        let d = d.map_err(|e| request_error(py, &e))?;
        Ok(self.answer(&d))
    }

    /// Robots report at time `now`: each report a dict `{"robot": id, "at": node,
    /// "ready_at": time, "done": [action ids begun since the last report]}` (`at` is the node
    /// it is at or, moving, the next node of its path; `ready_at` when it is there and free).
    /// Returns the events (picked up, transferred, delivered, delayed, dead, revised …).
    #[pyo3(signature = (now, reports))]
    fn advance<'py>(
        &mut self,
        py: Python<'py>,
        now: f64,
        reports: Vec<Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyList>> {
        let mut states = Vec::with_capacity(reports.len());
        for (i, rep) in reports.iter().enumerate() {
            let field = |k: &str| {
                rep.get_item(k)?
                    .ok_or_else(|| PyKeyError::new_err(format!("reports[{i}] has no {k:?}")))
            };
            let robot = self.robot(&field("robot")?.extract::<String>()?)?;
            let at = self.node(&field("at")?.extract::<String>()?)?;
            let ready_at: f64 = field("ready_at")?.extract()?;
            let done: Vec<u64> = match rep.get_item("done")? {
                Some(v) if !v.is_none() => v.extract()?,
                _ => Vec::new(),
            };
            if !ready_at.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "reports[{i}].ready_at must be a finite time"
                )));
            }
            states.push(RobotState {
                robot,
                at,
                ready_at: Time(ready_at),
                done,
            });
        }
        if !now.is_finite() {
            return Err(PyValueError::new_err("`now` must be a finite time"));
        }
        let planner = &mut self.planner;
        let events = detach::quiet(py, || planner.advance(Time(now), &states))?;
        self.events(py, &events)
    }

    /// The requester cancelled `item`: its actions leave the schedule (an item aboard is taken
    /// back to its pickup). Returns the robots whose plans changed.
    fn cancel(&mut self, py: Python<'_>, item: &str) -> PyResult<Vec<String>> {
        let m = self.item(item)?;
        let planner = &mut self.planner;
        let out = detach::quiet(py, || planner.cancel(m))?;
        let revised = out.map_err(|e| request_error(py, &e))?;
        Ok(self.names_of(&revised))
    }

    /// The robot fell behind: the items it is to carry but does not hold are re-auctioned.
    /// Returns the robots whose plans changed.
    fn robot_delayed(&mut self, py: Python<'_>, robot: &str) -> PyResult<Vec<String>> {
        let r = self.robot(robot)?;
        let planner = &mut self.planner;
        let revised = detach::quiet(py, || planner.robot_delayed(r))?;
        Ok(self.names_of(&revised))
    }

    /// The robot is dead: the items it holds are lost, the others re-auctioned. Returns the
    /// events.
    fn robot_dead<'py>(&mut self, py: Python<'py>, robot: &str) -> PyResult<Bound<'py, PyList>> {
        let r = self.robot(robot)?;
        let planner = &mut self.planner;
        let events = detach::quiet(py, || planner.robot_dead(r))?;
        self.events(py, &events)
    }

    /// Doors closed or reopened: `closed` lists every edge closed now, as `(node, node)` pairs
    /// of the original map (an empty list reopens everything). Plans are re-timed and items
    /// whose hard windows no longer hold are re-auctioned. Returns the robots whose plans
    /// changed. Grids and graphs only (a Euclidean map has no edges).
    fn map_changed(
        &mut self,
        py: Python<'_>,
        closed: Vec<(String, String)>,
    ) -> PyResult<Vec<String>> {
        let map = &self.original_map;
        let mut pairs = Vec::with_capacity(closed.len());
        for (a, b) in &closed {
            let n = |name: &str| {
                map.node(name).ok_or_else(|| {
                    PyKeyError::new_err(format!("{name:?} is not a node of the map"))
                })
            };
            pairs.push((n(a)?, n(b)?));
        }
        let new_map = without_edges(&**map, &pairs)
            .ok_or_else(|| PyValueError::new_err("a Euclidean map has no edges to close"))?;
        let planner = &mut self.planner;
        let out = detach::quiet(py, || planner.map_changed(Arc::new(new_map)))?;
        let revised = out.map_err(|e| request_error(py, &e))?;
        self.closed = pairs;
        Ok(self.names_of(&revised))
    }

    /// A robot joins the fleet: `robot` is a dict as in a scenario's `robots[]` (carrying
    /// nothing). Returns its id.
    fn add_robot(&mut self, py: Python<'_>, robot: &Bound<'_, PyAny>) -> PyResult<String> {
        let entry = to_value(robot, "robot")?;
        let mut doc_robot = entry.clone();
        if doc_robot.get("carrying").is_some() {
            doc_robot["carrying"] = json!([]);
        }
        let mut model = self.read_entry(py, "robots", "robot", entry)?;
        let new: Robot = model.robots.remove(0);
        let planner = &mut self.planner;
        let out = detach::quiet(py, || planner.add_robot(new))?;
        let r = out.map_err(|e| request_error(py, &e))?;
        if let Some(list) = self.probe.get_mut("robots").and_then(Value::as_array_mut) {
            list.push(doc_robot);
        }
        Ok(self.planner.scenario().robots[r].id.clone())
    }

    /// Spends `iterations` of ruin-and-recreate on the current schedule (idle time between
    /// requests); returns the robots whose plans changed.
    #[pyo3(signature = (iterations, seed = 1))]
    fn improve(&mut self, py: Python<'_>, iterations: u64, seed: u64) -> PyResult<Vec<String>> {
        let planner = &mut self.planner;
        let budget = baton::improve::Budget::Iterations(iterations);
        let revised = detach::quiet(py, || planner.improve(budget, seed))?;
        Ok(self.names_of(&revised))
    }

    /// The current schedule as a `Plan` (`baton-plan/1`, the items requested so far).
    fn schedule(&self, py: Python<'_>) -> PyResult<Plan> {
        let planner = &self.planner;
        let file = detach::quiet(py, || plan_file(planner.scenario(), planner.schedule()))?;
        Ok(Plan::of_file(file))
    }

    /// The edges closed by the last `map_changed`, as `(node, node)` pairs.
    #[getter]
    fn closed_edges(&self) -> Vec<(String, String)> {
        let map = &self.original_map;
        self.closed
            .iter()
            .map(|&(a, b)| (map.name(a), map.name(b)))
            .collect()
    }

    /// The planner's time (of the last report or change).
    #[getter]
    fn now(&self) -> f64 {
        self.planner.now().0
    }

    /// Robot ids, in order (robots added later at the end).
    #[getter(robot_ids)]
    fn robot_ids_py(&self) -> Vec<String> {
        let sc = self.planner.scenario();
        sc.robots.iter().map(|r| r.id.clone()).collect()
    }

    /// Ids of every item requested so far, in order.
    #[getter]
    fn item_ids(&self) -> Vec<String> {
        let sc = self.planner.scenario();
        sc.items.iter().map(|it| it.id.clone()).collect()
    }

    /// Where an item is in its life: `{"state": "planned" | "held" | "delivered" | "rejected" |
    /// "returning" | "cancelled" | "lost", ...}` with `robot`, `time` or `reason` as they apply.
    fn item_state<'py>(&self, py: Python<'py>, item: &str) -> PyResult<Bound<'py, PyDict>> {
        let m = self.item(item)?;
        let sc = self.planner.scenario();
        let d = PyDict::new(py);
        let robot = |r: &RobotIdx| sc.robots[*r].id.clone();
        match self.planner.item_state(m) {
            ItemState::Planned => d.set_item("state", "planned")?,
            ItemState::Held(r) => {
                d.set_item("state", "held")?;
                d.set_item("robot", robot(r))?;
            }
            ItemState::Delivered(t) => {
                d.set_item("state", "delivered")?;
                d.set_item("time", t.0)?;
            }
            ItemState::Rejected(why) => {
                d.set_item("state", "rejected")?;
                d.set_item("reason", why)?;
            }
            ItemState::Returning(r) => {
                d.set_item("state", "returning")?;
                d.set_item("robot", robot(r))?;
            }
            ItemState::Cancelled => d.set_item("state", "cancelled")?,
            ItemState::Lost(r) => {
                d.set_item("state", "lost")?;
                d.set_item("robot", robot(r))?;
            }
        }
        Ok(d)
    }

    /// Whether the robot is alive (not declared dead).
    fn is_alive(&self, robot: &str) -> PyResult<bool> {
        Ok(self.planner.is_alive(self.robot(robot)?))
    }

    /// The robot's current plan, one dict per action: id, kind, item, partner, location, time
    /// (planned start), duration, carried, and link (shared by the two halves of a transfer).
    fn plan_of<'py>(&self, py: Python<'py>, robot: &str) -> PyResult<Bound<'py, PyList>> {
        let r = self.robot(robot)?;
        let sc = self.planner.scenario();
        let plan = &self.planner.schedule().plans[r];
        let mut rows = Vec::with_capacity(plan.actions.len());
        for (i, a) in plan.actions.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("id", a.id)?;
            d.set_item("kind", kind_name(a.kind))?;
            d.set_item("item", a.item.map(|m| sc.items[m].id.clone()))?;
            d.set_item("partner", a.partner.map(|p| sc.robots[p].id.clone()))?;
            d.set_item("location", a.loc.map(|n| sc.map.name(n)))?;
            d.set_item("time", plan.times.get(i).map(|t| t.0))?;
            d.set_item("duration", a.dur.0)?;
            d.set_item("carried", a.carried)?;
            d.set_item("link", a.link)?;
            rows.push(d);
        }
        PyList::new(py, rows)
    }

    /// The nodes of the shortest path from `a` to `b` on the planner's current map (both ends
    /// included; empty when `b` cannot be reached).
    fn path(&self, a: &str, b: &str) -> PyResult<Vec<String>> {
        let (a, b) = (self.node(a)?, self.node(b)?);
        let map = &self.planner.scenario().map;
        Ok(map.path(a, b).into_iter().map(|n| map.name(n)).collect())
    }

    /// How long `robot` takes to drive from `a` to `b` on the current map.
    fn travel_time(&self, robot: &str, a: &str, b: &str) -> PyResult<f64> {
        let r = self.robot(robot)?;
        let (a, b) = (self.node(a)?, self.node(b)?);
        let sc = self.planner.scenario();
        Ok(leg(&*sc.map, Some(a), Some(b)).over(sc.robots[r].speed).0)
    }

    fn __repr__(&self) -> String {
        let sc = self.planner.scenario();
        format!(
            "OnlinePlanner(now={}, robots={}, items={})",
            self.planner.now().0,
            sc.robots.len(),
            sc.items.len()
        )
    }
}
