//! Pricing a candidate move without touching the schedule: the change in total cost if some
//! robots had new action sequences.
//!
//! Only what lies downstream of a change can move in time: the changed robots from their first
//! changed action on, and — through transfer ties — every partner from the tied action on, and so
//! on. [`Evaluator::delta`] finds that region (a suffix of each robot's plan), times it with the
//! timing kernel's forward pass (`crate::timing::graph`) from the stored times just before it,
//! and prices only what changed. A deadlock created by the candidate is a cycle through its new
//! tie, which lies in the region, so it is found here too. Two shortcuts price the common cases
//! without the region: two untied chains meeting at one new tie, and a move that only inserts
//! actions into one plan (the kernel's delay walk, `crate::timing::walk`, from the inserted
//! actions). [`Evaluator::delta_below`] gives up early on a move sure to cost more than a
//! cutoff. Scratch buffers are reused; nothing is allocated once warm.
//!
//! Start reading at [`Evaluator::delta_below`]. The files:
//! - this one: the [`Evaluator`], its read set, and the choice between the three ways to price;
//! - `region.rs`: the downstream region, closed under ties, timed and priced (the general way);
//! - `chains.rs`: two untied chains meeting at one new tie;
//! - `inserted.rs`: a move that only inserts actions into one plan (a delay walk);
//! - `floors.rs`: dropping one action ([`Evaluator::drop_gain`]), its [`Floors`], and pricing
//!   from below on them ([`Evaluator::exceeds_from_floors`], a delay walk too).

mod chains;
mod floors;
mod inserted;
mod region;

pub use floors::Floors;

use crate::model::{RobotIdx, Scenario};
use crate::schedule::{lateness, Action, Schedule};
use crate::timing::walk::DelayWalk;
use crate::timing::{arrival, Slots};
use crate::tol;
use crate::units::Cost;
use region::Region;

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
    /// The read set: robots whose plans the evaluations since [`Evaluator::begin_reads`]
    /// depended on.
    pub reads: Vec<RobotIdx>,
    /// The read set: whether each robot is in `reads`.
    read_mark: Vec<bool>,
    /// Price every move with the general walk of its whole region (see
    /// [`Evaluator::set_plain`]).
    plain: bool,
    /// The robots the current evaluation touched, and their slots (in the region or the walk).
    slots: Slots,
    /// Region scratch: the general way.
    region: Region,
    /// Walk scratch: the delay walks.
    walk: DelayWalk,
    /// Scratch for [`Evaluator::drop_gain`]'s sequence.
    dropped: Vec<Action>,
}

/// How long robot `t` waits at its action `j` (≥ 1) beyond its own arrival (for its partner, or
/// for a window): the most that action can move earlier when only its partner changes.
pub(crate) fn wait_at(sc: &Scenario, sched: &Schedule, t: RobotIdx, j: usize) -> f64 {
    let plan = &sched.plans[t];
    let (a, b) = (&plan.actions[j - 1], &plan.actions[j]);
    let own = arrival(sc.metric(t), sc.robots[t].speed, plan.times[j - 1].0, a, b);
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
    t - arr > max * (1.0 + tol::TIGHT) + tol::REL
}

/// Adds robot `x` to the read set `(reads, mark)`.
#[inline]
fn note(reads: &mut Vec<RobotIdx>, mark: &mut Vec<bool>, x: RobotIdx) {
    if x >= mark.len() {
        mark.resize(x + 1, false);
    }
    if !mark[x] {
        mark[x] = true;
        reads.push(x);
    }
}

/// Adds the lateness of `plan`'s actions `from..` (but `skip`), each capped at `cap`, to
/// `sum`, and counts the late ones.
fn capped_lateness(
    sc: &Scenario,
    plan: &crate::schedule::Plan,
    from: usize,
    cap: f64,
    skip: Option<usize>,
    sum: &mut (f64, u32),
) {
    for i in (from..plan.actions.len()).filter(|&i| Some(i) != skip) {
        let l = lateness(sc, &plan.actions[i], plan.times[i]).0;
        sum.0 += l.min(cap);
        sum.1 += u32::from(l > 0.0);
    }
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

    /// Releases the slots of the evaluation just made, adding their robots to the read set.
    fn release(&mut self) {
        let (reads, mark) = (&mut self.reads, &mut self.read_mark);
        self.slots.release(|x| note(reads, mark, x));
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
        note(&mut self.reads, &mut self.read_mark, x);
    }

    /// Priced lateness of everything downstream of action `from` of robot `r` (its later actions
    /// and, through transfer ties, its partners' later actions), each action's lateness capped at
    /// `cap` and action `skip` of `r` left out: the most a change that makes those actions
    /// earlier by at most `cap` can remove, and how many of those actions are late. Records the
    /// robots read.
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
        let mut sum = (0.0, 0);
        if !plan.actions[from.min(plan.actions.len())..]
            .iter()
            .any(|a| a.kind.is_transfer())
        {
            // Nothing downstream leaves r: its own later actions are the whole region.
            self.note_read(r);
            capped_lateness(sc, plan, from, cap, skip, &mut sum);
            return (sum.0 * sc.params.k_late, sum.1);
        }
        self.slots.start(sched.plans.len());
        let ok = self.region.close(&mut self.slots, sched, &[(r, from)], &[]);
        for (k, &x) in self.slots.robots.iter().enumerate() {
            let skip = skip.filter(|_| x == r);
            capped_lateness(sc, &sched.plans[x], self.region.aff[k], cap, skip, &mut sum);
        }
        self.release();
        if ok.is_none() {
            return (f64::INFINITY, u32::MAX);
        }
        (sum.0 * sc.params.k_late, sum.1)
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
    ///
    /// The cutoff is the **Cutoff** bound of docs/transfer-bounds.md. Guard:
    /// `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
    /// `Bound::Cutoff`).
    pub fn delta_below(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        cutoff: f64,
    ) -> Option<Cost> {
        self.evaluations += 1;
        if !self.plain {
            if let Some(fast) = chains::chains_delta(sc, sched, changed, self.max_handover_wait) {
                for &(r, _) in changed {
                    self.note_read(r);
                }
                return fast;
            }
            if let [(r, seq)] = *changed {
                if let Some(first) = self.inserted_only(sched, r, seq) {
                    self.slots.start(sched.plans.len());
                    let out = self.delays_only(sc, sched, r, seq, first, cutoff);
                    self.release();
                    return out;
                }
            }
        }
        self.slots.start(sched.plans.len());
        let out = self.price_region(sc, sched, changed, cutoff);
        self.release();
        out
    }
}
