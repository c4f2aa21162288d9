//! The timing kernel: how the planner turns action sequences into times.
//!
//! Every timing in the planner rests on one rule: an action starts at the latest of its window's
//! opening, its arrival from the action before it on its robot, and — for a hand-over — its other
//! half (the two halves are one moment away from a station; at a station the receive waits for
//! the send to end). Two ways to apply it live here:
//!
//! - [`graph::SlotGraph`]: the whole network of some robots' sequences (one *slot* per robot,
//!   a node per action, merged hand-over nodes, station edges), timed by one forward pass in
//!   topological order, which also finds deadlocks. [`crate::stn::Stn::solve`] times whole
//!   plans with it; [`crate::delta`]'s region evaluation times a candidate's downstream suffixes.
//! - [`walk::DelayWalk`]: a worklist that pushes delays forward from some start nodes over known
//!   times, stopping where waiting absorbs them, for moves that only add constraints. A
//!   [`walk::StopRule`] says where its times come from and when it may stop early.
//!
//! Start reading at [`graph::SlotGraph::forward`], then [`walk::DelayWalk::run`]. The
//! candidate's view of the schedule (which sequence a robot has, where a hand-over's other half
//! is) is in this file.

pub(crate) mod graph;
pub(crate) mod walk;

use crate::map::Metric;
use crate::model::RobotIdx;
use crate::schedule::{Action, Schedule};

/// "No node" / "no slot" in the kernel's `u32` index arrays.
pub(crate) const NONE: u32 = u32::MAX;

/// When a robot driving at `speed` that starts action `prev` at `t` arrives at `next`: `t`,
/// plus `prev`'s duration, plus the drive (summed in that order everywhere).
#[inline(always)]
pub(crate) fn arrival(map: Metric<'_>, speed: f64, t: f64, prev: &Action, next: &Action) -> f64 {
    t + prev.dur.0 + map.leg(prev.loc, next.loc).0 / speed
}

/// Robot `x`'s sequence in a candidate: its new one when `changed` has it, else its plan's.
#[inline]
pub(crate) fn seq_of<'a>(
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
pub(crate) fn find_mate(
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

/// The first position where `seq` differs from `plan` (at least 1: a Start never changes).
/// Before it, actions and — being upstream of every change — times are the stored ones.
pub(crate) fn first_changed(plan: &[Action], seq: &[Action]) -> usize {
    let mut f = 0;
    while f < seq.len() && f < plan.len() && seq[f].id == plan[f].id && seq[f].id != 0 {
        f += 1;
    }
    f.max(1)
}

/// Which robots a computation has given a slot, and which slot: `robots[k]` is slot `k`'s
/// robot. Slots are handed out in order of first use and released together.
#[derive(Clone, Debug, Default)]
pub(crate) struct Slots {
    /// Slot of each robot of the schedule (`NONE`: none).
    of: Vec<u32>,
    /// Robot of each slot.
    pub robots: Vec<RobotIdx>,
}

impl Slots {
    /// Makes room for a schedule of `n` robots and forgets every slot (without releasing:
    /// call after [`Slots::release`]).
    #[inline]
    pub fn start(&mut self, n: usize) {
        if self.of.len() < n {
            self.of.resize(n, NONE);
        }
        self.robots.clear();
    }

    /// Robot `x`'s slot, if it has one.
    #[inline]
    pub fn get(&self, x: RobotIdx) -> Option<usize> {
        let k = self.of[x];
        (k != NONE).then_some(k as usize)
    }

    /// Gives robot `x` (which has none) the next slot.
    #[inline]
    pub fn add(&mut self, x: RobotIdx) -> usize {
        let k = self.robots.len();
        self.of[x] = k as u32;
        self.robots.push(x);
        k
    }

    /// Releases every slot, calling `each` with its robot.
    #[inline]
    pub fn release(&mut self, mut each: impl FnMut(RobotIdx)) {
        for &x in &self.robots {
            self.of[x] = NONE;
            each(x);
        }
    }
}
