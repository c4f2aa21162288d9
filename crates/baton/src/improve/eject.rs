//! Route elimination by an ejection pool, in the manner of Nagata & Kobayashi's route
//! minimisation for the PDPTW (our own code): one robot's items all go into a pool and the robot
//! is barred; items leave the pool one at a time, each by its cheapest feasible insertion into
//! the other robots or, when none fits, by taking the place of one item of some robot (an
//! *ejection*), the ejected item joining the pool. Which item to eject: the one ejected least
//! often so far in this attempt, whose removal lets the pooled item in cheapest — every item
//! that fits nowhere earns a penalty, so items that are hard to place stay in and the easy ones
//! move around them; an item that fits nowhere even by ejecting one waits at the bottom of the
//! pool. The attempt succeeds when the pool empties (the schedule has one robot fewer) and
//! fails after a stretch of steps that did not bring the pool below its smallest so far (or a
//! cap of a few stretches in all; [`StepLimit`]), or when every pooled item has failed since the
//! last placed.
//!
//! **Shake.** Every [`SHAKE_EVERY`] steps without a new smallest pool, a few planned items
//! related to the pooled item on top (Shaw: near in pickup, dropoff and window) are taken out
//! and put at the bottom of the pool, so the pooled items get the room they leave first and
//! the taken ones must find a place again (by insertion or ejection). Single ejections tend to
//! cycle through the same few items when the pool is down to its last ones; taking out a
//! related group changes the routes near the hard item more than one ejection can, a cheap
//! stand-in for Nagata & Kobayashi's multiple ejections and perturbation. The shake never
//! takes a robot's last item (the attempt may not empty a second robot: it only inserts into
//! robots in use).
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

/// The steps of a stretch, per item of the route an attempt empties, plus a floor: the attempt
/// gives up after a stretch of steps in a row that did not bring the pool below the smallest it
/// has been in this attempt. Kept small: a step prices about every planned item, so one attempt
/// on long routes costs many ordinary iterations, and the share of work
/// ([`super::EjectionShare`]) is only checked between iterations.
///
/// **Why progress, not a fixed count.** With a fixed count of one stretch, attempts on Li &
/// Lim's wide-window lr211 (3 routes of 8–23 items, 2 possible) kept ending with one to three
/// items left in the pool, still moving down: a new smallest pool is evidence the attempt is
/// getting somewhere, so it earns another stretch. An attempt that cannot succeed (one robot
/// fewer than the windows allow) reaches its smallest pool early and stops after one stretch,
/// as before.
const STEPS_PER_ITEM: usize = 10;
const MIN_STEPS: usize = 100;

/// The most stretches one attempt may use in all, progress or not: a hard cap on an attempt's
/// steps (the deadline aside), so its cost stays within a few times that of a stretch.
const MAX_STRETCHES: usize = 4;

/// Steps without a new smallest pool between two shakes (see the module documentation). Well
/// below a stretch (at least [`MIN_STEPS`]), so a stalled attempt is shaken a few times before
/// it gives up.
const SHAKE_EVERY: usize = 20;

/// The fewest and most planned items one shake takes out (drawn uniformly).
const SHAKE_ITEMS: (usize, usize) = (2, 5);

/// An attempt is a *near miss* when its smallest pool held at most this many items, or a third
/// of the route it tried to empty if that is more ([`near_miss`]).
const NEAR_MISS: usize = 2;

/// Whether an attempt on a route of `route` items whose pool got down to `smallest` came near
/// to emptying it: [`super::EjectionShare`] then backs off less after its failure. Absolute for
/// short routes (two items left of six is near), relative for long ones.
pub(super) fn near_miss(smallest: usize, route: usize) -> bool {
    smallest <= NEAR_MISS.max(route / 3)
}

/// When an attempt gives up on its steps: after a stretch ([`STEPS_PER_ITEM`]) without a new
/// smallest pool, or [`MAX_STRETCHES`] stretches in all.
#[derive(Clone, Copy, Debug)]
pub(super) struct StepLimit {
    stretch: usize,
    max: usize,
    /// The smallest pool so far, and the step that reached it.
    smallest: usize,
    reached: usize,
}

impl StepLimit {
    /// The limit of an attempt on a route of `items` items (the pool's size at step 0).
    pub(super) fn new(items: usize) -> Self {
        let stretch = MIN_STEPS + STEPS_PER_ITEM * items;
        StepLimit {
            stretch,
            max: MAX_STRETCHES * stretch,
            smallest: items,
            reached: 0,
        }
    }

    /// Notes the pool's size before step `steps` (counted from 0).
    pub(super) fn note(&mut self, pool: usize, steps: usize) {
        if pool < self.smallest {
            (self.smallest, self.reached) = (pool, steps);
        }
    }

    /// Steps since the smallest pool was reached.
    pub(super) fn idle(&self, steps: usize) -> usize {
        steps - self.reached
    }

    /// Whether the attempt is to give up before step `steps`.
    pub(super) fn spent(&self, steps: usize) -> bool {
        steps >= self.max || self.idle(steps) >= self.stretch
    }

    /// The smallest pool so far.
    pub(super) fn smallest(&self) -> usize {
        self.smallest
    }
}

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
    /// (checked before each step and each robot's ejections). With it, the smallest the pool
    /// got (for [`near_miss`]).
    pub(super) fn eject_route(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        lay: &Layout,
        r: RobotIdx,
    ) -> (Option<bool>, usize) {
        let mut pool: Vec<ItemIdx> = lay.routes[r].0.clone();
        if !remove_items(sc, cand, &pool, &mut self.stn) {
            return (Some(false), pool.len());
        }
        let mut limit = StepLimit::new(pool.len());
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
        let mut last_shake = None;
        let outcome = loop {
            limit.note(pool.len(), steps);
            let idle = limit.idle(steps);
            if idle > 0
                && idle.is_multiple_of(SHAKE_EVERY)
                && last_shake != Some(steps)
                && !pool.is_empty()
            {
                last_shake = Some(steps);
                if !self.shake(sc, cand, &mut pool, &movable) {
                    break Some(false);
                }
            }
            let Some(m) = pool.pop() else {
                break Some(true);
            };
            if limit.spent(steps) || stuck > pool.len() {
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
            let Some(ejection) = self.best_ejection(sc, cand, m, &movable, &penalty) else {
                break None;
            };
            let Some((to, out)) = ejection else {
                pool.insert(0, m);
                stuck += 1;
                continue;
            };
            if !self.swap_in(sc, cand, m, to, out) {
                break Some(false);
            }
            pool.push(out);
            stuck = 0;
        };
        cand.plans[r].active = was_active;
        self.stats.ejection_steps += steps as u64;
        (outcome, limit.smallest())
    }

    /// The ejection chosen for pooled item `m`: item `out` leaves robot `to`'s plan and `m`
    /// takes its cheapest place there. False when either step failed (the attempt then gives
    /// up; `cand` is thrown away).
    fn swap_in(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        m: ItemIdx,
        to: RobotIdx,
        out: ItemIdx,
    ) -> bool {
        if !remove_items(sc, cand, &[out], &mut self.stn) {
            return false;
        }
        let Some(ins) = best_insertion(sc, cand, to, m, &mut self.ev, &mut self.scratch) else {
            return false;
        };
        let mv = insertion_move(sc, cand, to, m, &ins);
        apply(sc, cand, &mv, &mut self.stn).is_ok()
    }

    /// Shake (see the module documentation): takes out a few planned movable items of active
    /// unlinked robots related to the pooled item on top, never a robot's last, and puts them
    /// at the bottom of the pool. False when their removal failed (the attempt then gives up).
    fn shake(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        pool: &mut Vec<ItemIdx>,
        movable: &[bool],
    ) -> bool {
        let Some(&seed) = pool.last() else {
            return true;
        };
        let mut owner: Vec<Option<RobotIdx>> = vec![None; sc.items.len()];
        let mut left = vec![0usize; cand.plans.len()];
        let mut candidates = Vec::new();
        for (r, plan) in cand.plans.iter().enumerate() {
            if !plan.active || plan.linked || !plan.is_used() {
                continue;
            }
            let retrieved = plan
                .actions
                .iter()
                .filter(|a| a.kind == ActionKind::Retrieve && !a.carried)
                .filter_map(|a| a.item)
                .filter(|&j| movable[j]);
            for j in retrieved {
                owner[j] = Some(r);
                left[r] += 1;
                candidates.push(j);
            }
        }
        let k = self.rng.gen_range(SHAKE_ITEMS.0..=SHAKE_ITEMS.1);
        let mut related = Vec::new();
        self.related(sc, &candidates, seed, k + 1, &mut related);
        let mut gone = Vec::new();
        for &j in related.iter().filter(|&&j| j != seed) {
            let Some(r) = owner[j] else { continue };
            if left[r] > 1 {
                left[r] -= 1;
                gone.push(j);
            }
        }
        if gone.is_empty() {
            return true;
        }
        if !remove_items(sc, cand, &gone, &mut self.stn) {
            return false;
        }
        for j in gone {
            pool.insert(0, j);
        }
        true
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_attempt_without_progress_gives_up_after_one_stretch() {
        let items = 8;
        let stretch = MIN_STEPS + STEPS_PER_ITEM * items;
        let mut limit = StepLimit::new(items);
        // The pool never drops below its first size.
        for steps in 0..stretch {
            limit.note(items, steps);
            assert!(!limit.spent(steps), "step {steps}");
        }
        limit.note(items, stretch);
        assert!(limit.spent(stretch));
        assert_eq!(limit.smallest(), items);
    }

    #[test]
    fn a_new_smallest_pool_earns_another_stretch() {
        let items = 8;
        let stretch = MIN_STEPS + STEPS_PER_ITEM * items;
        let mut limit = StepLimit::new(items);
        limit.note(3, 50);
        assert_eq!(limit.idle(60), 10);
        assert!(!limit.spent(50 + stretch - 1));
        assert!(limit.spent(50 + stretch));
        // A pool back up to a larger size is no progress.
        limit.note(5, 60);
        assert_eq!(limit.smallest(), 3);
        assert!(limit.spent(50 + stretch));
    }

    #[test]
    fn progress_or_not_an_attempt_stops_after_max_stretches() {
        let items = 8;
        let stretch = MIN_STEPS + STEPS_PER_ITEM * items;
        let mut limit = StepLimit::new(items);
        let mut steps = 0;
        // A pool shrinking by one just before each stretch runs out never idles a whole one.
        while !limit.spent(steps) {
            limit.note(items.saturating_sub(steps / (stretch - 1)), steps);
            steps += 1;
        }
        assert!(limit.smallest() > 0);
        assert_eq!(steps, MAX_STRETCHES * stretch);
        // A stalled attempt is shaken before it gives up.
        const { assert!(SHAKE_EVERY < MIN_STEPS) };
    }

    #[test]
    fn near_misses_are_a_few_items_or_a_third_of_the_route() {
        assert!(near_miss(0, 1));
        assert!(near_miss(2, 6));
        assert!(!near_miss(3, 6));
        assert!(near_miss(7, 21));
        assert!(!near_miss(8, 21));
        assert!(!near_miss(24, 25));
    }
}
