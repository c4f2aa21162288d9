//! Pricing a candidate move without touching the schedule: the change in total cost if some
//! robots had new action sequences.
//!
//! Only what lies downstream of a change can move in time: the changed robots from their first
//! changed action on, and — through transfer ties — every partner from the tied action on, and so
//! on. [`Evaluator::delta`] finds that region (a suffix of each robot's plan), times it in
//! topological order from the stored times just before it, and prices only what changed. A
//! deadlock created by the candidate is a cycle through its new tie, which lies in the region,
//! so it is found here too. A tie at a station is an edge (receive ≥ send + its duration), not a
//! merged node, as in [`crate::stn`]. Two shortcuts price the common cases without the region:
//! two untied chains meeting at one new tie, and a move that only inserts actions into one plan
//! (delays pushed forward from the inserted actions, stopping where waiting absorbs them).
//! [`Evaluator::delta_below`] gives up early on a move sure to cost more than a cutoff. Scratch
//! buffers are reused; nothing is allocated once warm.

use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::moves::seq_dist;
use crate::schedule::{bounds, due, lateness, Action, ActionKind, Schedule};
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
    /// The transfer halves met while closing a region: (slot, position, partner, position).
    found: Vec<(u32, u32, u32, u32)>,
    /// For each node: when its lateness starts (a soft Deliver's `latest`; ∞ for others).
    due: Vec<f64>,
    /// Scratch for [`Evaluator::drop_gain`]'s sequence.
    dropped: Vec<Action>,
    /// Price every move with the general walk of its whole region (see
    /// [`Evaluator::set_plain`]).
    plain: bool,
    /// For [`Evaluator::drop_gain`] of a transfer half: the link its other half no longer
    /// pairs on (that half is then an action tied to nothing), and that half's robot and
    /// position, where the region starts too.
    free: Option<(u64, RobotIdx, usize)>,
    /// [`Evaluator::delays_only`]: the changed robot's new positions' old positions, the
    /// nodes to look at again, and which nodes moved.
    old_pos: Vec<u32>,
    work: Vec<(u32, u32)>,
    ties: Vec<(u32, u32, u32, u32)>,
    moved: Vec<bool>,
}

/// The times of the schedule with one action of one robot dropped and nothing else changed
/// (those [`Evaluator::drop_gain`] finds), kept over the region that drop can make earlier, by
/// stored position. As `drop_gain` explains, a move that drops the same action and otherwise
/// only inserts actions (a transfer taking that action over) has no time earlier than these;
/// [`Evaluator::exceeds_from_floors`] prices such moves from below by pushing delays forward
/// from them.
#[derive(Clone, Debug, Default)]
pub struct Floors {
    /// The robot whose action was dropped, and that action's stored position.
    r: RobotIdx,
    dropped: usize,
    /// Per robot of the region: the robot, its first stored position with a floor, and where
    /// its floors start in `t` (before that position its stored times are its floors).
    robots: Vec<(RobotIdx, u32, u32)>,
    /// The floors (r's dropped position holds a NaN, never read).
    t: Vec<f64>,
    /// Σ over the region of stored lateness less lateness at the floors, the dropped action's
    /// stored lateness included (unpriced): what a move loses at most, all in all, by getting
    /// actions earlier.
    gain: f64,
}

impl Floors {
    /// Robot `x`'s floors by stored position: its stored times before `start`, then `t` from
    /// `base` on (`start` past its plan when it has none here).
    fn of(&self, x: RobotIdx) -> (usize, usize) {
        self.robots
            .iter()
            .find(|e| e.0 == x)
            .map_or((usize::MAX, 0), |&(_, start, base)| {
                (start as usize, base as usize)
            })
    }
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
    /// With `on`, every move is priced by timing its whole downstream region in topological
    /// order, as the general case does (giving up early only under [`Evaluator::delta_below`]'s
    /// cutoff): the shortcuts for two untied chains and for moves that only insert actions are
    /// off. The results must be the same either way; tests
    /// compare the two.
    pub fn set_plain(&mut self, on: bool) {
        self.plain = on;
    }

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

    /// Empties the region (its robots, their first affected and scanned positions) before a
    /// walk closes a new one.
    fn start_region(&mut self, sched: &Schedule) {
        if self.slot_of.len() < sched.plans.len() {
            self.slot_of.resize(sched.plans.len(), NONE);
        }
        self.robots.clear();
        self.aff.clear();
        self.scanned.clear();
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
        self.start_region(sched);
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
        self.found.clear();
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
                for (i, a) in seq.iter().enumerate().take(to).skip(from) {
                    if !a.kind.is_transfer() || self.free.is_some_and(|f| f.0 == a.link) {
                        continue;
                    }
                    let (p, j) = find_mate(sched, changed, a)?;
                    self.found.push((k as u32, i as u32, p as u32, j as u32));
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
        self.delta_below(sc, sched, changed, f64::INFINITY)
    }

    /// [`Evaluator::delta`] for a search that only wants moves cheaper than `cutoff`: `None`
    /// also when the change is sure to cost at least that, which the general walk of a tied
    /// region may find before it has timed the whole region (the lateness timed so far, less
    /// all the lateness the region had, only grows). A result below `cutoff` is exact.
    pub fn delta_below(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        cutoff: f64,
    ) -> Option<Cost> {
        self.evaluations += 1;
        if self.slot_of.len() < sched.plans.len() {
            self.slot_of.resize(sched.plans.len(), NONE);
        }
        if !self.plain {
            if let Some(fast) = chains_delta(sc, sched, changed, self.max_handover_wait) {
                for &(r, _) in changed {
                    self.note_read(r);
                }
                return fast;
            }
            if let [(r, seq)] = *changed {
                if let Some(first) = self.inserted_only(sched, r, seq) {
                    self.robots.clear();
                    self.base.clear();
                    let out = self.delays_only(sc, sched, r, seq, first, cutoff);
                    self.cleanup();
                    return out;
                }
            }
        }
        self.start_region(sched);
        let out = self.delta_inner(sc, sched, changed, cutoff);
        self.cleanup();
        out
    }

    fn delta_inner(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        cutoff: f64,
    ) -> Option<Cost> {
        let p = &sc.params;
        // Each changed robot's distance, sends and fixed cost: known before any timing, they
        // leave the lateness a budget to stay under `cutoff`.
        let mut terms = [(Cost::ZERO, Cost::ZERO, Cost::ZERO); 4];
        let mut fixed = 0.0;
        for (term, &(r, seq)) in terms.iter_mut().zip(changed) {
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
            let fixed_cost = match (used, plan.is_used()) {
                (true, false) => p.robot_fixed_cost,
                (false, true) => -p.robot_fixed_cost,
                _ => 0.0,
            };
            *term = (
                (seq_dist(sc, seq) - plan.dist).priced(p.distance_cost),
                Cost(p.transfer_cost * (sends as f64 - old_sends as f64)),
                Cost(fixed_cost),
            );
            fixed += (term.0).0 + (term.1).0 + (term.2).0;
        }
        self.time_region(sc, sched, changed, cutoff - fixed)?;
        // 5. Price what changed.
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
        for &(dist, sends, fixed) in &terms[..changed.len()] {
            delta += dist;
            delta += sends;
            delta += fixed;
        }
        Some(delta)
    }

    /// What robot `r` dropping its action at `pos` (a Retrieve or a Deliver, or a transfer half,
    /// whose other half is then tied to nothing), and nothing else, would give: the priced lateness every action but r's action at `skip` (a stored position
    /// after `pos`) would lose, and that action's priced lateness then (0 without `skip`).
    ///
    /// Dropping an action only saves time, so no time of that schedule is later than now. A
    /// candidate that drops the same action and adds others (a hand-over on r, the moved action
    /// and its half on another robot) only adds constraints to it — an added action delays what
    /// follows it by the triangle inequality, and a new tie or wait only delays — so every one
    /// of its times is no earlier than these: these bound, action by action, what lateness it
    /// can remove. Records the robots read; `None` when a transfer half has no partner.
    pub fn drop_gain(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        pos: usize,
        skip: Option<usize>,
        floors: Option<&mut Floors>,
    ) -> Option<(f64, f64)> {
        let plan = &sched.plans[r];
        let a = &plan.actions[pos];
        if a.kind.is_transfer() {
            // Its other half is left tied to nothing.
            let (t, j) = find_mate(sched, &[], a)?;
            self.free = Some((a.link, t, j));
        }
        let mut seq = std::mem::take(&mut self.dropped);
        seq.clear();
        seq.extend_from_slice(&plan.actions[..pos]);
        seq.extend_from_slice(&plan.actions[pos + 1..]);
        self.start_region(sched);
        // Waits at planned hand-overs grow when robots get there sooner: no bound here.
        let limit = self.max_handover_wait.take();
        let changed = [(r, seq.as_slice())];
        let out = self
            .time_region(sc, sched, &changed, f64::INFINITY)
            .map(|()| {
                let (mut gain, mut m_after) = (Time::ZERO, Time::ZERO);
                for k in 0..self.robots.len() {
                    let x = self.robots[k];
                    let plan = &sched.plans[x];
                    let new = seq_of(sched, &changed, x);
                    let aff = self.aff[k];
                    // In r's new sequence, stored position `j > pos` is at `j - 1`.
                    let skip_new = skip.filter(|_| x == r).map(|j| j - 1);
                    let skip_old = skip.filter(|_| x == r);
                    for (i, a) in new.iter().enumerate().skip(aff) {
                        let l = lateness(sc, a, Time(self.t[self.base[k] + i - aff]));
                        if Some(i) == skip_new {
                            m_after += l;
                        } else {
                            gain -= l;
                        }
                    }
                    for (j, (a, &t)) in plan.actions.iter().zip(&plan.times).enumerate().skip(aff) {
                        if Some(j) != skip_old {
                            gain += lateness(sc, a, t);
                        }
                    }
                }
                // (r's region starts at `pos`, before `skip`: both sums see it.)
                (
                    gain.priced(sc.params.k_late).0.max(0.0),
                    m_after.priced(sc.params.k_late).0,
                )
            });
        self.free = None;
        if let (Some(_), Some(f)) = (out, floors) {
            self.keep_floors(sc, sched, r, pos, &changed, f);
        }
        self.max_handover_wait = limit;
        self.cleanup();
        self.dropped = seq;
        out
    }

    /// Keeps the times [`Evaluator::drop_gain`] just found (robot `r`'s action at `pos`
    /// dropped) as floors, by stored position, with what the drop gains (see [`Floors`]).
    fn keep_floors(
        &self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        pos: usize,
        changed: &[(RobotIdx, &[Action])],
        f: &mut Floors,
    ) {
        f.r = r;
        f.dropped = pos;
        f.robots.clear();
        f.t.clear();
        let mut gain = 0.0;
        for k in 0..self.robots.len() {
            let x = self.robots[k];
            let plan = &sched.plans[x];
            let new = seq_of(sched, changed, x);
            let aff = self.aff[k];
            f.robots.push((x, aff as u32, f.t.len() as u32));
            for (j, (a, &t)) in plan.actions.iter().zip(&plan.times).enumerate().skip(aff) {
                gain += lateness(sc, a, t).0;
                // In r's new sequence, stored position `j > pos` is at `j - 1`.
                let i = match j {
                    _ if x != r || j < pos => j,
                    _ if j == pos => {
                        f.t.push(f64::NAN); // never read: no candidate has it
                        continue;
                    }
                    _ => j - 1,
                };
                let d = self.t[self.base[k] + i - aff];
                gain -= lateness(sc, &new[i], Time(d)).0;
                f.t.push(d);
            }
        }
        f.gain = gain;
    }

    /// Times the region downstream of `changed` (steps 1–4 of [`Evaluator::delta`]) into
    /// `self.t`; `None` on a deadlock, a missed hard bound or an unpaired transfer half.
    ///
    /// With a finite `budget`, gives up (`None`) as soon as the lateness change is sure to be
    /// at least that (priced): what is timed so far, less all the lateness the region had.
    fn time_region(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        budget: f64,
    ) -> Option<()> {
        let map = Metric::of(&*sc.map);
        let bounded = budget.is_finite();
        // 1. First changed position of each changed robot; 2. close under transfer ties.
        let mut seeds = [(0usize, 0usize); 5];
        let mut ns = changed.len().min(4);
        for (slot, &(r, seq)) in seeds.iter_mut().zip(changed) {
            let plan = &sched.plans[r].actions;
            let mut f = 0;
            while f < seq.len() && f < plan.len() && seq[f].id == plan[f].id && seq[f].id != 0 {
                f += 1;
            }
            *slot = (r, f.max(1));
        }
        debug_assert!(changed.len() <= 4, "moves change at most four robots");
        if let Some((_, t, j)) = self.free {
            seeds[ns] = (t, j);
            ns += 1;
        }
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
            &mut self.due,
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
        // The hand-overs' other halves, as the region's closing found them, in node order.
        self.found.sort_unstable();
        let mut next_found = 0;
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
                if bounded {
                    self.due[g] = due(sc, a).0;
                }
                if a.kind.is_transfer() && self.free.is_none_or(|f| f.0 != a.link) {
                    // Every transfer half of the region was met while closing it, in this
                    // order once sorted.
                    let (p, j) = match self.found.get(next_found) {
                        Some(&(fk, fi, p, j)) if (fk as usize, fi as usize) == (k, i) => {
                            next_found += 1;
                            (p as usize, j as usize)
                        }
                        _ => find_mate(sched, changed, a)?,
                    };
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
        // The lateness the region has now, all of which a candidate could at best remove.
        let k_late = sc.params.k_late;
        let mut late_old = 0.0;
        if bounded {
            for k in 0..self.robots.len() {
                let plan = &sched.plans[self.robots[k]];
                for (a, &t) in plan.actions.iter().zip(&plan.times).skip(self.aff[k]) {
                    late_old += lateness(sc, a, t).0;
                }
            }
        }
        // Shaded so rounding never gives up on a candidate that stays under the budget.
        let give_up = budget + 1e-9 * budget.abs().max(1.0) + 1e-9;
        let mut late_new = 0.0;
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
            if bounded {
                for g in [r, m as usize] {
                    if g != NONE as usize {
                        late_new += (t - self.due[g]).max(0.0);
                    }
                }
                if (late_new - late_old) * k_late > give_up {
                    return None;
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
        Some(())
    }

    /// When `seq` is robot `r`'s plan with actions inserted and nothing else changed (no
    /// action dropped or reordered, none inserted a transfer half): the first inserted position,
    /// with `old_pos` set to each new position's old one (`NONE` for the inserted).
    fn inserted_only(&mut self, sched: &Schedule, r: RobotIdx, seq: &[Action]) -> Option<usize> {
        let plan = &sched.plans[r].actions;
        if seq.len() <= plan.len() {
            return None;
        }
        self.old_pos.clear();
        let mut o = 0;
        let mut first = None;
        for (i, a) in seq.iter().enumerate() {
            if o < plan.len() && a.id != 0 && a.id == plan[o].id {
                self.old_pos.push(o as u32);
                o += 1;
            } else if a.id == 0 && !a.kind.is_transfer() && i > 0 {
                self.old_pos.push(NONE);
                first.get_or_insert(i);
            } else {
                return None;
            }
        }
        (o == plan.len()).then_some(first?)
    }

    /// The slot of robot `x` in the delay walk, its times copied in on first use (the changed
    /// robot `r` is slot 0, set up by the caller).
    fn walk_slot(&mut self, sched: &Schedule, x: RobotIdx) -> usize {
        let k = self.slot_of[x];
        if k != NONE {
            return k as usize;
        }
        let k = self.robots.len();
        self.slot_of[x] = k as u32;
        self.robots.push(x);
        self.base.push(self.t.len());
        self.t.extend(sched.plans[x].times.iter().map(|t| t.0));
        self.moved.resize(self.t.len(), false);
        k
    }

    /// [`Evaluator::delta`] when robot `r`'s new sequence only inserts actions into its plan
    /// (positions from `first` on; see [`Evaluator::inserted_only`]), as an insertion does.
    ///
    /// Added actions only delay: every time of the result is no earlier than the stored one
    /// (times are max-plus in their predecessors, and an inserted action delays what follows
    /// it by the triangle inequality). So the result is found by pushing delays forward from
    /// the inserted actions, along each robot's plan and across its hand-overs, looking at an
    /// action again only when one before it (on its robot or its partner's) got later; the
    /// walk stops wherever waiting absorbs the delay. Only actions that move are priced and
    /// checked against their hard bounds and the hand-over wait bound, and only robots the walk
    /// reaches are read; the rest of a tied group is never looked at. No deadlock can arise.
    /// (So an action already past its hard bound, which the world can make happen online, stops
    /// only the moves that delay it; the general walk refuses every move upstream of it.) With
    /// a finite `cutoff` ([`Evaluator::delta_below`]'s) it gives up as soon as the lateness
    /// added so far, which only grows, and r's distance reach it.
    fn delays_only(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        seq: &[Action],
        first: usize,
        cutoff: f64,
    ) -> Option<Cost> {
        let map = Metric::of(&*sc.map);
        let plan_r = &sched.plans[r];
        let p = &sc.params;
        // r's distance and fixed cost, known before any timing: the lateness the walk adds
        // (which only grows) gets what is left of `cutoff`.
        let dist = (seq_dist(sc, seq) - plan_r.dist).priced(p.distance_cost);
        let fixed = (!plan_r.is_used() && seq.iter().any(|a| a.item.is_some()))
            .then_some(Cost(p.robot_fixed_cost));
        let known = dist.0 + fixed.map_or(0.0, |c| c.0);
        // Shaded so rounding never gives up on a move the exact sum keeps under `cutoff`.
        let over = |added: f64| {
            let total = known + p.k_late * added;
            cutoff.is_finite()
                && total > cutoff + 1e-9 * (cutoff.abs() + known.abs() + total.abs() + 1.0)
        };
        let mut added = 0.0;
        // Slot 0: r's new sequence, stored times for the old actions.
        self.t.clear();
        self.moved.clear();
        self.slot_of[r] = 0;
        self.robots.push(r);
        self.base.push(0);
        for &o in &self.old_pos {
            self.t.push(if o == NONE {
                f64::NEG_INFINITY
            } else {
                plan_r.times[o as usize].0
            });
        }
        self.moved.resize(self.t.len(), false);
        self.work.clear();
        self.ties.clear();
        for i in first..seq.len() {
            if self.old_pos[i] == NONE {
                self.work.push((0, i as u32));
            }
        }
        // The sequence of the robot in slot `k`.
        let seq_k = |k: usize, robots: &[RobotIdx]| -> &[Action] {
            if k == 0 {
                seq
            } else {
                &sched.plans[robots[k]].actions
            }
        };
        let mut w = 0;
        while w < self.work.len() {
            let (k, i) = self.work[w];
            w += 1;
            let (k, i) = (k as usize, i as usize);
            let x = self.robots[k];
            let sq = seq_k(k, &self.robots);
            let a = &sq[i];
            let half = if a.kind.is_transfer() {
                let (y, j) = find_mate(sched, &[(r, seq)], a)?;
                Some((y, self.walk_slot(sched, y), j))
            } else {
                None
            };
            let (t, hi, merged) = earliest_at(
                sc,
                map,
                sched,
                &self.t,
                (x, sq, self.base[k], i),
                half.map(|(y, pk, j)| (y, seq_k(pk, &self.robots), self.base[pk], j)),
            );
            let mate = half.filter(|_| merged).map(|(_, pk, j)| (pk, j));
            let g = self.base[k] + i;
            let old = self.t[g];
            if old != f64::NEG_INFINITY && t <= old + 1e-9 * old.abs().max(1.0) {
                continue; // absorbed
            }
            // Times only grow as the walk goes, so a missed bound stays missed.
            if late_hi(hi.0, t) {
                return None;
            }
            if let (Some(_), Some((pk, j))) = (self.max_handover_wait, mate) {
                self.ties.push((k as u32, i as u32, pk as u32, j as u32));
            }
            added += (lateness(sc, a, Time(t)) - lateness(sc, a, Time(old))).0;
            self.t[g] = t;
            self.moved[g] = true;
            if i + 1 < sq.len() {
                self.work.push((k as u32, i as u32 + 1));
            }
            if let Some((pk, j)) = mate {
                let h = self.base[pk] + j;
                let b = &seq_k(pk, &self.robots)[j];
                added += (lateness(sc, b, Time(t)) - lateness(sc, b, Time(self.t[h]))).0;
                self.t[h] = t;
                self.moved[h] = true;
                if j + 1 < seq_k(pk, &self.robots).len() {
                    self.work.push((pk as u32, j as u32 + 1));
                }
            } else if let (Some((_, pk, j)), ActionKind::TransferSend) = (half, a.kind) {
                // At a station: the receive waits for the send.
                self.work.push((pk as u32, j as u32));
            }
            // Every time only grows from here: sure to cost at least `cutoff`.
            if over(added) {
                return None;
            }
        }
        // Waits at planned hand-overs that moved, from the final times (an arrival there may
        // still have grown after the hand-over was first moved): none longer than both the
        // bound and what it was.
        if let Some(limit) = self.max_handover_wait {
            for &(k, i, pk, j) in &self.ties {
                let (k, i, pk, j) = (k as usize, i as usize, pk as usize, j as usize);
                let t = self.t[self.base[k] + i];
                for (k, i) in [(k, i), (pk, j)] {
                    let y = self.robots[k];
                    let sq = seq_k(k, &self.robots);
                    let b = &sq[i - 1];
                    let arr = self.t[self.base[k] + i - 1]
                        + b.dur.0
                        + map.leg(b.loc, sq[i].loc).0 / sc.robots[y].speed;
                    let was = stored_wait(sc, sched, y, sq[i].id);
                    if too_long(t, arr, limit.max(was)) {
                        return None;
                    }
                }
            }
        }
        // Price what moved: lateness, and r's distance.
        let mut late = Time::ZERO;
        for k in 0..self.robots.len() {
            let x = self.robots[k];
            let sq = seq_k(k, &self.robots);
            let stored = &sched.plans[x].times;
            for (i, a) in sq.iter().enumerate() {
                let g = self.base[k] + i;
                if !self.moved[g] {
                    continue;
                }
                late += lateness(sc, a, Time(self.t[g]));
                let o = if k == 0 { self.old_pos[i] as usize } else { i };
                if k != 0 || self.old_pos[i] != NONE {
                    late -= lateness(sc, a, stored[o]);
                }
            }
        }
        let mut delta = late.priced(p.k_late);
        delta += dist;
        if let Some(fixed) = fixed {
            delta += fixed;
        }
        Some(delta)
    }

    /// The slot of robot `x` in [`Evaluator::exceeds_from_floors`]'s walk, its floors copied in
    /// on first use, with each position's stored position in `old_pos` (`NONE` for an
    /// inserted action). `None` when `x`'s sequence is not its plan with actions inserted (and,
    /// for the floors' robot, the dropped action left out).
    fn floor_slot(
        &mut self,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        floors: &Floors,
        x: RobotIdx,
    ) -> Option<usize> {
        let k = self.slot_of[x];
        if k != NONE {
            return Some(k as usize);
        }
        let k = self.robots.len();
        self.slot_of[x] = k as u32;
        self.robots.push(x);
        self.base.push(self.t.len());
        let plan = &sched.plans[x];
        let (start, base) = floors.of(x);
        let floor = |o: usize| {
            if o >= start {
                floors.t[base + o - start]
            } else {
                plan.times[o].0
            }
        };
        let Some(&(_, seq)) = changed.iter().find(|c| c.0 == x) else {
            // Not changed: its plan, every action where it was.
            for o in 0..plan.actions.len() {
                self.old_pos.push(o as u32);
                self.t.push(floor(o));
            }
            return (x != floors.r).then_some(k);
        };
        let acts = &plan.actions;
        let mut o = 0;
        for a in seq {
            if x == floors.r && o == floors.dropped {
                o += 1;
            }
            if o < acts.len() && a.id != 0 && a.id == acts[o].id {
                self.old_pos.push(o as u32);
                self.t.push(floor(o));
                o += 1;
            } else {
                self.old_pos.push(NONE);
                self.t.push(f64::NEG_INFINITY);
            }
        }
        if x == floors.r && o == floors.dropped {
            o += 1;
        }
        (o == acts.len() && (x != floors.r || floors.dropped < acts.len())).then_some(k)
    }

    /// Whether a move that drops the action `floors` dropped and otherwise only inserts
    /// actions (a transfer taking it over) surely costs at least `cutoff`, or is infeasible:
    /// priced from below without timing its region. No time of the move is earlier than the
    /// floors (see [`Floors`]), so, as in [`Evaluator::delays_only`], its times are found by
    /// pushing delays forward from the inserted actions over the floors, and every time the
    /// walk holds meanwhile is a lower bound. The lateness the move adds over the floors, less
    /// all the floors gain, bounds its lateness change from below; the walk stops as soon as
    /// that and `fixed` (the move's distance, transfer and fixed-cost terms, priced, which the
    /// caller knows) reach `cutoff` (or a hard bound is missed). `false` when it cannot tell
    /// (the move is not of that shape, or the walk runs long, as around a deadlock, which the
    /// exact pricing then finds). Records the robots read.
    pub fn exceeds_from_floors(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        floors: &Floors,
        fixed: f64,
        cutoff: f64,
    ) -> bool {
        if !cutoff.is_finite() {
            return false;
        }
        if self.slot_of.len() < sched.plans.len() {
            self.slot_of.resize(sched.plans.len(), NONE);
        }
        self.robots.clear();
        self.base.clear();
        self.t.clear();
        self.old_pos.clear();
        let out = self.floors_walk(sc, sched, changed, floors, fixed, cutoff) == Some(true);
        self.cleanup();
        // A candidate priced here is not priced again.
        self.evaluations += u64::from(out);
        out
    }

    fn floors_walk(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        floors: &Floors,
        fixed: f64,
        cutoff: f64,
    ) -> Option<bool> {
        let p = &sc.params;
        let map = Metric::of(&*sc.map);
        // Shaded so rounding never refuses a move the exact pricing would keep.
        let base = fixed - p.k_late * floors.gain;
        let shade = 1e-9 * (cutoff.abs() + base.abs() + p.k_late * floors.gain.abs() + 1.0);
        let over = |added: f64| base + p.k_late * added > cutoff + shade;
        self.work.clear();
        let mut nodes = 0;
        for &(x, _) in changed {
            let k = self.floor_slot(sched, changed, floors, x)?;
            let b = self.base[k];
            for i in 0..self.t.len() - b {
                if self.old_pos[b + i] == NONE {
                    if i == 0 {
                        return None;
                    }
                    self.work.push((k as u32, i as u32));
                }
            }
            nodes += self.t.len() - b;
        }
        let limit = 16 * nodes + 64;
        let mut added = 0.0;
        let seq_k = |k: usize, robots: &[RobotIdx]| seq_of(sched, changed, robots[k]);
        let mut w = 0;
        while w < self.work.len() {
            if w > limit {
                return None;
            }
            let (k, i) = self.work[w];
            w += 1;
            let (k, i) = (k as usize, i as usize);
            let x = self.robots[k];
            let sq = seq_k(k, &self.robots);
            let a = &sq[i];
            let half = if a.kind.is_transfer() {
                let Some((y, j)) = find_mate(sched, changed, a) else {
                    return Some(true); // unpaired: infeasible
                };
                Some((y, self.floor_slot(sched, changed, floors, y)?, j))
            } else {
                None
            };
            let (mut t, hi, merged) = earliest_at(
                sc,
                map,
                sched,
                &self.t,
                (x, sq, self.base[k], i),
                half.map(|(y, pk, j)| (y, seq_k(pk, &self.robots), self.base[pk], j)),
            );
            let mate = half.filter(|_| merged).map(|(_, pk, j)| (pk, j));
            let g = self.base[k] + i;
            let old = self.t[g];
            // A relay's half the floors left untied can be later there than this one.
            if let Some((pk, j)) = mate {
                t = t.max(self.t[self.base[pk] + j]);
            }
            // (Leaving a rounding-sized delay out keeps every time a lower bound.)
            if old != f64::NEG_INFINITY && t <= old + 1e-9 * old.abs().max(1.0) {
                continue; // absorbed
            }
            if late_hi(hi.0, t) {
                return Some(true); // no time of the move is earlier: infeasible
            }
            added += (lateness(sc, a, Time(t)) - lateness(sc, a, Time(old))).0;
            self.t[g] = t;
            if i + 1 < sq.len() {
                self.work.push((k as u32, i as u32 + 1));
            }
            if let Some((pk, j)) = mate {
                let h = self.base[pk] + j;
                let psq = seq_k(pk, &self.robots);
                added +=
                    (lateness(sc, &psq[j], Time(t)) - lateness(sc, &psq[j], Time(self.t[h]))).0;
                self.t[h] = t;
                if j + 1 < psq.len() {
                    self.work.push((pk as u32, j as u32 + 1));
                }
            } else if let (Some((_, pk, j)), ActionKind::TransferSend) = (half, a.kind) {
                // At a station: the receive waits for the send.
                self.work.push((pk as u32, j as u32));
            }
            if over(added) {
                return Some(true);
            }
        }
        Some(false)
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

/// One step of the delay walks ([`Evaluator::delays_only`], `floors_walk`; `map` is the
/// scenario's, made once per walk): the earliest time action `i` of robot `x`'s sequence `sq`
/// (its times in `t` from `base` on) can take, from its predecessor's time there and its
/// window, and the latest its hard bound allows. `half` is a hand-over's other half (robot,
/// sequence, base, position). Away from a station the two are merged (one time): its window
/// and arrival count too, and the third value says so. At a station only a receive waits, for
/// its send to end.
#[inline(always)]
fn earliest_at(
    sc: &Scenario,
    map: Metric,
    sched: &Schedule,
    t: &[f64],
    (x, sq, base, i): (RobotIdx, &[Action], usize, usize),
    half: Option<(RobotIdx, &[Action], usize, usize)>,
) -> (f64, Time, bool) {
    // (Inlined by hand: the walks' hottest step.)
    #[inline(always)]
    fn arrival(
        sc: &Scenario,
        map: Metric,
        t: &[f64],
        y: RobotIdx,
        sq: &[Action],
        base: usize,
        i: usize,
    ) -> f64 {
        let b = &sq[i - 1];
        t[base + i - 1] + b.dur.0 + map.leg(b.loc, sq[i].loc).0 / sc.robots[y].speed
    }
    let a = &sq[i];
    let (lo, mut hi) = bounds(sc, x, a, sched.plans[x].start_time);
    let mut at = lo.0.max(arrival(sc, map, t, x, sq, base, i));
    let mut merged = false;
    if let Some((y, psq, pbase, j)) = half {
        if !sc.is_station(a.loc) {
            let (plo, phi) = bounds(sc, y, &psq[j], sched.plans[y].start_time);
            at = at.max(plo.0).max(arrival(sc, map, t, y, psq, pbase, j));
            hi = hi.min(phi);
            merged = true;
        } else if a.kind == ActionKind::TransferReceive {
            at = at.max(t[pbase + j] + psq[j].dur.0);
        }
    }
    (at, hi, merged)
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
