//! The common case of [`Evaluator::delta`](super::Evaluator::delta), without the general
//! machinery: one or two robots whose plans have no transfer at or after their first changed
//! action (they may have ties before it), and whose new sequences share at most one new
//! transfer pair. Nothing then leaves the two changed suffixes, so each chain is timed from its
//! first changed action (stored times before it hold) and the two meet at the tie.
//! [`chains_delta`] is the entry; [`Chain`] times one robot's suffix.

use super::too_long;
use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::moves::{seq_dist_of, NEW_LINK};
use crate::schedule::{bounds, lateness, Action, ActionKind, Schedule};
use crate::timing::{arrival, first_changed};
use crate::tol;
use crate::units::{Cost, Time};

/// No tie on this chain.
const NO_TIE: usize = usize::MAX;

/// The total cost change of `changed` when the case applies (see the module docs): `None` when
/// it does not; `Some(None)` when the candidate is infeasible.
pub(super) fn chains_delta(
    sc: &Scenario,
    sched: &Schedule,
    changed: &[(RobotIdx, &[Action])],
    max_wait: Option<f64>,
) -> Option<Option<Cost>> {
    let (first, tie) = chain_starts(sched, changed)?;
    let mut chains = [Chain::default(), Chain::default()];
    for (k, &(r, seq)) in changed.iter().enumerate() {
        let plan = &sched.plans[r];
        let f = first[k];
        let c = &mut chains[k];
        c.next = f;
        c.t_prev = plan.times[f - 1].0;
        for (a, &t) in seq[..f].iter().zip(&plan.times) {
            c.late += lateness(sc, a, t);
        }
        let stop = if tie[k] == NO_TIE { seq.len() } else { tie[k] };
        if !c.run(sc, sched, r, seq, stop) {
            return Some(None);
        }
    }
    if tie[0] != NO_TIE {
        let Some(t) = meet(sc, sched, changed, &chains, tie, max_wait) else {
            return Some(None);
        };
        for (k, &(r, seq)) in changed.iter().enumerate() {
            let c = &mut chains[k];
            c.t_prev = t[k];
            c.next = tie[k] + 1;
            if !c.run(sc, sched, r, seq, seq.len()) {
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
        let cost = seq_dist_of(sc, r, seq).priced(p.distance_cost)
            + chains[k].late.priced(p.k_late)
            + Cost(p.transfer_cost * sends)
            + Cost(if used { p.robot_fixed_cost } else { 0.0 });
        delta += cost - plan.cost;
    }
    Some(Some(delta))
}

/// Each chain's first changed position, and the position of its half of the one new tie
/// ([`NO_TIE`] without one); `None` when the case does not apply.
fn chain_starts(
    sched: &Schedule,
    changed: &[(RobotIdx, &[Action])],
) -> Option<([usize; 2], [usize; 2])> {
    if changed.is_empty() || changed.len() > 2 {
        return None;
    }
    let mut first = [0usize; 2];
    for (k, &(r, seq)) in changed.iter().enumerate() {
        let plan = &sched.plans[r].actions;
        let f = first_changed(plan, seq);
        // An existing tie after the change (kept, moved or dropped) reaches other robots.
        if plan[f.min(plan.len())..]
            .iter()
            .any(|a| a.kind.is_transfer())
        {
            return None;
        }
        first[k] = f;
    }
    let mut tie = [NO_TIE; 2];
    for (k, (_, seq)) in changed.iter().enumerate() {
        for (i, a) in seq.iter().enumerate().skip(first[k]) {
            if a.kind.is_transfer() {
                if a.link != NEW_LINK || tie[k] != NO_TIE || changed.len() != 2 {
                    return None;
                }
                tie[k] = i;
            }
        }
    }
    if changed.len() == 2 && (tie[0] == NO_TIE) != (tie[1] == NO_TIE) {
        return None;
    }
    Some((first, tie))
}

/// The times of the two halves of the new tie, both chains timed up to it; `None` when one
/// misses its hard bound or waits too long.
fn meet(
    sc: &Scenario,
    sched: &Schedule,
    changed: &[(RobotIdx, &[Action])],
    chains: &[Chain; 2],
    tie: [usize; 2],
    max_wait: Option<f64>,
) -> Option<[f64; 2]> {
    let map = Metric::of(&*sc.map);
    let (r0, s0) = changed[0];
    let (r1, s1) = changed[1];
    let a0 = chains[0].arrival(map, sc, r0, s0);
    let a1 = chains[1].arrival(map, sc, r1, s1);
    let (lo, hi) = bounds(sc, r0, &s0[tie[0]], sched.plans[r0].start_time);
    let mut t = [a0.max(a1).max(lo.0); 2];
    let station = sc.is_station(s0[tie[0]].loc);
    if station {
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
    if t.iter().any(|&x| tol::past(x, hi.0)) {
        return None;
    }
    if let Some(w) = max_wait {
        if !station && (too_long(t[0], a0, w) || too_long(t[1], a1, w)) {
            return None;
        }
    }
    Some(t)
}

/// A forward walk along one candidate chain.
#[derive(Default)]
struct Chain {
    /// Next position to time.
    next: usize,
    /// Time of the action before `next`.
    t_prev: f64,
    /// Lateness so far.
    late: Time,
}

impl Chain {
    /// Arrival time at action `next` from the one before.
    #[inline]
    fn arrival(&self, map: Metric<'_>, sc: &Scenario, r: RobotIdx, seq: &[Action]) -> f64 {
        let (prev, next) = (&seq[self.next - 1], &seq[self.next]);
        arrival(
            sc.metric_with(r, map),
            sc.robots[r].speed,
            self.t_prev,
            prev,
            next,
        )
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
            if tol::past(t, hi.0) {
                return false;
            }
            self.late += lateness(sc, a, Time(t));
            self.t_prev = t;
            self.next += 1;
        }
        true
    }
}
