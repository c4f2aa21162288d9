//! Route elimination by an ejection pool, in the manner of Nagata & Kobayashi's route
//! minimisation for the PDPTW (our own code): one robot's items all go into a pool and the robot
//! is barred; items leave the pool one at a time, each by its cheapest feasible insertion into
//! the other robots or, when none fits, by taking the place of one item of some robot (an
//! *ejection*), the ejected item joining the pool. Which item to eject: the one ejected least
//! often so far in this attempt, whose removal lets the pooled item in cheapest — every item
//! that fits nowhere earns a penalty, so items that are hard to place stay in and the easy ones
//! move around them; an item that fits nowhere even by ejecting one waits at the bottom of the
//! pool. The attempt succeeds when the pool empties (the schedule has one robot fewer) and
//! fails after a number of steps, or when every pooled item has failed since the last placed.
//!
//! **Cost of a step.** A plain insertion prices every robot once; an ejection prices each
//! movable item of each robot once (the robot's plan without it, then the pooled item's best
//! insertion): O(items × route length²), linear in the fleet at a given route length.
//!
//! Only robots whose plans have no transfer actions take part in ejections (an item then lives
//! on one robot alone, and its removal changes only that robot's plan), and only movable items
//! are ejected.

use super::ruin::Layout;
use super::Improver;
use crate::insert::{best_insertion, insertion_move, Insertion};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, remove_items};
use crate::schedule::{ActionKind, Schedule};
use crate::stn::refresh;
use rand::seq::SliceRandom;
use rand::Rng;

/// The most pool steps of one attempt per item of the route it empties, plus a floor. Kept
/// small: a step prices about every planned item, so one attempt on long routes costs many
/// ordinary iterations, and the share of work ([`super::EjectionShare`]) is only checked
/// between iterations.
const STEPS_PER_ITEM: usize = 10;
const MIN_STEPS: usize = 100;

/// Relative noise on an ejection's delta when two candidates of equal penalty are compared.
const NOISE: f64 = 0.2;

impl Improver {
    /// Picks a robot to empty: among the used robots whose plans hold nothing fixed and no
    /// transfer, sorted by how many items they serve, a random one biased toward the smallest.
    pub(super) fn route_to_eject(&mut self, cand: &Schedule, lay: &Layout) -> Option<RobotIdx> {
        let mut by_size: Vec<RobotIdx> = (0..cand.plans.len())
            .filter(|&r| !lay.routes[r].0.is_empty() && !lay.routes[r].1 && !cand.plans[r].linked)
            .collect();
        if by_size.len() < 2 {
            return None;
        }
        by_size.sort_by_key(|&r| (lay.routes[r].0.len(), r));
        let y: f64 = self.rng.gen();
        let idx = ((y * y * y * by_size.len() as f64) as usize).min(by_size.len() - 1);
        Some(by_size[idx])
    }

    /// One attempt to empty robot `r` of `cand` through the ejection pool (see the module
    /// documentation). True when every item of its route found a place elsewhere, false when
    /// the attempt gave up (`cand` is then to be thrown away), `None` when the deadline passed
    /// (checked before each step and each robot's ejections).
    pub(super) fn eject_route(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        lay: &Layout,
        r: RobotIdx,
    ) -> Option<bool> {
        let mut pool: Vec<ItemIdx> = lay.routes[r].0.clone();
        if !remove_items(sc, cand, &pool, &mut self.stn) {
            return Some(false);
        }
        let max_steps = MIN_STEPS + STEPS_PER_ITEM * pool.len();
        let mut movable = vec![false; sc.items.len()];
        for &m in &lay.movable {
            movable[m] = true;
        }
        let mut penalty = vec![0u32; sc.items.len()];
        pool.shuffle(&mut self.rng);
        let was_active = cand.plans[r].active;
        cand.plans[r].active = false;
        let mut steps = 0;
        // Items that fit nowhere, even by an ejection, since the last one placed: they wait at
        // the bottom of the pool, and the attempt gives up once every pooled item has.
        let mut stuck = 0;
        let outcome = loop {
            let Some(m) = pool.pop() else {
                break Some(true);
            };
            if steps >= max_steps || stuck > pool.len() {
                break Some(false);
            }
            if self.deadline.passed() {
                break None;
            }
            steps += 1;
            if let Some((to, ins)) = self.cheapest_insertion(sc, cand, m) {
                let mv = insertion_move(sc, cand, to, m, &ins);
                if apply(sc, cand, &mv, &mut self.stn).is_err() {
                    break Some(false);
                }
                stuck = 0;
                continue;
            }
            penalty[m] += 1;
            let Some((to, out)) = self.best_ejection(sc, cand, m, &movable, &penalty)? else {
                pool.insert(0, m);
                stuck += 1;
                continue;
            };
            if !remove_items(sc, cand, &[out], &mut self.stn) {
                break Some(false);
            }
            let Some(ins) = best_insertion(sc, cand, to, m, &mut self.ev, &mut self.scratch) else {
                break Some(false);
            };
            let mv = insertion_move(sc, cand, to, m, &ins);
            if apply(sc, cand, &mv, &mut self.stn).is_err() {
                break Some(false);
            }
            pool.push(out);
            stuck = 0;
        };
        cand.plans[r].active = was_active;
        self.stats.ejection_steps += steps as u64;
        outcome
    }

    /// The cheapest feasible insertion of `m` into an active robot already in use (the first on
    /// ties): the attempt never starts a robot, or emptying one would save nothing.
    fn cheapest_insertion(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        m: ItemIdx,
    ) -> Option<(RobotIdx, Insertion)> {
        let mut best: Option<(RobotIdx, Insertion)> = None;
        for r in 0..sched.plans.len() {
            if !sched.plans[r].active || !sched.plans[r].is_used() {
                continue;
            }
            if let Some(ins) = best_insertion(sc, sched, r, m, &mut self.ev, &mut self.scratch) {
                if best.is_none_or(|(_, b)| ins.delta < b.delta) {
                    best = Some((r, ins));
                }
            }
        }
        best
    }

    /// The best single ejection for `m`: over every active unlinked robot and each movable item
    /// `j` it retrieves, `m`'s best insertion into the plan without `j`; the least penalised `j`
    /// first, then the cheapest insertion (with a little noise). `Ok(None)` when no ejection
    /// lets `m` in; `None` when the deadline passed. `sched` is unchanged on return.
    fn best_ejection(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        m: ItemIdx,
        movable: &[bool],
        penalty: &[u32],
    ) -> Option<Option<(RobotIdx, ItemIdx)>> {
        let mut best: Option<(u32, f64, RobotIdx, ItemIdx)> = None;
        for r in 0..sched.plans.len() {
            let plan = &sched.plans[r];
            if !plan.active || plan.linked || !plan.is_used() {
                continue;
            }
            if sc.items[m].size > sc.robots[r].capacity
                || !sc.may_visit(r, Some(sc.items[m].pickup))
                || !sc.may_visit(r, Some(sc.items[m].dropoff))
            {
                continue;
            }
            if self.deadline.passed() {
                return None;
            }
            let items: Vec<ItemIdx> = plan
                .actions
                .iter()
                .filter(|a| a.kind == ActionKind::Retrieve && !a.carried)
                .filter_map(|a| a.item)
                .filter(|&j| movable[j])
                .collect();
            let saved = plan.clone();
            for j in items {
                if best.is_some_and(|b| penalty[j] > b.0) {
                    continue;
                }
                let plan = &mut sched.plans[r];
                plan.actions.retain(|a| a.item != Some(j));
                plan.dirty = true;
                let timed = refresh(sc, sched, &[r], &mut self.stn).is_ok();
                let ins = timed
                    .then(|| best_insertion(sc, sched, r, m, &mut self.ev, &mut self.scratch))
                    .flatten();
                sched.plans[r] = saved.clone();
                let Some(ins) = ins else { continue };
                let f = 1.0 + NOISE * self.rng.gen::<f64>();
                let key = (penalty[j], ins.delta.0 * f);
                if best.is_none_or(|b| key.0 < b.0 || (key.0 == b.0 && key.1 < b.1)) {
                    best = Some((key.0, key.1, r, j));
                }
            }
        }
        Some(best.map(|b| (b.2, b.3)))
    }
}
