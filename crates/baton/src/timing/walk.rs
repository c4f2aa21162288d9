//! The delay walk: times pushed forward from some start nodes over times known to be lower
//! bounds, for a move that only adds constraints.
//!
//! Times are max-plus in their predecessors, so when a move only adds constraints (inserted
//! actions, which delay what follows them by the triangle inequality, and new ties) no time of
//! the result is earlier than the times it starts from. The walk then finds the result by
//! pushing delays forward: from each start node along its robot's sequence and across its
//! hand-overs, looking at a node again only when one before it (on its robot or its partner's)
//! got later, and stopping wherever waiting absorbs the delay. Every time the walk holds is a
//! lower bound of the result all along, and the lateness it adds only grows.
//!
//! A [`StopRule`] configures a walk: where a robot's starting times come from (its stored
//! times, or the floors of a dropped action), and when the lateness added so far is enough to
//! stop. [`DelayWalk::run`] is the walk; [`crate::delta`] runs it for moves that only insert
//! actions into one plan (stored times) and for transfer candidates priced from below (floors).

use super::{arrival, find_mate, seq_of, Slots};
use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::schedule::{bounds, lateness, Action, ActionKind, Schedule};
use crate::tol;
use crate::units::Time;

/// How a walk ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum WalkEnd {
    /// Every delay was pushed through: the walk's times are the result's.
    Settled,
    /// A hard bound is missed (no time of the result is earlier) or a hand-over half has no
    /// other half.
    Infeasible,
    /// The rule's [`StopRule::over`] says the lateness added is already enough.
    Over,
    /// The walk cannot tell: a robot's starting times are missing, or it ran past its limit.
    Unknown,
}

/// The configuration of one kind of walk.
pub(crate) trait StopRule {
    /// Whether a merged hand-over is also no earlier than its other half's starting time
    /// (floors can leave the two halves of a relay apart; stored times never do).
    const KEEP_MATE_LATER: bool;
    /// Robot `x`'s slot, its starting times entered into `walk` on first use; `None` when the
    /// rule has none for it.
    fn slot(&self, walk: &mut DelayWalk, slots: &mut Slots, x: RobotIdx) -> Option<usize>;
    /// Whether to record the merged hand-overs that moved (in [`DelayWalk::ties`]).
    fn record_ties(&self) -> bool;
    /// Whether lateness `added` so far (unpriced) is enough to stop.
    fn over(&self, added: f64) -> bool;
}

/// Scratch of the delay walk. Slot `k`'s times are `t[base[k]..]`, by position in its robot's
/// sequence; the changed robots' slots come first.
#[derive(Clone, Debug, Default)]
pub(crate) struct DelayWalk {
    /// Where each slot's times start in `t`.
    pub base: Vec<usize>,
    /// The times, flattened (−∞ for an inserted action not reached yet).
    pub t: Vec<f64>,
    /// For the changed robots' slots: each position's stored position (`NONE`: inserted).
    pub old_pos: Vec<u32>,
    /// Whether each time moved.
    pub moved: Vec<bool>,
    /// Merged hand-overs that moved, when the rule records them: (slot, position, the other
    /// half's slot, position).
    pub ties: Vec<(u32, u32, u32, u32)>,
    /// Nodes to look at again, (slot, position), in order.
    work: Vec<(u32, u32)>,
}

impl DelayWalk {
    /// Empties the times, slots' bases, work and ties (not `old_pos`, which the caller may
    /// have just filled).
    pub fn clear(&mut self) {
        self.base.clear();
        self.t.clear();
        self.moved.clear();
        self.ties.clear();
        self.work.clear();
    }

    /// Starts the walk at position `i` of slot `k`.
    #[inline]
    pub fn seed(&mut self, k: usize, i: usize) {
        self.work.push((k as u32, i as u32));
    }

    /// Robot `x`'s slot with its stored times, entered on first use.
    pub fn stored_slot(&mut self, slots: &mut Slots, sched: &Schedule, x: RobotIdx) -> usize {
        if let Some(k) = slots.get(x) {
            return k;
        }
        let k = slots.add(x);
        self.base.push(self.t.len());
        self.t.extend(sched.plans[x].times.iter().map(|t| t.0));
        self.moved.resize(self.t.len(), false);
        k
    }

    /// Pushes the delays from the seeded nodes through (see the module docs), looking at no
    /// more than `limit` nodes. Only times that move are checked against their hard bounds.
    pub fn run<R: StopRule>(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        slots: &mut Slots,
        rule: &R,
        limit: usize,
    ) -> WalkEnd {
        let map = Metric::of(&*sc.map);
        let mut added = 0.0;
        let mut w = 0;
        while w < self.work.len() {
            if w > limit {
                return WalkEnd::Unknown;
            }
            let (k, i) = self.work[w];
            w += 1;
            let (k, i) = (k as usize, i as usize);
            let x = slots.robots[k];
            let sq = seq_of(sched, changed, x);
            let a = &sq[i];
            let half = if a.kind.is_transfer() {
                let Some((y, j)) = find_mate(sched, changed, a) else {
                    return WalkEnd::Infeasible; // unpaired
                };
                let Some(pk) = rule.slot(self, slots, y) else {
                    return WalkEnd::Unknown;
                };
                Some((y, pk, j))
            } else {
                None
            };
            let (mut t, hi, merged) = earliest_at(
                sc,
                map,
                sched,
                &self.t,
                (x, sq, self.base[k], i),
                half.map(|(y, pk, j)| (y, seq_of(sched, changed, y), self.base[pk], j)),
            );
            let mate = half.filter(|_| merged);
            let g = self.base[k] + i;
            let old = self.t[g];
            if let (true, Some((_, pk, j))) = (R::KEEP_MATE_LATER, mate) {
                t = t.max(self.t[self.base[pk] + j]);
            }
            // (Leaving a rounding-sized delay out keeps every time a lower bound.)
            if old != f64::NEG_INFINITY && t <= old + tol::slack(old) {
                continue; // absorbed
            }
            // Times only grow as the walk goes, so a missed bound stays missed.
            if tol::past(t, hi.0) {
                return WalkEnd::Infeasible;
            }
            if let (true, Some((_, pk, j))) = (rule.record_ties(), mate) {
                self.ties.push((k as u32, i as u32, pk as u32, j as u32));
            }
            added += self.set(sc, a, g, t);
            if i + 1 < sq.len() {
                self.seed(k, i + 1);
            }
            if let Some((y, pk, j)) = mate {
                let psq = seq_of(sched, changed, y);
                added += self.set(sc, &psq[j], self.base[pk] + j, t);
                if j + 1 < psq.len() {
                    self.seed(pk, j + 1);
                }
            } else if let (Some((_, pk, j)), ActionKind::TransferSend) = (half, a.kind) {
                // At a station: the receive waits for the send.
                self.seed(pk, j);
            }
            if rule.over(added) {
                return WalkEnd::Over;
            }
        }
        WalkEnd::Settled
    }

    /// Moves node `g` (action `a`) to `t`: the lateness that adds (unpriced).
    #[inline(always)]
    fn set(&mut self, sc: &Scenario, a: &Action, g: usize, t: f64) -> f64 {
        let added = (lateness(sc, a, Time(t)) - lateness(sc, a, Time(self.t[g]))).0;
        self.t[g] = t;
        self.moved[g] = true;
        added
    }
}

/// One step of the walk (`map` is the scenario's, made once per walk; a zoned robot drives its
/// zone's): the earliest time
/// action `i` of robot `x`'s sequence `sq` (its times in `t` from `base` on) can take, from its
/// predecessor's time there and its window, and the latest its hard bound allows. `half` is a
/// hand-over's other half (robot, sequence, base, position). Away from a station the two are
/// merged (one time): its window and arrival count too, and the third value says so. At a
/// station only a receive waits, for its send to end.
#[inline(always)]
fn earliest_at(
    sc: &Scenario,
    map: Metric,
    sched: &Schedule,
    t: &[f64],
    (x, sq, base, i): (RobotIdx, &[Action], usize, usize),
    half: Option<(RobotIdx, &[Action], usize, usize)>,
) -> (f64, Time, bool) {
    // The arrival at action `i` of robot `y`'s sequence `sq` from its predecessor's time.
    let from = |y: RobotIdx, sq: &[Action], base: usize, i: usize| {
        arrival(
            sc.metric_with(y, map),
            sc.robots[y].speed,
            t[base + i - 1],
            &sq[i - 1],
            &sq[i],
        )
    };
    let a = &sq[i];
    let (lo, mut hi) = bounds(sc, x, a, sched.plans[x].start_time);
    let mut at = lo.0.max(from(x, sq, base, i));
    let mut merged = false;
    if let Some((y, psq, pbase, j)) = half {
        if !sc.is_station(a.loc) {
            let (plo, phi) = bounds(sc, y, &psq[j], sched.plans[y].start_time);
            at = at.max(plo.0).max(from(y, psq, pbase, j));
            hi = hi.min(phi);
            merged = true;
        } else if a.kind == ActionKind::TransferReceive {
            at = at.max(t[pbase + j] + psq[j].dur.0);
        }
    }
    (at, hi, merged)
}
