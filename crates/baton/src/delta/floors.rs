//! Dropping one action, and pricing from below the moves that drop it.
//!
//! [`Evaluator::drop_gain`] times the schedule with one action dropped and nothing else
//! changed (the region way, [`super::region`]) and can keep those times as [`Floors`].
//! [`Evaluator::exceeds_from_floors`] then prices a move that drops the same action and
//! otherwise only inserts actions from below, with a delay walk ([`crate::timing::walk`]) over
//! the floors: the floors' rule ([`OnFloors`]) gives each robot's starting times and stops the
//! walk once the lateness added is sure to reach the cutoff.

use super::region::FreeHalf;
use super::Evaluator;
use crate::model::{RobotIdx, Scenario};
use crate::schedule::{lateness, Action, Schedule};
use crate::timing::walk::{DelayWalk, StopRule, WalkEnd};
use crate::timing::{find_mate, seq_of, Slots, NONE};
use crate::tol;
use crate::units::Time;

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
    /// The robots of the region, with where their floors are.
    robots: Vec<FloorRun>,
    /// The floors (r's dropped position holds a NaN, never read).
    t: Vec<f64>,
    /// Σ over the region of stored lateness less lateness at the floors, the dropped action's
    /// stored lateness included (unpriced): what a move loses at most, all in all, by getting
    /// actions earlier.
    gain: f64,
}

/// Where one robot's floors are: before `start` its stored times are its floors, from `start`
/// on they are `Floors::t` from `base` on.
#[derive(Clone, Copy, Debug)]
struct FloorRun {
    robot: RobotIdx,
    /// Its first stored position with a floor.
    start: u32,
    /// Where its floors start in `Floors::t`.
    base: u32,
}

impl Floors {
    /// Robot `x`'s floors by stored position: its stored times before `start`, then `t` from
    /// `base` on (`start` past its plan when it has none here).
    fn of(&self, x: RobotIdx) -> (usize, usize) {
        self.robots
            .iter()
            .find(|e| e.robot == x)
            .map_or((usize::MAX, 0), |e| (e.start as usize, e.base as usize))
    }
}

/// The walk of a move on the floors: each robot starts at its floors, inserted actions at −∞;
/// stop once the move's known terms and the lateness it adds, less all the floors gain, reach
/// the cutoff.
struct OnFloors<'a> {
    sched: &'a Schedule,
    floors: &'a Floors,
    changed: &'a [(RobotIdx, &'a [Action])],
    /// The known terms less the floors' gain, priced.
    base: f64,
    /// The cutoff, and the rounding slack under it.
    cutoff: f64,
    shade: f64,
    k_late: f64,
}

impl StopRule for OnFloors<'_> {
    // A relay's half the floors left untied can be later there than this one.
    const KEEP_MATE_LATER: bool = true;

    #[inline]
    fn slot(&self, walk: &mut DelayWalk, slots: &mut Slots, x: RobotIdx) -> Option<usize> {
        floor_slot(walk, slots, self.sched, self.changed, self.floors, x)
    }

    #[inline]
    fn record_ties(&self) -> bool {
        false
    }

    #[inline]
    fn over(&self, added: f64) -> bool {
        self.base + self.k_late * added > self.cutoff + self.shade
    }
}

/// The slot of robot `x` in the walk on `floors`, its floors copied in on first use, with each
/// position's stored position in `old_pos` for a changed robot (`NONE` for an inserted action).
/// `None` when `x`'s sequence is not its plan with actions inserted (and, for the floors'
/// robot, the dropped action left out).
fn floor_slot(
    walk: &mut DelayWalk,
    slots: &mut Slots,
    sched: &Schedule,
    changed: &[(RobotIdx, &[Action])],
    floors: &Floors,
    x: RobotIdx,
) -> Option<usize> {
    if let Some(k) = slots.get(x) {
        return Some(k);
    }
    let k = slots.add(x);
    walk.base.push(walk.t.len());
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
        walk.t.extend((0..plan.actions.len()).map(floor));
        walk.moved.resize(walk.t.len(), false);
        return (x != floors.r).then_some(k);
    };
    let acts = &plan.actions;
    let mut o = 0;
    for a in seq {
        if x == floors.r && o == floors.dropped {
            o += 1;
        }
        if o < acts.len() && a.id != 0 && a.id == acts[o].id {
            walk.old_pos.push(o as u32);
            walk.t.push(floor(o));
            o += 1;
        } else {
            walk.old_pos.push(NONE);
            walk.t.push(f64::NEG_INFINITY);
        }
    }
    walk.moved.resize(walk.t.len(), false);
    if x == floors.r && o == floors.dropped {
        o += 1;
    }
    (o == acts.len() && (x != floors.r || floors.dropped < acts.len())).then_some(k)
}

impl Evaluator {
    /// What robot `r` dropping its action at `pos` (a Retrieve or a Deliver, or a transfer
    /// half, whose other half is then tied to nothing), and nothing else, would give: the
    /// priced lateness every action but r's action at `skip` (a stored position after `pos`)
    /// would lose, and that action's priced lateness then (0 without `skip`).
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
            let (robot, pos) = find_mate(sched, &[], a)?;
            self.region.free = Some(FreeHalf {
                link: a.link,
                robot,
                pos,
            });
        }
        let mut seq = std::mem::take(&mut self.dropped);
        seq.clear();
        seq.extend_from_slice(&plan.actions[..pos]);
        seq.extend_from_slice(&plan.actions[pos + 1..]);
        self.slots.start(sched.plans.len());
        // Waits at planned hand-overs grow when robots get there sooner: no bound here.
        let limit = self.max_handover_wait.take();
        let changed = [(r, seq.as_slice())];
        let out = self
            .time_region(sc, sched, &changed, f64::INFINITY)
            .map(|()| self.dropped_lateness(sc, sched, r, skip, &changed));
        self.region.free = None;
        if let (Some(_), Some(f)) = (out, floors) {
            self.keep_floors(sc, sched, r, pos, &changed, f);
        }
        self.max_handover_wait = limit;
        self.release();
        self.dropped = seq;
        out
    }

    /// [`Evaluator::drop_gain`]'s two sums from the region just timed.
    fn dropped_lateness(
        &self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        skip: Option<usize>,
        changed: &[(RobotIdx, &[Action])],
    ) -> (f64, f64) {
        let graph = &self.region.graph;
        let (mut gain, mut m_after) = (Time::ZERO, Time::ZERO);
        for (k, &x) in self.slots.robots.iter().enumerate() {
            let plan = &sched.plans[x];
            let new = seq_of(sched, changed, x);
            let aff = self.region.aff[k];
            // In r's new sequence, stored position `j > pos` is at `j - 1`.
            let skip_new = skip.filter(|_| x == r).map(|j| j - 1);
            let skip_old = skip.filter(|_| x == r);
            for (i, a) in new.iter().enumerate().skip(aff) {
                let l = lateness(sc, a, Time(graph.t[graph.off[k] + i - aff]));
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
        let graph = &self.region.graph;
        let mut gain = 0.0;
        for (k, &x) in self.slots.robots.iter().enumerate() {
            let plan = &sched.plans[x];
            let new = seq_of(sched, changed, x);
            let aff = self.region.aff[k];
            f.robots.push(FloorRun {
                robot: x,
                start: aff as u32,
                base: f.t.len() as u32,
            });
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
                let d = graph.t[graph.off[k] + i - aff];
                gain -= lateness(sc, &new[i], Time(d)).0;
                f.t.push(d);
            }
        }
        f.gain = gain;
    }

    /// Whether a move that drops the action `floors` dropped and otherwise only inserts
    /// actions (a transfer taking it over) surely costs at least `cutoff`, or is infeasible:
    /// priced from below without timing its region. No time of the move is earlier than the
    /// floors (see [`Floors`]), so its times are found by pushing delays forward from the
    /// inserted actions over the floors, and every time the walk holds meanwhile is a lower
    /// bound. The lateness the move adds over the floors, less all the floors gain, bounds its
    /// lateness change from below; the walk stops as soon as that and `fixed` (the move's
    /// distance, transfer and fixed-cost terms, priced, which the caller knows) reach `cutoff`
    /// (or a hard bound is missed). `false` when it cannot tell (the move is not of that shape,
    /// or the walk runs long, as around a deadlock, which the exact pricing then finds).
    /// Records the robots read.
    ///
    /// This is the **Floors** bound of docs/transfer-bounds.md. Guard:
    /// `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
    /// `Bound::Floors`).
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
        self.slots.start(sched.plans.len());
        self.walk.clear();
        self.walk.old_pos.clear();
        let k_late = sc.params.k_late;
        // Shaded so rounding never refuses a move the exact pricing would keep.
        let base = fixed - k_late * floors.gain;
        let rule = OnFloors {
            sched,
            floors,
            changed,
            base,
            cutoff,
            shade: tol::REL * (cutoff.abs() + base.abs() + k_late * floors.gain.abs() + 1.0),
            k_late,
        };
        let out = self.walk_on_floors(sc, sched, &rule) == Some(true);
        self.release();
        // A candidate priced here is not priced again.
        self.evaluations += u64::from(out);
        out
    }

    /// The walk of [`Evaluator::exceeds_from_floors`]: `Some(true)` when the move surely costs
    /// at least the cutoff or is infeasible, `None` when it cannot tell.
    fn walk_on_floors(&mut self, sc: &Scenario, sched: &Schedule, rule: &OnFloors) -> Option<bool> {
        let walk = &mut self.walk;
        let mut nodes = 0;
        for &(x, _) in rule.changed {
            let k = rule.slot(walk, &mut self.slots, x)?;
            let b = walk.base[k];
            for i in 0..walk.t.len() - b {
                if walk.old_pos[b + i] == NONE {
                    if i == 0 {
                        return None;
                    }
                    walk.seed(k, i);
                }
            }
            nodes += walk.t.len() - b;
        }
        let limit = 16 * nodes + 64;
        match walk.run(sc, sched, rule.changed, &mut self.slots, rule, limit) {
            WalkEnd::Infeasible | WalkEnd::Over => Some(true),
            WalkEnd::Settled => Some(false),
            WalkEnd::Unknown => None,
        }
    }
}
