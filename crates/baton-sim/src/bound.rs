//! A cost no schedule can beat, for the experiments' "cost / bound" columns.
//!
//! [`lower_bound`] = distance_cost · [`drive_floor`] + K_late · Σ_m [`lateness_floor`]. It bounds
//! every schedule that delivers each soft-window item (the planner rejects a soft item only
//! when no robot can carry it at all); hard-window items, which may be rejected, count nowhere.
//! Transfer costs and robots' fixed costs are never negative, so leaving them out keeps it a
//! bound. It fits both readings of the paper's window ([`crate::generate::WindowReading`])
//! because it reads the item's own fields: the trip starts no earlier than `earliest`, which is
//! m_S when the window holds the whole trip and the release when it holds only the delivery,
//! so the delivery reading's floor is max(0, d(pickup, dropoff)/v − (m_E − release)) (or later,
//! when no robot can be at the pickup by then).
//!
//! Each piece is guarded by the unit tests below (exact values, and a case where the bound is
//! met), and the whole by `tests/experiment_modes.rs`, which checks that it never exceeds the
//! checker's cost of any arm (online and offline, with and without transfers, improved) on
//! random small grids under both readings.

use baton::map::NodeId;
use baton::model::{ItemIdx, Scenario, WindowKind};
use baton::units::Time;

/// The lower bound of `sc` (see the module docs); `+∞` when some item cannot be reached.
pub fn lower_bound(sc: &Scenario) -> f64 {
    let vmax = sc.robots.iter().map(|r| r.speed).fold(0.0, f64::max);
    let late: f64 = (0..sc.items.len())
        .map(|m| lateness_floor(sc, m, vmax))
        .sum();
    drive_floor(sc) * sc.params.distance_cost + sc.params.k_late * late
}

/// Where and from when item `m` can first move: its pickup, no earlier than
/// [`pickup_floor`]; or, for an item aboard a robot at the start, that robot's start at its
/// `available_from`.
pub fn trip_origin(sc: &Scenario, m: ItemIdx) -> (NodeId, Time) {
    match sc.robots.iter().find(|r| r.carrying.contains(&m)) {
        Some(r) => (r.start, r.available_from),
        None => (sc.items[m].pickup, pickup_floor(sc, m)),
    }
}

/// The earliest item `m` (not aboard at the start) can be retrieved: not before its
/// `earliest`, and not before the first robot that can get there does. Sound because the
/// Retrieve is an action of some robot at the pickup, and every robot's plan starts at its
/// `start` at its `available_from` and drives at its own speed along shortest paths at best
/// (the map's distances are shortest-path lengths).
pub fn pickup_floor(sc: &Scenario, m: ItemIdx) -> Time {
    let p = sc.items[m].pickup;
    let reach = sc
        .robots
        .iter()
        .map(|r| r.available_from.0 + sc.map.dist(r.start, p).0 / r.speed)
        .fold(f64::INFINITY, f64::min);
    Time(sc.items[m].earliest.0.max(reach))
}

/// How late soft-window item `m` is at least, in time units: max(0, t₀ + d(o, dropoff)/vmax −
/// latest) with (o, t₀) its [`trip_origin`]. Sound because whichever robots carry it, and
/// wherever they hand it over, it cannot cover the distance from o to its dropoff faster than
/// the fastest robot drives (hand-overs and retrieves take time ≥ 0, never less). Zero for
/// hard-window items (never late, possibly rejected).
pub fn lateness_floor(sc: &Scenario, m: ItemIdx, vmax: f64) -> f64 {
    if sc.window_kind(m) != WindowKind::Soft {
        return 0.0;
    }
    let (origin, from) = trip_origin(sc, m);
    let it = &sc.items[m];
    (from.0 + sc.map.dist(origin, it.dropoff).0 / vmax - it.latest.0).max(0.0)
}

/// The distance the fleet drives at least: the larger of two floors.
/// - Every robot with a station drives from its start to it (its plan runs Start … End).
/// - Every soft-window item is carried from its [`trip_origin`] to its dropoff, at least the
///   shortest distance between them whatever hand-overs it takes, and a robot driving a stretch
///   carries at most its capacity in item sizes over it: the fleet drives at least
///   Σ size · d(origin, dropoff) / (largest capacity).
pub fn drive_floor(sc: &Scenario) -> f64 {
    let map = &*sc.map;
    let stations: f64 = sc
        .robots
        .iter()
        .map(|r| r.end.map_or(0.0, |e| map.dist(r.start, e).0))
        .sum();
    let cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(0);
    if cap == 0 {
        return stations;
    }
    let carried: f64 = (0..sc.items.len())
        .filter(|&m| sc.window_kind(m) == WindowKind::Soft)
        .map(|m| {
            let (origin, _) = trip_origin(sc, m);
            sc.items[m].size as f64 * map.dist(origin, sc.items[m].dropoff).0
        })
        .sum();
    stations.max(carried / cap as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::auction::{solve, AuctionOptions};
    use baton::check::check;
    use baton::format::plan_file;
    use baton::map::GridMap;
    use baton::model::{Item, Params, Robot};
    use baton::units::Dist;
    use std::sync::Arc;

    /// A 10×1 grid (nodes 0…9 in a row, one block apart), soft windows, the paper's costs.
    fn line(robots: Vec<Robot>, items: Vec<Item>) -> Scenario {
        Scenario {
            map: Arc::new(GridMap::new(10, 1, 1.0)),
            transfer_points: None,
            stations: Vec::new(),
            params: Params::default(),
            robots,
            items,
        }
    }

    fn robot(id: &str, start: NodeId, end: NodeId, capacity: u32) -> Robot {
        Robot {
            id: id.into(),
            start,
            end: Some(end),
            capacity,
            speed: 1.0,
            budget: Dist(0.0),
            available_from: Time::ZERO,
            end_latest: None,
            carrying: Vec::new(),
            zone: None,
        }
    }

    #[test]
    fn the_pickup_waits_for_the_nearest_robot_and_the_earliest_time() {
        let far = Item::new("m", 8, 2, Time(1.0), Time(20.0));
        let sc = line(vec![robot("a", 0, 1, 3), robot("b", 5, 6, 3)], vec![far]);
        // Robot b reaches node 8 at 3, after earliest 1.
        assert_eq!(pickup_floor(&sc, 0), Time(3.0));
        let mut later = sc.clone();
        later.items[0].earliest = Time(7.0);
        assert_eq!(pickup_floor(&later, 0), Time(7.0));
    }

    #[test]
    fn lateness_starts_from_the_origin_and_hard_items_are_never_late() {
        // From 8 at 3 to node 2 arrives at 9 at best: 4 past latest 5.
        let sc = line(
            vec![robot("a", 0, 1, 3), robot("b", 5, 6, 3)],
            vec![Item::new("m", 8, 2, Time(1.0), Time(5.0))],
        );
        assert_eq!(lateness_floor(&sc, 0, 1.0), 4.0);
        let mut hard = sc.clone();
        hard.items[0].windows = Some(WindowKind::Hard);
        assert_eq!(lateness_floor(&hard, 0, 1.0), 0.0);
        // Aboard robot a at node 0 from time 0: to node 2 by 2, on time.
        let mut aboard = sc.clone();
        aboard.robots[0].carrying = vec![0];
        assert_eq!(trip_origin(&aboard, 0), (0, Time::ZERO));
        assert_eq!(lateness_floor(&aboard, 0, 1.0), 0.0);
    }

    #[test]
    fn the_drive_floor_is_the_larger_of_stations_and_carrying() {
        // Stations: 1 + 1 blocks. Carrying: 3 items of 6 blocks, capacity 2: 9 blocks.
        let items = (0..3)
            .map(|i| Item::new(format!("m{i}"), 1, 7, Time::ZERO, Time(100.0)))
            .collect();
        let sc = line(vec![robot("a", 0, 1, 2), robot("b", 5, 6, 1)], items);
        assert_eq!(drive_floor(&sc), 9.0);
        let mut few = sc.clone();
        few.items.truncate(0);
        assert_eq!(drive_floor(&few), 2.0);
    }

    #[test]
    fn the_bound_is_met_where_the_trip_is_forced() {
        // One robot from the pickup to the dropoff, which is its station: the plan drives 6
        // blocks and delivers at 6, one past latest 5; the bound says 6 + 50 · 1.
        let sc = line(
            vec![robot("a", 1, 7, 3)],
            vec![Item::new("m", 1, 7, Time::ZERO, Time(5.0))],
        );
        assert_eq!(lower_bound(&sc), 56.0);
        let (sched, _) = solve(&sc, AuctionOptions::default());
        let report = check(&sc, &plan_file(&sc, &sched));
        assert!(report.is_valid(), "{:?}", report.violations);
        assert_eq!(report.summary.cost, 56.0);
    }
}
