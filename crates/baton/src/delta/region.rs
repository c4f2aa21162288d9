//! The general way to price a move: time its whole downstream region.
//!
//! [`Region::close`] finds the region — from each changed robot's first changed action on,
//! and through every transfer tie met there, the partner from the tied action on, until no tie
//! leads out. [`Evaluator::time_region`] fills a [`SlotGraph`] with one slot per robot of the
//! region (its suffix, the arrival at its first node from the stored time before it) and times
//! it with the kernel's forward pass, checking hard bounds, hand-over waits and the budget as
//! each node is timed. [`Evaluator::price_region`] prices what changed.

use super::{stored_wait, too_long, Evaluator};
use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::moves::{seq_dist_of, NEW_LINK};
use crate::schedule::{bounds, due, lateness, Action, ActionKind, Schedule};
use crate::timing::graph::{Departure, SlotGraph};
use crate::timing::{arrival, find_mate, first_changed, seq_of, Slots, NONE};
use crate::tol;
use crate::units::{Cost, Time};

/// A transfer half met while closing a region, and where its other half is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Found {
    /// The half's slot and position.
    slot: u32,
    pos: u32,
    /// Its other half's robot and position.
    mate_robot: u32,
    mate_pos: u32,
}

/// A transfer half a dropped action leaves tied to nothing ([`Evaluator::drop_gain`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct FreeHalf {
    /// The link its other half no longer pairs on.
    pub link: u64,
    /// Its robot and position, where the region starts too.
    pub robot: RobotIdx,
    pub pos: usize,
}

/// Scratch space of the region: per slot its first affected position, the graph of its
/// suffixes and what the checks need per node.
#[derive(Clone, Debug, Default)]
pub(super) struct Region {
    /// Per slot: the first position of the region.
    pub aff: Vec<usize>,
    /// Per slot: where closing the region has scanned it from (down to `aff` when done).
    scanned: Vec<usize>,
    /// The transfer halves met while closing the region.
    found: Vec<Found>,
    /// The region's nodes: slot `k`'s node `off[k] + i - aff[k]` is its robot's position `i`.
    pub graph: SlotGraph,
    /// Whether each node is a half of the hand-over the candidate creates.
    fresh: Vec<bool>,
    /// For a half of a hand-over already planned: how long its robot waits there now (with
    /// `max_handover_wait` only; a candidate may not make a wait longer than both).
    old_wait: Vec<f64>,
    /// For each node: when its lateness starts (a soft Deliver's `latest`; ∞ for others).
    due: Vec<f64>,
    /// Set by [`Evaluator::drop_gain`] for a transfer half's drop.
    pub free: Option<FreeHalf>,
}

impl Region {
    /// Empties the graph and the per-node checks for the region of `robots` (closed), and
    /// sorts the hand-overs found into node order.
    fn reset_nodes(
        &mut self,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        robots: &[RobotIdx],
    ) {
        let lens = robots.iter().enumerate();
        self.graph.reset(
            lens.map(|(k, &x)| seq_of(sched, changed, x).len() - self.aff[k]),
            Departure::AfterStep,
        );
        let n = self.graph.len();
        self.fresh.clear();
        self.fresh.resize(n, false);
        self.old_wait.clear();
        self.old_wait.resize(n, 0.0);
        self.due.clear();
        self.due.resize(n, f64::NEG_INFINITY);
        // The hand-overs' other halves, as the region's closing found them, in node order.
        self.found.sort_unstable();
    }

    /// Robot `x`'s region starts at `pos` at the latest (its sequence has `len` actions).
    fn mark(&mut self, slots: &mut Slots, x: RobotIdx, pos: usize, len: usize) {
        match slots.get(x) {
            None => {
                slots.add(x);
                self.aff.push(pos);
                self.scanned.push(len);
            }
            Some(s) if pos < self.aff[s] => self.aff[s] = pos,
            Some(_) => {}
        }
    }

    /// Marks `seeds` and closes the region under transfer ties (`slots` just started). `None`
    /// when a transfer half has no other half.
    pub fn close(
        &mut self,
        slots: &mut Slots,
        sched: &Schedule,
        seeds: &[(RobotIdx, usize)],
        changed: &[(RobotIdx, &[Action])],
    ) -> Option<()> {
        self.aff.clear();
        self.scanned.clear();
        self.found.clear();
        for &(r, f) in seeds {
            let len = seq_of(sched, changed, r).len();
            self.mark(slots, r, f, len);
        }
        let mut grew = true;
        while grew {
            grew = false;
            for k in 0..slots.robots.len() {
                let (from, to) = (self.aff[k], self.scanned[k]);
                if from >= to {
                    continue;
                }
                self.scanned[k] = from;
                let seq = seq_of(sched, changed, slots.robots[k]);
                for (i, a) in seq.iter().enumerate().take(to).skip(from) {
                    if !a.kind.is_transfer() || self.free.is_some_and(|f| f.link == a.link) {
                        continue;
                    }
                    let (p, j) = find_mate(sched, changed, a)?;
                    self.found.push(Found {
                        slot: k as u32,
                        pos: i as u32,
                        mate_robot: p as u32,
                        mate_pos: j as u32,
                    });
                    self.mark(slots, p, j, seq_of(sched, changed, p).len());
                    grew = true;
                }
            }
        }
        Some(())
    }
}

/// A changed robot's cost terms known before any timing: distance, sends and fixed cost.
#[derive(Clone, Copy, Debug, Default)]
struct KnownTerms {
    dist: Cost,
    sends: Cost,
    fixed: Cost,
}

impl KnownTerms {
    /// The terms of robot `r` getting `seq` instead of its plan.
    fn of(sc: &Scenario, sched: &Schedule, r: RobotIdx, seq: &[Action]) -> Self {
        let p = &sc.params;
        let plan = &sched.plans[r];
        let count_sends = |s: &[Action]| {
            s.iter()
                .filter(|a| a.kind == ActionKind::TransferSend)
                .count()
        };
        let (old_sends, sends) = (count_sends(&plan.actions), count_sends(seq));
        let used = seq.iter().any(|a| a.item.is_some());
        let fixed_cost = match (used, plan.is_used()) {
            (true, false) => p.robot_fixed_cost,
            (false, true) => -p.robot_fixed_cost,
            _ => 0.0,
        };
        KnownTerms {
            dist: (seq_dist_of(sc, r, seq) - plan.dist).priced(p.distance_cost),
            sends: Cost(p.transfer_cost * (sends as f64 - old_sends as f64)),
            fixed: Cost(fixed_cost),
        }
    }
}

impl Evaluator {
    /// [`Evaluator::delta_below`] the general way (`slots` just started): the region's timing
    /// given what the known terms leave of `cutoff`, then the price of what changed.
    pub(super) fn price_region(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        cutoff: f64,
    ) -> Option<Cost> {
        // Each changed robot's distance, sends and fixed cost: known before any timing, they
        // leave the lateness a budget to stay under `cutoff`.
        let mut terms = [KnownTerms::default(); 4];
        let mut fixed = 0.0;
        for (term, &(r, seq)) in terms.iter_mut().zip(changed) {
            *term = KnownTerms::of(sc, sched, r, seq);
            fixed += term.dist.0 + term.sends.0 + term.fixed.0;
        }
        self.time_region(sc, sched, changed, cutoff - fixed)?;
        let region = &self.region;
        let graph = &region.graph;
        let mut delta = Cost::ZERO;
        for (k, &x) in self.slots.robots.iter().enumerate() {
            let plan = &sched.plans[x];
            let seq = seq_of(sched, changed, x);
            // Before the region, actions and times are the stored ones: only suffixes differ.
            let aff = region.aff[k];
            let mut late = Time::ZERO;
            for (i, a) in seq.iter().enumerate().skip(aff) {
                late += lateness(sc, a, Time(graph.t[graph.off[k] + i - aff]));
            }
            for (a, &t) in plan.actions.iter().zip(&plan.times).skip(aff) {
                late -= lateness(sc, a, t);
            }
            delta += late.priced(sc.params.k_late);
        }
        for term in &terms[..changed.len()] {
            delta += term.dist;
            delta += term.sends;
            delta += term.fixed;
        }
        Some(delta)
    }

    /// Times the region downstream of `changed` into `self.region.graph` (`slots` just
    /// started); `None` on a deadlock, a missed hard bound or an unpaired transfer half.
    ///
    /// With a finite `budget`, gives up (`None`) as soon as the lateness change is sure to be
    /// at least that (priced): what is timed so far, less all the lateness the region had.
    pub(super) fn time_region(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        budget: f64,
    ) -> Option<()> {
        // 1. First changed position of each changed robot; 2. close under transfer ties.
        let mut seeds = [(0usize, 0usize); 5];
        let mut ns = changed.len().min(4);
        for (slot, &(r, seq)) in seeds.iter_mut().zip(changed) {
            *slot = (r, first_changed(&sched.plans[r].actions, seq));
        }
        debug_assert!(changed.len() <= 4, "moves change at most four robots");
        if let Some(f) = self.region.free {
            seeds[ns] = (f.robot, f.pos);
            ns += 1;
        }
        self.region
            .close(&mut self.slots, sched, &seeds[..ns], changed)?;
        // 3. The region's nodes; 4. their times in topological order.
        self.fill_region(sc, sched, changed, budget.is_finite())?;
        self.forward_region(sc, sched, budget)
    }

    /// Fills the region's graph: a slot per robot of the region, its suffix from the region's
    /// start, the hand-overs found while closing it.
    fn fill_region(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        changed: &[(RobotIdx, &[Action])],
        bounded: bool,
    ) -> Option<()> {
        let map = Metric::of(&*sc.map);
        let max_wait = self.max_handover_wait;
        self.region.reset_nodes(sched, changed, &self.slots.robots);
        let Region {
            aff: affs,
            found,
            graph,
            fresh,
            old_wait,
            due: due_at,
            free,
            ..
        } = &mut self.region;
        let robots = &self.slots.robots;
        let mut next_found = 0;
        for (k, &x) in robots.iter().enumerate() {
            let seq = seq_of(sched, changed, x);
            let (aff, base) = (affs[k], graph.off[k]);
            let speed = sc.robots[x].speed;
            let map = sc.metric_with(x, map);
            let start = sched.plans[x].start_time;
            for i in aff..seq.len() {
                let g = base + i - aff;
                let a = &seq[i];
                let (lo, hi) = bounds(sc, x, a, start);
                graph.lo[g] = lo.0;
                graph.hi[g] = hi.0;
                graph.dur[g] = a.dur.0;
                if let Some(b) = seq.get(i + 1) {
                    graph.travel[g] = map.leg(a.loc, b.loc).0 / speed;
                }
                if bounded {
                    due_at[g] = due(sc, a).0;
                }
                if a.kind.is_transfer() && free.is_none_or(|f| f.link != a.link) {
                    // Every transfer half of the region was met while closing it, in this
                    // order once sorted.
                    let (p, j) = match found.get(next_found) {
                        Some(f) if (f.slot as usize, f.pos as usize) == (k, i) => {
                            next_found += 1;
                            (f.mate_robot as usize, f.mate_pos as usize)
                        }
                        _ => find_mate(sched, changed, a)?,
                    };
                    let pk = self.slots.get(p).expect("the region is closed under ties");
                    let h = (graph.off[pk] + j - affs[pk]) as u32;
                    if !sc.is_station(a.loc) {
                        graph.mate[g] = h;
                        fresh[g] = a.link == NEW_LINK;
                        if max_wait.is_some() && !fresh[g] {
                            old_wait[g] = stored_wait(sc, sched, x, a.id);
                        }
                    } else if a.kind == ActionKind::TransferSend {
                        graph.after[g] = h;
                    }
                }
            }
            if let Some(a) = seq.get(aff) {
                // Arrival from the stored time of the action before the region.
                let tp = sched.plans[x].times[aff - 1].0;
                graph.arr[base] = arrival(map, speed, tp, &seq[aff - 1], a);
            }
        }
        Some(())
    }

    /// Times the filled region in topological order, checking each node as it is timed: its
    /// hard bound, the hand-over wait bound, and (with a finite `budget`) whether the lateness
    /// change is already sure to reach the budget.
    fn forward_region(&mut self, sc: &Scenario, sched: &Schedule, budget: f64) -> Option<()> {
        let bounded = budget.is_finite();
        // The lateness the region has now, all of which a candidate could at best remove.
        let k_late = sc.params.k_late;
        let mut late_old = 0.0;
        if bounded {
            for (k, &x) in self.slots.robots.iter().enumerate() {
                let plan = &sched.plans[x];
                for (a, &t) in plan
                    .actions
                    .iter()
                    .zip(&plan.times)
                    .skip(self.region.aff[k])
                {
                    late_old += lateness(sc, a, t).0;
                }
            }
        }
        // Shaded so rounding never gives up on a candidate that stays under the budget.
        let give_up = budget + tol::slack(budget) + tol::REL;
        let mut late_new = 0.0;
        let max_wait = self.max_handover_wait;
        let Region {
            graph,
            fresh,
            old_wait,
            due,
            ..
        } = &mut self.region;
        let acyclic = graph
            .forward(|graph, r, m, t, hi| {
                if tol::past(t, hi) {
                    return Err(());
                }
                if let (Some(w), true) = (max_wait, m != NONE) {
                    for g in [r, m as usize] {
                        let limit = if fresh[g] { w } else { w.max(old_wait[g]) };
                        if too_long(t, graph.arr[g], limit) {
                            return Err(());
                        }
                    }
                }
                if bounded {
                    for g in [r, m as usize] {
                        if g != NONE as usize {
                            late_new += (t - due[g]).max(0.0);
                        }
                    }
                    if (late_new - late_old) * k_late > give_up {
                        return Err(());
                    }
                }
                Ok(())
            })
            .ok()?;
        acyclic.then_some(()) // not: a deadlock
    }
}
