//! The Li & Lim PDPTW instances (SINTEF TOP format) as Baton scenarios.
//!
//! A file is `K Q S` (vehicles, capacity, speed) on its first line, then one task per line:
//! `id x y demand ready due service pickup_index delivery_index`. Task 0 is the depot; a pickup
//! names its delivery (`pickup_index = 0`), a delivery its pickup (`delivery_index = 0`), and
//! their demands cancel. Windows bound the start of service. [`parse`] reads a file into an
//! [`Instance`], reporting every problem with its line; [`Instance::to_scenario`] builds the
//! scenario:
//!
//! - a Euclidean map whose node ids are the task ids (the depot is `"0"`);
//! - K robots `v1…vK` of capacity Q starting and ending at the depot, available from the
//!   depot's ready time, back by its due time (`end_latest`); speed S (1 when the file says 0:
//!   the field is documented as unused, travel time equals distance);
//! - one item per pair, id `"<pickup>-<delivery>"`: `earliest`/`pickup_latest` are the pickup's
//!   window, `dropoff_earliest`/`latest` the delivery's, durations the service times, size the
//!   pickup's demand; windows hard;
//! - the hierarchical objective (fewest vehicles, then distance) as [`ROBOT_FIXED_COST`] per
//!   robot used plus distance; PDPTW has no transfers, so each costs [`TRANSFER_COST`] (and the
//!   benchmark plans without them).

use crate::bench::{code, rows, ImportError, Problems, Row};
use baton::map::EuclideanMap;
use baton::model::{Item, Params, Robot, Scenario, TransferChooser, WindowKind};
use baton::units::{Dist, Time};
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

/// Price of each robot used: above any route's length in these instances (every route fits in
/// the depot's horizon, at most 3,390), so one robot fewer always beats any distance saved.
pub const ROBOT_FIXED_COST: f64 = 10_000.0;
/// Price of a hand-over, which PDPTW does not allow: prohibitive, so a planner with transfers
/// on uses one only when an item could not be served at all otherwise.
pub const TRANSFER_COST: f64 = 1_000_000.0;

/// Name of the format in error messages.
const FORMAT: &str = "Li & Lim PDPTW";
const HEADER: [&str; 3] = ["K", "Q", "S"];
const COLUMNS: [&str; 9] = [
    "id",
    "x",
    "y",
    "demand",
    "ready",
    "due",
    "service",
    "pickup_index",
    "delivery_index",
];

/// One task line.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// Task id (0: the depot).
    pub id: u32,
    /// Coordinates.
    pub x: f64,
    /// Coordinates.
    pub y: f64,
    /// Positive at a pickup, its negation at the delivery, 0 at the depot.
    pub demand: i64,
    /// Earliest start of service.
    pub ready: f64,
    /// Latest start of service.
    pub due: f64,
    /// Service duration.
    pub service: f64,
    /// For a delivery, its pickup's id (else 0).
    pub pickup: u32,
    /// For a pickup, its delivery's id (else 0).
    pub delivery: u32,
    /// Line of the file it came from.
    pub line: usize,
}

/// A parsed instance; every pickup has its delivery and the depot exists.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Fleet size K.
    pub vehicles: u32,
    /// Vehicle capacity Q.
    pub capacity: u32,
    /// Speed as written (0 in ten files).
    pub speed: f64,
    /// Tasks in file order.
    pub tasks: Vec<Task>,
}

/// Reads a Li & Lim instance.
///
/// # Errors
/// Every problem of the file, each with its line: wrong column counts, non-numbers, invalid
/// header values, duplicate ids, a missing depot, pickups and deliveries that do not name each
/// other or whose demands do not cancel, inverted windows, demands above Q.
pub fn parse(text: &str) -> Result<Instance, ImportError> {
    let mut ps = Problems::new(FORMAT);
    let lines = rows(text);
    let Some((head, body)) = lines.split_first() else {
        ps.push(
            0,
            code::BAD_HEADER,
            "the file is empty",
            "start with a `K Q S` line, then one line per task",
        );
        return Err(ps.into_error());
    };
    let (vehicles, capacity, speed) = header(head, &mut ps);
    let mut tasks = Vec::with_capacity(body.len());
    // Ids of lines already reported as broken: references to them are not reported again.
    let mut broken = HashSet::new();
    for row in body {
        match task(row, &mut ps) {
            Some(t) => tasks.push(t),
            None => broken.extend(row.cols.first().and_then(|c| c.parse::<u32>().ok())),
        }
    }
    if body.is_empty() {
        ps.push(
            head.line,
            code::BAD_HEADER,
            "the file has a header but no tasks",
            "add the depot (task 0) and the pickup and delivery tasks",
        );
    }
    let index = check_ids(&tasks, &broken, &mut ps);
    check_pairs(&tasks, &index, &broken, capacity, &mut ps);
    ps.finish(|| Instance {
        vehicles: vehicles.unwrap_or(0),
        capacity: capacity.unwrap_or(0),
        speed: speed.unwrap_or(0.0),
        tasks,
    })
}

/// Reads a Li & Lim instance and builds its scenario.
///
/// # Errors
/// As [`parse`].
pub fn import(text: &str) -> Result<Scenario, ImportError> {
    parse(text).map(|i| i.to_scenario())
}

fn header(row: &Row<'_>, ps: &mut Problems) -> (Option<u32>, Option<u32>, Option<f64>) {
    if !row.arity(&HEADER, "the header `K Q S`", ps) && row.cols.len() < HEADER.len() {
        return (None, None, None);
    }
    let mut count = |i: usize, name: &str, what: &str| {
        let v = row.whole(i, name, ps)?;
        if (1..=i64::from(u32::MAX)).contains(&v) {
            Some(v as u32)
        } else {
            ps.push(
                row.line,
                code::INVALID_VALUE,
                format!("{what} `{name}` is {v}, but it must be at least 1"),
                format!("write the {what} as a whole number ≥ 1"),
            );
            None
        }
    };
    let k = count(0, "K", "number of vehicles");
    let q = count(1, "Q", "vehicle capacity");
    let s = row.num(2, "S", ps).filter(|&s| {
        let ok = s >= 0.0;
        if !ok {
            ps.push(
                row.line,
                code::INVALID_VALUE,
                format!("speed `S` is {s}, but it cannot be negative"),
                "write 1 (the benchmark's travel time equals distance)",
            );
        }
        ok
    });
    (k, q, s)
}

fn task(row: &Row<'_>, ps: &mut Problems) -> Option<Task> {
    if !row.arity(&COLUMNS, "a task line", ps) && row.cols.len() < COLUMNS.len() {
        return None;
    }
    let before = ps.len();
    let id = row.whole(0, "id", ps);
    let x = row.num(1, "x", ps);
    let y = row.num(2, "y", ps);
    let demand = row.whole(3, "demand", ps);
    let ready = row.num(4, "ready", ps);
    let due = row.num(5, "due", ps);
    let service = row.num(6, "service", ps);
    let pickup = row.whole(7, "pickup_index", ps);
    let delivery = row.whole(8, "delivery_index", ps);
    let mut index = |v: Option<i64>, name: &str| {
        let v = v?;
        if (0..=i64::from(u32::MAX)).contains(&v) {
            Some(v as u32)
        } else {
            ps.push(
                row.line,
                code::INVALID_VALUE,
                format!("`{name}` is {v}, but task ids are whole numbers ≥ 0"),
                "use the id of a task of this file",
            );
            None
        }
    };
    let (id, pickup, delivery) = (
        index(id, "id"),
        index(pickup, "pickup_index"),
        index(delivery, "delivery_index"),
    );
    if let (Some(r), Some(d)) = (ready, due) {
        if d < r {
            ps.push(
                row.line,
                code::INVERTED_WINDOW,
                format!("the window closes (due {d}) before it opens (ready {r})"),
                "make `due` at least `ready` (are they swapped?)",
            );
        }
    }
    if let Some(s) = service.filter(|&s| s < 0.0) {
        ps.push(
            row.line,
            code::INVALID_VALUE,
            format!("`service` is {s}, but a duration cannot be negative"),
            "write a service time ≥ 0",
        );
    }
    if ps.len() > before {
        return None;
    }
    Some(Task {
        id: id?,
        x: x?,
        y: y?,
        demand: demand?,
        ready: ready?,
        due: due?,
        service: service?,
        pickup: pickup?,
        delivery: delivery?,
        line: row.line,
    })
}

/// Position of each task id; duplicate ids and a missing depot are reported.
fn check_ids(tasks: &[Task], broken: &HashSet<u32>, ps: &mut Problems) -> HashMap<u32, usize> {
    let mut index = HashMap::with_capacity(tasks.len());
    for (i, t) in tasks.iter().enumerate() {
        if let Some(&first) = index.get(&t.id) {
            let first: &Task = &tasks[first];
            ps.push(
                t.line,
                code::DUPLICATE_ID,
                format!("task id {} is already used on line {}", t.id, first.line),
                "give every task its own id",
            );
        } else {
            index.insert(t.id, i);
        }
    }
    if !index.contains_key(&0) && !broken.contains(&0) && !tasks.is_empty() {
        ps.push(
            tasks[0].line,
            code::UNKNOWN_TASK,
            "there is no depot (task 0)",
            "the first task line should be the depot: id 0, demand 0, its window the horizon",
        );
    }
    index
}

/// The pickup/delivery structure: every task is the depot, a pickup naming its delivery or a
/// delivery naming its pickup, partners agree, demands cancel and fit Q.
fn check_pairs(
    tasks: &[Task],
    index: &HashMap<u32, usize>,
    broken: &HashSet<u32>,
    capacity: Option<u32>,
    ps: &mut Problems,
) {
    for t in tasks {
        let partner = |id: u32| index.get(&id).map(|&i| &tasks[i]);
        match (t.id, t.pickup, t.delivery) {
            (0, 0, 0) if t.demand == 0 => {}
            (0, ..) => ps.push(
                t.line,
                code::INVALID_VALUE,
                format!(
                    "the depot has demand {}, pickup_index {} and delivery_index {}",
                    t.demand, t.pickup, t.delivery
                ),
                "the depot (task 0) has demand 0 and both indices 0",
            ),
            (_, 0, 0) => ps.push(
                t.line,
                code::BAD_PAIR,
                format!("task {} names neither a pickup nor a delivery", t.id),
                "a pickup names its delivery in the last column, a delivery its pickup in the \
                 one before",
            ),
            (_, p, d) if p != 0 && d != 0 => ps.push(
                t.line,
                code::BAD_PAIR,
                format!(
                    "task {} names both a pickup ({p}) and a delivery ({d})",
                    t.id
                ),
                "set one of the two indices to 0",
            ),
            (_, 0, d) => match partner(d) {
                None if broken.contains(&d) => {}
                None => ps.push(
                    t.line,
                    code::UNKNOWN_TASK,
                    format!("pickup {} names delivery {d}, which is not a task", t.id),
                    "name the id of its delivery task",
                ),
                Some(dt) if dt.pickup != t.id || dt.delivery != 0 => ps.push(
                    t.line,
                    code::BAD_PAIR,
                    format!(
                        "pickup {} names delivery {d}, but task {d} (line {}) names pickup {}",
                        t.id, dt.line, dt.pickup
                    ),
                    "a pickup and its delivery must name each other",
                ),
                Some(dt) => {
                    if t.demand <= 0 {
                        ps.push(
                            t.line,
                            code::INVALID_VALUE,
                            format!(
                                "pickup {} has demand {}, but it must be > 0",
                                t.id, t.demand
                            ),
                            "a pickup's demand is positive, its delivery's the negation",
                        );
                    } else if let Some(q) = capacity.filter(|&q| t.demand > i64::from(q)) {
                        ps.push(
                            t.line,
                            code::CANNOT_CARRY,
                            format!(
                                "pickup {} has demand {} above the capacity Q = {q}",
                                t.id, t.demand
                            ),
                            "no vehicle can carry it: lower the demand or raise Q",
                        );
                    }
                    if dt.due < t.ready {
                        ps.push(
                            dt.line,
                            code::INVERTED_WINDOW,
                            format!(
                                "delivery {} is due at {} before its pickup {} opens at {}",
                                dt.id, dt.due, t.id, t.ready
                            ),
                            "the delivery's due time must be at least its pickup's ready time",
                        );
                    }
                }
            },
            (_, p, _) => match partner(p) {
                None if broken.contains(&p) => {}
                None => ps.push(
                    t.line,
                    code::UNKNOWN_TASK,
                    format!("delivery {} names pickup {p}, which is not a task", t.id),
                    "name the id of its pickup task",
                ),
                Some(pt) if pt.delivery != t.id || pt.pickup != 0 => ps.push(
                    t.line,
                    code::BAD_PAIR,
                    format!(
                        "delivery {} names pickup {p}, but task {p} (line {}) names delivery {}",
                        t.id, pt.line, pt.delivery
                    ),
                    "a pickup and its delivery must name each other",
                ),
                Some(pt) if pt.demand + t.demand != 0 => ps.push(
                    t.line,
                    code::BAD_PAIR,
                    format!(
                        "delivery {} has demand {}, but its pickup {p} has {}",
                        t.id, t.demand, pt.demand
                    ),
                    "a delivery's demand is the negation of its pickup's",
                ),
                Some(_) => {}
            },
        }
    }
}

impl Instance {
    /// The depot (task 0).
    pub fn depot(&self) -> &Task {
        self.tasks
            .iter()
            .find(|t| t.id == 0)
            .expect("parse checked the depot")
    }

    /// (pickup, delivery) task pairs, in the pickups' file order.
    pub fn pairs(&self) -> Vec<(&Task, &Task)> {
        let by_id: HashMap<u32, &Task> = self.tasks.iter().map(|t| (t.id, t)).collect();
        self.tasks
            .iter()
            .filter(|t| t.id != 0 && t.pickup == 0)
            .map(|p| (p, by_id[&p.delivery]))
            .collect()
    }

    /// The speed robots drive at: S, or 1 when the file says 0.
    pub fn robot_speed(&self) -> f64 {
        if self.speed > 0.0 {
            self.speed
        } else {
            1.0
        }
    }

    /// The scenario (see the module documentation).
    pub fn to_scenario(&self) -> Scenario {
        let points = self
            .tasks
            .iter()
            .map(|t| (t.id.to_string(), t.x, t.y))
            .collect();
        let node: HashMap<u32, u32> = self
            .tasks
            .iter()
            .enumerate()
            .map(|(i, t)| (t.id, i as u32))
            .collect();
        let depot = self.depot();
        let robots = (1..=self.vehicles)
            .map(|k| Robot {
                id: format!("v{k}"),
                start: node[&0],
                end: Some(node[&0]),
                capacity: self.capacity,
                speed: self.robot_speed(),
                budget: Dist::ZERO,
                available_from: Time(depot.ready),
                end_latest: Some(Time(depot.due)),
                carrying: Vec::new(),
                zone: None,
            })
            .collect();
        let items = self
            .pairs()
            .into_iter()
            .map(|(p, d)| Item {
                size: p.demand as u32,
                pickup_latest: Some(Time(p.due)),
                dropoff_earliest: Some(Time(d.ready)),
                pickup_duration: Some(Time(p.service)),
                dropoff_duration: Some(Time(d.service)),
                ..Item::new(
                    format!("{}-{}", p.id, d.id),
                    node[&p.id],
                    node[&d.id],
                    Time(p.ready),
                    Time(d.due),
                )
            })
            .collect();
        Scenario {
            map: Arc::new(EuclideanMap::new(points)),
            transfer_points: None,
            stations: Vec::new(),
            params: Params {
                windows: WindowKind::Hard,
                k_late: 0.0,
                transfer_cost: TRANSFER_COST,
                robot_fixed_cost: ROBOT_FIXED_COST,
                chooser: TransferChooser::Meeting,
                ..Params::default()
            },
            robots,
            items,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "2\t10\t1\r\n\
        0\t0\t0\t0\t0\t100\t0\t0\t0\r\n\
        1\t3\t4\t5\t0\t50\t2\t0\t2\r\n\
        2\t6\t8\t-5\t10\t80\t3\t1\t0\r\n";

    #[test]
    fn a_tiny_file_becomes_a_scenario() {
        let sc = import(TINY).unwrap();
        assert_eq!(sc.robots.len(), 2);
        assert_eq!(sc.items.len(), 1);
        let it = &sc.items[0];
        assert_eq!(it.id, "1-2");
        assert_eq!((it.earliest.0, it.pickup_latest.unwrap().0), (0.0, 50.0));
        assert_eq!((it.dropoff_earliest.unwrap().0, it.latest.0), (10.0, 80.0));
        assert_eq!(it.size, 5);
        assert_eq!(sc.map.dist(it.pickup, it.dropoff).0, 5.0);
        assert_eq!(sc.robots[0].end_latest, Some(Time(100.0)));
        assert_eq!(sc.map.name(sc.robots[0].start), "0");
    }

    #[test]
    fn every_problem_is_named_by_line() {
        let bad = "2\t10\n\
            0\t0\t0\t0\t0\t100\t0\t0\t0\n\
            1\t3\tfour\t5\t0\t50\t2\t0\t2\n\
            2\t6\t8\t-4\t90\t80\t3\t1\t0\n\
            3\t6\t8\t-4\t10\t80\t3\t1\n";
        let err = parse(bad).unwrap_err();
        assert!(err.has(code::MISSING_FIELD, 1), "{err}");
        assert!(err.has(code::NOT_A_NUMBER, 3), "{err}");
        assert!(err.has(code::INVERTED_WINDOW, 4), "{err}");
        assert!(err.has(code::MISSING_FIELD, 5), "{err}");
    }
}
