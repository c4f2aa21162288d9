//! Chain bids: an unassigned item that no robot may serve alone and no two robots can bridge
//! (their zones share no node between its ends: a floor-bound robot, a lift shuttle and a robot
//! on another floor) is carried by three or more robots, each handing it to the next at a node
//! both may visit.
//!
//! A chain is searched only when no pair can carry the item at all, so it never competes with
//! an insertion or a joint bid. The robots come from the *link graph*: robots are linked when
//! their zones share a node ([`share_a_node`]). The chains tried are the shortest paths in that
//! graph from a robot that may visit the pickup to one that may visit the dropoff (at most
//! [`MAX_PATHS`] of them, at most [`MAX_ROBOTS`] robots each). Along a path each hand-over node
//! is chosen greedily: the node both robots may visit (and a transfer point, when the scenario
//! names them) that is nearest to the previous one plus the way on to the dropoff. Each robot's
//! leg is then placed where it inserts most cheaply into its own plan (as if it were an item of
//! its own, from its receive to its send), or, as a second candidate, last in every plan (never
//! a cycle of ties: see [`Place`]), and each candidate is priced exactly: applied to a
//! copy of the schedule, timed by the temporal network across every tie, and refused when a hard
//! bound or a capacity breaks. This is a heuristic: the best chain is not guaranteed, but every
//! bid returned is feasible and its `delta` is the exact change in total cost.

use crate::insert::{best_insertion, materialize, Insertion};
use crate::model::{share_a_node, ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, capacity_ok, new_link, Evaluator, Move, MoveKind};
use crate::schedule::{bounds, Action, ActionKind, Schedule};
use crate::stn::Stn;
use crate::tol;
use crate::units::Cost;
use std::collections::VecDeque;

/// The most robots one chain may have (so at most this many minus one hand-overs): far more
/// than any building needs (a floor robot, lift shuttles, a robot on another floor), and it
/// bounds the depth of the path search.
pub const MAX_ROBOTS: usize = 64;
/// The most robot paths tried for one item.
pub const MAX_PATHS: usize = 32;

/// The cheapest feasible chain bid for unassigned item `m` (see the module docs), or `None`
/// when some pair of robots could carry it (joint bids cover that), when no chain of at most
/// [`MAX_ROBOTS`] robots joins its ends, or when no chain tried fits.
///
/// Its own evaluator prices the legs: their insertions read a scenario in which m's ends are
/// the leg's, and what an evaluator learns must not outlive that.
pub fn best_chain(sc: &Scenario, sched: &Schedule, m: ItemIdx, stn: &mut Stn) -> Option<Move> {
    let paths = robot_paths(sc, sched, m);
    let mut best: Option<Move> = None;
    let mut scratch = Vec::new();
    let mut ev = Evaluator::default();
    for path in paths {
        for place in [Place::Cheapest, Place::Last] {
            let Some(mv) = chain_move(sc, sched, m, &path, place, &mut ev, &mut scratch) else {
                continue;
            };
            let Some(delta) = exact_delta(sc, sched, &mv, stn) else {
                continue;
            };
            if best.as_ref().is_none_or(|b| delta < b.delta.0) {
                best = Some(Move {
                    delta: Cost(delta),
                    ..mv
                });
            }
        }
    }
    best
}

/// Where each robot's leg of a chain goes in its plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    /// At the leg's cheapest insertion, each robot on its own. The positions are chosen apart,
    /// so together they may tie the plans into a cycle (a robot receiving m after something it
    /// must first hand on to a robot of the chain): the exact pricing then refuses the chain.
    Cheapest,
    /// After every other action (before End) of every robot of the chain. This never makes a
    /// cycle: each new tie joins the last item actions of two plans, and nothing follows
    /// those but the chain's own next tie and the Ends. With soft windows and no deadline on
    /// the Ends it is always feasible, so a soft item a chain can bridge is never refused.
    Last,
}

/// The shortest paths of the link graph from a robot that may visit m's pickup to one that may
/// visit its dropoff, when they have three to [`MAX_ROBOTS`] robots (none when a pair is
/// linked: a joint bid's case); active robots that can hold m only, at most [`MAX_PATHS`].
fn robot_paths(sc: &Scenario, sched: &Schedule, m: ItemIdx) -> Vec<Vec<RobotIdx>> {
    let it = &sc.items[m];
    let ok: Vec<RobotIdx> = (0..sched.plans.len())
        .filter(|&r| sched.plans[r].active && sc.robots[r].capacity >= it.size)
        .collect();
    let links = ZoneLinks::new(sc);
    let linked = |a: RobotIdx, b: RobotIdx| a != b && links.linked(sc, a, b);
    // Hops from each robot to one that may visit the dropoff (breadth first, backwards).
    let mut hops = vec![usize::MAX; sc.robots.len()];
    let mut queue = VecDeque::new();
    for &r in ok.iter().filter(|&&r| sc.may_visit(r, Some(it.dropoff))) {
        hops[r] = 0;
        queue.push_back(r);
    }
    while let Some(r) = queue.pop_front() {
        for &s in &ok {
            if hops[s] == usize::MAX && linked(r, s) {
                hops[s] = hops[r] + 1;
                queue.push_back(s);
            }
        }
    }
    let start = ok
        .iter()
        .filter(|&&r| sc.may_visit(r, Some(it.pickup)))
        .map(|&r| hops[r])
        .min()
        .unwrap_or(usize::MAX);
    // `start` hand-overs, so `start + 1` robots: at least three, at most MAX_ROBOTS.
    if !(2..MAX_ROBOTS).contains(&start) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for &r in ok
        .iter()
        .filter(|&&r| hops[r] == start && sc.may_visit(r, Some(it.pickup)))
    {
        extend(&ok, &hops, &linked, &mut vec![r], &mut out);
    }
    out
}

/// Whether two robots' zones share a node ([`share_a_node`]), decided once per pair of
/// distinct zones: robots bound to one zone share one `ZoneMap`, so a fleet of many robots on
/// a few floors asks a few questions, not one per pair of robots.
struct ZoneLinks {
    /// Per robot: the index of its zone among the distinct ones (`None`: unbound).
    zone: Vec<Option<usize>>,
    /// Per pair of distinct zones (`i * n + j`): not asked yet, or the answer.
    known: std::cell::RefCell<Vec<Option<bool>>>,
    /// A robot bound to each distinct zone, to ask [`share_a_node`] with.
    holder: Vec<RobotIdx>,
}

impl ZoneLinks {
    fn new(sc: &Scenario) -> Self {
        let mut holder: Vec<RobotIdx> = Vec::new();
        let zone = (0..sc.robots.len())
            .map(|r| {
                let z = sc.robots[r].zone.as_ref()?;
                let same = |&h: &RobotIdx| {
                    sc.robots[h]
                        .zone
                        .as_ref()
                        .is_some_and(|y| std::sync::Arc::ptr_eq(y, z))
                };
                Some(holder.iter().position(same).unwrap_or_else(|| {
                    holder.push(r);
                    holder.len() - 1
                }))
            })
            .collect();
        let n = holder.len();
        ZoneLinks {
            zone,
            known: std::cell::RefCell::new(vec![None; n * n]),
            holder,
        }
    }

    fn linked(&self, sc: &Scenario, a: RobotIdx, b: RobotIdx) -> bool {
        let (Some(i), Some(j)) = (self.zone[a], self.zone[b]) else {
            return true;
        };
        let k = i * self.holder.len() + j;
        if let Some(v) = self.known.borrow()[k] {
            return v;
        }
        let v = share_a_node(sc, self.holder[i], self.holder[j]);
        self.known.borrow_mut()[k] = Some(v);
        v
    }
}

/// Depth first from the end of `path` down the hop counts, into `out` (at most [`MAX_PATHS`]).
fn extend(
    ok: &[RobotIdx],
    hops: &[usize],
    linked: &dyn Fn(RobotIdx, RobotIdx) -> bool,
    path: &mut Vec<RobotIdx>,
    out: &mut Vec<Vec<RobotIdx>>,
) {
    if out.len() >= MAX_PATHS {
        return;
    }
    let last = *path.last().expect("a path has a first robot");
    if hops[last] == 0 {
        out.push(path.clone());
        return;
    }
    for &s in ok {
        if hops[s] + 1 == hops[last] && linked(last, s) {
            path.push(s);
            extend(ok, hops, linked, path, out);
            path.pop();
        }
    }
}

/// The nodes where the robots of `path` hand m on (one per hand-over), chosen greedily: the
/// node both may visit (a transfer point, when the scenario names them) nearest to the previous
/// node in the giving robot's distances plus the way on to the dropoff; `None` when a pair has
/// no such node it can reach.
fn handover_nodes(sc: &Scenario, m: ItemIdx, path: &[RobotIdx]) -> Option<Vec<u32>> {
    let it = &sc.items[m];
    let full = &*sc.map;
    let mut prev = it.pickup;
    let mut out = Vec::with_capacity(path.len() - 1);
    for w in path.windows(2) {
        let (r, s) = (w[0], w[1]);
        let mr = sc.robot_map(r);
        let x = (0..sc.map.len() as u32)
            .filter(|&x| {
                sc.may_visit(r, Some(x))
                    && sc.may_visit(s, Some(x))
                    && sc.transfer_points.as_ref().is_none_or(|p| p.contains(&x))
            })
            .map(|x| (mr.dist(prev, x).0 + full.dist(x, it.dropoff).0, x))
            .filter(|&(d, _)| d.is_finite())
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))?
            .1;
        out.push(x);
        prev = x;
    }
    Some(out)
}

/// The chain along `path` as a move (its `delta` not yet known: NaN): each robot's leg placed
/// as `place` says (at its cheapest insertion, priced as an item of its own from where it
/// takes m to where it gives m on, or last).
fn chain_move(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    path: &[RobotIdx],
    place: Place,
    ev: &mut Evaluator,
    scratch: &mut Vec<Action>,
) -> Option<Move> {
    let xs = handover_nodes(sc, m, path)?;
    let it = &sc.items[m];
    let last = path.len() - 1;
    // Each leg as the item itself with other ends (m is unassigned: no plan refers to it).
    let mut leg = sc.clone();
    let mut changes = Vec::with_capacity(path.len());
    for (i, &r) in path.iter().enumerate() {
        let from = if i == 0 { it.pickup } else { xs[i - 1] };
        let to = if i == last { it.dropoff } else { xs[i] };
        leg.items[m].pickup = from;
        leg.items[m].dropoff = to;
        let ins = match place {
            Place::Cheapest => best_insertion(&leg, sched, r, m, ev, scratch)?,
            Place::Last => {
                let last = sched.plans[r].actions.len() - 2;
                Insertion {
                    delta: Cost(0.0),
                    after_pickup: last,
                    after_deliver: last,
                }
            }
        };
        let take = if i == 0 {
            item_action(sc, m, ActionKind::Retrieve, from, None, 0)
        } else {
            item_action(
                sc,
                m,
                ActionKind::TransferReceive,
                from,
                Some(path[i - 1]),
                i - 1,
            )
        };
        let give = if i == last {
            item_action(sc, m, ActionKind::Deliver, to, None, 0)
        } else {
            item_action(sc, m, ActionKind::TransferSend, to, Some(path[i + 1]), i)
        };
        let mut seq = Vec::new();
        materialize(&sched.plans[r].actions, &ins, take, give, &mut seq);
        if !capacity_ok(sc, r, &seq) {
            return None;
        }
        changes.push((r, seq));
    }
    Some(Move {
        kind: MoveKind::Joint,
        item: m,
        delta: Cost(f64::NAN),
        changes,
    })
}

/// One new action of m's chain: a Retrieve or Deliver, or the half of hand-over `k` (its link
/// the placeholder [`new_link`]`(k)`) with `partner`.
fn item_action(
    sc: &Scenario,
    m: ItemIdx,
    kind: ActionKind,
    at: u32,
    partner: Option<RobotIdx>,
    k: usize,
) -> Action {
    let dur = match kind {
        ActionKind::Retrieve => sc.retrieve_duration(m),
        ActionKind::Deliver => sc.deliver_duration(m),
        _ => sc.params.transfer_duration,
    };
    Action {
        id: 0,
        kind,
        item: Some(m),
        partner,
        link: if kind.is_transfer() { new_link(k) } else { 0 },
        loc: Some(at),
        dur,
        carried: false,
    }
}

/// The exact change in total cost when `mv` is applied: on a copy of the schedule, timed by the
/// temporal network; `None` when it deadlocks or breaks a hard bound of any plan it reaches.
fn exact_delta(sc: &Scenario, sched: &Schedule, mv: &Move, stn: &mut Stn) -> Option<f64> {
    let mut copy = sched.clone();
    let bumped = apply(sc, &mut copy, mv, stn).ok()?;
    for r in bumped {
        let p = &copy.plans[r];
        let broken = p.actions.iter().zip(&p.times).any(|(a, &t)| {
            let (_, hi) = bounds(sc, r, a, p.start_time);
            tol::past(t.0, hi.0)
        });
        if broken {
            return None;
        }
    }
    Some(copy.cost().0 - sched.cost().0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::read_scenario;

    /// Three floors in a row: `a` — `ab` — `b` — `bc` — `c`; robot A bound to {a, ab}, B to
    /// {ab, b, bc}, C to {bc, c}. An item from `a` to `c` needs A → B → C.
    fn three_zones() -> Scenario {
        read_scenario(
            r#"{
  "format": "baton-scenario/1",
  "map": {"kind": "graph",
    "nodes": [{"id": "a", "x": 0, "y": 0}, {"id": "ab", "x": 1, "y": 0}, {"id": "b", "x": 2, "y": 0},
              {"id": "bc", "x": 3, "y": 0}, {"id": "c", "x": 4, "y": 0}],
    "edges": [{"from": "a", "to": "ab", "length": 1}, {"from": "ab", "to": "b", "length": 1},
              {"from": "b", "to": "bc", "length": 1}, {"from": "bc", "to": "c", "length": 1}],
    "zones": [{"name": "west", "nodes": ["a", "ab"]}, {"name": "mid", "nodes": ["ab", "b", "bc"]},
              {"name": "east", "nodes": ["bc", "c"]}]},
  "params": {"windows": "soft", "transfer_cost": 1, "robot_fixed_cost": 0},
  "robots": [{"id": "A", "start": "a", "capacity": 1, "speed": 1, "zone": "west"},
             {"id": "B", "start": "b", "capacity": 1, "speed": 1, "zone": "mid"},
             {"id": "C", "start": "c", "capacity": 1, "speed": 1, "zone": "east"}],
  "items": [{"id": "m", "pickup": "a", "dropoff": "c", "earliest": 0, "latest": 100}]
}"#,
        )
        .expect("the fixture reads")
    }

    #[test]
    fn the_only_path_is_west_mid_east() {
        let sc = three_zones();
        let sched = Schedule::empty(&sc);
        assert_eq!(robot_paths(&sc, &sched, 0), vec![vec![0, 1, 2]]);
        assert_eq!(handover_nodes(&sc, 0, &[0, 1, 2]), Some(vec![1, 3]));
    }

    #[test]
    fn zone_links_answer_as_share_a_node_does() {
        let mut sc = three_zones();
        // A fourth robot on the west zone's own map (the same Arc) and one unbound.
        let mut twin = sc.robots[0].clone();
        twin.id = "A2".into();
        sc.robots.push(twin);
        let mut free = sc.robots[1].clone();
        free.id = "F".into();
        free.zone = None;
        sc.robots.push(free);
        let links = ZoneLinks::new(&sc);
        assert_eq!(links.holder.len(), 3, "A and A2 share one zone");
        for a in 0..sc.robots.len() {
            for b in 0..sc.robots.len() {
                assert_eq!(links.linked(&sc, a, b), share_a_node(&sc, a, b), "{a} {b}");
            }
        }
    }

    #[test]
    fn a_pair_that_can_meet_leaves_it_to_joint_bids() {
        let mut sc = three_zones();
        sc.robots[1].zone = None;
        let sched = Schedule::empty(&sc);
        assert!(robot_paths(&sc, &sched, 0).is_empty());
    }
}
