//! The largest (and smallest) numbers a scenario or plan file may hold, and why each is safe.
//!
//! The readers refuse anything outside these bounds with code `out_of_range`, the field's path
//! and a reason that states the bound. The bounds are far beyond every real instance (the
//! Li & Lim and PDPT benchmarks stay below 10^4 in every field, the examples below 10^3, a
//! server clock counts seconds since its first start) and far inside what `f64` arithmetic
//! handles exactly enough: every sum the planner, the simulator or the checker forms over a plan
//! of an accepted scenario stays finite, and the checker's relative tolerance (`1e-9`) stays
//! far above the rounding of `f64` (`1.1e-16` relative per operation).
//!
//! The chain that makes them safe, in numbers: a shortest path is at most
//! `(MAX_NODES − 1) · MAX_LENGTH < 1e15` long; at [`MIN_SPEED`] it takes less than `1e21`; a
//! plan has at most `4 · MAX_ITEMS + 2` actions, so no time a plan can reach exceeds
//! `TIME_LIMIT + 4e6 · (1e21 + 3 · MAX_DURATION) < 5e27` ([`PLAN_TIME_LIMIT`] is `1e30`); the
//! totals (distance `< MAX_ROBOTS · 4e6 · 1e15`, lateness `< MAX_ITEMS · PLAN_TIME_LIMIT`, cost
//! `< 4 · MAX_PRICE · 1e36`) stay below `1e46` ([`PLAN_TOTAL_LIMIT`] is `1e60`), some 250
//! orders of magnitude short of overflowing.

use crate::map::NodeId;
use crate::model::{Scenario, WindowKind};

/// Largest magnitude of any time a scenario names (`earliest`, `latest`, `release`,
/// `pickup_latest`, `dropoff_earliest`, `available_from`, `end_latest`): 10^9, which is 31
/// years in seconds and 1,900 years in minutes. Times may be negative down to `−TIME_LIMIT`
/// (an item due before the fleet starts). At this size `f64` still resolves 1.2e-7, so a time
/// plus a small duration never rounds back to the time.
pub const TIME_LIMIT: f64 = 1e9;

/// Largest duration (`params.retrieve_duration`, `deliver_duration`, `transfer_duration`,
/// `items[].pickup_duration`, `dropoff_duration`): the time horizon, as no action can take
/// longer than the whole plan.
pub const MAX_DURATION: f64 = TIME_LIMIT;

/// Largest magnitude of a node coordinate (`map.nodes[].x`, `y`) and of a grid's extent
/// (`width · block`, `height · block`): 10^9, a million kilometres in metres. A straight line
/// between two nodes is then at most `2√2 · 10^9`, so squaring coordinates never overflows.
pub const MAX_COORD: f64 = 1e9;

/// Largest edge length (`map.edges[].length`) and grid block (`map.block`): 10^9. With at most
/// [`MAX_NODES`] nodes, no shortest path exceeds `10^15`, where whole units are still exact.
pub const MAX_LENGTH: f64 = 1e9;

/// Shortest edge length and grid block: 10^-6. Every edge is then longer than the checker's
/// tolerance at unit scale (`1e-9`), so a drive between two nodes never looks like standing
/// still.
pub const MIN_LENGTH: f64 = 1e-6;

/// Longest possible shortest path, `MAX_NODES · MAX_LENGTH`: the largest transfer budget
/// (`robots[].budget`) that can mean anything.
pub const MAX_BUDGET: f64 = MAX_NODES as f64 * MAX_LENGTH;

/// Slowest robot (`robots[].speed`): 10^-6 distance units per time unit. Travel times are
/// distances divided by a speed, so this bounds them by `10^21`.
pub const MIN_SPEED: f64 = 1e-6;

/// Fastest robot: 10^6 distance units per time unit (a metre-based robot at a thousand
/// kilometres a second). Beyond it, travel times of adjacent nodes fall below the resolution
/// of the times they are added to.
pub const MAX_SPEED: f64 = 1e6;

/// Largest capacity (`robots[].capacity`) and item size (`items[].size`): a million. Loads are
/// sums of sizes over at most [`MAX_ITEMS`] items, far inside `u64`, and a capacity this large
/// already means "unlimited" for every fleet.
pub const MAX_CAPACITY: u64 = 1_000_000;

/// Largest price (`params.k_late`, `distance_cost`, `transfer_cost`, `robot_fixed_cost`):
/// 10^9 per unit. Li & Lim's fewest-vehicles objective uses 10^4 per robot.
pub const MAX_PRICE: f64 = 1e9;

/// Most nodes a map may have (`map.nodes`, or a grid's `(width + 1) · (height + 1)`
/// intersections): a million. Maps keep per-node tables (a grid its coordinates, a graph a
/// shortest-path row per source used), so a six-character `width` must not ask for gigabytes.
pub const MAX_NODES: u64 = 1_000_000;

/// Most edges a graph map may have: ten million (ten per node on average at [`MAX_NODES`]).
pub const MAX_EDGES: usize = 10_000_000;

/// Most robots in a scenario or plan: ten thousand. The auction keeps per-robot-pair state.
pub const MAX_ROBOTS: usize = 10_000;

/// Most items in a scenario (and ids in a plan's `rejected`, `lost`, `cancelled`): a million.
pub const MAX_ITEMS: usize = 1_000_000;

/// Largest magnitude of a time, duration or `died_at` in a plan file: 10^30, above every time a
/// plan of an accepted scenario can reach (see the module doc), so the planner's own plans
/// always read back.
pub const PLAN_TIME_LIMIT: f64 = 1e30;

/// Largest magnitude of a plan's `summary.cost`, `distance` and `lateness`: 10^60, above every
/// total a plan of an accepted scenario can reach (see the module doc).
pub const PLAN_TOTAL_LIMIT: f64 = 1e60;

/// Largest whole number read exactly from JSON by every tool: 2^53 (JavaScript's
/// `Number.MAX_SAFE_INTEGER + 1`). Action ids above it would not survive a round trip through
/// a browser or `jq`.
pub const MAX_EXACT_INT: u64 = 1 << 53;

/// Most robot reports a `baton simulate` run may need: two million. The simulator has every
/// robot report every `report_interval` of simulated time, busy or idle, at about a microsecond
/// each, so a run lasts at least its span divided by the interval, times the robots. Within the
/// time horizon a single `release` of 10^9 would mean an hour of reports at the default interval:
/// `baton simulate` refuses such a scenario up front, naming the field that sets the span and the
/// interval that would do ([`least_span`]). A day at one report a second with twelve robots is
/// about a million.
pub const MAX_SIM_REPORTS: f64 = 2e6;

/// A lower bound on when any execution of `sc` can be over, and the path of the field that
/// sets it: the latest `release` (every request must be made), the earliest a soft-window item
/// can be delivered (after its `earliest` or `dropoff_earliest`, at the fleet's top speed, with
/// its pickup and dropoff durations), the
/// earliest a robot can reach its end, the earliest an item aboard can reach its dropoff.
/// Hard-window items count by their release only, as they may be rejected. `(0, "")` for an
/// empty scenario. Unreachable pairs (refused by the reader) count as zero distance.
pub fn least_span(sc: &Scenario) -> (f64, String) {
    let map = &*sc.map;
    let dist = |a: NodeId, b: NodeId| Some(map.dist(a, b).0).filter(|d| d.is_finite());
    let top = sc.robots.iter().map(|r| r.speed).fold(0.0, f64::max);
    let travel = |a: NodeId, b: NodeId| dist(a, b).map_or(0.0, |d| d / top);
    let mut best = (0.0, String::new());
    let mut consider = |t: f64, path: String| {
        if t > best.0 {
            best = (t, path);
        }
    };
    for (i, it) in sc.items.iter().enumerate() {
        consider(it.release.0, format!("items[{i}].release"));
        if it.windows.unwrap_or(sc.params.windows) == WindowKind::Soft && top > 0.0 {
            let from = it
                .dropoff_earliest
                .map_or(it.earliest.0, |d| d.0.max(it.earliest.0));
            let field = if it.dropoff_earliest.is_some_and(|d| d.0 > it.earliest.0) {
                "dropoff_earliest"
            } else {
                "earliest"
            };
            let pickup = it.pickup_duration.unwrap_or(sc.params.retrieve_duration).0;
            let dropoff = it.dropoff_duration.unwrap_or(sc.params.deliver_duration).0;
            let arrive = it.earliest.0 + pickup + travel(it.pickup, it.dropoff);
            consider(from.max(arrive) + dropoff, format!("items[{i}].{field}"));
        }
    }
    for (j, r) in sc.robots.iter().enumerate() {
        consider(r.available_from.0, format!("robots[{j}].available_from"));
        if let Some(d) = r.end.and_then(|e| dist(r.start, e)) {
            consider(r.available_from.0 + d / r.speed, format!("robots[{j}].end"));
        }
        for (k, &m) in r.carrying.iter().enumerate() {
            let t = r.available_from.0 + travel(r.start, sc.items[m].dropoff);
            consider(t, format!("robots[{j}].carrying[{k}]"));
        }
    }
    best
}

/// Why a simulation of `sc` reporting every `report_interval` would need more than
/// [`MAX_SIM_REPORTS`] robot reports, naming the field that sets its span and the interval
/// that would do; `None` when it would not.
pub fn too_long_to_simulate(sc: &Scenario, report_interval: f64) -> Option<String> {
    let (span, field) = least_span(sc);
    let robots = sc.robots.len().max(1) as f64;
    let reports = span / report_interval * robots;
    (reports > MAX_SIM_REPORTS).then(|| {
        format!(
            "`{field}` makes the run last at least {span} time units: with {robots} robot(s) \
             reporting every {report_interval} that is {reports:.3e} reports, more than the {MAX_SIM_REPORTS:e} \
             a simulation may take; report less often (--report-interval {} or more)",
            (span * robots / MAX_SIM_REPORTS).ceil()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::read_scenario;

    #[test]
    fn the_least_span_names_its_field() {
        let text = r#"{ "format": "baton-scenario/1", "map": { "kind": "grid", "width": 10, "height": 0 },
            "robots": [{ "id": "r", "start": "0,0", "end": "10,0", "capacity": 1, "speed": 0.5 }],
            "items": [{ "id": "a", "pickup": "0,0", "dropoff": "4,0", "earliest": 3, "latest": 9, "release": 2 }] }"#;
        let sc = read_scenario(text).unwrap();
        // The robot needs 20 to reach its end; the item is done at 3 + 4 / 0.5 = 11 at the earliest.
        assert_eq!(least_span(&sc), (20.0, "robots[0].end".to_string()));
        let late = text.replace(r#""release": 2"#, r#""release": 500"#);
        let sc = read_scenario(&late).unwrap();
        assert_eq!(least_span(&sc), (500.0, "items[0].release".to_string()));
        let far = text
            .replace(r#""earliest": 3"#, r#""earliest": 100"#)
            .replace(r#""latest": 9"#, r#""latest": 200"#);
        let sc = read_scenario(&far).unwrap();
        assert_eq!(least_span(&sc), (108.0, "items[0].earliest".to_string()));
        assert_eq!(too_long_to_simulate(&sc, 1.0), None);
        let issue = text.replace(r#""release": 2"#, r#""release": 1e9"#);
        let sc = read_scenario(&issue).unwrap();
        let why = too_long_to_simulate(&sc, 1.0).unwrap();
        assert!(
            why.contains("items[0].release") && why.contains("--report-interval 500"),
            "{why}"
        );
        assert_eq!(too_long_to_simulate(&sc, 500.0), None);
    }

    /// The chain of the module doc, recomputed: plans of accepted scenarios stay inside the plan
    /// bounds, and those inside `f64`.
    #[test]
    fn the_bounds_chain_holds() {
        let longest_path = (MAX_NODES - 1) as f64 * MAX_LENGTH;
        assert!(longest_path < 1e15);
        assert!(longest_path <= MAX_BUDGET);
        let slowest_leg = longest_path / MIN_SPEED;
        let actions = 4.0 * MAX_ITEMS as f64 + 2.0;
        let latest = TIME_LIMIT + actions * (slowest_leg + 3.0 * MAX_DURATION);
        assert!(latest < 5e27);
        assert!(latest < PLAN_TIME_LIMIT);
        let distance = MAX_ROBOTS as f64 * actions * longest_path;
        let lateness = MAX_ITEMS as f64 * PLAN_TIME_LIMIT;
        let cost = MAX_PRICE * (distance + lateness + actions * MAX_ROBOTS as f64 + 1.0);
        assert!(cost < 1e46);
        assert!(cost < PLAN_TOTAL_LIMIT);
        assert!((PLAN_TOTAL_LIMIT * MAX_ITEMS as f64 * 1e4).is_finite());
        // Euclidean distances square coordinates.
        assert!((4.0 * MAX_COORD * MAX_COORD).is_finite());
        const { assert!(MIN_LENGTH > 1e-9) };
        assert_eq!(MAX_EXACT_INT as f64 + 1.0, MAX_EXACT_INT as f64);
    }
}
