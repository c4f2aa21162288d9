//! Checks that need the map's distances: a scenario whose every field is fine on its own can
//! still ask for what no plan can do, and the planner cannot answer that with a valid plan (a
//! soft-window item is never rejected, an item aboard cannot be, a robot's own trip to its end
//! is part of every plan). Each refusal here is *sound*: it is made only when no plan, with or
//! without hand-overs, could do what the file asks.
//!
//! - `unreachable`: a robot's end that its start cannot reach; an item aboard a robot whose
//!   start cannot reach the item's dropoff; a soft-window item whose dropoff its pickup cannot
//!   reach, whose pickup no robot can reach, or after whose dropoff no robot can reach its end.
//!   Only graph maps have unreachable pairs (grids and Euclidean maps are connected); on any
//!   map, a soft-window item with an empty fleet.
//! - `impossible_window`: a robot that cannot reach its end by `end_latest` even driving
//!   straight there; a hard-window item aboard at the start that cannot reach its dropoff by
//!   `latest` even at the fleet's top speed.
//!
//! Hard-window items that cannot be served are not refused: rejecting them is a valid plan.

use super::decode::Sink;
use super::error::code;
use crate::map::{Map, MapKind, NodeId};
use crate::model::{can_bridge, zone_groups, Robot, Scenario, WindowKind};
use crate::tol;

/// Slack on time comparisons, as the checker's: `REL · max(1, |x|, |y|)`.
fn later(x: f64, y: f64) -> bool {
    x > y + tol::slack(x.abs().max(y.abs()))
}

/// Records every problem of `sc` that only distances show.
pub(super) fn check_feasible(sc: &Scenario, sink: &mut Sink) {
    let map = Reach {
        map: &*sc.map,
        graph: sc.map.kind() == MapKind::Graph,
        top_speed: sc.robots.iter().map(|r| r.speed).fold(0.0, f64::max),
    };
    for (j, r) in sc.robots.iter().enumerate() {
        let own = Reach {
            map: sc.robot_map(j),
            graph: sc.map.kind() == MapKind::Graph || r.zone.is_some(),
            top_speed: map.top_speed,
        };
        check_robot_end(&own, j, r, sink);
        check_aboard(sc, &map, j, r, sink);
    }
    let aboard: Vec<bool> = {
        let mut v = vec![false; sc.items.len()];
        sc.robots
            .iter()
            .flat_map(|r| &r.carrying)
            .for_each(|&m| v[m] = true);
        v
    };
    for (i, it) in sc.items.iter().enumerate() {
        let soft = it.windows.unwrap_or(sc.params.windows) == WindowKind::Soft;
        if soft && !aboard[i] {
            check_soft_item(sc, &map, i, sink);
        }
    }
    if sc.has_zones() {
        check_zone_bridges(sc, sink);
    }
}

/// With zones: an item aboard a zoned robot must have its dropoff in the zone (`outside_zone`),
/// and a soft-window item whose pickup and dropoff no chain of robots with shared zone nodes
/// joins can never be delivered (`unreachable`, [`crate::model::can_bridge`]).
fn check_zone_bridges(sc: &Scenario, sink: &mut Sink) {
    let groups = zone_groups(sc);
    let hint = "let the zones share a node where robots can hand the item over, or unbind a robot";
    for (j, r) in sc.robots.iter().enumerate() {
        let Some(zone) = &r.zone else { continue };
        for (k, &m) in r.carrying.iter().enumerate() {
            let it = &sc.items[m];
            if !zone.contains(it.dropoff) {
                // The planner delivers an item aboard with the robot it is aboard first (it
                // cannot be refused); hand-overs may move it later, but only from a plan that
                // already delivers it.
                let reason = format!(
                    "item \"{}\" is aboard a robot bound to its {}, which does not contain the item's dropoff \"{}\"",
                    it.id,
                    zone.label(),
                    sc.map.name(it.dropoff)
                );
                sink.push(
                    code::OUTSIDE_ZONE,
                    &format!("robots[{j}].carrying[{k}]"),
                    reason,
                    "start the item aboard a robot whose zone holds its dropoff",
                );
            }
        }
    }
    for (i, it) in sc.items.iter().enumerate() {
        let soft = it.windows.unwrap_or(sc.params.windows) == WindowKind::Soft;
        let aboard = sc.robots.iter().any(|r| r.carrying.contains(&i));
        if soft
            && !aboard
            && !sc.robots.is_empty()
            && !can_bridge(sc, &groups, it.pickup, it.dropoff)
        {
            let reason = format!(
                "no chain of robots whose zones share nodes leads from the pickup \"{}\" to the dropoff \"{}\" (a soft-window item cannot be rejected)",
                sc.map.name(it.pickup),
                sc.map.name(it.dropoff)
            );
            sink.push(
                code::UNREACHABLE,
                &format!("items[{i}].dropoff"),
                reason,
                hint,
            );
        }
    }
}

/// The map with the question which nodes reach which (only graphs have unreachable pairs), and
/// the fleet's top speed.
struct Reach<'a> {
    map: &'a dyn Map,
    graph: bool,
    top_speed: f64,
}

impl Reach<'_> {
    fn reach(&self, a: NodeId, b: NodeId) -> bool {
        !self.graph || self.map.dist(a, b).0.is_finite()
    }
    fn name(&self, n: NodeId) -> String {
        self.map.name(n)
    }
}

/// Robot `j` can reach its end, and by `end_latest` driving straight there.
fn check_robot_end(map: &Reach<'_>, j: usize, r: &Robot, sink: &mut Sink) {
    let at = |k: &str| format!("robots[{j}].{k}");
    let Some(end) = r.end else { return };
    if !map.reach(r.start, end) {
        let reason = format!(
            "no path leads from the robot's start \"{}\" to its end \"{}\"",
            map.name(r.start),
            map.name(end)
        );
        let hint = "connect the two nodes on the map, or give the robot another end";
        sink.push(code::UNREACHABLE, &at("end"), reason, hint);
    } else if let Some(latest) = r.end_latest {
        let arrive = r.available_from.0 + map.map.dist(r.start, end).0 / r.speed;
        if later(arrive, latest.0) {
            let reason = format!(
                "the robot cannot be at its end before {arrive} even driving straight there, but `end_latest` is {}",
                latest.0
            );
            let hint = "make `end_latest` later, or the robot faster or available sooner";
            sink.push(code::IMPOSSIBLE_WINDOW, &at("end_latest"), reason, hint);
        }
    }
}

/// Every item aboard robot `j` at its start can reach its dropoff, a hard-window one in time.
fn check_aboard(sc: &Scenario, map: &Reach<'_>, j: usize, r: &Robot, sink: &mut Sink) {
    let top_speed = map.top_speed;
    for (k, &m) in r.carrying.iter().enumerate() {
        let it = &sc.items[m];
        let path = format!("robots[{j}].carrying[{k}]");
        if !map.reach(r.start, it.dropoff) {
            let reason = format!(
                "item \"{}\" is aboard at \"{}\", from where no path leads to its dropoff \"{}\"",
                it.id,
                map.name(r.start),
                map.name(it.dropoff)
            );
            let hint = "connect the nodes on the map, or start the item aboard another robot";
            sink.push(code::UNREACHABLE, &path, reason, hint);
            continue;
        }
        let hard = it.windows.unwrap_or(sc.params.windows) == WindowKind::Hard;
        let soonest = r.available_from.0 + map.map.dist(r.start, it.dropoff).0 / top_speed;
        if hard && later(soonest, it.latest.0) {
            let reason = format!(
                "item \"{}\" is aboard with a hard window, but it cannot reach its dropoff before {soonest} even at the fleet's top speed, and its `latest` is {}",
                it.id, it.latest.0
            );
            let hint = "make the item's `latest` later or its window soft (an item aboard cannot be rejected)";
            sink.push(code::IMPOSSIBLE_WINDOW, &path, reason, hint);
        }
    }
}

/// Soft-window item `i` (not aboard at the start) can be delivered by some robot.
fn check_soft_item(sc: &Scenario, map: &Reach<'_>, i: usize, sink: &mut Sink) {
    let it = &sc.items[i];
    let at = |k: &str| format!("items[{i}].{k}");
    let hint = "connect the nodes on the map, make the item's window hard (it is then rejected), or move it";
    let (p, d) = (it.pickup, it.dropoff);
    if !map.reach(p, d) {
        let reason = format!(
            "no path leads from the pickup \"{}\" to the dropoff \"{}\", so the item can never be delivered (a soft-window item cannot be rejected)",
            map.name(p),
            map.name(d)
        );
        sink.push(code::UNREACHABLE, &at("dropoff"), reason, hint);
    } else if sc.robots.is_empty() {
        let reason = "the fleet is empty, so nobody can deliver the item (a soft-window item cannot be rejected)";
        sink.push(
            code::UNREACHABLE,
            &at("pickup"),
            reason,
            "add a robot, or make the item's window hard",
        );
    } else if !sc.robots.iter().any(|r| map.reach(r.start, p)) {
        let reason = format!(
            "no robot can reach the pickup \"{}\" from its start (a soft-window item cannot be rejected)",
            map.name(p)
        );
        sink.push(code::UNREACHABLE, &at("pickup"), reason, hint);
    } else if !sc
        .robots
        .iter()
        .any(|r| r.end.is_none_or(|e| map.reach(d, e)))
    {
        let reason = format!(
            "no robot that delivers at \"{}\" could reach its end afterwards (a soft-window item cannot be rejected)",
            map.name(d)
        );
        sink.push(code::UNREACHABLE, &at("dropoff"), reason, hint);
    }
}
