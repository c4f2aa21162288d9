//! What one MIP solve plans: the robots as they stand (where and when each starts, what it
//! carries) and the items to place, turned into the nodes and arcs of the formulation.
//!
//! Nodes: one Start and one End per robot, a Pickup and a Dropoff per item to place, and a
//! Dropoff only (bound to its robot) for each item already aboard. Arcs are `(i, j, robot)`
//! triples, pruned of those no plan can use: into a Start or out of an End, another robot's
//! Start, End or aboard item, an item the robot cannot fit, a Dropoff before its own Pickup,
//! unreachable pairs, and (hard windows) pairs that miss the later node's window even when left
//! at the earliest. A zone-bound robot's arcs are measured in its zone (`Scenario::robot_map`),
//! so arcs to or from a node outside its zone are unreachable and removed: an item no single
//! robot may serve has no route at all (the model has no transfers).

use crate::MipError;
use baton::map::{leg, NodeId};
use baton::model::{ItemIdx, RobotIdx, Scenario, WindowKind};
use baton::units::Time;

/// A robot as the MIP sees it: where and when its plan starts and what it already carries.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotView {
    /// The scenario's robot.
    pub robot: RobotIdx,
    /// Where its Start is.
    pub start: NodeId,
    /// When its Start is.
    pub start_time: Time,
    /// Items aboard: each must be delivered by this robot (no transfers in this model).
    pub carried: Vec<ItemIdx>,
}

impl RobotView {
    /// The robot as the scenario defines it (offline planning).
    pub fn of_scenario(sc: &Scenario, robot: RobotIdx) -> RobotView {
        let r = &sc.robots[robot];
        RobotView {
            robot,
            start: r.start,
            start_time: r.available_from,
            carried: r.carrying.clone(),
        }
    }
}

/// An item to place, and whether leaving it out is allowed (a rejection, hard windows only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ItemTask {
    /// The scenario's item.
    pub item: ItemIdx,
    /// True when the solve may reject it (it then counts against the first objective).
    pub optional: bool,
}

/// What a node of the formulation stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// Robot `k`'s Start (index into [`Instance::robots`]).
    Start(usize),
    /// Robot `k`'s End.
    End(usize),
    /// Pickup of task `j` (index into [`Instance::tasks`]).
    Pickup(usize),
    /// Dropoff of task `j`.
    Dropoff(usize),
    /// Dropoff of item `m`, aboard robot `k` at its Start.
    Aboard(usize, ItemIdx),
}

/// One node: where, how long, its time window, and how it changes the load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// What it is.
    pub kind: NodeKind,
    /// Where (`None`: a station-less End, the wildcard location).
    pub loc: Option<NodeId>,
    /// Duration of the action.
    pub dur: f64,
    /// Earliest start.
    pub lo: f64,
    /// Latest start (the horizon when the window does not bound it).
    pub hi: f64,
    /// Item size picked up (+) or put down (−).
    pub load: f64,
    /// The only robot that may visit it, if any.
    pub only: Option<usize>,
    /// The scenario item it moves.
    pub item: Option<ItemIdx>,
    /// A soft-window Dropoff: lateness past this time is priced.
    pub soft_due: Option<f64>,
}

/// One arc a robot may drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// From node.
    pub i: usize,
    /// To node.
    pub j: usize,
    /// Robot (index into [`Instance::robots`]).
    pub k: usize,
    /// Distance driven.
    pub dist: f64,
    /// Travel time at this robot's speed.
    pub tt: f64,
}

/// Nodes and arcs of one solve.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The robots.
    pub robots: Vec<RobotView>,
    /// The items to place.
    pub tasks: Vec<ItemTask>,
    /// Starts (`0..K`), Ends (`K..2K`), then Pickup/Dropoff pairs, then aboard Dropoffs.
    pub nodes: Vec<Node>,
    /// The arcs left after pruning.
    pub arcs: Vec<Arc>,
    /// An upper bound on every time of a plan that waits only when a window makes it.
    pub horizon: f64,
}

impl Instance {
    /// Builds the nodes and arcs. `upper`, when given, is the cost of a known plan of these
    /// robots and items (the MIP start): with every item mandatory it bounds how late a better
    /// plan can be, and so every soft-window time.
    ///
    /// # Errors
    /// [`MipError::Input`] when a robot or item index is out of range, an item is both aboard and
    /// to be placed, or a time is not finite.
    pub fn new(
        sc: &Scenario,
        robots: Vec<RobotView>,
        tasks: Vec<ItemTask>,
        upper: Option<f64>,
    ) -> Result<Instance, MipError> {
        validate(sc, &robots, &tasks)?;
        let kk = robots.len();
        let mut nodes = Vec::with_capacity(2 * kk + 2 * tasks.len());
        let blank = |kind| Node {
            kind,
            loc: None,
            dur: 0.0,
            lo: 0.0,
            hi: f64::INFINITY,
            load: 0.0,
            only: None,
            item: None,
            soft_due: None,
        };
        for (k, rv) in robots.iter().enumerate() {
            nodes.push(Node {
                loc: Some(rv.start),
                lo: rv.start_time.0,
                hi: rv.start_time.0,
                only: Some(k),
                ..blank(NodeKind::Start(k))
            });
        }
        for (k, rv) in robots.iter().enumerate() {
            let r = &sc.robots[rv.robot];
            nodes.push(Node {
                loc: r.end,
                lo: rv.start_time.0,
                hi: r.end_latest.map_or(f64::INFINITY, |t| t.0),
                only: Some(k),
                ..blank(NodeKind::End(k))
            });
        }
        let window = |m: ItemIdx, pickup: bool| -> (f64, f64, Option<f64>) {
            let it = &sc.items[m];
            let hard = sc.window_kind(m) == WindowKind::Hard;
            if pickup {
                let hi = match (hard, it.pickup_latest) {
                    (true, Some(p)) => p.0.min(it.latest.0),
                    (true, None) => it.latest.0,
                    (false, _) => f64::INFINITY,
                };
                (it.earliest.0, hi, None)
            } else {
                let lo = it
                    .dropoff_earliest
                    .map_or(it.earliest.0, |d| d.0.max(it.earliest.0));
                if hard {
                    (lo, it.latest.0, None)
                } else {
                    (lo, f64::INFINITY, Some(it.latest.0))
                }
            }
        };
        for (j, t) in tasks.iter().enumerate() {
            let m = t.item;
            let it = &sc.items[m];
            let (lo, hi, _) = window(m, true);
            nodes.push(Node {
                loc: Some(it.pickup),
                dur: sc.retrieve_duration(m).0,
                lo,
                hi,
                load: f64::from(it.size),
                item: Some(m),
                ..blank(NodeKind::Pickup(j))
            });
            let (lo, hi, soft_due) = window(m, false);
            nodes.push(Node {
                loc: Some(it.dropoff),
                dur: sc.deliver_duration(m).0,
                lo,
                hi,
                load: -f64::from(it.size),
                item: Some(m),
                soft_due,
                ..blank(NodeKind::Dropoff(j))
            });
        }
        for (k, rv) in robots.iter().enumerate() {
            for &m in &rv.carried {
                let (lo, hi, soft_due) = window(m, false);
                nodes.push(Node {
                    loc: Some(sc.items[m].dropoff),
                    dur: sc.deliver_duration(m).0,
                    lo,
                    hi,
                    load: -f64::from(sc.items[m].size),
                    only: Some(k),
                    item: Some(m),
                    soft_due,
                    ..blank(NodeKind::Aboard(k, m))
                });
            }
        }
        let horizon = horizon(sc, &robots, &nodes);
        for n in &mut nodes {
            n.hi = n.hi.min(horizon);
        }
        // With every item mandatory, a plan better than one of cost `upper` has no item later
        // than upper / k_late (the other terms are ≥ 0), and its Pickup is no later than its
        // Dropoff: soft windows get that upper bound, which keeps the big-M terms small.
        let p = &sc.params;
        let all_mandatory = tasks.iter().all(|t| !t.optional);
        if let Some(cap) = upper.filter(|c| c.is_finite() && *c >= 0.0) {
            if all_mandatory
                && p.k_late > 0.0
                && p.distance_cost >= 0.0
                && p.robot_fixed_cost >= 0.0
            {
                // A hair of room, so a start plan exactly at the bound stays inside it.
                let slack = cap / p.k_late + 1e-6 * cap.max(1.0);
                for n in &mut nodes {
                    if let Some(m) = n.item {
                        if sc.window_kind(m) == WindowKind::Soft {
                            n.hi = n.hi.min(sc.items[m].latest.0 + slack).max(n.lo);
                        }
                    }
                }
            }
        }
        let arcs = arcs(sc, &robots, &nodes);
        Ok(Instance {
            robots,
            tasks,
            nodes,
            arcs,
            horizon,
        })
    }

    /// Number of robots.
    pub fn k(&self) -> usize {
        self.robots.len()
    }
}

fn validate(sc: &Scenario, robots: &[RobotView], tasks: &[ItemTask]) -> Result<(), MipError> {
    let mut errs = Vec::new();
    let nm = sc.items.len();
    for (k, rv) in robots.iter().enumerate() {
        if rv.robot >= sc.robots.len() {
            errs.push(format!(
                "robots[{k}].robot: {} is not a robot of the scenario",
                rv.robot
            ));
            continue;
        }
        if (rv.start as usize) >= sc.map.len() {
            errs.push(format!("robots[{k}].start: not a node of the map"));
        }
        if !rv.start_time.0.is_finite() {
            errs.push(format!("robots[{k}].start_time: must be finite"));
        }
        for &m in &rv.carried {
            if m >= nm {
                errs.push(format!(
                    "robots[{k}].carried: {m} is not an item of the scenario"
                ));
            } else if tasks.iter().any(|t| t.item == m) {
                errs.push(format!(
                    "robots[{k}].carried: item {:?} is aboard and also listed to place",
                    sc.items[m].id
                ));
            }
        }
    }
    for (j, t) in tasks.iter().enumerate() {
        if t.item >= nm {
            errs.push(format!(
                "tasks[{j}].item: {} is not an item of the scenario",
                t.item
            ));
        } else if tasks[..j].iter().any(|u| u.item == t.item) {
            errs.push(format!(
                "tasks[{j}].item: {:?} listed twice",
                sc.items[t.item].id
            ));
        }
    }
    if errs.is_empty() {
        Ok(())
    } else {
        Err(MipError::Input(errs.join("; ")))
    }
}

/// Latest time any action of a plan timed at its earliest can start: no action waits past the
/// latest window opening, and after it at most every duration and one longest drive per node
/// follow.
fn horizon(sc: &Scenario, robots: &[RobotView], nodes: &[Node]) -> f64 {
    let open = nodes.iter().map(|n| n.lo).fold(0.0, f64::max);
    let durs: f64 = nodes.iter().map(|n| n.dur).sum();
    let vmin = robots
        .iter()
        .map(|rv| sc.robots[rv.robot].speed)
        .fold(f64::INFINITY, f64::min);
    // The longest finite drive of any robot (a zone's drives can be longer than the map's).
    let mut far = 0.0_f64;
    let mut maps: Vec<&dyn baton::map::Map> = vec![&*sc.map];
    maps.extend(
        robots
            .iter()
            .filter(|rv| sc.robots[rv.robot].zone.is_some())
            .map(|rv| sc.robot_map(rv.robot)),
    );
    for map in maps {
        for a in nodes {
            for b in nodes {
                let d = leg(map, a.loc, b.loc).0;
                if d.is_finite() {
                    far = far.max(d);
                }
            }
        }
    }
    let drive = if vmin.is_finite() && vmin > 0.0 {
        far / vmin
    } else {
        0.0
    };
    open + durs + drive * (nodes.len() as f64 + 1.0) + 1.0
}

fn arcs(sc: &Scenario, robots: &[RobotView], nodes: &[Node]) -> Vec<Arc> {
    let mut out = Vec::new();
    for (k, rv) in robots.iter().enumerate() {
        let robot = &sc.robots[rv.robot];
        let fits = |n: &Node| n.item.is_none_or(|m| sc.items[m].size <= robot.capacity);
        for (i, a) in nodes.iter().enumerate() {
            if matches!(a.kind, NodeKind::End(_)) || a.only.is_some_and(|o| o != k) || !fits(a) {
                continue;
            }
            for (j, b) in nodes.iter().enumerate() {
                if i == j
                    || matches!(b.kind, NodeKind::Start(_))
                    || b.only.is_some_and(|o| o != k)
                    || !fits(b)
                {
                    continue;
                }
                let ok = match (a.kind, b.kind) {
                    // Straight to the End only with nothing aboard to deliver.
                    (NodeKind::Start(_), NodeKind::End(_)) => rv.carried.is_empty(),
                    (NodeKind::Start(_), NodeKind::Dropoff(_)) => false,
                    (NodeKind::Pickup(_), NodeKind::End(_)) => false,
                    (NodeKind::Dropoff(x), NodeKind::Pickup(y)) => x != y,
                    _ => true,
                };
                if !ok {
                    continue;
                }
                let dist = leg(sc.robot_map(rv.robot), a.loc, b.loc).0;
                if !dist.is_finite() {
                    continue;
                }
                let tt = dist / robot.speed;
                if a.lo + a.dur + tt > b.hi + 1e-9 * b.hi.abs().max(1.0) {
                    continue;
                }
                out.push(Arc { i, j, k, dist, tt });
            }
        }
    }
    out
}
