//! `insert_transfer(m, r, s)` (Section IV-B): split robot r's transport of item m with robot s.
//!
//! For every pair of consecutive actions `(a, b)` of r while it holds m and `(c, d)` of s, a
//! transfer point is chosen ([`crate::points`]) and two variants are tried:
//! - **s delivers**: r hands m to s at the point (TransferSend after `a`), r's release of m (its
//!   Deliver, or its TransferSend to a third robot) moves to s, at s's best position after the
//!   TransferReceive;
//! - **s retrieves**: r's acquisition of m (its Retrieve, or TransferReceive from a third robot)
//!   moves to s, at s's best position before s's TransferSend, and r receives m at the point.
//!
//! Each candidate is priced by the change in total cost over every robot linked to r or s, with
//! times from the temporal network, which also rejects deadlocks (robots waiting on each other in
//! a cycle) and missed hard bounds. Capacity is checked on both plans.
//!
//! **Budget r_B**: s is skipped when both ends of m's portion of r's route are further than s's
//! budget from s's planned path (the union of the shortest paths of its legs; the budget is the
//! joining robot's, since it bounds how far s leaves its route). A lower bound on each
//! candidate's cost (distance change + transfer cost − all lateness it could possibly remove)
//! skips candidates that cannot beat the best so far before the network is solved.
//!
//! Joint bids ([`best_joint`]) use the "s delivers" variant on a plan with the new item virtually
//! inserted, so an item no single robot can serve in time can still be accepted.

use crate::insert::{fixed_prefix, item_actions};
use crate::map::{leg, NodeId};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{capacity_ok, custody, seq_dist, Evaluator, Move, MoveKind, NEW_LINK};
use crate::points::candidates;
use crate::schedule::{lateness, Action, ActionKind, Schedule};
use crate::units::{Cost, Dist};

/// Reusable buffers for transfer evaluation.
#[derive(Debug, Default)]
pub struct TransferScratch {
    r_seq: Vec<Action>,
    s_seq: Vec<Action>,
    best_r: Vec<Action>,
    best_s: Vec<Action>,
    pts: Vec<NodeId>,
    base: Vec<Action>,
}

/// Least distance from `x` to robot `s`'s planned path.
pub fn dist_to_plan(sc: &Scenario, seq: &[Action], x: NodeId) -> Dist {
    let map = &*sc.map;
    let mut best = Dist::INFINITY;
    let mut any = false;
    for w in seq.windows(2) {
        if let (Some(a), Some(b)) = (w[0].loc, w[1].loc) {
            best = best.min(map.dist_to_leg(x, a, b));
            any = true;
        }
    }
    if !any {
        if let Some(a) = seq.iter().find_map(|a| a.loc) {
            best = map.dist(a, x).min(map.dist(x, a));
        }
    }
    best
}

fn transfer_pair(
    sc: &Scenario,
    m: ItemIdx,
    from: RobotIdx,
    to: RobotIdx,
    x: NodeId,
) -> (Action, Action) {
    let dur = sc.params.transfer_duration;
    let send = Action {
        id: 0,
        kind: ActionKind::TransferSend,
        item: Some(m),
        partner: Some(to),
        link: NEW_LINK,
        loc: Some(x),
        dur,
        carried: false,
    };
    let recv = Action {
        kind: ActionKind::TransferReceive,
        partner: Some(from),
        ..send
    };
    (send, recv)
}

struct Search<'a> {
    sc: &'a Scenario,
    sched: &'a Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    /// Current distance of r's and s's plans.
    base_dist: f64,
    /// Cost terms every candidate adds regardless of its shape.
    fixed: f64,
    /// Lateness (priced) the candidates could remove at most, whatever their shape.
    removable: f64,
    /// When r and s are not linked to other robots: priced lateness of r's actions after each
    /// position (only those can get earlier; everything on s can only get later).
    suffix: Option<Vec<f64>>,
    best: f64,
}

impl Search<'_> {
    /// Priced lateness a candidate whose first change to r's plan is after position `k` can
    /// remove at most.
    fn removable_after(&self, k: usize) -> f64 {
        match &self.suffix {
            Some(v) => v[k],
            None => self.removable,
        }
    }

    /// Evaluates the candidate in `ws.r_seq` / `ws.s_seq` and keeps it if best.
    fn consider(&mut self, removable: f64, ev: &mut Evaluator, ws: &mut TransferScratch) {
        let sc = self.sc;
        let dc = sc.params.distance_cost;
        let dd = seq_dist(sc, &ws.r_seq).0 + seq_dist(sc, &ws.s_seq).0 - self.base_dist;
        if dc * dd + self.fixed - removable >= self.best {
            return;
        }
        if !capacity_ok(sc, self.s, &ws.s_seq) || !capacity_ok(sc, self.r, &ws.r_seq) {
            return;
        }
        let changed = [(self.r, ws.r_seq.as_slice()), (self.s, ws.s_seq.as_slice())];
        if let Some(delta) = ev.delta(sc, self.sched, &changed) {
            if delta.0 < self.best {
                self.best = delta.0;
                ws.best_r.clone_from(&ws.r_seq);
                ws.best_s.clone_from(&ws.s_seq);
            }
        }
    }

    /// "s delivers": r (plan `rs`, holding m from `p` to `q`) sends m to s.
    fn s_delivers(
        &mut self,
        rs: &[Action],
        p: usize,
        q: usize,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
    ) {
        let sc = self.sc;
        let map = &*sc.map;
        let ss = &self.sched.plans[self.s].actions;
        let rel = rs[q];
        let dc = sc.params.distance_cost;
        for k in p..q {
            let next = if k + 1 == q { &rs[q + 1] } else { &rs[k + 1] };
            for l in fixed_prefix(ss)..ss.len() - 1 {
                candidates(
                    sc,
                    rs[k].loc,
                    next.loc,
                    ss[l].loc,
                    ss[l + 1].loc,
                    &mut ws.pts,
                );
                for pi in 0..ws.pts.len() {
                    let x = ws.pts[pi];
                    let detour_s = (leg(map, ss[l].loc, Some(x))
                        + leg(map, Some(x), ss[l + 1].loc)
                        - leg(map, ss[l].loc, ss[l + 1].loc))
                    .0;
                    let (send, recv) = transfer_pair(sc, self.m, self.r, self.s, x);
                    ws.r_seq.clear();
                    ws.r_seq.extend_from_slice(&rs[..=k]);
                    ws.r_seq.push(send);
                    ws.r_seq.extend(
                        rs[k + 1..]
                            .iter()
                            .enumerate()
                            .filter(|(i, _)| k + 1 + i != q)
                            .map(|(_, a)| *a),
                    );
                    let dr = seq_dist(sc, &ws.r_seq).0;
                    let removable = self.removable_after(k);
                    let lb = dc * (dr + seq_dist(sc, ss).0 + detour_s - self.base_dist)
                        + self.fixed
                        - removable;
                    if lb >= self.best {
                        continue;
                    }
                    for l2 in l..ss.len() - 1 {
                        ws.s_seq.clear();
                        ws.s_seq.extend_from_slice(&ss[..=l]);
                        ws.s_seq.push(recv);
                        ws.s_seq.extend_from_slice(&ss[l + 1..=l2]);
                        ws.s_seq.push(rel);
                        ws.s_seq.extend_from_slice(&ss[l2 + 1..]);
                        self.consider(removable, ev, ws);
                    }
                }
            }
        }
    }

    /// "s retrieves": s takes over r's acquisition of m at `p` and sends m to r.
    fn s_retrieves(&mut self, p: usize, q: usize, ev: &mut Evaluator, ws: &mut TransferScratch) {
        let sc = self.sc;
        let map = &*sc.map;
        let rs = &self.sched.plans[self.r].actions;
        let ss = &self.sched.plans[self.s].actions;
        let acq = rs[p];
        if acq.carried {
            return;
        }
        let dc = sc.params.distance_cost;
        let sfix = fixed_prefix(ss);
        for k in p..q {
            let prev = if k == p { &rs[p - 1] } else { &rs[k] };
            for l in sfix..ss.len() - 1 {
                candidates(
                    sc,
                    prev.loc,
                    rs[k + 1].loc,
                    ss[l].loc,
                    ss[l + 1].loc,
                    &mut ws.pts,
                );
                for pi in 0..ws.pts.len() {
                    let x = ws.pts[pi];
                    let detour_s = (leg(map, ss[l].loc, Some(x))
                        + leg(map, Some(x), ss[l + 1].loc)
                        - leg(map, ss[l].loc, ss[l + 1].loc))
                    .0;
                    let (send, recv) = transfer_pair(sc, self.m, self.s, self.r, x);
                    ws.r_seq.clear();
                    ws.r_seq.extend_from_slice(&rs[..p]);
                    ws.r_seq.extend_from_slice(&rs[p + 1..=k]);
                    ws.r_seq.push(recv);
                    ws.r_seq.extend_from_slice(&rs[k + 1..]);
                    let dr = seq_dist(sc, &ws.r_seq).0;
                    let removable = self.removable_after(p - 1);
                    let lb = dc * (dr + seq_dist(sc, ss).0 + detour_s - self.base_dist)
                        + self.fixed
                        - removable;
                    if lb >= self.best {
                        continue;
                    }
                    for l2 in sfix..=l {
                        ws.s_seq.clear();
                        ws.s_seq.extend_from_slice(&ss[..=l2]);
                        ws.s_seq.push(acq);
                        ws.s_seq.extend_from_slice(&ss[l2 + 1..=l]);
                        ws.s_seq.push(send);
                        ws.s_seq.extend_from_slice(&ss[l + 1..]);
                        self.consider(removable, ev, ws);
                    }
                }
            }
        }
    }
}

/// For unlinked r and s: `v[k]` = priced lateness of r's actions after position `k`.
fn suffix_lateness(sc: &Scenario, sched: &Schedule, r: RobotIdx, s: RobotIdx) -> Option<Vec<f64>> {
    let (pr, ps) = (&sched.plans[r], &sched.plans[s]);
    if pr.linked || ps.linked {
        return None;
    }
    let n = pr.actions.len();
    let mut v = vec![0.0; n];
    for k in (0..n - 1).rev() {
        v[k] = v[k + 1] + lateness(sc, &pr.actions[k + 1], pr.times[k + 1]).0 * sc.params.k_late;
    }
    Some(v)
}

fn within_budget(sc: &Scenario, sched: &Schedule, s: RobotIdx, ends: [Option<NodeId>; 2]) -> bool {
    let budget = sc.robots[s].budget;
    let ss = &sched.plans[s].actions;
    ends.iter()
        .flatten()
        .any(|&x| dist_to_plan(sc, ss, x) <= budget)
}

/// The best transfer of item `m`, transported by `r`, to or from robot `s`: a move that lowers
/// total cost, or `None`.
pub fn best_transfer(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
) -> Option<Move> {
    ev.note_read(r);
    ev.note_read(s);
    if r == s || sc.items[m].size > sc.robots[s].capacity {
        return None;
    }
    let rs = &sched.plans[r].actions;
    let ss = &sched.plans[s].actions;
    if ss.iter().any(|a| a.item == Some(m)) {
        return None;
    }
    let (p, q) = custody(rs, m)?;
    if !within_budget(sc, sched, s, [rs[p].loc, rs[q].loc]) {
        return None;
    }
    let p_ = &sc.params;
    let mut search = Search {
        sc,
        sched,
        m,
        r,
        s,
        base_dist: (sched.plans[r].dist + sched.plans[s].dist).0,
        fixed: p_.transfer_cost
            + if sched.plans[s].is_used() {
                0.0
            } else {
                p_.robot_fixed_cost
            },
        // Only r's actions from its acquisition on (and what they hold up through ties) can get
        // earlier; everything on s only gets later.
        removable: ev.downstream_lateness(sc, sched, r, p),
        suffix: suffix_lateness(sc, sched, r, s),
        // Transfer bids are valid only when they lower total cost.
        best: -1e-7,
    };
    search.s_delivers(rs, p, q, ev, ws);
    search.s_retrieves(p, q, ev, ws);
    (search.best < -1e-7).then(|| Move {
        kind: MoveKind::Transfer,
        item: m,
        delta: Cost(search.best),
        changes: vec![(r, ws.best_r.clone()), (s, ws.best_s.clone())],
    })
}

/// The best joint bid for unassigned item `m`: `r` retrieves it and hands it to `s`, who
/// delivers. Any cost (it competes with plain insertions); `None` when infeasible.
pub fn best_joint(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
) -> Option<Move> {
    ev.note_read(r);
    ev.note_read(s);
    let it = &sc.items[m];
    if r == s || it.size > sc.robots[s].capacity || it.size > sc.robots[r].capacity {
        return None;
    }
    let p_ = &sc.params;
    let used = |x: RobotIdx| {
        if sched.plans[x].is_used() {
            0.0
        } else {
            p_.robot_fixed_cost
        }
    };
    let mut search = Search {
        sc,
        sched,
        m,
        r,
        s,
        base_dist: (sched.plans[r].dist + sched.plans[s].dist).0,
        fixed: p_.transfer_cost + used(r) + used(s),
        removable: 0.0,
        suffix: None,
        best: f64::INFINITY,
    };
    let (pa, da) = item_actions(sc, m);
    let rs = &sched.plans[r].actions;
    let n = rs.len();
    let mut base = std::mem::take(&mut ws.base);
    for i in fixed_prefix(rs)..n - 1 {
        base.clear();
        base.extend_from_slice(&rs[..=i]);
        base.push(pa);
        base.extend_from_slice(&rs[i + 1..n - 1]);
        base.push(da);
        base.push(rs[n - 1]);
        search.s_delivers(&base, i + 1, base.len() - 2, ev, ws);
    }
    ws.base = base;
    search.best.is_finite().then(|| Move {
        kind: MoveKind::Joint,
        item: m,
        delta: Cost(search.best),
        changes: vec![(r, ws.best_r.clone()), (s, ws.best_s.clone())],
    })
}
