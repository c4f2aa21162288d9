//! The insertion heuristic, `insert(plan, item)` (Section IV-B).
//!
//! Tries every pair of positions for the item's Retrieve and Deliver in one robot's plan, keeping
//! the order of the other actions, and returns the pair of lowest total cost change (distance,
//! lateness of the item and lateness pushed onto later actions) that keeps capacity and every
//! hard bound.
//!
//! A plan with no transfer actions is a chain, so a candidate is checked in O(1) per position
//! pair from the plan's stored earliest and latest times, with the lateness it pushes downstream
//! found by a forward walk that stops as soon as waiting absorbs the delay. A plan linked to
//! others by transfers is evaluated through the temporal network of its whole linked group.
//! Evaluation allocates nothing on the chain path; [`materialize`] builds the chosen sequence.

use crate::map::Metric;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{capacity_ok, Evaluator, Move, MoveKind};
use crate::schedule::{bounds, lateness, Action, ActionKind, Plan, Schedule};
use crate::units::{Cost, Time};

/// Best insertion found for one robot: Retrieve right after action `after_pickup`, Deliver right
/// after action `after_deliver` (of the original plan; equal means the two are adjacent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Insertion {
    /// Cost change.
    pub delta: Cost,
    /// Retrieve goes after this action.
    pub after_pickup: usize,
    /// Deliver goes after this action (≥ `after_pickup`).
    pub after_deliver: usize,
}

#[inline]
fn eps(x: f64) -> f64 {
    1e-9 * x.abs().max(1.0)
}

/// The Retrieve and Deliver actions of item `m` (ids 0: new).
pub fn item_actions(sc: &Scenario, m: ItemIdx) -> (Action, Action) {
    let it = &sc.items[m];
    let mk = |kind, loc, dur| Action {
        id: 0,
        kind,
        item: Some(m),
        partner: None,
        link: 0,
        loc: Some(loc),
        dur,
        carried: false,
    };
    (
        mk(ActionKind::Retrieve, it.pickup, sc.retrieve_duration(m)),
        mk(ActionKind::Deliver, it.dropoff, sc.deliver_duration(m)),
    )
}

/// Index of the last action of the plan's fixed prefix (Start and carried Retrieves): nothing
/// may be inserted before it.
pub fn fixed_prefix(actions: &[Action]) -> usize {
    actions
        .iter()
        .take_while(|a| a.kind == ActionKind::Start || a.carried)
        .count()
        - 1
}

/// The plan with the item inserted at the given positions.
pub fn materialize(plan: &[Action], ins: &Insertion, p: Action, d: Action, out: &mut Vec<Action>) {
    out.clear();
    out.extend_from_slice(&plan[..=ins.after_pickup]);
    out.push(p);
    out.extend_from_slice(&plan[ins.after_pickup + 1..=ins.after_deliver]);
    out.push(d);
    out.extend_from_slice(&plan[ins.after_deliver + 1..]);
}

/// The best insertion of item `m` into robot `r`'s plan, or `None` when no position pair keeps
/// capacity and the hard bounds.
pub fn best_insertion(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    m: ItemIdx,
    ev: &mut Evaluator,
    scratch: &mut Vec<Action>,
) -> Option<Insertion> {
    let plan = &sched.plans[r];
    if sc.items[m].size > sc.robots[r].capacity {
        return None;
    }
    if plan.linked {
        linked_insertion(sc, sched, r, m, ev, scratch)
    } else {
        ev.evaluations += 1;
        chain_insertion(sc, plan, m)
    }
}

/// Lateness change pushed downstream when action `k` of a chain plan moves to `new_t`.
#[inline]
fn pushed_lateness(sc: &Scenario, plan: &Plan, speed: f64, mut k: usize, mut new_t: f64) -> Time {
    let acts = &plan.actions;
    let t = &plan.times;
    let mut late = Time::ZERO;
    let map = Metric::of(&*sc.map);
    while k < acts.len() {
        if new_t <= t[k].0 + eps(t[k].0) {
            break;
        }
        late += lateness(sc, &acts[k], Time(new_t)) - lateness(sc, &acts[k], t[k]);
        if k + 1 < acts.len() {
            let arr = new_t + acts[k].dur.0 + map.leg(acts[k].loc, acts[k + 1].loc).0 / speed;
            new_t = arr.max(t[k + 1].0);
        }
        k += 1;
    }
    late
}

fn chain_insertion(sc: &Scenario, plan: &Plan, m: ItemIdx) -> Option<Insertion> {
    let map = Metric::of(&*sc.map);
    let robot = &sc.robots[plan.robot];
    let speed = robot.speed;
    let cap = robot.capacity;
    let size = sc.items[m].size;
    let (pa, da) = item_actions(sc, m);
    let (lo_p, hi_p) = bounds(sc, plan.robot, &pa, plan.start_time);
    let (lo_d, hi_d) = bounds(sc, plan.robot, &da, plan.start_time);
    let (lo_p, hi_p, lo_d, hi_d) = (lo_p.0, hi_p.0, lo_d.0, hi_d.0);
    let acts = &plan.actions;
    let t = &plan.times;
    let lat = &plan.latest;
    let load = &plan.load;
    let n = acts.len();
    let p = &sc.params;
    let (dc, kl) = (p.distance_cost, p.k_late);
    let fixed = if plan.is_used() {
        0.0
    } else {
        p.robot_fixed_cost
    };
    let own_late = |td: f64| lateness(sc, &da, Time(td)).0 * kl;
    let d = |a: &Action, b: &Action| map.leg(a.loc, b.loc).0;
    let mut best: Option<Insertion> = None;
    let mut best_cost = f64::INFINITY;
    for i in fixed_prefix(acts)..n - 1 {
        if load[i] + size > cap {
            continue;
        }
        let (ai, b) = (&acts[i], &acts[i + 1]);
        let d_in = d(ai, &pa);
        let tp = (t[i].0 + ai.dur.0 + d_in / speed).max(lo_p);
        if tp > hi_p + eps(hi_p) {
            continue;
        }
        let dep_p = tp + pa.dur.0;
        let base_ab = d(ai, b);
        // Deliver right after the Retrieve.
        {
            let dpd = d(&pa, &da);
            let td = (dep_p + dpd / speed).max(lo_d);
            if td <= hi_d + eps(hi_d) {
                let d_out = d(&da, b);
                let nb = (td + da.dur.0 + d_out / speed).max(t[i + 1].0);
                if nb <= lat[i + 1].0 + eps(lat[i + 1].0) {
                    let lb = dc * (d_in + dpd + d_out - base_ab) + own_late(td) + fixed;
                    if lb < best_cost {
                        let c = lb + kl * pushed_lateness(sc, plan, speed, i + 1, nb).0;
                        if c < best_cost {
                            best_cost = c;
                            best = Some(Insertion {
                                delta: Cost(c),
                                after_pickup: i,
                                after_deliver: i,
                            });
                        }
                    }
                }
            }
        }
        // Deliver after a later action j.
        let d_pb = d(&pa, b);
        let mut cur = (dep_p + d_pb / speed).max(t[i + 1].0);
        let mut prefix_late = 0.0;
        for j in i + 1..n - 1 {
            if cur > lat[j].0 + eps(lat[j].0) || load[j] + size > cap {
                break;
            }
            let (aj, c) = (&acts[j], &acts[j + 1]);
            prefix_late += (lateness(sc, aj, Time(cur)) - lateness(sc, aj, t[j])).0;
            let d_jd = d(aj, &da);
            let td = (cur + aj.dur.0 + d_jd / speed).max(lo_d);
            if td <= hi_d + eps(hi_d) {
                let d_dc = d(&da, c);
                let nc = (td + da.dur.0 + d_dc / speed).max(t[j + 1].0);
                if nc <= lat[j + 1].0 + eps(lat[j + 1].0) {
                    let dd = d_in + d_pb - base_ab + d_jd + d_dc - d(aj, c);
                    let lb = dc * dd + kl * prefix_late + own_late(td) + fixed;
                    if lb < best_cost {
                        let cost = lb + kl * pushed_lateness(sc, plan, speed, j + 1, nc).0;
                        if cost < best_cost {
                            best_cost = cost;
                            best = Some(Insertion {
                                delta: Cost(cost),
                                after_pickup: i,
                                after_deliver: j,
                            });
                        }
                    }
                }
            }
            cur = (cur + aj.dur.0 + d(aj, c) / speed).max(t[j + 1].0);
        }
    }
    best
}

fn linked_insertion(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    m: ItemIdx,
    ev: &mut Evaluator,
    scratch: &mut Vec<Action>,
) -> Option<Insertion> {
    let plan = &sched.plans[r];
    let acts = &plan.actions;
    let n = acts.len();
    let (pa, da) = item_actions(sc, m);
    let map = Metric::of(&*sc.map);
    let p = &sc.params;
    let fixed = if plan.is_used() {
        0.0
    } else {
        p.robot_fixed_cost
    };
    let d = |a: &Action, b: &Action| map.leg(a.loc, b.loc).0;
    // An insertion only adds to r's work, so no time of any plan gets earlier (times are
    // max-plus in their predecessors) and no lateness shrinks: r's stored times bound its times
    // after the change from below, m is no earlier at its dropoff than from them, and a delay
    // at an action pushes back the late deliveries of r's own run from it (`Plan::late_run`)
    // one for one. Shaded a little so rounding never prunes a candidate that could win.
    let speed = sc.robots[r].speed;
    let kl = p.k_late * (1.0 - 1e-9);
    let (lo_p, _) = bounds(sc, r, &pa, plan.start_time);
    let (lo_d, _) = bounds(sc, r, &da, plan.start_time);
    let t = &plan.times;
    let run = |k: usize| f64::from(plan.late_run.get(k).copied().unwrap_or(0));
    // A delay of the action at k to no earlier than `at`: the lateness it adds to r's run.
    let pushed = |k: usize, at: f64| (at - t[k].0).max(0.0) * kl * run(k);
    let mut best: Option<Insertion> = None;
    let mut best_cost = f64::INFINITY;
    for i in fixed_prefix(acts)..n - 1 {
        let tp = (t[i].0 + acts[i].dur.0 + d(&acts[i], &pa) / speed).max(lo_p.0);
        let left_p = tp + pa.dur.0;
        for j in i..n - 1 {
            let dd = if i == j {
                d(&acts[i], &pa) + d(&pa, &da) + d(&da, &acts[i + 1]) - d(&acts[i], &acts[i + 1])
            } else {
                d(&acts[i], &pa) + d(&pa, &acts[i + 1]) - d(&acts[i], &acts[i + 1])
                    + d(&acts[j], &da)
                    + d(&da, &acts[j + 1])
                    - d(&acts[j], &acts[j + 1])
            };
            let lb = p.distance_cost * dd + fixed;
            if lb >= best_cost {
                continue;
            }
            let (td, push) = if i == j {
                let td = (left_p + d(&pa, &da) / speed).max(lo_d.0);
                let next = td + da.dur.0 + d(&da, &acts[i + 1]) / speed;
                (td, pushed(i + 1, next))
            } else {
                let next_p = left_p + d(&pa, &acts[i + 1]) / speed;
                let td = (t[j].0 + acts[j].dur.0 + d(&acts[j], &da) / speed)
                    .max(next_p)
                    .max(lo_d.0);
                let next_d = td + da.dur.0 + d(&da, &acts[j + 1]) / speed;
                (td, pushed(i + 1, next_p).max(pushed(j + 1, next_d)))
            };
            let own = lateness(sc, &da, Time(td)).0 * kl;
            if lb + own + push >= best_cost {
                continue;
            }
            let ins = Insertion {
                delta: Cost::ZERO,
                after_pickup: i,
                after_deliver: j,
            };
            materialize(acts, &ins, pa, da, scratch);
            if !capacity_ok(sc, r, scratch) {
                continue;
            }
            if let Some(delta) = ev.delta_below(sc, sched, &[(r, scratch.as_slice())], best_cost) {
                if delta.0 < best_cost {
                    best_cost = delta.0;
                    best = Some(Insertion { delta, ..ins });
                }
            }
        }
    }
    best
}

/// The insertion as a [`Move`].
pub fn insertion_move(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    m: ItemIdx,
    ins: &Insertion,
) -> Move {
    let (pa, da) = item_actions(sc, m);
    let mut seq = Vec::with_capacity(sched.plans[r].actions.len() + 2);
    materialize(&sched.plans[r].actions, ins, pa, da, &mut seq);
    Move {
        kind: MoveKind::Insert,
        item: m,
        delta: ins.delta,
        changes: vec![(r, seq)],
    }
}

/// Best position for the Deliver of an item already aboard robot `r` (a carried Retrieve with
/// no Deliver yet, e.g. after a hand-over it was to make was undone). Positions that would
/// overload the robot (it keeps the item longer than planned) are skipped. When every position
/// misses a hard bound or capacity, the earliest is taken: the item is aboard and must be
/// delivered, late or not, and dropping it first can only lower the load after.
pub fn carried_delivery_move(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    m: ItemIdx,
    ev: &mut Evaluator,
) -> Move {
    let (_, da) = item_actions(sc, m);
    release_move(sc, sched, r, m, da, ev)
}

/// The cheapest place in robot `r`'s plan, after its fixed prefix, for `release`: the action that
/// puts down item `m`, already aboard (its Deliver, or a Return to its pickup). Positions that
/// would overload the robot or miss a hard bound are skipped; when none is left the earliest is
/// taken (the item must be put down, late or not, and putting it down first only lowers the load).
pub fn release_move(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    m: ItemIdx,
    release: Action,
    ev: &mut Evaluator,
) -> Move {
    let acts = &sched.plans[r].actions;
    let first = fixed_prefix(acts);
    let mut best: Option<(Cost, Vec<Action>)> = None;
    let mut seq = Vec::with_capacity(acts.len() + 1);
    for j in first..acts.len() - 1 {
        seq.clear();
        seq.extend_from_slice(&acts[..=j]);
        seq.push(release);
        seq.extend_from_slice(&acts[j + 1..]);
        if !capacity_ok(sc, r, &seq) {
            continue;
        }
        if let Some(delta) = ev.delta(sc, sched, &[(r, seq.as_slice())]) {
            if best.as_ref().is_none_or(|(c, _)| delta < *c) {
                best = Some((delta, seq.clone()));
            }
        }
    }
    let (delta, seq) = best.unwrap_or_else(|| {
        seq.clear();
        seq.extend_from_slice(&acts[..=first]);
        seq.push(release);
        seq.extend_from_slice(&acts[first + 1..]);
        (Cost::ZERO, seq)
    });
    Move {
        kind: MoveKind::Insert,
        item: m,
        delta,
        changes: vec![(r, seq)],
    }
}
