//! Shared fixtures for the scenario tests: a scenario builder with sensible defaults, hand-made
//! schedules, checker helpers, and the proptest generators of small random scenarios.
//!
//! Each test file uses only part of this module, hence the `dead_code` allowance.
#![allow(dead_code)]

use baton::auction::AuctionOptions;
use baton::check::{check, Report};
use baton::format::plan_file;
use baton::map::{EuclideanMap, GraphEdge, GraphMap, GridMap, Map, NodeId, ZoneMap};
use baton::model::{Item, ItemIdx, Params, Robot, RobotIdx, Scenario, TransferChooser, WindowKind};
use baton::schedule::{ActionKind, Schedule};
use baton::stn::{refresh_all, Stn, StnError};
use baton::units::{Dist, Time};
use proptest::prelude::*;
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------
// Builders
// ---------------------------------------------------------------------------------------------

/// A scenario under construction. Defaults: `Params::default()` (soft windows, K_late 50, 1 per
/// unit of distance, 4 per transfer, no durations, the paper's chooser), no transfer points.
pub struct ScenarioBuilder {
    map: Arc<dyn Map>,
    /// Blocks across, when the map is a grid (for [`ScenarioBuilder::at`]).
    grid_width: Option<u32>,
    transfer_points: Option<Vec<NodeId>>,
    stations: Vec<NodeId>,
    params: Params,
    robots: Vec<Robot>,
    items: Vec<Item>,
}

impl ScenarioBuilder {
    /// Any map.
    pub fn on(map: Arc<dyn Map>) -> Self {
        ScenarioBuilder {
            map,
            grid_width: None,
            transfer_points: None,
            stations: Vec::new(),
            params: Params::default(),
            robots: Vec::new(),
            items: Vec::new(),
        }
    }

    /// A `w × h`-block grid with unit blocks.
    pub fn grid(w: u32, h: u32) -> Self {
        ScenarioBuilder {
            grid_width: Some(w),
            ..Self::on(Arc::new(GridMap::new(w, h, 1.0)))
        }
    }

    /// Points `p0, p1, …` at the given coordinates.
    pub fn euclidean(points: &[(f64, f64)]) -> Self {
        let pts = points
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| (format!("p{i}"), x, y))
            .collect();
        Self::on(Arc::new(EuclideanMap::new(pts)))
    }

    /// Nodes `n0 … n{n-1}` (drawn on a line) joined by `(from, to, length, directed)` edges.
    pub fn graph(n: usize, edges: &[(NodeId, NodeId, f64, bool)]) -> Self {
        let nodes = (0..n).map(|i| (format!("n{i}"), i as f64, 0.0)).collect();
        let edges = edges
            .iter()
            .map(|&(from, to, length, directed)| GraphEdge {
                from,
                to,
                length,
                directed,
            })
            .collect();
        Self::on(Arc::new(GraphMap::new(nodes, edges)))
    }

    /// The node at intersection `(x, y)` of a grid built with [`ScenarioBuilder::grid`].
    pub fn at(&self, x: u32, y: u32) -> NodeId {
        let w = self.grid_width.expect("`at` needs a grid map");
        y * (w + 1) + x
    }

    /// A node by name.
    pub fn node(&self, name: &str) -> NodeId {
        self.map.node(name).expect("node on the test map")
    }

    /// The map, for distances in expected values.
    pub fn map(&self) -> &dyn Map {
        &*self.map
    }

    /// Hard windows by default.
    pub fn hard(mut self) -> Self {
        self.params.windows = WindowKind::Hard;
        self
    }

    /// Soft windows by default.
    pub fn soft(mut self) -> Self {
        self.params.windows = WindowKind::Soft;
        self
    }

    /// Edits the parameters.
    pub fn params(mut self, edit: impl FnOnce(&mut Params)) -> Self {
        edit(&mut self.params);
        self
    }

    /// Restricts transfers to these nodes.
    pub fn transfer_points(mut self, pts: Vec<NodeId>) -> Self {
        self.transfer_points = Some(pts);
        self
    }

    /// Stations: nodes where a hand-over's item may wait between its two halves.
    pub fn stations(mut self, pts: Vec<NodeId>) -> Self {
        self.stations = pts;
        self
    }

    /// Adds a robot.
    pub fn robot(mut self, r: Robot) -> Self {
        self.robots.push(r);
        self
    }

    /// Adds an item.
    pub fn item(mut self, m: Item) -> Self {
        self.items.push(m);
        self
    }

    /// The scenario.
    pub fn build(self) -> Scenario {
        Scenario {
            map: self.map,
            transfer_points: self.transfer_points,
            stations: {
                let mut s = self.stations;
                s.sort_unstable();
                s.dedup();
                s
            },
            params: self.params,
            robots: self.robots,
            items: self.items,
        }
    }
}

/// A robot with capacity 1, speed 1, no station, available at 0, and a budget large enough to
/// never prune a transfer.
pub fn robot(id: &str, start: NodeId) -> Robot {
    Robot {
        id: id.into(),
        start,
        end: None,
        capacity: 1,
        speed: 1.0,
        budget: Dist(1e9),
        available_from: Time::ZERO,
        end_latest: None,
        carrying: Vec::new(),
        zone: None,
    }
}

/// Chainable edits of a [`Robot`].
pub trait RobotExt: Sized {
    /// Its station.
    fn ends(self, station: NodeId) -> Self;
    /// Its capacity.
    fn cap(self, c: u32) -> Self;
    /// Its speed.
    fn moving_at(self, v: f64) -> Self;
    /// Its transfer budget.
    fn within(self, budget: f64) -> Self;
    /// When it becomes available.
    fn available_at(self, t: f64) -> Self;
    /// Latest End.
    fn end_by(self, t: f64) -> Self;
    /// An item aboard at the start.
    fn holding(self, m: ItemIdx) -> Self;
}

impl RobotExt for Robot {
    fn ends(self, station: NodeId) -> Self {
        Robot {
            end: Some(station),
            ..self
        }
    }
    fn cap(self, c: u32) -> Self {
        Robot {
            capacity: c,
            ..self
        }
    }
    fn moving_at(self, v: f64) -> Self {
        Robot { speed: v, ..self }
    }
    fn within(self, budget: f64) -> Self {
        Robot {
            budget: Dist(budget),
            ..self
        }
    }
    fn available_at(self, t: f64) -> Self {
        Robot {
            available_from: Time(t),
            ..self
        }
    }
    fn end_by(self, t: f64) -> Self {
        Robot {
            end_latest: Some(Time(t)),
            ..self
        }
    }
    fn holding(mut self, m: ItemIdx) -> Self {
        self.carrying.push(m);
        self
    }
}

/// An item of size 1 with window `[earliest, latest]` of the scenario's default kind.
pub fn item(id: &str, pickup: NodeId, dropoff: NodeId, earliest: f64, latest: f64) -> Item {
    Item::new(id, pickup, dropoff, Time(earliest), Time(latest))
}

/// Chainable edits of an [`Item`].
pub trait ItemExt: Sized {
    /// Its size.
    fn sized(self, s: u32) -> Self;
    /// A hard window whatever the scenario's default.
    fn hard(self) -> Self;
    /// A soft window whatever the scenario's default.
    fn soft(self) -> Self;
}

impl ItemExt for Item {
    fn sized(self, s: u32) -> Self {
        Item { size: s, ..self }
    }
    fn hard(self) -> Self {
        Item {
            windows: Some(WindowKind::Hard),
            ..self
        }
    }
    fn soft(self) -> Self {
        Item {
            windows: Some(WindowKind::Soft),
            ..self
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Hand-made schedules
// ---------------------------------------------------------------------------------------------

/// One action of a hand-made plan (Start and End are added).
#[derive(Clone, Copy, Debug)]
pub enum Step {
    /// Retrieve the item at its pickup.
    Get(ItemIdx),
    /// Deliver the item at its dropoff.
    Put(ItemIdx),
    /// Hand the item to a robot at a node; the `u64` pairs it with the matching [`Step::Recv`].
    Send(ItemIdx, RobotIdx, NodeId, u64),
    /// Take the item from a robot at a node.
    Recv(ItemIdx, RobotIdx, NodeId, u64),
}

/// A schedule with the given plans (one list of steps per robot, carried Retrieves added after
/// Start), timed by the planner's temporal network.
pub fn hand_schedule(sc: &Scenario, plans: &[Vec<Step>]) -> Result<Schedule, StnError> {
    let mut sched = Schedule::empty(sc);
    let dur = sc.params.transfer_duration;
    for (r, steps) in plans.iter().enumerate() {
        let fixed = 1 + sc.robots[r].carrying.len();
        let mut mid = Vec::new();
        for s in steps {
            let a = match *s {
                Step::Get(m) => {
                    let d = sc.retrieve_duration(m);
                    sched.action(ActionKind::Retrieve, Some(m), Some(sc.items[m].pickup), d)
                }
                Step::Put(m) => {
                    let d = sc.deliver_duration(m);
                    sched.action(ActionKind::Deliver, Some(m), Some(sc.items[m].dropoff), d)
                }
                Step::Send(m, to, x, link) => {
                    let mut a = sched.action(ActionKind::TransferSend, Some(m), Some(x), dur);
                    a.partner = Some(to);
                    a.link = link;
                    a
                }
                Step::Recv(m, from, x, link) => {
                    let mut a = sched.action(ActionKind::TransferReceive, Some(m), Some(x), dur);
                    a.partner = Some(from);
                    a.link = link;
                    a
                }
            };
            mid.push(a);
        }
        let acts = &mut sched.plans[r].actions;
        let end = acts.split_off(fixed);
        acts.extend(mid);
        acts.extend(end);
    }
    // Links of hand-made transfers are small numbers; keep fresh ids clear of them.
    sched.next_id = sched.next_id.max(1_000);
    refresh_all(sc, &mut sched, &mut Stn::default())?;
    Ok(sched)
}

// ---------------------------------------------------------------------------------------------
// Checking
// ---------------------------------------------------------------------------------------------

/// Every even-numbered robot waits at its Start until `now` (as a robot that reported idle
/// would), its Start marked moved; returns how many did. The caller refreshes the plans.
pub fn even_robots_wait_until(sched: &mut Schedule, now: Time) -> usize {
    let mut moved = 0;
    for p in sched.plans.iter_mut().filter(|p| p.robot % 2 == 0) {
        if p.start_time < now {
            p.start_time = now;
            p.start_dirty = true;
            moved += 1;
        }
    }
    moved
}

/// The robots' progress by `now`, as their reports would give it: each even-numbered robot
/// drives its first leg on schedule, its Start (and what it carries) moved to the first node of
/// the leg's path it reaches at or after `now`, ready there when it arrives (one that would
/// reach the leg's end by then is left where it was); robots 1, 5, 9, … stood still and are
/// ready only at `now`, late on their plans; robots 3, 7, 11, … strayed: they are reported,
/// ready at `now`, at the node within two hops' distance of where they were that is furthest
/// from where they were going (off the leg, where new hand-overs may open). Robots not yet due
/// to leave, and those whose prefix takes time (a duration), are left alone. Returns how many
/// moved; the caller refreshes the plans.
pub fn robots_progress_to(sc: &Scenario, sched: &mut Schedule, now: Time) -> usize {
    let mut moved = 0;
    for p in sched.plans.iter_mut() {
        let fs = baton::insert::fixed_prefix(&p.actions);
        let still = p.actions[..=fs].iter().all(|a| a.dur == Time::ZERO);
        let leave = p.times.get(fs).map_or(f64::INFINITY, |t| t.0);
        let next = p.actions.get(fs + 1).and_then(|a| a.loc);
        let (Some(at), Some(next), true) = (p.actions[fs].loc, next, still) else {
            continue;
        };
        if leave >= now.0 {
            continue;
        }
        let target = if p.robot % 4 == 1 {
            Some((at, now.0))
        } else if p.robot % 4 == 3 {
            let map = sc.robot_map(p.robot);
            let hop = map
                .path(at, next)
                .windows(2)
                .map(|w| map.dist(w[0], w[1]).0)
                .fold(f64::INFINITY, f64::min);
            (0..map.len() as NodeId)
                .filter(|&n| map.dist(at, n).0 <= 2.0 * hop)
                .max_by(|&a, &b| {
                    map.dist(a, next)
                        .0
                        .total_cmp(&map.dist(b, next).0)
                        .then(b.cmp(&a))
                })
                .map(|n| (n, now.0))
        } else {
            let map = sc.robot_map(p.robot);
            let v = sc.robots[p.robot].speed;
            let path = map.path(at, next);
            let mut driven = 0.0;
            path.windows(2)
                .map(|w| {
                    driven += map.dist(w[0], w[1]).0;
                    (w[1], leave + driven / v)
                })
                .take_while(|&(n, _)| n != next)
                .find(|&(_, t)| t >= now.0)
        };
        if let Some((node, t)) = target {
            for a in p.actions[..=fs].iter_mut() {
                a.loc = Some(node);
            }
            p.start_time = Time(t);
            p.start_dirty = true;
            moved += 1;
        }
    }
    moved
}

/// Cancels the first item (in item order) that some plan hands over, as a cancelled request
/// would: every action on it leaves the plans, and the plans it left are refreshed. The hand-over
/// it undoes can split the tie group of robots whose plans it does not touch. Returns the item,
/// if any was handed over.
pub fn cancel_a_handed_over_item(
    sc: &Scenario,
    sched: &mut Schedule,
    stn: &mut Stn,
) -> Option<ItemIdx> {
    let m = sched
        .plans
        .iter()
        .flat_map(|p| &p.actions)
        .filter(|a| a.kind == ActionKind::TransferSend)
        .filter_map(|a| a.item)
        .min()?;
    assert!(
        baton::moves::remove_items(sc, sched, &[m], stn),
        "removing an item times"
    );
    Some(m)
}

/// The counters two runs must share when they differ only in what they cache or how many
/// robots they ask: the rounds, and the insertions, transfers, joint bids and relay collapses
/// applied.
pub fn rounds_and_moves(s: &baton::auction::AuctionStats) -> [u64; 5] {
    [
        s.rounds,
        s.inserts,
        s.transfers,
        s.joints,
        s.relays_collapsed,
    ]
}

/// The auction with neither transfer nor joint bids (the CLI's `--no-transfers`).
pub fn no_transfers() -> AuctionOptions {
    AuctionOptions {
        transfers: false,
        joint: false,
        cache: true,
        ..AuctionOptions::default()
    }
}

/// The property tests' configuration: `cases` cases, or `PROPTEST_CASES` when set (for
/// longer hunts); shrinking bounded; no regression files.
pub fn proptest_config(cases: u32) -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    ProptestConfig {
        cases,
        max_shrink_iters: 2_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// The checker's report on a planner schedule.
pub fn report(sc: &Scenario, sched: &Schedule) -> Report {
    check(sc, &plan_file(sc, sched))
}

/// Panics with every violation and the plan when the checker rejects the schedule.
pub fn assert_valid(sc: &Scenario, sched: &Schedule) -> Report {
    let rep = report(sc, sched);
    assert!(rep.is_valid(), "{rep}\nplan: {}", describe(sc, sched));
    rep
}

/// `a` and `b` agree to `rel` relative (absolute below 1).
pub fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

/// Number of transfers of item `m` in a schedule.
pub fn transfers_of(sched: &Schedule, m: ItemIdx) -> usize {
    sched
        .plans
        .iter()
        .flat_map(|p| &p.actions)
        .filter(|a| a.kind == ActionKind::TransferSend && a.item == Some(m))
        .count()
}

/// Each transfer half of `sched` away from a station, as (robot, position, how long the robot
/// stands there past its own arrival: waiting for its partner).
pub fn handover_waits(sc: &Scenario, sched: &Schedule) -> Vec<(RobotIdx, usize, f64)> {
    let mut waits = Vec::new();
    for (r, p) in sched.plans.iter().enumerate() {
        for j in 1..p.actions.len() {
            let (a, b) = (&p.actions[j - 1], &p.actions[j]);
            if b.kind.is_transfer() && !sc.is_station(b.loc) {
                let own = p.times[j - 1].0
                    + a.dur.0
                    + baton::map::leg(&*sc.map, a.loc, b.loc).0 / sc.robots[r].speed;
                waits.push((r, j, p.times[j].0 - own));
            }
        }
    }
    waits
}

/// Number of transfers in a schedule.
pub fn transfer_count(sched: &Schedule) -> usize {
    sched
        .plans
        .iter()
        .flat_map(|p| &p.actions)
        .filter(|a| a.kind == ActionKind::TransferSend)
        .count()
}

/// One line per robot: `r0: start@0 [0,0] retrieve m0@1 [1,0] … end@9`.
pub fn describe(sc: &Scenario, sched: &Schedule) -> String {
    let mut out = String::new();
    for p in &sched.plans {
        out.push_str(&format!("\n  {}:", sc.robots[p.robot].id));
        for (i, a) in p.actions.iter().enumerate() {
            let kind = match a.kind {
                ActionKind::Retrieve if a.carried => "Carried".to_string(),
                k => format!("{k:?}"),
            };
            let what = a
                .item
                .map_or(String::new(), |m| format!(" {}", sc.items[m].id));
            let with = a
                .partner
                .map_or(String::new(), |r| format!("→{}", sc.robots[r].id));
            let at = a.loc.map_or("*".to_string(), |n| sc.map.name(n));
            let t = p.times.get(i).map_or(f64::NAN, |t| t.0);
            out.push_str(&format!(" {kind}{what}{with}@{t:.3}[{at}]"));
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Generators
// ---------------------------------------------------------------------------------------------

/// Which window kinds the generated items get.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Windows {
    /// All soft.
    Soft,
    /// All hard.
    Hard,
    /// A random default, and some items overriding it either way.
    Mixed,
}

/// Shape of the generated scenarios.
#[derive(Clone, Copy, Debug)]
pub struct GenOpts {
    /// Robots: `1..=max_robots`.
    pub max_robots: usize,
    /// Items: `min_items..=max_items`.
    pub min_items: usize,
    /// Upper end of the item count.
    pub max_items: usize,
    /// Window kinds.
    pub windows: Windows,
    /// Whether some robots start with an item aboard.
    pub carrying: bool,
    /// Transfers priced 0 or 1 and taking no time, so many hand-overs pay (chains, linked plans).
    pub cheap_transfers: bool,
}

impl GenOpts {
    /// Many items, cheap transfers: schedules full of hand-overs.
    pub fn busy() -> Self {
        GenOpts {
            min_items: 3,
            cheap_transfers: true,
            ..GenOpts::default()
        }
    }
}

impl Default for GenOpts {
    fn default() -> Self {
        GenOpts {
            max_robots: 4,
            min_items: 1,
            max_items: 7,
            windows: Windows::Mixed,
            carrying: true,
            cheap_transfers: false,
        }
    }
}

/// A map as drawn by the generator (built into a [`Map`] in [`build`]).
#[derive(Clone, Debug)]
enum MapSpec {
    /// `w × h` unit blocks.
    Grid(u32, u32),
    /// Integer points; transfer points by index (taken modulo the point count).
    Euclid(Vec<(u8, u8)>, Option<Vec<u32>>),
    /// `n` nodes on a cycle `0 → 1 → … → 0` (each cycle edge one-way or both ways, so the graph
    /// is strongly connected), plus chords; lengths in half units.
    Graph(u32, Vec<(bool, u8)>, Vec<(u32, u32, bool, u8)>),
}

#[derive(Clone, Debug)]
struct RobotSpec {
    start: u32,
    end: Option<u32>,
    cap: u32,
    speed: f64,
    budget: f64,
    from: f64,
    /// Slack over the direct trip for `end_latest`.
    end_slack: Option<f64>,
    carrying: Option<u32>,
}

#[derive(Clone, Debug)]
struct ItemSpec {
    pickup: u32,
    dropoff: u32,
    same_place: bool,
    size: u32,
    earliest: f64,
    window: f64,
    kind: Option<WindowKind>,
    pickup_slack: Option<f64>,
    dropoff_after: Option<f64>,
    durations: (Option<f64>, Option<f64>),
}

#[derive(Clone, Debug)]
struct ParamSpec {
    windows: WindowKind,
    k_late: f64,
    distance_cost: f64,
    transfer_cost: f64,
    fixed: f64,
    transfer_duration: f64,
    retrieve: f64,
    deliver: f64,
    meeting: bool,
}

fn half(max: u8) -> impl Strategy<Value = f64> {
    (0..=max).prop_map(|k| k as f64 / 2.0)
}

fn map_spec() -> impl Strategy<Value = MapSpec> {
    let grid = (1..=6u32, 1..=6u32).prop_map(|(w, h)| MapSpec::Grid(w, h));
    let tps = prop::option::weighted(0.6, prop::collection::vec(0..8u32, 1..=4));
    let euclid = (prop::collection::vec((0..=10u8, 0..=10u8), 2..=8), tps)
        .prop_map(|(pts, tps)| MapSpec::Euclid(pts, tps));
    let graph = (
        2..=8u32,
        prop::collection::vec((any::<bool>(), 1..=8u8), 8),
        prop::collection::vec((0..8u32, 0..8u32, any::<bool>(), 1..=8u8), 0..=6),
    )
        .prop_map(|(n, cycle, chords)| MapSpec::Graph(n, cycle, chords));
    prop_oneof![2 => grid, 1 => euclid, 1 => graph]
}

fn robot_spec(carrying: bool) -> impl Strategy<Value = RobotSpec> {
    (
        (0..64u32, prop::option::of(0..64u32), 1..=3u32),
        (
            prop::sample::select(vec![0.5, 1.0, 1.5, 2.0]),
            prop::sample::select(vec![1.0, 3.0, 5.0, 1e9]),
        ),
        prop_oneof![3 => Just(0.0), 1 => half(10)],
        prop::option::weighted(0.2, half(60)),
        prop::option::weighted(if carrying { 0.2 } else { 0.0 }, 0..8u32),
    )
        .prop_map(
            |((start, end, cap), (speed, budget), from, end_slack, carrying)| RobotSpec {
                start,
                end,
                cap,
                speed,
                budget,
                from,
                end_slack,
                carrying,
            },
        )
}

fn item_spec(windows: Windows) -> impl Strategy<Value = ItemSpec> {
    let kind = match windows {
        Windows::Mixed => prop_oneof![
            2 => Just(None),
            1 => Just(Some(WindowKind::Hard)),
            1 => Just(Some(WindowKind::Soft)),
        ]
        .boxed(),
        _ => Just(None).boxed(),
    };
    let dur = || prop::option::weighted(0.25, half(4));
    (
        (0..64u32, 0..64u32, prop::bool::weighted(0.15), 1..=2u32),
        (half(40), half(60), kind),
        (
            prop::option::weighted(0.2, half(30)),
            prop::option::weighted(0.2, half(40)),
        ),
        (dur(), dur()),
    )
        .prop_map(
            |(
                (pickup, dropoff, same_place, size),
                (earliest, window, kind),
                (ps, da),
                durations,
            )| {
                ItemSpec {
                    pickup,
                    dropoff,
                    same_place,
                    size,
                    earliest,
                    window,
                    kind,
                    pickup_slack: ps,
                    dropoff_after: da,
                    durations,
                }
            },
        )
}

fn param_spec(windows: Windows, cheap: bool) -> impl Strategy<Value = ParamSpec> {
    let kind = match windows {
        Windows::Soft => Just(WindowKind::Soft).boxed(),
        Windows::Hard => Just(WindowKind::Hard).boxed(),
        Windows::Mixed => prop_oneof![Just(WindowKind::Soft), Just(WindowKind::Hard)].boxed(),
    };
    (
        (
            kind,
            0..=50u32,
            prop::sample::select(vec![0.5, 1.0, 1.5, 2.0]),
        ),
        (
            0..=if cheap { 1 } else { 5u32 },
            prop::sample::select(vec![0.0, 100.0]),
        ),
        (
            half(if cheap { 0 } else { 4 }),
            half(2),
            half(2),
            any::<bool>(),
        ),
    )
        .prop_map(
            |((windows, k_late, dc), (tc, fixed), (td, rd, dd, meeting))| ParamSpec {
                windows,
                k_late: k_late as f64,
                distance_cost: dc,
                transfer_cost: tc as f64,
                fixed,
                transfer_duration: td,
                retrieve: rd,
                deliver: dd,
                meeting,
            },
        )
}

/// Random small scenarios (see the brief of each test file for the ranges).
pub fn scenarios(opts: GenOpts) -> impl Strategy<Value = Scenario> {
    (
        map_spec(),
        prop::collection::vec(robot_spec(opts.carrying), 1..=opts.max_robots),
        prop::collection::vec(item_spec(opts.windows), opts.min_items..=opts.max_items),
        param_spec(opts.windows, opts.cheap_transfers),
        prop::option::weighted(0.3, any::<u8>()),
    )
        .prop_map(|(map, robots, items, params, stations)| {
            let mut sc = build(map, robots, items, params);
            sc.stations = stations.map_or(Vec::new(), |mask| station_nodes(&sc, mask));
            sc
        })
}

/// Stations drawn by a bit mask over the first eight transfer points (or nodes, when transfers
/// may happen anywhere): where the item of a hand-over may wait between its halves.
fn station_nodes(sc: &Scenario, mask: u8) -> Vec<NodeId> {
    let pool: Vec<NodeId> = match &sc.transfer_points {
        Some(tp) => tp.clone(),
        None => (0..sc.map.len() as NodeId).collect(),
    };
    let mut s: Vec<NodeId> = pool
        .into_iter()
        .take(8)
        .enumerate()
        .filter(|&(i, _)| mask & (1 << i) != 0)
        .map(|(_, n)| n)
        .collect();
    s.sort_unstable();
    s
}

fn build_map(spec: MapSpec) -> (Arc<dyn Map>, Option<Vec<NodeId>>) {
    match spec {
        MapSpec::Grid(w, h) => (Arc::new(GridMap::new(w, h, 1.0)), None),
        MapSpec::Euclid(pts, tps) => {
            let n = pts.len() as u32;
            let named = pts
                .iter()
                .enumerate()
                .map(|(i, &(x, y))| (format!("p{i}"), x as f64, y as f64))
                .collect();
            let tps = tps.map(|v| {
                let mut v: Vec<NodeId> = v.into_iter().map(|i| i % n).collect();
                v.sort_unstable();
                v.dedup();
                v
            });
            (Arc::new(EuclideanMap::new(named)), tps)
        }
        MapSpec::Graph(n, cycle, chords) => {
            let nodes = (0..n)
                .map(|i| (format!("n{i}"), i as f64, (i % 2) as f64))
                .collect();
            let mut edges: Vec<GraphEdge> = (0..n)
                .map(|i| {
                    let (directed, len) = cycle[i as usize];
                    GraphEdge {
                        from: i,
                        to: (i + 1) % n,
                        length: len as f64 / 2.0,
                        directed: directed && n > 2,
                    }
                })
                .collect();
            edges.extend(
                chords
                    .into_iter()
                    .map(|(a, b, directed, len)| GraphEdge {
                        from: a % n,
                        to: b % n,
                        length: len as f64 / 2.0,
                        directed,
                    })
                    .filter(|e| e.from != e.to),
            );
            (Arc::new(GraphMap::new(nodes, edges)), None)
        }
    }
}

fn build(
    map: MapSpec,
    robots: Vec<RobotSpec>,
    items: Vec<ItemSpec>,
    params: ParamSpec,
) -> Scenario {
    let (map, transfer_points) = build_map(map);
    let n = map.len() as u32;
    let params = Params {
        windows: params.windows,
        k_late: params.k_late,
        distance_cost: params.distance_cost,
        transfer_cost: params.transfer_cost,
        robot_fixed_cost: params.fixed,
        retrieve_duration: Time(params.retrieve),
        deliver_duration: Time(params.deliver),
        transfer_duration: Time(params.transfer_duration),
        chooser: if params.meeting {
            TransferChooser::Meeting
        } else {
            TransferChooser::Paper
        },
    };
    // The robot of largest capacity never has an `end_latest`, so every soft item has a robot
    // that can always take it at the end of its plan (only hard items may be rejected).
    let big = (0..robots.len())
        .max_by_key(|&i| (robots[i].cap, std::cmp::Reverse(i)))
        .expect("at least one robot");
    let max_cap = robots[big].cap;
    let mut out_items: Vec<Item> = items
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let pickup = s.pickup % n;
            let dropoff = if s.same_place { pickup } else { s.dropoff % n };
            let earliest = s.earliest;
            let latest = earliest + s.window;
            Item {
                size: s.size.min(max_cap),
                pickup_latest: s.pickup_slack.map(|x| Time(earliest + x)),
                dropoff_earliest: s.dropoff_after.map(|x| Time(earliest + x)),
                pickup_duration: s.durations.0.map(Time),
                dropoff_duration: s.durations.1.map(Time),
                windows: s.kind,
                ..Item::new(
                    format!("m{i}"),
                    pickup,
                    dropoff,
                    Time(earliest),
                    Time(latest),
                )
            }
        })
        .collect();
    let mut carried = vec![false; out_items.len()];
    let out_robots = robots
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let start = s.start % n;
            let end = s.end.map(|e| e % n);
            let mut r = Robot {
                id: format!("r{i}"),
                start,
                end,
                capacity: s.cap,
                speed: s.speed,
                budget: Dist(s.budget),
                available_from: Time(s.from),
                end_latest: None,
                carrying: Vec::new(),
                zone: None,
            };
            if let Some(c) = s.carrying {
                let m = c as usize % out_items.len();
                if !carried[m] && out_items[m].size <= r.capacity {
                    carried[m] = true;
                    r.carrying.push(m);
                    // An item aboard cannot be refused: give it room to be delivered on time.
                    out_items[m].latest += Time(200.0);
                }
            }
            if let (Some(slack), true) = (s.end_slack, i != big && r.carrying.is_empty()) {
                let trip = end.map_or(0.0, |e| map.dist(start, e).0 / r.speed);
                r.end_latest = Some(Time(s.from + trip + slack));
            }
            r
        })
        .collect();
    Scenario {
        map,
        transfer_points,
        stations: Vec::new(),
        params,
        robots: out_robots,
        items: out_items,
    }
}

/// Random zoned scenarios: [`scenarios`] on grids at least two blocks wide, split into two
/// overlapping column bands, `west` (x ≤ c + overlap) and `east` (x ≥ c), c drawn inside the
/// grid; robot 0 is bound to `west`, robot 1 to `east`, the others to either or to none (a
/// lone robot stays unzoned). To
/// keep every soft item deliverable (a pair west/east can always take it with one hand-over in
/// the shared columns): every robot gets the fleet's largest capacity; zoned robots start
/// inside their zone (moved across at their row), get no `end_latest`, and a station outside
/// their zone dropped; a
/// zoned robot carrying an item whose dropoff lies outside its zone is left unzoned.
pub fn zoned_scenarios(opts: GenOpts) -> impl Strategy<Value = Scenario> {
    (
        scenarios(opts).prop_filter("a grid at least 2 wide", |sc| {
            sc.map.kind() == baton::map::MapKind::Grid
                && sc
                    .map
                    .grid_table()
                    .is_some_and(|(xy, _)| xy.iter().any(|p| p.0 >= 1))
        }),
        0..16u32,
        0..2u32,
        prop::collection::vec(0..3u8, 8),
    )
        .prop_map(|(sc, cut, overlap, picks)| zone_split(sc, cut, overlap, &picks))
}

/// The zones of [`zoned_scenarios`] on any grid scenario at least two blocks wide: the cut
/// column is `cut` modulo the width, `west` reaches `overlap` columns past it.
pub fn zone_split(mut sc: Scenario, cut: u32, overlap: u32, picks: &[u8]) -> Scenario {
    let (xy, _) = sc.map.grid_table().expect("a grid");
    let xy: Vec<(u32, u32)> = xy.to_vec();
    let width = xy.iter().map(|p| p.0).max().unwrap_or(0) + 1;
    let c = cut % (width - 1);
    let hi = (c + overlap).min(width - 1);
    let at = |x: u32, y: u32| -> NodeId {
        xy.iter().position(|&p| p == (x, y)).expect("a grid node") as NodeId
    };
    let band = |lo: u32, up: u32| -> Vec<NodeId> {
        (0..xy.len() as NodeId)
            .filter(|&n| (lo..=up).contains(&xy[n as usize].0))
            .collect()
    };
    let west = Arc::new(ZoneMap::new(
        sc.map.clone(),
        Some("west".into()),
        band(0, hi),
    ));
    let east = Arc::new(ZoneMap::new(
        sc.map.clone(),
        Some("east".into()),
        band(c, width - 1),
    ));
    let max_cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(1);
    let n = sc.robots.len();
    for (i, r) in sc.robots.iter_mut().enumerate() {
        r.capacity = max_cap;
        let pick = match i {
            _ if n == 1 => 0,
            0 => 1,
            1 => 2,
            _ => picks[i % picks.len()],
        };
        let zone = match pick {
            1 => west.clone(),
            2 => east.clone(),
            _ => continue,
        };
        let aboard_outside = r
            .carrying
            .iter()
            .any(|&m| !zone.contains(sc.items[m].dropoff));
        if aboard_outside {
            continue;
        }
        if !zone.contains(r.start) {
            let (_, y) = xy[r.start as usize];
            r.start = at(if pick == 1 { hi } else { c }, y);
        }
        if r.end.is_some_and(|e| !zone.contains(e)) {
            r.end = None;
        }
        r.end_latest = None;
        r.zone = Some(zone);
    }
    sc
}

/// Three column bands of a grid scenario at least three blocks wide, each sharing one column
/// with the next: `west` = 0..=a, `mid` = a..=b, `east` = b..=width−1 (a < b, from `cuts`).
/// Robots 0, 1 and 2 are bound to west, mid and east; the others by `picks` (0: unbound).
/// An item from west to east can only cross by a chain of two hand-overs when mid has no
/// unbound robot. A robot carrying an item whose dropoff is outside its band stays unbound.
pub fn band_split(mut sc: Scenario, cuts: (u32, u32), picks: &[u8]) -> Scenario {
    let (xy, _) = sc.map.grid_table().expect("a grid");
    let xy: Vec<(u32, u32)> = xy.to_vec();
    let width = xy.iter().map(|p| p.0).max().unwrap_or(0) + 1;
    assert!(width >= 3, "band_split needs a grid three blocks wide");
    let a = cuts.0 % (width - 2);
    let b = a + 1 + cuts.1 % (width - 2 - a);
    let band = |lo: u32, up: u32| -> Vec<NodeId> {
        (0..xy.len() as NodeId)
            .filter(|&n| (lo..=up).contains(&xy[n as usize].0))
            .collect()
    };
    let zones: Vec<(Arc<ZoneMap>, u32)> = [("west", 0, a), ("mid", a, b), ("east", b, width - 1)]
        .into_iter()
        .map(|(name, lo, up)| {
            let z = ZoneMap::new(sc.map.clone(), Some(name.into()), band(lo, up));
            (Arc::new(z), lo)
        })
        .collect();
    let max_cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(1);
    for (i, r) in sc.robots.iter_mut().enumerate() {
        r.capacity = max_cap;
        let pick = if i < 3 {
            i + 1
        } else {
            picks[i % picks.len()] as usize % 4
        };
        let Some((zone, lo)) = pick.checked_sub(1).map(|k| zones[k].clone()) else {
            continue;
        };
        if r.carrying
            .iter()
            .any(|&m| !zone.contains(sc.items[m].dropoff))
        {
            continue;
        }
        if !zone.contains(r.start) {
            let (_, y) = xy[r.start as usize];
            let at = xy.iter().position(|&p| p == (lo, y)).expect("a grid node");
            r.start = at as NodeId;
        }
        if r.end.is_some_and(|e| !zone.contains(e)) {
            r.end = None;
        }
        r.end_latest = None;
        r.zone = Some(zone);
    }
    sc
}
