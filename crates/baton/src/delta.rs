//! Pricing a candidate move without touching the schedule: the change in total cost if some
//! robots had new action sequences.
//!
//! Only what lies downstream of a change can move in time: the changed robots from their first
//! changed action on, and — through transfer ties — every partner from the tied action on, and so
//! on. [`Evaluator::delta`] finds that region (a suffix of each robot's plan), times it in
//! topological order from the stored times just before it, and prices only what changed. A
//! deadlock created by the candidate is a cycle through its new tie, which lies in the region,
//! so it is found here too. A tie at a station is an edge (receive ≥ send + its duration), not a
//! merged node, as in [`crate::stn`]. Scratch buffers are reused; nothing is allocated once warm.

use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::moves::seq_dist;
use crate::schedule::{bounds, lateness, Action, ActionKind, Schedule};
use crate::units::{Cost, Time};

const NONE: u32 = u32::MAX;

/// Scratch space for evaluating moves.
#[derive(Clone, Debug, Default)]
pub struct Evaluator {
    /// Candidate evaluations made (for statistics).
    pub evaluations: u64,
    /// Longest a robot may stand at a meeting point waiting for its partner: a candidate that
    /// plans a longer wait at the hand-over it creates, or makes a wait at a planned hand-over
    /// longer than this and than it was, is infeasible. `None`: no limit (the paper's rule).
    /// (Robots falling behind their plans can still make waits grow.)
    pub max_handover_wait: Option<f64>,
    /// Robots whose plans the evaluations since [`Evaluator::begin_reads`] depended on.
    pub reads: Vec<RobotIdx>,
    read_mark: Vec<bool>,
    slot_of: Vec<u32>,
    robots: Vec<RobotIdx>,
    aff: Vec<usize>,
    scanned: Vec<usize>,
    base: Vec<usize>,
    t: Vec<f64>,
    arr: Vec<f64>,
    indeg: Vec<u32>,
    mate: Vec<u32>,
    node_slot: Vec<u32>,
    stack: Vec<u32>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Duration of each node plus the travel time to its successor on the same robot.
    step: Vec<f64>,
    /// For a TransferSend at a station: its receive and the send's duration (the item waits
    /// there: the receive is no earlier than the send plus its duration).
    after: Vec<(u32, f64)>,
    /// Whether each node is a half of the hand-over the candidate creates.
    fresh: Vec<bool>,
    /// For a half of a hand-over already planned: how long its robot waits there now (with
    /// `max_handover_wait` only; a candidate may not make a wait longer than both).
    old_wait: Vec<f64>,
}

#[inline]
fn seq_of<'a>(
    sched: &'a Schedule,
    changed: &[(RobotIdx, &'a [Action])],
    x: RobotIdx,
) -> &'a [Action] {
    changed
        .iter()
        .find(|(r, _)| *r == x)
        .map(|(_, s)| *s)
        .unwrap_or(&sched.plans[x].actions)
}

/// The other half of transfer action `a`: in its partner's sequence, or — when a move hands
/// that half's counterpart to another robot (a robot joining the middle of a relay) — in one of
/// the changed sequences, whose partner field `apply` will correct.
fn find_mate(
    sched: &Schedule,
    changed: &[(RobotIdx, &[Action])],
    a: &Action,
) -> Option<(RobotIdx, usize)> {
    let is_mate = |b: &Action| b.link == a.link && b.kind.is_transfer() && b.kind != a.kind;
    let p = a.partner?;
    if let Some(j) = seq_of(sched, changed, p).iter().position(is_mate) {
        return Some((p, j));
    }
    changed
        .iter()
        .find_map(|&(r, seq)| seq.iter().position(is_mate).map(|j| (r, j)))
}

/// How long robot `t` waits at its action `j` (≥ 1) beyond its own arrival (for its partner, or
/// for a window): the most that action can move earlier when only its partner changes.
pub(crate) fn wait_at(sc: &Scenario, sched: &Schedule, t: RobotIdx, j: usize) -> f64 {
    let plan = &sched.plans[t];
    let (a, b) = (&plan.actions[j - 1], &plan.actions[j]);
    let own = plan.times[j - 1].0
        + a.dur.0
        + Metric::of(&*sc.map).leg(a.loc, b.loc).0 / sc.robots[t].speed;
    (plan.times[j].0 - own).max(0.0)
}

/// How long robot `x` waits now at its planned action `id` (0 if it has none past its Start).
fn stored_wait(sc: &Scenario, sched: &Schedule, x: RobotIdx, id: u64) -> f64 {
    sched.plans[x]
        .actions
        .iter()
        .position(|b| b.id == id)
        .filter(|&j| j > 0)
        .map_or(0.0, |j| wait_at(sc, sched, x, j))
}

/// Whether a robot arriving at `arr` and leaving at `t` waits longer than `max`.
#[inline]
fn too_long(t: f64, arr: f64, max: f64) -> bool {
    t - arr > max * (1.0 + 1e-12) + 1e-9
}

#[inline]
fn late_hi(hi: f64, t: f64) -> bool {
    t > hi + 1e-9 * hi.abs().max(1.0)
}

impl Evaluator {
    fn mark(&mut self, x: RobotIdx, pos: usize, len: usize) {
        let s = self.slot_of[x];
        if s == NONE {
            self.slot_of[x] = self.robots.len() as u32;
            self.robots.push(x);
            self.aff.push(pos);
            self.scanned.push(len);
        } else if pos < self.aff[s as usize] {
            self.aff[s as usize] = pos;
        }
    }

    fn cleanup(&mut self) {
        for i in 0..self.robots.len() {
            let x = self.robots[i];
            self.slot_of[x] = NONE;
            self.note_read(x);
        }
    }

    /// Starts a fresh read set (the dependencies of one bid).
    pub fn begin_reads(&mut self, n_robots: usize) {
        for &x in &self.reads {
            self.read_mark[x] = false;
        }
        self.reads.clear();
        if self.read_mark.len() < n_robots {
            self.read_mark.resize(n_robots, false);
        }
    }

    /// Records that the current bid depends on robot `x`'s plan.
    #[inline]
    pub fn note_read(&mut self, x: RobotIdx) {
        if x >= self.read_mark.len() {
            self.read_mark.resize(x + 1, false);
        }
        if !self.read_mark[x] {
            self.read_mark[x] = true;
            self.reads.push(x);
        }
    }

    /// Priced lateness of everything downstream of action `from` of robot `r` (its later actions
    /// and, through transfer ties, its partners' later actions), each action's lateness capped at
    /// `cap` and action `skip` of `r` left out: the most a change that makes those actions
    /// earlier by at most `cap` can remove. Records the robots read.
    pub fn downstream_lateness(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        from: usize,
        cap: f64,
        skip: Option<usize>,
    ) -> f64 {
        self.downstream_late(sc, sched, r, from, cap, skip).0
    }

    /// [`Evaluator::downstream_lateness`], and how many of those actions are late.
    pub fn downstream_late(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        from: usize,
        cap: f64,
        skip: Option<usize>,
    ) -> (f64, u32) {
        let plan = &sched.plans[r];
        if !plan.actions[from.min(plan.actions.len())..]
            .iter()
            .any(|a| a.kind.is_transfer())
        {
            // Nothing downstream leaves r: its own later actions are the whole region.
            self.note_read(r);
            let (mut late, mut n) = (0.0, 0);
            for i in (from..plan.actions.len()).filter(|&i| Some(i) != skip) {
                let l = lateness(sc, &plan.actions[i], plan.times[i]).0;
                late += l.min(cap);
                n += u32::from(l > 0.0);
            }
            return (late * sc.params.k_late, n);
        }
        if self.slot_of.len() < sched.plans.len() {
            self.slot_of.resize(sched.plans.len(), NONE);
        }
        self.robots.clear();
        self.aff.clear();
        self.scanned.clear();
        let ok = self.close_region(sched, &[(r, from)], &[]);
        let (mut late, mut n) = (0.0, 0);
        for k in 0..self.robots.len() {
            let x = self.robots[k];
            let plan = &sched.plans[x];
            for i in self.aff[k]..plan.actions.len() {
                if x == r && Some(i) == skip {
                    continue;
                }
                let l = lateness(sc, &plan.actions[i], plan.times[i]).0;
                late += l.min(cap);
                n += u32::from(l > 0.0);
            }
        }
        self.cleanup();
        if ok.is_none() {
            return (f64::INFINITY, u32::MAX);
        }
        (late * sc.params.k_late, n)
    }

    /// Marks `seeds` and closes the region under transfer ties.
    fn close_region(
        &mut self,
        sched: &Schedule,
        seeds: &[(RobotIdx, usize)],
        changed: &[(RobotIdx, &[Action])],
    ) -> Option<()> {
        for &(r, f) in seeds {
            let len = seq_of(sched, changed, r).len();
            self.mark(r, f, len);
        }
        let mut grew = true;
        while grew {
            grew = false;
            for k in 0..self.robots.len() {
                let (from, to) = (self.aff[k], self.scanned[k]);
                if from >= to {
                    continue;
                }
                self.scanned[k] = from;
                let x = self.robots[k];
                let seq = seq_of(sched, changed, x);
                for a in &seq[from..to] {
                    if !a.kind.is_transfer() {
                        continue;
                    }
                    let (p, j) = find_mate(sched, changed, a)?;
                    self.mark(p, j, seq_of(sched, changed, p).len());
                    grew = true;
                }
            }
        }
        Some(())
    }

    /// Total cost change if the robots in `changed` had the given sequences instead of their
    /// plans. `None` when the result has a deadlock, misses a hard bound, or pairs a transfer
    /// half with nothing.
    pub fn delta(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
    ) -> Option<Cost> {
        self.evaluations += 1;
        if self.slot_of.len() < sched.plans.len() {
            self.slot_of.resize(sched.plans.len(), NONE);
        }
        if let Some(fast) = chains_delta(sc, sched, changed, self.max_handover_wait) {
            for &(r, _) in changed {
                self.note_read(r);
            }
            return fast;
        }
        self.robots.clear();
        self.aff.clear();
        self.scanned.clear();
        let out = self.delta_inner(sc, sched, changed);
        self.cleanup();
        out
    }

    fn delta_inner(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
    ) -> Option<Cost> {
        let map = Metric::of(&*sc.map);
        // 1. First changed position of each changed robot; 2. close under transfer ties.
        let mut seeds = [(0usize, 0usize); 4];
        let ns = changed.len().min(4);
        for (slot, &(r, seq)) in seeds.iter_mut().zip(changed) {
            let plan = &sched.plans[r].actions;
            let mut f = 0;
            while f < seq.len() && f < plan.len() && seq[f].id == plan[f].id && seq[f].id != 0 {
                f += 1;
            }
            *slot = (r, f.max(1));
        }
        debug_assert!(changed.len() <= 4, "moves change at most four robots");
        self.close_region(sched, &seeds[..ns], changed)?;
        // 3. Nodes of the region, flattened per robot.
        self.base.clear();
        let mut n = 0;
        for k in 0..self.robots.len() {
            self.base.push(n);
            n += seq_of(sched, changed, self.robots[k]).len() - self.aff[k];
        }
        for v in [
            &mut self.t,
            &mut self.arr,
            &mut self.lo,
            &mut self.hi,
            &mut self.step,
        ] {
            v.clear();
            v.resize(n, f64::NEG_INFINITY);
        }
        self.indeg.clear();
        self.indeg.resize(n, 0);
        self.mate.clear();
        self.mate.resize(n, NONE);
        self.after.clear();
        self.after.resize(n, (NONE, 0.0));
        self.fresh.clear();
        self.fresh.resize(n, false);
        self.old_wait.clear();
        self.old_wait.resize(n, 0.0);
        self.node_slot.clear();
        for k in 0..self.robots.len() {
            let x = self.robots[k];
            let seq = seq_of(sched, changed, x);
            let (aff, base) = (self.aff[k], self.base[k]);
            let speed = sc.robots[x].speed;
            let start = sched.plans[x].start_time;
            for i in aff..seq.len() {
                self.node_slot.push(k as u32);
                let g = base + i - aff;
                let a = &seq[i];
                let (lo, hi) = bounds(sc, x, a, start);
                self.lo[g] = lo.0;
                self.hi[g] = hi.0;
                if let Some(b) = seq.get(i + 1) {
                    self.step[g] = a.dur.0 + map.leg(a.loc, b.loc).0 / speed;
                }
                if a.kind.is_transfer() {
                    let (p, j) = find_mate(sched, changed, a)?;
                    let pk = self.slot_of[p] as usize;
                    let h = (self.base[pk] + j - self.aff[pk]) as u32;
                    if !sc.is_station(a.loc) {
                        self.mate[g] = h;
                        self.fresh[g] = a.link == crate::moves::NEW_LINK;
                        if self.max_handover_wait.is_some() && !self.fresh[g] {
                            self.old_wait[g] = stored_wait(sc, sched, x, a.id);
                        }
                    } else if a.kind == ActionKind::TransferSend {
                        self.after[g] = (h, a.dur.0);
                    }
                }
                if i == aff {
                    // Arrival from the stored time of the action before the region.
                    let prev = &seq[i - 1];
                    let tp = sched.plans[x].times[i - 1].0;
                    self.arr[g] = tp + prev.dur.0 + map.leg(prev.loc, a.loc).0 / speed;
                }
            }
        }
        for g in 0..n {
            let k = self.node_slot[g] as usize;
            if g > self.base[k] {
                let r = self.rep(g);
                self.indeg[r] += 1;
            }
            let (w, _) = self.after[g];
            if w != NONE {
                self.indeg[w as usize] += 1;
            }
        }
        // 4. Times in topological order.
        self.stack.clear();
        let mut reps = 0;
        for g in 0..n {
            if self.rep(g) == g {
                reps += 1;
                if self.indeg[g] == 0 {
                    self.stack.push(g as u32);
                }
            }
        }
        let mut done = 0;
        while let Some(r) = self.stack.pop() {
            let r = r as usize;
            done += 1;
            let m = self.mate[r];
            let mut t = self.lo[r].max(self.arr[r]);
            let mut hi = self.hi[r];
            if m != NONE {
                let m = m as usize;
                t = t.max(self.lo[m]).max(self.arr[m]);
                hi = hi.min(self.hi[m]);
            }
            if late_hi(hi, t) {
                return None;
            }
            if let Some(w) = self.max_handover_wait {
                if m != NONE {
                    for g in [r, m as usize] {
                        let limit = if self.fresh[g] {
                            w
                        } else {
                            w.max(self.old_wait[g])
                        };
                        if too_long(t, self.arr[g], limit) {
                            return None;
                        }
                    }
                }
            }
            for g in [r, m as usize] {
                if g == NONE as usize {
                    continue;
                }
                self.t[g] = t;
                let k = self.node_slot[g] as usize;
                let (w, dur) = self.after[g];
                if w != NONE {
                    let w = w as usize;
                    if t + dur > self.arr[w] {
                        self.arr[w] = t + dur;
                    }
                    self.indeg[w] -= 1;
                    if self.indeg[w] == 0 {
                        self.stack.push(w as u32);
                    }
                }
                // The successor on the same robot, if any, is the next node of its slot.
                if g + 1 < self.base.get(k + 1).copied().unwrap_or(n) {
                    let s = g + 1;
                    let dep = t + self.step[g];
                    if dep > self.arr[s] {
                        self.arr[s] = dep;
                    }
                    let rs = self.rep(s);
                    self.indeg[rs] -= 1;
                    if self.indeg[rs] == 0 {
                        self.stack.push(rs as u32);
                    }
                }
            }
        }
        if done != reps {
            return None; // deadlock
        }
        // 5. Price what changed.
        let p = &sc.params;
        let mut delta = Cost::ZERO;
        for k in 0..self.robots.len() {
            let x = self.robots[k];
            let plan = &sched.plans[x];
            let seq = seq_of(sched, changed, x);
            // Before the region, actions and times are the stored ones: only suffixes differ.
            let aff = self.aff[k];
            let mut late = Time::ZERO;
            for (i, a) in seq.iter().enumerate().skip(aff) {
                late += lateness(sc, a, Time(self.t[self.base[k] + i - aff]));
            }
            for (a, &t) in plan.actions.iter().zip(&plan.times).skip(aff) {
                late -= lateness(sc, a, t);
            }
            delta += late.priced(p.k_late);
        }
        for &(r, seq) in changed {
            let plan = &sched.plans[r];
            let old_sends = plan
                .actions
                .iter()
                .filter(|a| a.kind == ActionKind::TransferSend)
                .count();
            let sends = seq
                .iter()
                .filter(|a| a.kind == ActionKind::TransferSend)
                .count();
            let used = seq.iter().any(|a| a.item.is_some());
            delta += (seq_dist(sc, seq) - plan.dist).priced(p.distance_cost);
            delta += Cost(p.transfer_cost * (sends as f64 - old_sends as f64));
            if used != plan.is_used() {
                delta += Cost(if used {
                    p.robot_fixed_cost
                } else {
                    -p.robot_fixed_cost
                });
            }
        }
        Some(delta)
    }

    #[inline]
    fn rep(&self, g: usize) -> usize {
        let m = self.mate[g];
        if m != NONE && (m as usize) < g {
            m as usize
        } else {
            g
        }
    }
}

/// The common case of [`Evaluator::delta`], without the general machinery: one or two robots
/// whose plans have no transfer at or after their first changed action (they may have ties
/// before it), and whose new sequences share at most one new transfer pair. Nothing then leaves
/// the two changed suffixes, so each chain is timed from its first changed action (stored times
/// before it hold) and the two meet at the tie. `None` when the case does not apply;
/// `Some(None)` when the candidate is infeasible.
fn chains_delta(
    sc: &Scenario,
    sched: &Schedule,
    changed: &[(RobotIdx, &[Action])],
    max_wait: Option<f64>,
) -> Option<Option<Cost>> {
    if changed.is_empty() || changed.len() > 2 {
        return None;
    }
    // First changed position of each robot. Before it, actions and (the prefix being upstream
    // of every change) times are the stored ones.
    let mut first = [0usize; 2];
    for (k, &(r, seq)) in changed.iter().enumerate() {
        let plan = &sched.plans[r].actions;
        let mut f = 0;
        while f < seq.len() && f < plan.len() && seq[f].id == plan[f].id && seq[f].id != 0 {
            f += 1;
        }
        let f = f.max(1);
        // An existing tie after the change (kept, moved or dropped) reaches other robots.
        if plan[f.min(plan.len())..]
            .iter()
            .any(|a| a.kind.is_transfer())
        {
            return None;
        }
        first[k] = f;
    }
    let mut tie = [usize::MAX; 2];
    for (k, (_, seq)) in changed.iter().enumerate() {
        for (i, a) in seq.iter().enumerate().skip(first[k]) {
            if a.kind.is_transfer() {
                if a.link != crate::moves::NEW_LINK || tie[k] != usize::MAX || changed.len() != 2 {
                    return None;
                }
                tie[k] = i;
            }
        }
    }
    if changed.len() == 2 && (tie[0] == usize::MAX) != (tie[1] == usize::MAX) {
        return None;
    }
    let mut walks = [Walk::default(), Walk::default()];
    for (k, &(r, seq)) in changed.iter().enumerate() {
        let plan = &sched.plans[r];
        let f = first[k];
        let w = &mut walks[k];
        w.next = f;
        w.t_prev = plan.times[f - 1].0;
        for (a, &t) in seq[..f].iter().zip(&plan.times) {
            w.late += lateness(sc, a, t);
        }
        let stop = if tie[k] == usize::MAX {
            seq.len()
        } else {
            tie[k]
        };
        if !w.run(sc, sched, r, seq, stop) {
            return Some(None);
        }
    }
    if tie[0] != usize::MAX {
        let map = Metric::of(&*sc.map);
        let (r0, s0) = changed[0];
        let (r1, s1) = changed[1];
        let a0 = walks[0].arrival(map, sc, r0, s0);
        let a1 = walks[1].arrival(map, sc, r1, s1);
        let (lo, hi) = bounds(sc, r0, &s0[tie[0]], sched.plans[r0].start_time);
        let mut t = [a0.max(a1).max(lo.0); 2];
        if sc.is_station(s0[tie[0]].loc) {
            // The item waits at the station: the send when its robot arrives, the receive
            // when the other does, but not before the send is done.
            let send = usize::from(s0[tie[0]].kind != ActionKind::TransferSend);
            let seqs = [s0, s1];
            let ts = [a0, a1][send].max(lo.0);
            t[send] = ts;
            t[1 - send] = [a0, a1][1 - send]
                .max(ts + seqs[send][tie[send]].dur.0)
                .max(lo.0);
        }
        if t.iter().any(|&x| late_hi(hi.0, x)) {
            return Some(None);
        }
        if let Some(w) = max_wait {
            let station = sc.is_station(s0[tie[0]].loc);
            if !station && (too_long(t[0], a0, w) || too_long(t[1], a1, w)) {
                return Some(None);
            }
        }
        for (k, &(r, seq)) in changed.iter().enumerate() {
            let w = &mut walks[k];
            w.t_prev = t[k];
            w.next = tie[k] + 1;
            if !w.run(sc, sched, r, seq, seq.len()) {
                return Some(None);
            }
        }
    }
    let p = &sc.params;
    let mut delta = Cost::ZERO;
    for (k, &(r, seq)) in changed.iter().enumerate() {
        let plan = &sched.plans[r];
        let sends = seq
            .iter()
            .filter(|a| a.kind == ActionKind::TransferSend)
            .count() as f64;
        let used = seq.iter().any(|a| a.item.is_some());
        let cost = seq_dist(sc, seq).priced(p.distance_cost)
            + walks[k].late.priced(p.k_late)
            + Cost(p.transfer_cost * sends)
            + Cost(if used { p.robot_fixed_cost } else { 0.0 });
        delta += cost - plan.cost;
    }
    Some(Some(delta))
}

/// A forward walk along one candidate chain.
#[derive(Default)]
struct Walk {
    /// Next position to time.
    next: usize,
    /// Time of the action before `next`.
    t_prev: f64,
    /// Lateness so far.
    late: Time,
}

impl Walk {
    /// Arrival time at action `next` from the one before.
    #[inline]
    fn arrival(&self, map: Metric<'_>, sc: &Scenario, r: RobotIdx, seq: &[Action]) -> f64 {
        let a = &seq[self.next - 1];
        self.t_prev + a.dur.0 + map.leg(a.loc, seq[self.next].loc).0 / sc.robots[r].speed
    }

    /// Times actions `next..stop`; false when one misses its hard upper bound.
    fn run(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        seq: &[Action],
        stop: usize,
    ) -> bool {
        let map = Metric::of(&*sc.map);
        let start = sched.plans[r].start_time;
        while self.next < stop {
            let a = &seq[self.next];
            let (lo, hi) = bounds(sc, r, a, start);
            let t = self.arrival(map, sc, r, seq).max(lo.0);
            if late_hi(hi.0, t) {
                return false;
            }
            self.late += lateness(sc, a, Time(t));
            self.t_prev = t;
            self.next += 1;
        }
        true
    }
}
