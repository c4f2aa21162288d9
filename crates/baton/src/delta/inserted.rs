//! Pricing a move that only inserts actions into one robot's plan, as an insertion does: a
//! delay walk ([`crate::timing::walk`]) from the inserted actions over the stored times.
//!
//! Added actions only delay, so the result is found by pushing delays forward from the
//! inserted actions, along each robot's plan and across its hand-overs, stopping wherever
//! waiting absorbs the delay. Only actions that move are priced and checked against their hard
//! bounds and the hand-over wait bound, and only robots the walk reaches are read; the rest of
//! a tied group is never looked at. No deadlock can arise. (So an action already past its hard
//! bound, which the world can make happen online, stops only the moves that delay it; the
//! general walk refuses every move upstream of it.) [`Evaluator::delays_only`] is the entry.

use super::{stored_wait, too_long, Evaluator};
use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::moves::seq_dist_of;
use crate::schedule::{lateness, Action, Schedule};
use crate::timing::walk::{DelayWalk, StopRule, WalkEnd};
use crate::timing::{arrival, seq_of, Slots, NONE};
use crate::tol;
use crate::units::{Cost, Time};

/// The walk of an insertion: stored times; stop once the lateness added and the robot's
/// distance and fixed cost reach the cutoff.
struct Insertion<'a> {
    sched: &'a Schedule,
    /// The changed robot's distance and fixed cost, priced.
    known: f64,
    cutoff: f64,
    k_late: f64,
    /// Whether hand-over waits are bounded (then the moved hand-overs are checked at the end).
    bounded_waits: bool,
}

impl StopRule for Insertion<'_> {
    const KEEP_MATE_LATER: bool = false;

    #[inline]
    fn slot(&self, walk: &mut DelayWalk, slots: &mut Slots, x: RobotIdx) -> Option<usize> {
        Some(walk.stored_slot(slots, self.sched, x))
    }

    #[inline]
    fn record_ties(&self) -> bool {
        self.bounded_waits
    }

    #[inline]
    fn over(&self, added: f64) -> bool {
        // Every time only grows from here: sure to cost at least `cutoff`. Shaded so rounding
        // never gives up on a move the exact sum keeps under `cutoff`.
        let total = self.known + self.k_late * added;
        self.cutoff.is_finite()
            && total
                > self.cutoff
                    + tol::REL * (self.cutoff.abs() + self.known.abs() + total.abs() + 1.0)
    }
}

impl Evaluator {
    /// When `seq` is robot `r`'s plan with actions inserted and nothing else changed (no
    /// action dropped or reordered, none inserted a transfer half): the first inserted
    /// position, with the walk's `old_pos` set to each new position's old one (`NONE` for the
    /// inserted).
    pub(super) fn inserted_only(
        &mut self,
        sched: &Schedule,
        r: RobotIdx,
        seq: &[Action],
    ) -> Option<usize> {
        let plan = &sched.plans[r].actions;
        if seq.len() <= plan.len() {
            return None;
        }
        let old_pos = &mut self.walk.old_pos;
        old_pos.clear();
        let mut o = 0;
        let mut first = None;
        for (i, a) in seq.iter().enumerate() {
            if o < plan.len() && a.id != 0 && a.id == plan[o].id {
                old_pos.push(o as u32);
                o += 1;
            } else if a.id == 0 && !a.kind.is_transfer() && i > 0 {
                old_pos.push(NONE);
                first.get_or_insert(i);
            } else {
                return None;
            }
        }
        (o == plan.len()).then_some(first?)
    }

    /// [`Evaluator::delta`] when robot `r`'s new sequence only inserts actions into its plan
    /// (positions from `first` on; see [`Evaluator::inserted_only`]; `slots` just started).
    /// With a finite `cutoff` ([`Evaluator::delta_below`]'s) it gives up as soon as the
    /// lateness added so far, which only grows, and r's distance reach it.
    pub(super) fn delays_only(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        seq: &[Action],
        first: usize,
        cutoff: f64,
    ) -> Option<Cost> {
        let plan_r = &sched.plans[r];
        let p = &sc.params;
        // r's distance and fixed cost, known before any timing: the lateness the walk adds
        // (which only grows) gets what is left of `cutoff`.
        let dist = (seq_dist_of(sc, r, seq) - plan_r.dist).priced(p.distance_cost);
        let fixed = (!plan_r.is_used() && seq.iter().any(|a| a.item.is_some()))
            .then_some(Cost(p.robot_fixed_cost));
        let rule = Insertion {
            sched,
            known: dist.0 + fixed.map_or(0.0, |c| c.0),
            cutoff,
            k_late: p.k_late,
            bounded_waits: self.max_handover_wait.is_some(),
        };
        // Slot 0: r's new sequence, stored times for the old actions.
        let walk = &mut self.walk;
        walk.clear();
        self.slots.add(r);
        walk.base.push(0);
        for &o in &walk.old_pos {
            walk.t.push(if o == NONE {
                f64::NEG_INFINITY
            } else {
                plan_r.times[o as usize].0
            });
        }
        walk.moved.resize(walk.t.len(), false);
        for i in first..seq.len() {
            if walk.old_pos[i] == NONE {
                walk.seed(0, i);
            }
        }
        let changed = [(r, seq)];
        let end = walk.run(sc, sched, &changed, &mut self.slots, &rule, usize::MAX);
        if end != WalkEnd::Settled {
            return None;
        }
        if let Some(limit) = self.max_handover_wait {
            self.check_waits(sc, sched, &changed, limit)?;
        }
        // Price what moved: lateness, and r's distance.
        let walk = &self.walk;
        let mut late = Time::ZERO;
        for (k, &x) in self.slots.robots.iter().enumerate() {
            let sq = seq_of(sched, &changed, x);
            let stored = &sched.plans[x].times;
            for (i, a) in sq.iter().enumerate() {
                let g = walk.base[k] + i;
                if !walk.moved[g] {
                    continue;
                }
                late += lateness(sc, a, Time(walk.t[g]));
                let o = if k == 0 { walk.old_pos[i] as usize } else { i };
                if k != 0 || walk.old_pos[i] != NONE {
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

    /// Waits at planned hand-overs that moved, from the final times (an arrival there may
    /// still have grown after the hand-over was first moved): none longer than both `limit`
    /// and what it was. `None` when one is.
    fn check_waits(
        &self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        limit: f64,
    ) -> Option<()> {
        let map = Metric::of(&*sc.map);
        let walk = &self.walk;
        for &(k, i, pk, j) in &walk.ties {
            let (k, i, pk, j) = (k as usize, i as usize, pk as usize, j as usize);
            let t = walk.t[walk.base[k] + i];
            for (k, i) in [(k, i), (pk, j)] {
                let y = self.slots.robots[k];
                let sq = seq_of(sched, changed, y);
                let t_prev = walk.t[walk.base[k] + i - 1];
                let arr = arrival(
                    sc.metric_with(y, map),
                    sc.robots[y].speed,
                    t_prev,
                    &sq[i - 1],
                    &sq[i],
                );
                let was = stored_wait(sc, sched, y, sq[i].id);
                if too_long(t, arr, limit.max(was)) {
                    return None;
                }
            }
        }
        Some(())
    }
}
