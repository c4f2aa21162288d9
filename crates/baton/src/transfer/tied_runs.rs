//! The joining robot's runs of late deliveries through ties ([`TiedRuns`]): how many late
//! deliveries a known delay of one of s's actions pushes back, used by the **TiedPush** bound
//! (`bounds::tied_push`, docs/transfer-bounds.md).

use super::holder::mate_of;
use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::moves::Evaluator;
use crate::schedule::{lateness, Schedule};
use crate::tol;

/// For each action `i` of the joining robot s, found when first asked for: how many late soft
/// deliveries a delay of that action's time pushes back one for one. Itself if late, then, as
/// far as each next action starts right when the one before it lets it (no wait), along the
/// robot's plan and across each hand-over to the partner's next action, the longest such run;
/// the plan of `avoid` (the robot giving the item up, whose dropped action changes its ties)
/// is never entered. A hand-over at a station (an edge, not a tie) is not followed.
///
/// In a candidate, every edge these runs follow is still there (the actions a candidate adds
/// to s keep the old edges' bounds by the triangle inequality, and nothing else of the robots
/// reached changes), and each action on a run starts right at its predecessor's time plus
/// the step between them: so when the candidate's time of action `i` is later than the
/// stored one by δ, so is every action on the run, whatever their stored times become.
#[derive(Clone, Debug, Default)]
pub(super) struct TiedRuns {
    s: RobotIdx,
    avoid: RobotIdx,
    /// Per robot, the offset of its plan's actions in `memo` (empty until first needed).
    off: Vec<usize>,
    /// Runs found, by action; entries of other epochs are stale.
    memo: Vec<(u32, u32)>,
    epoch: u32,
    /// The robots whose plans the runs found so far read: the bid depends on them.
    read: Vec<RobotIdx>,
}

impl TiedRuns {
    /// Records the plans the runs found so far read as the current bid's dependencies: their
    /// stored times decided which candidates were priced.
    pub(super) fn note_reads(&self, ev: &mut Evaluator) {
        for &x in &self.read {
            ev.note_read(x);
        }
    }

    /// Starts on the runs of robot `s`'s actions, never entering `avoid`'s plan.
    pub(super) fn begin(&mut self, s: RobotIdx, avoid: RobotIdx) {
        self.s = s;
        self.avoid = avoid;
        self.off.clear();
        self.read.clear();
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.memo.clear();
            self.epoch = 1;
        }
    }

    /// What a delay of s's action `i` by `delay` (when positive) costs at least, at `per_unit`
    /// per unit of time for each late delivery on its run (`bounds::tied_push`).
    #[inline]
    pub(super) fn penalty(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        i: usize,
        per_unit: f64,
        delay: f64,
    ) -> f64 {
        super::bounds::tied_push(per_unit, delay, || self.at(sc, sched, i))
    }

    /// The run from action `i` of s.
    fn at(&mut self, sc: &Scenario, sched: &Schedule, i: usize) -> f64 {
        let ps = &sched.plans[self.s];
        if !ps.linked {
            // No hand-over: the action, then its plan's own run from the next one
            // (`Plan::late_run` counts from an action that does not wait).
            let own = u32::from(lateness(sc, &ps.actions[i], ps.times[i]).0 > 0.0);
            let next = ps.late_run.get(i + 1).copied().unwrap_or(0);
            return f64::from(own + next);
        }
        if self.off.is_empty() {
            let mut n = 0;
            for p in &sched.plans {
                self.off.push(n);
                n += p.actions.len();
            }
            if self.memo.len() < n {
                self.memo.resize(n, (0, 0));
            }
        }
        f64::from(self.run(sc, sched, self.s, i))
    }

    fn run(&mut self, sc: &Scenario, sched: &Schedule, x: RobotIdx, i: usize) -> u32 {
        if x == self.avoid {
            return 0;
        }
        let g = self.off[x] + i;
        if self.memo[g].0 == self.epoch {
            return self.memo[g].1;
        }
        if !self.read.contains(&x) {
            self.read.push(x);
        }
        let map = Metric::of(&*sc.map);
        let plan = &sched.plans[x];
        let a = &plan.actions[i];
        // Whether the action after `j` on robot `y` starts right when `j` lets it.
        let tight = |y: RobotIdx, j: usize| {
            let p = &sched.plans[y];
            p.actions.get(j + 1).is_some_and(|b| {
                let at = p.times[j].0
                    + p.actions[j].dur.0
                    + sc.metric_with(y, map).leg(p.actions[j].loc, b.loc).0 / sc.robots[y].speed;
                p.times[j + 1].0 <= at + tol::slack(at)
            })
        };
        self.memo[g] = (self.epoch, 0); // (the plans have no cycles; a guard all the same)
        let mut best = 0;
        if tight(x, i) {
            best = self.run(sc, sched, x, i + 1);
        }
        if a.kind.is_transfer() && !sc.is_station(a.loc) {
            if let Some((p, j)) = mate_of(sched, a) {
                if p != self.avoid && tight(p, j) {
                    best = best.max(self.run(sc, sched, p, j + 1));
                }
            }
        }
        let v = u32::from(lateness(sc, a, plan.times[i]).0 > 0.0) + best;
        self.memo[g] = (self.epoch, v);
        v
    }
}
