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
use crate::tol;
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
    // A zoned robot serves only items whose both ends lie in its zone.
    let it = &sc.items[m];
    if !sc.may_visit(r, Some(it.pickup)) || !sc.may_visit(r, Some(it.dropoff)) {
        return None;
    }
    let item = NewItem::of(sc, plan, m);
    if plan.linked {
        linked_insertion(sc, sched, r, &item, ev, scratch)
    } else {
        ev.evaluations += 1;
        ChainInsertion::new(sc, plan, &item).best()
    }
}

/// The item being inserted: its new Retrieve and Deliver and the hard bounds on their times in
/// the robot's plan.
struct NewItem {
    size: u32,
    pickup: Action,
    deliver: Action,
    pickup_lo: f64,
    pickup_hi: f64,
    deliver_lo: f64,
    deliver_hi: f64,
}

impl NewItem {
    fn of(sc: &Scenario, plan: &Plan, m: ItemIdx) -> Self {
        let (pickup, deliver) = item_actions(sc, m);
        let (pickup_lo, pickup_hi) = bounds(sc, plan.robot, &pickup, plan.start_time);
        let (deliver_lo, deliver_hi) = bounds(sc, plan.robot, &deliver, plan.start_time);
        NewItem {
            size: sc.items[m].size,
            pickup,
            deliver,
            pickup_lo: pickup_lo.0,
            pickup_hi: pickup_hi.0,
            deliver_lo: deliver_lo.0,
            deliver_hi: deliver_hi.0,
        }
    }
}

/// The robot's fixed cost when the plan does not use it yet (an insertion starts using it).
fn fixed_cost_added(sc: &Scenario, plan: &Plan) -> f64 {
    if plan.is_used() {
        0.0
    } else {
        sc.params.robot_fixed_cost
    }
}

/// Lateness change pushed downstream when action `k` of a chain plan moves to `new_t`.
#[inline]
fn pushed_lateness(sc: &Scenario, plan: &Plan, speed: f64, mut k: usize, mut new_t: f64) -> Time {
    let acts = &plan.actions;
    let t = &plan.times;
    let mut late = Time::ZERO;
    let map = sc.metric(plan.robot);
    while k < acts.len() {
        if new_t <= t[k].0 + tol::slack(t[k].0) {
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

/// The cheapest insertion found so far.
struct Best {
    cost: f64,
    found: Option<Insertion>,
}

impl Best {
    /// Keeps the insertion after `after_pickup` and `after_deliver` when it costs less.
    #[inline]
    fn offer(&mut self, cost: f64, after_pickup: usize, after_deliver: usize) {
        if cost < self.cost {
            self.cost = cost;
            self.found = Some(Insertion {
                delta: Cost(cost),
                after_pickup,
                after_deliver,
            });
        }
    }
}

/// The Retrieve placed right after action `i` of a chain plan.
struct Pickup {
    i: usize,
    /// Distance from action `i` to the pickup.
    d_in: f64,
    /// When the robot leaves the pickup.
    leaves: f64,
    /// Distance of the leg `i → i + 1` the Retrieve replaces.
    base: f64,
}

/// Insertion into a chain plan (no transfers): every position pair checked in O(1) from the
/// plan's stored earliest and latest times, its pushed lateness walked only for a candidate whose
/// lower bound can still win.
struct ChainInsertion<'a> {
    sc: &'a Scenario,
    plan: &'a Plan,
    item: &'a NewItem,
    map: Metric<'a>,
    speed: f64,
    capacity: u32,
    distance_cost: f64,
    k_late: f64,
    fixed: f64,
}

impl<'a> ChainInsertion<'a> {
    fn new(sc: &'a Scenario, plan: &'a Plan, item: &'a NewItem) -> Self {
        let robot = &sc.robots[plan.robot];
        ChainInsertion {
            sc,
            plan,
            item,
            map: sc.metric(plan.robot),
            speed: robot.speed,
            capacity: robot.capacity,
            distance_cost: sc.params.distance_cost,
            k_late: sc.params.k_late,
            fixed: fixed_cost_added(sc, plan),
        }
    }

    #[inline]
    fn d(&self, a: &Action, b: &Action) -> f64 {
        self.map.leg(a.loc, b.loc).0
    }

    /// The item's own lateness cost when delivered at `td`.
    #[inline]
    fn own_late(&self, td: f64) -> f64 {
        lateness(self.sc, &self.item.deliver, Time(td)).0 * self.k_late
    }

    /// The cheapest position pair, if any keeps capacity and the hard bounds.
    fn best(&self) -> Option<Insertion> {
        let acts = &self.plan.actions;
        let t = &self.plan.times;
        let item = self.item;
        let mut best = Best {
            cost: f64::INFINITY,
            found: None,
        };
        for i in fixed_prefix(acts)..acts.len() - 1 {
            if self.plan.load[i] + item.size > self.capacity {
                continue;
            }
            let (ai, b) = (&acts[i], &acts[i + 1]);
            let d_in = self.d(ai, &item.pickup);
            let tp = (t[i].0 + ai.dur.0 + d_in / self.speed).max(item.pickup_lo);
            if tp > item.pickup_hi + tol::slack(item.pickup_hi) {
                continue;
            }
            let pickup = Pickup {
                i,
                d_in,
                leaves: tp + item.pickup.dur.0,
                base: self.d(ai, b),
            };
            self.deliver_next(&pickup, &mut best);
            self.deliver_later(&pickup, &mut best);
        }
        best.found
    }

    /// The Deliver right after the Retrieve.
    #[inline]
    fn deliver_next(&self, pickup: &Pickup, best: &mut Best) {
        let (item, i) = (self.item, pickup.i);
        let (b, next) = (&self.plan.actions[i + 1], i + 1);
        let (t, lat) = (&self.plan.times, &self.plan.latest);
        let dpd = self.d(&item.pickup, &item.deliver);
        let td = (pickup.leaves + dpd / self.speed).max(item.deliver_lo);
        if td <= item.deliver_hi + tol::slack(item.deliver_hi) {
            let d_out = self.d(&item.deliver, b);
            let nb = (td + item.deliver.dur.0 + d_out / self.speed).max(t[next].0);
            if nb <= lat[next].0 + tol::slack(lat[next].0) {
                let lb = self.distance_cost * (pickup.d_in + dpd + d_out - pickup.base)
                    + self.own_late(td)
                    + self.fixed;
                if lb < best.cost {
                    let pushed = pushed_lateness(self.sc, self.plan, self.speed, next, nb);
                    best.offer(lb + self.k_late * pushed.0, i, i);
                }
            }
        }
    }

    /// The Deliver after a later action `j`, for every `j` until the delayed plan breaks a bound
    /// or the load would exceed the capacity.
    #[inline]
    fn deliver_later(&self, pickup: &Pickup, best: &mut Best) {
        let (sc, item, i) = (self.sc, self.item, pickup.i);
        let acts = &self.plan.actions;
        let (t, lat, load) = (&self.plan.times, &self.plan.latest, &self.plan.load);
        let d_pb = self.d(&item.pickup, &acts[i + 1]);
        let mut cur = (pickup.leaves + d_pb / self.speed).max(t[i + 1].0);
        let mut prefix_late = 0.0;
        for j in i + 1..acts.len() - 1 {
            if tol::past(cur, lat[j].0) || load[j] + item.size > self.capacity {
                break;
            }
            let (aj, c) = (&acts[j], &acts[j + 1]);
            prefix_late += (lateness(sc, aj, Time(cur)) - lateness(sc, aj, t[j])).0;
            let d_jd = self.d(aj, &item.deliver);
            let td = (cur + aj.dur.0 + d_jd / self.speed).max(item.deliver_lo);
            if td <= item.deliver_hi + tol::slack(item.deliver_hi) {
                let d_dc = self.d(&item.deliver, c);
                let nc = (td + item.deliver.dur.0 + d_dc / self.speed).max(t[j + 1].0);
                if nc <= lat[j + 1].0 + tol::slack(lat[j + 1].0) {
                    let dd = pickup.d_in + d_pb - pickup.base + d_jd + d_dc - self.d(aj, c);
                    let lb = self.distance_cost * dd
                        + self.k_late * prefix_late
                        + self.own_late(td)
                        + self.fixed;
                    if lb < best.cost {
                        let pushed = pushed_lateness(sc, self.plan, self.speed, j + 1, nc);
                        best.offer(lb + self.k_late * pushed.0, i, j);
                    }
                }
            }
            cur = (cur + aj.dur.0 + self.d(aj, c) / self.speed).max(t[j + 1].0);
        }
    }
}

/// Extra distance of the Retrieve after action `i` and the Deliver after action `j ≥ i`.
fn detour(map: &Metric<'_>, acts: &[Action], pa: &Action, da: &Action, i: usize, j: usize) -> f64 {
    let d = |a: &Action, b: &Action| map.leg(a.loc, b.loc).0;
    if i == j {
        d(&acts[i], pa) + d(pa, da) + d(da, &acts[i + 1]) - d(&acts[i], &acts[i + 1])
    } else {
        d(&acts[i], pa) + d(pa, &acts[i + 1]) - d(&acts[i], &acts[i + 1])
            + d(&acts[j], da)
            + d(da, &acts[j + 1])
            - d(&acts[j], &acts[j + 1])
    }
}

/// Insertion into a plan linked to others by transfers: each position pair that a lower bound
/// from the stored times cannot rule out is evaluated through the linked group's network.
fn linked_insertion(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    item: &NewItem,
    ev: &mut Evaluator,
    scratch: &mut Vec<Action>,
) -> Option<Insertion> {
    let plan = &sched.plans[r];
    let acts = &plan.actions;
    let n = acts.len();
    let (pa, da) = (&item.pickup, &item.deliver);
    let map = sc.metric(r);
    let p = &sc.params;
    let fixed = fixed_cost_added(sc, plan);
    let d = |a: &Action, b: &Action| map.leg(a.loc, b.loc).0;
    // An insertion only adds to r's work, so no time of any plan gets earlier (times are
    // max-plus in their predecessors) and no lateness shrinks: r's stored times bound its times
    // after the change from below, m is no earlier at its dropoff than from them, and a delay
    // at an action pushes back the late deliveries of r's own run from it (`Plan::late_run`)
    // one for one. Shaded a little so rounding never prunes a candidate that could win.
    let speed = sc.robots[r].speed;
    let kl = tol::shade_down(p.k_late);
    let t = &plan.times;
    let run = |k: usize| f64::from(plan.late_run.get(k).copied().unwrap_or(0));
    // A delay of the action at k to no earlier than `at`: the lateness it adds to r's run.
    let pushed = |k: usize, at: f64| (at - t[k].0).max(0.0) * kl * run(k);
    let mut best: Option<Insertion> = None;
    let mut best_cost = f64::INFINITY;
    for i in fixed_prefix(acts)..n - 1 {
        let tp = (t[i].0 + acts[i].dur.0 + d(&acts[i], pa) / speed).max(item.pickup_lo);
        let left_p = tp + pa.dur.0;
        for j in i..n - 1 {
            let lb = p.distance_cost * detour(&map, acts, pa, da, i, j) + fixed;
            if lb >= best_cost {
                continue;
            }
            let (td, push) = if i == j {
                let td = (left_p + d(pa, da) / speed).max(item.deliver_lo);
                let next = td + da.dur.0 + d(da, &acts[i + 1]) / speed;
                (td, pushed(i + 1, next))
            } else {
                let next_p = left_p + d(pa, &acts[i + 1]) / speed;
                let td = (t[j].0 + acts[j].dur.0 + d(&acts[j], da) / speed)
                    .max(next_p)
                    .max(item.deliver_lo);
                let next_d = td + da.dur.0 + d(da, &acts[j + 1]) / speed;
                (td, pushed(i + 1, next_p).max(pushed(j + 1, next_d)))
            };
            let own = lateness(sc, da, Time(td)).0 * kl;
            if lb + own + push >= best_cost {
                continue;
            }
            let ins = Insertion {
                delta: Cost::ZERO,
                after_pickup: i,
                after_deliver: j,
            };
            materialize(acts, &ins, *pa, *da, scratch);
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
