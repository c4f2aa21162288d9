//! Pickup-and-delivery instances *with transfers* (the Lyu & Yu 2023 PDPT, PDPT-vehicle and
//! PDPTWT sets, and Ghilas et al. 2018 reformatted) as Baton scenarios.
//!
//! A file is tab-separated: the names `nr nv nt capacity` and their values (requests, vehicles,
//! transfer stations, capacity; −1 for a heterogeneous fleet), then the columns
//! `node x y a b load` (Ghilas adds `s vcap`: service time and vehicle capacity) and one row per
//! node: `p<i>`/`d<i>` the pickup and delivery of request i, `o<k>`/`e<k>` the start and end
//! depots of vehicle k, `t<j>` a transfer station (Ghilas writes each station as two rows
//! `ts.<j>`/`tf.<j>` at the same place). `[a, b]` bounds when service starts. [`parse`] reads a
//! file into an [`Instance`], reporting every problem with its line; [`Instance::to_scenario`]
//! builds the scenario:
//!
//! - a Euclidean map whose node ids are the row names (`tf.<j>` rows, which repeat their
//!   `ts.<j>`, are not nodes); `transfer_points` are the stations; speed 1 (travel time equals
//!   distance in both sets);
//! - robots `v<k>` from `o<k>` (available from its `a`) to `e<k>` (back by its `b`), of the
//!   header's capacity or their `vcap`, with a transfer budget the size of the map (the models
//!   do not limit detours to a station);
//! - items `r<i>`: `earliest`/`pickup_latest` the pickup's window, `dropoff_earliest`/`latest`
//!   the delivery's, size the load, durations the service times; windows hard (every instance
//!   has hard windows; PDPT's `[0, 999]` is no constraint);
//! - cost = distance (the published objective): no price per transfer or robot; hand-over
//!   points by least detour ([`TransferChooser::Meeting`]), since on a plane a station is almost
//!   never exactly on a robot's straight leg; the transfer duration (each half) is the largest
//!   `s` of a Ghilas station (a scenario has one transfer duration; the longest keeps plans
//!   feasible at every station), 0 for Lyu & Yu.
//!
//! The published models let an item wait at a station between its drop-off and its pick-up:
//! every station is also a scenario station ([`baton::model::Scenario::stations`]), where a
//! receive may come any time after its send is done. With a Ghilas station's service time the
//! receiving vehicle waits for the whole send (the models' own timing at a station may differ).
//!
//! What a scenario cannot say is refused as [`code::UNSUPPORTED`]: a station whose window does
//! not cover every item's window, or `tf` rows away from their `ts`. The service time Ghilas files give some end depots is ignored (the files do
//! not say what it means).

use crate::bench::{code, rows, ImportError, Problems, Row};
use baton::map::EuclideanMap;
use baton::model::{Item, Params, Robot, Scenario, TransferChooser, WindowKind};
use baton::units::{Dist, Time};
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

const FORMAT: &str = "PDPT";
const NAMES: [&str; 4] = ["nr", "nv", "nt", "capacity"];
const COLUMNS: [&str; 6] = ["node", "x", "y", "a", "b", "load"];
const COLUMNS_GHILAS: [&str; 8] = ["node", "x", "y", "a", "b", "load", "s", "vcap"];

/// What a row is, by its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NodeKind {
    /// `p<i>`: pickup of request i.
    Pickup,
    /// `d<i>`: delivery of request i.
    Delivery,
    /// `o<k>`: start depot of vehicle k.
    Origin,
    /// `e<k>`: end depot of vehicle k.
    End,
    /// `t<j>` or `ts.<j>`: transfer station j.
    Station,
    /// `tf.<j>`: the second row of a Ghilas station.
    StationFinish,
}

/// One node row.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The name as written (`p0`, `ts.1`).
    pub name: String,
    /// Its kind.
    pub kind: NodeKind,
    /// The number after the prefix.
    pub index: usize,
    /// Coordinates.
    pub x: f64,
    /// Coordinates.
    pub y: f64,
    /// Window: service starts in `[a, b]`.
    pub a: f64,
    /// Window end.
    pub b: f64,
    /// Load: positive at a pickup, its negation at the delivery, 0 elsewhere.
    pub load: i64,
    /// Service time (0 when the file has no `s` column).
    pub service: f64,
    /// Vehicle capacity of a depot row (`vcap`; 0 when absent).
    pub vcap: i64,
    /// Line of the file.
    pub line: usize,
}

/// A parsed instance: every request, vehicle and station the header counts is present.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Requests (`nr`).
    pub requests: usize,
    /// Vehicles (`nv`).
    pub vehicles: usize,
    /// Transfer stations (`nt`).
    pub stations: usize,
    /// Capacity of every vehicle, or `None` for a heterogeneous fleet (`vcap` per vehicle).
    pub capacity: Option<u32>,
    /// Rows in file order.
    pub nodes: Vec<Node>,
}

/// Reads a PDPT instance (Lyu & Yu or Ghilas layout).
///
/// # Errors
/// Every problem of the file, each with its line: a wrong header, column counts, non-numbers,
/// unknown or duplicate node names, counts that do not match the header, loads that do not
/// cancel, inverted windows, loads above capacity, and what a scenario cannot represent.
pub fn parse(text: &str) -> Result<Instance, ImportError> {
    let mut ps = Problems::new(FORMAT);
    let lines = rows(text);
    let (names, values, columns, body) = match lines.as_slice() {
        [n, v, c, body @ ..] => (n, v, c, body),
        _ => {
            ps.push(
                lines.last().map_or(0, |r| r.line),
                code::BAD_HEADER,
                "the file ends before its node rows",
                "write `nr nv nt capacity`, their values, the column names, then one row per node",
            );
            return Err(ps.into_error());
        }
    };
    if names.cols != NAMES {
        ps.push(
            names.line,
            code::BAD_HEADER,
            format!("the first line is `{}`", names.cols.join(" ")),
            "a PDPT file starts with the names `nr nv nt capacity`",
        );
    }
    let header = header(values, &mut ps);
    let ghilas = columns.cols == COLUMNS_GHILAS;
    if columns.cols != COLUMNS && !ghilas {
        ps.push(
            columns.line,
            code::BAD_HEADER,
            format!("the column names are `{}`", columns.cols.join(" ")),
            "write `node x y a b load` (or `node x y a b load s vcap`)",
        );
        return Err(ps.into_error());
    }
    let width: &[&str] = if ghilas { &COLUMNS_GHILAS } else { &COLUMNS };
    // Rows already reported as broken: their absence is not reported again.
    let mut broken = HashSet::new();
    let mut nodes = Vec::with_capacity(body.len());
    for r in body {
        match node(r, width, &mut ps) {
            Some(n) => nodes.push(n),
            None => broken.extend(r.cols.first().and_then(|c| kind_of(c))),
        }
    }
    let Some((nr, nv, nt, cap)) = header else {
        return Err(ps.into_error());
    };
    if cap.is_none() && !ghilas {
        ps.push(
            values.line,
            code::INVALID_VALUE,
            "capacity is −1 (one per vehicle) but the file has no `vcap` column",
            "give the capacity, or add the `s vcap` columns",
        );
    }
    let inst = Instance {
        requests: nr,
        vehicles: nv,
        stations: nt,
        capacity: cap,
        nodes,
    };
    inst.check(values.line, &broken, &mut ps);
    ps.finish(|| inst)
}

/// Reads a PDPT instance and builds its scenario.
///
/// # Errors
/// As [`parse`].
pub fn import(text: &str) -> Result<Scenario, ImportError> {
    parse(text).map(|i| i.to_scenario())
}

type Header = (usize, usize, usize, Option<u32>);

fn header(row: &Row<'_>, ps: &mut Problems) -> Option<Header> {
    if !row.arity(&NAMES, "the values line `nr nv nt capacity`", ps) {
        return None;
    }
    let mut count = |i: usize, least: i64| {
        let v = row.whole(i, NAMES[i], ps)?;
        if v >= least && v <= i64::from(u32::MAX) {
            Some(v as usize)
        } else {
            ps.push(
                row.line,
                code::INVALID_VALUE,
                format!("`{}` is {v}, but it must be at least {least}", NAMES[i]),
                format!("write `{}` as a whole number ≥ {least}", NAMES[i]),
            );
            None
        }
    };
    let (nr, nv, nt) = (count(0, 0), count(1, 1), count(2, 0));
    let cap = match row.whole(3, "capacity", ps) {
        Some(-1) => Some(None),
        Some(c) if c >= 1 && c <= i64::from(u32::MAX) => Some(Some(c as u32)),
        Some(c) => {
            ps.push(
                row.line,
                code::INVALID_VALUE,
                format!("`capacity` is {c}"),
                "write a whole number ≥ 1, or −1 for a capacity per vehicle (`vcap`)",
            );
            None
        }
        None => None,
    };
    Some((nr?, nv?, nt?, cap?))
}

fn kind_of(name: &str) -> Option<(NodeKind, usize)> {
    let (kind, rest) = if let Some(r) = name.strip_prefix("ts.") {
        (NodeKind::Station, r)
    } else if let Some(r) = name.strip_prefix("tf.") {
        (NodeKind::StationFinish, r)
    } else {
        let kind = match name.chars().next()? {
            'p' => NodeKind::Pickup,
            'd' => NodeKind::Delivery,
            'o' => NodeKind::Origin,
            'e' => NodeKind::End,
            't' => NodeKind::Station,
            _ => return None,
        };
        (kind, &name[1..])
    };
    let digits = !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit());
    digits.then(|| rest.parse().ok().map(|i| (kind, i)))?
}

fn node(row: &Row<'_>, width: &[&str], ps: &mut Problems) -> Option<Node> {
    if !row.arity(width, "a node row", ps) {
        return None;
    }
    let before = ps.len();
    let name = row.cols[0];
    let kind = kind_of(name);
    if kind.is_none() {
        ps.push(
            row.line,
            code::INVALID_VALUE,
            format!("`{name}` is not a node name"),
            "nodes are p<i>, d<i> (requests), o<k>, e<k> (vehicles), t<j> or ts.<j>/tf.<j> \
             (stations)",
        );
    }
    let x = row.num(1, "x", ps);
    let y = row.num(2, "y", ps);
    let a = row.num(3, "a", ps);
    let b = row.num(4, "b", ps);
    let load = row.whole(5, "load", ps);
    let service = if width.len() > 6 {
        row.num(6, "s", ps)
    } else {
        Some(0.0)
    };
    let vcap = if width.len() > 7 {
        row.whole(7, "vcap", ps)
    } else {
        Some(0)
    };
    if let (Some(a), Some(b)) = (a, b) {
        if b < a {
            ps.push(
                row.line,
                code::INVERTED_WINDOW,
                format!("`{name}`'s window closes (b = {b}) before it opens (a = {a})"),
                "make `b` at least `a` (are they swapped?)",
            );
        }
    }
    if let Some(s) = service.filter(|&s| s < 0.0) {
        ps.push(
            row.line,
            code::INVALID_VALUE,
            format!("`s` is {s}, but a service time cannot be negative"),
            "write a service time ≥ 0",
        );
    }
    if ps.len() > before {
        return None;
    }
    let (kind, index) = kind?;
    Some(Node {
        name: name.to_string(),
        kind,
        index,
        x: x?,
        y: y?,
        a: a?,
        b: b?,
        load: load?,
        service: service?,
        vcap: vcap?,
        line: row.line,
    })
}

impl Instance {
    /// The row of kind `k` and index `i`.
    pub fn find(&self, k: NodeKind, i: usize) -> Option<&Node> {
        self.nodes.iter().find(|n| n.kind == k && n.index == i)
    }

    fn get(&self, k: NodeKind, i: usize) -> &Node {
        self.find(k, i).expect("parse checked every row exists")
    }

    /// Capacity of vehicle k.
    pub fn vehicle_capacity(&self, k: usize) -> u32 {
        self.capacity.unwrap_or_else(|| {
            self.get(NodeKind::Origin, k)
                .vcap
                .clamp(0, i64::from(u32::MAX)) as u32
        })
    }

    /// Counts, names, loads and windows against the header (see [`parse`]).
    fn check(&self, header_line: usize, broken: &HashSet<(NodeKind, usize)>, ps: &mut Problems) {
        use NodeKind::*;
        let mut seen: HashMap<(NodeKind, usize), usize> = HashMap::new();
        let count = |k: NodeKind| match k {
            Pickup | Delivery => self.requests,
            Origin | End => self.vehicles,
            Station | StationFinish => self.stations,
        };
        for n in &self.nodes {
            if let Some(first) = seen.insert((n.kind, n.index), n.line) {
                ps.push(
                    n.line,
                    code::DUPLICATE_ID,
                    format!("`{}` is already on line {first}", n.name),
                    "give every node its own name",
                );
            } else if n.index >= count(n.kind) {
                ps.push(
                    n.line,
                    code::BAD_HEADER,
                    format!(
                        "`{}` is beyond the header's count ({})",
                        n.name,
                        count(n.kind)
                    ),
                    "fix the header counts `nr nv nt` or the node's number",
                );
            }
            if !matches!(n.kind, Pickup | Delivery) && n.load != 0 {
                ps.push(
                    n.line,
                    code::INVALID_VALUE,
                    format!(
                        "`{}` has load {}, but only requests have loads",
                        n.name, n.load
                    ),
                    "write load 0 for depots and stations",
                );
            }
        }
        let ghilas = self.nodes.iter().any(|n| n.kind == StationFinish);
        let needs: &[(NodeKind, &str)] = if ghilas {
            &[
                (Pickup, "p"),
                (Delivery, "d"),
                (Origin, "o"),
                (End, "e"),
                (Station, "ts."),
                (StationFinish, "tf."),
            ]
        } else {
            &[
                (Pickup, "p"),
                (Delivery, "d"),
                (Origin, "o"),
                (End, "e"),
                (Station, "t"),
            ]
        };
        for &(k, prefix) in needs {
            for i in 0..count(k) {
                if !seen.contains_key(&(k, i)) && !broken.contains(&(k, i)) {
                    ps.push(
                        header_line,
                        code::UNKNOWN_TASK,
                        format!("the header counts it, but there is no row `{prefix}{i}`"),
                        "add the row, or fix the header counts",
                    );
                }
            }
        }
        self.check_rows(ps);
    }

    /// Pairs, capacities, station windows and rows, for the rows present (missing ones are
    /// reported by [`Instance::check`]).
    fn check_rows(&self, ps: &mut Problems) {
        use NodeKind::*;
        let max_cap = (0..self.vehicles)
            .filter_map(|k| self.find(Origin, k))
            .map(|o| {
                if self.capacity.is_none() && o.vcap < 1 {
                    ps.push(
                        o.line,
                        code::INVALID_VALUE,
                        format!(
                            "`{}` has vcap {}, but the header asks for one per vehicle",
                            o.name, o.vcap
                        ),
                        "write the vehicle's capacity (≥ 1) in `vcap`",
                    );
                }
                self.capacity
                    .unwrap_or(o.vcap.clamp(0, i64::from(u32::MAX)) as u32)
            })
            .max()
            .unwrap_or(0);
        let (mut first, mut last) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..self.requests {
            let (Some(p), Some(d)) = (self.find(Pickup, i), self.find(Delivery, i)) else {
                continue;
            };
            first = first.min(p.a);
            last = last.max(d.b);
            if p.load <= 0 {
                ps.push(
                    p.line,
                    code::INVALID_VALUE,
                    format!(
                        "pickup `{}` has load {}, but it must be > 0",
                        p.name, p.load
                    ),
                    "a pickup's load is positive, its delivery's the negation",
                );
            } else if p.load > i64::from(max_cap) {
                ps.push(
                    p.line,
                    code::CANNOT_CARRY,
                    format!(
                        "pickup `{}` has load {} above every capacity (at most {max_cap})",
                        p.name, p.load
                    ),
                    "lower the load or raise the capacity",
                );
            }
            if p.load + d.load != 0 {
                ps.push(
                    d.line,
                    code::BAD_PAIR,
                    format!(
                        "delivery `{}` has load {}, but its pickup `{}` has {}",
                        d.name, d.load, p.name, p.load
                    ),
                    "a delivery's load is the negation of its pickup's",
                );
            }
            if d.b < p.a {
                ps.push(
                    d.line,
                    code::INVERTED_WINDOW,
                    format!(
                        "`{}` closes at {} before `{}` opens at {}",
                        d.name, d.b, p.name, p.a
                    ),
                    "the delivery's `b` must be at least its pickup's `a`",
                );
            }
        }
        for j in 0..self.stations {
            let Some(t) = self.find(Station, j) else {
                continue;
            };
            if self.requests > 0 && (t.a > first || t.b < last) {
                ps.push(
                    t.line,
                    code::UNSUPPORTED,
                    format!(
                        "station `{}` is open [{}, {}], less than the items' windows [{first}, {last}]",
                        t.name, t.a, t.b
                    ),
                    "baton-scenario/1 has no station windows: widen the station's window",
                );
            }
            if let Some(f) = self.find(StationFinish, j) {
                if (f.x, f.y) != (t.x, t.y) {
                    ps.push(
                        f.line,
                        code::UNSUPPORTED,
                        format!(
                            "`{}` is at ({}, {}), away from `{}` at ({}, {})",
                            f.name, f.x, f.y, t.name, t.x, t.y
                        ),
                        "a station's `ts` and `tf` rows must be at the same place",
                    );
                }
            }
        }
    }

    /// The scenario (see the module documentation).
    pub fn to_scenario(&self) -> Scenario {
        use NodeKind::*;
        let nodes: Vec<&Node> = self
            .nodes
            .iter()
            .filter(|n| n.kind != StationFinish)
            .collect();
        let at: HashMap<(NodeKind, usize), u32> = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| ((n.kind, n.index), i as u32))
            .collect();
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for n in &nodes {
            lo = (lo.0.min(n.x), lo.1.min(n.y));
            hi = (hi.0.max(n.x), hi.1.max(n.y));
        }
        // No detour inside the map is ever out of budget (whole, so it reads back exactly).
        let budget = Dist((hi.0 - lo.0).hypot(hi.1 - lo.1).max(0.0).ceil() + 1.0);
        let robots = (0..self.vehicles)
            .map(|k| {
                let (o, e) = (self.get(Origin, k), self.get(End, k));
                Robot {
                    id: format!("v{k}"),
                    start: at[&(Origin, k)],
                    end: Some(at[&(End, k)]),
                    capacity: self.vehicle_capacity(k),
                    speed: 1.0,
                    budget,
                    available_from: Time(o.a),
                    end_latest: Some(Time(e.b)),
                    carrying: Vec::new(),
                    zone: None,
                }
            })
            .collect();
        let items = (0..self.requests)
            .map(|i| {
                let (p, d) = (self.get(Pickup, i), self.get(Delivery, i));
                Item {
                    size: p.load as u32,
                    pickup_latest: Some(Time(p.b)),
                    dropoff_earliest: Some(Time(d.a)),
                    pickup_duration: Some(Time(p.service)),
                    dropoff_duration: Some(Time(d.service)),
                    ..Item::new(
                        format!("r{i}"),
                        at[&(Pickup, i)],
                        at[&(Delivery, i)],
                        Time(p.a),
                        Time(d.b),
                    )
                }
            })
            .collect();
        let stations: Vec<u32> = (0..self.stations).map(|j| at[&(Station, j)]).collect();
        // One duration for every hand-over: the longest station's, so a plan that fits with it
        // fits at every station.
        let transfer_duration = (0..self.stations)
            .filter_map(|j| self.find(Station, j))
            .map(|t| t.service)
            .fold(0.0, f64::max);
        Scenario {
            map: Arc::new(EuclideanMap::new(
                nodes.iter().map(|n| (n.name.clone(), n.x, n.y)).collect(),
            )),
            // No station: hand-overs are priced out below (a scenario cannot list no points).
            transfer_points: (!stations.is_empty()).then(|| stations.clone()),
            // The models let an item wait at a station between the two vehicles.
            stations: {
                let mut s = stations;
                s.sort_unstable();
                s.dedup();
                s
            },
            params: Params {
                windows: WindowKind::Hard,
                k_late: 0.0,
                transfer_cost: if self.stations == 0 { 1e6 } else { 0.0 },
                transfer_duration: Time(transfer_duration),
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

    const TINY: &str = "nr\tnv\tnt\tcapacity\n1\t2\t1\t10\n\nnode\tx\ty\ta\tb\tload\n\
        p0\t0\t0\t0\t50\t3\nd0\t10\t0\t5\t60\t-3\no0\t0\t1\t0\t100\t0\no1\t10\t1\t0\t100\t0\n\
        e0\t0\t1\t0\t100\t0\ne1\t10\t1\t0\t90\t0\nt0\t5\t0\t0\t100\t0\n";

    #[test]
    fn a_tiny_file_becomes_a_scenario() {
        let sc = import(TINY).unwrap();
        assert_eq!((sc.robots.len(), sc.items.len()), (2, 1));
        assert_eq!(sc.transfer_points.as_ref().map(Vec::len), Some(1));
        assert_eq!(sc.map.name(sc.transfer_points.as_ref().unwrap()[0]), "t0");
        assert_eq!(sc.robots[1].end_latest, Some(Time(90.0)));
        let it = &sc.items[0];
        assert_eq!(
            (it.size, it.latest.0, it.dropoff_earliest.unwrap().0),
            (3, 60.0, 5.0)
        );
    }

    #[test]
    fn every_problem_is_named_by_line() {
        let bad = TINY
            .replace("d0\t10\t0\t5\t60\t-3", "d0\t10\t0\t5\t60\t-4")
            .replace("o1\t10\t1\t0\t100\t0", "o1\t10\t1\t0\tlate\t0")
            .replace("t0\t5\t0\t0\t100\t0", "x0\t5\t0\t0\t100\t0");
        let err = parse(&bad).unwrap_err();
        assert!(err.has(code::BAD_PAIR, 6), "{err}");
        assert!(err.has(code::NOT_A_NUMBER, 8), "{err}");
        assert!(err.has(code::INVALID_VALUE, 11), "{err}");
    }
}
