//! Algorithm 1, line 7: the transfer bids of a round, owned by the joining robot.
//!
//! [`Auction::transfer_round`] is the outline: list the items in custody, make one block of
//! jobs per item and holder ([`Auction::block_for`]: the cheap filters, then what last round's
//! jobs still answer: with the cache on, the kept blocks are the transfer bids' cache), compute
//! the parts nothing answered ([`Auction::compute_transfer_bids`], on the rayon pool when there
//! are enough), and offer each job's better part to its joining robot. Results never depend
//! on the cache or on threads.

use super::bids::{Bid, Worker};
use super::cache::{ByPart, Moved, PartBid, PartKind, Reads, TransferJob};
use super::filters::{HeldPortion, PairFilter, TieGroups};
use super::{Auction, Round, TransferScope};
use crate::model::{RobotIdx, Scenario};
use crate::moves::{custody, Evaluator};
use crate::schedule::Schedule;
use crate::transfer::{best_transfer_parts, Holder, TransferScratch};
use rayon::prelude::*;
use std::sync::Arc;

/// Fewest bids to compute before the work is spread over threads.
const PARALLEL_MIN: usize = 64;

/// Most changed robots whose pairs with a kept item are looked at one by one; past it they are
/// found through the plan index (a query costs about as much as filtering this many robots).
const CHANGED_SCAN_MAX: usize = 16;

impl Auction {
    /// Places this round's transfer bids into `round.best`; returns whether it looked at any
    /// (transfers on and the run's budget not spent), so the book's blocks are this round's.
    ///
    /// Cheap filters and cache lookups in order; the bids left to compute are computed, then
    /// every bid is offered in item and holder order (an item and holder's bids each go to a
    /// different joining robot, so their own order does not matter).
    pub(super) fn transfer_round(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        round: &mut Round,
    ) -> bool {
        // Past the budget or the idle-round cap: no more transfer bids in this run.
        let within = self.transfer_budget.is_none_or(|b| self.run_jobs < b)
            && self.transfer_work_budget.is_none_or(|b| self.run_work < b);
        if !self.opts.transfers || !within || round.transfers_cut || self.stop() {
            return false;
        }
        self.book.list_custody(sched);
        if self.opts.cache {
            self.book.prune();
        }
        let mut moved = std::mem::take(&mut self.moved);
        let mut boxes = std::mem::take(&mut self.boxes);
        let groups = self.max_tied.map(|_| TieGroups::of(sched));
        self.book
            .begin_round(sc, sched, groups.as_ref(), &mut moved);
        {
            let indexed = !self.scan_all_pairs && self.legs.update(sc, sched);
            let scoped = self.scope == TransferScope::Touched;
            let boxed = boxes.update(sc, sched);
            let boxes = boxed.then_some(&boxes);
            let ties = self.max_tied.zip(groups.as_ref());
            let filter = PairFilter::new(sc, sched, scoped, &round.touched, ties, boxes);
            for i in 0..self.book.custody.len() {
                if self.stop() {
                    break;
                }
                self.block_for(sc, sched, i, (&filter, indexed), &moved, round);
            }
        }
        self.moved = moved;
        self.boxes = boxes;
        self.book.end_blocks();
        if self.interrupted {
            return false;
        }
        if self.transfer_budget.is_some() || self.transfer_work_budget.is_some() {
            let left = |b: Option<u64>, used: u64| b.map_or(u64::MAX, |b| b.saturating_sub(used));
            let jobs = left(self.transfer_budget, self.run_jobs) as usize;
            let work = left(self.transfer_work_budget, self.run_work);
            self.run_work += self.book.cut_to_budget(sched, jobs, work);
        }
        self.run_jobs += self
            .book
            .blocks
            .iter()
            .map(|b| b.jobs.len() as u64)
            .sum::<u64>();
        if !self.compute_transfer_bids(sc, sched) {
            return false;
        }
        for job in self.book.jobs() {
            // Its plans are listed only for a bid its robot keeps.
            if let Some(mv) = job
                .best()
                .filter(|mv| round.best.would_keep(job.s, mv.delta))
            {
                let bid = Bid::Transfer(Arc::clone(mv), job.deps(sched));
                round.best.offer(job.s, bid);
            }
        }
        true
    }

    /// The block of jobs for custody entry `i`. After the first round, a pair of robots keeps
    /// last round's outcome in place unless the filters' answer may have changed; each part is
    /// checked against the versions it was cached under (the tail part's tail versions: a
    /// Start that moved leaves it): none of its robots moved since last round's look
    /// (`moved`).
    ///
    /// The filters read the joining robot's plan and, of the holder's, only the item's ends there
    /// (with the scope or the bound on ties, more of both plans than where they go:
    /// [`PairFilter::reads_more_than_places`]). So the block is made afresh (every robot near the
    /// item filtered) only when it had no block last round or the ends moved (or, with the scope or
    /// ties, the holder changed); otherwise the joining robots filtered again are those whose
    /// places moved (for last round's jobs: [`Moved::relocated`]; the tie bound is checked for
    /// every job) and those that grew (for the others: a robot with the same route whose Start
    /// stayed or moved within its first leg fails what it failed, see
    /// [`super::filters::reach_shrank`]; with the scope or ties, every one that changed). A pair
    /// that passes and had a job last round keeps that job's parts that still hold, and a pair new
    /// to the block has both parts computed. The scope cannot have changed for a pair of robots
    /// neither of which changed: a robot comes into it when its plan changes. With the plan index
    /// (`indexed`), a pair looked at afresh is one of the robots the index finds near the item (a
    /// superset of those the budget admits, see `locality.rs`), in robot order; a robot it does not
    /// find fails the filters, so last round's jobs are filtered whether found or not.
    fn block_for(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        i: usize,
        (filter, indexed): (&PairFilter, bool),
        moved: &Moved,
        round: &Round,
    ) {
        let c = self.book.custody[i];
        let (m, r) = (c.item, c.holder);
        let acts = &sched.plans[r].actions;
        let Some((p, q)) = custody(acts, m) else {
            return;
        };
        let ends = [acts[p].loc, acts[q].loc];
        let pts = ends.map(|e| e.map(|n| sc.map.coords(n)));
        let held = HeldPortion { r, ends, pts };
        let cache = self.opts.cache;
        let Some(h) = self.book.holder_for(sc, sched, m, r, &mut self.ev, cache) else {
            return;
        };
        let k = super::cache::key(m, r);
        let old = self.book.take_old_block(i, k).filter(|_| cache);
        let afresh = round.first
            || old.as_ref().is_none_or(|o| o.ends != ends)
            || (filter.reads_more_than_places() && moved.changed.has(r));
        // The joining robots to look at: every one the index finds near the item (or the whole
        // fleet), or, for a kept block, the grown ones.
        let mut to_look = std::mem::take(&mut self.near);
        // Where the filters read only places, a robot that changed and did not grow fails what
        // it failed.
        let places_only = !filter.reads_more_than_places();
        self.robots_to_look(
            &pts,
            (moved, places_only),
            (afresh, indexed),
            sched.plans.len(),
            &mut to_look,
        );
        let mut jobs = old.map_or_else(Vec::new, |o| o.jobs);
        let mut hits = 0;
        // Last round's jobs first: each keeps its parts that read no plan moved since. A
        // joining robot is filtered again where the filters' answer may have changed. `had`
        // marks the joining robots that had a job.
        let had = &mut self.old_jobs;
        had.begin(sched.plans.len());
        jobs.retain_mut(|job| {
            had.mark(job.s);
            // A joining robot whose places did not move passes as it did (its plan still
            // active; the ties are checked again).
            let refilter = moved.relocated.has(job.s) || !sched.plans[job.s].active;
            let pass = if afresh || refilter {
                filter.passes(&held, job.s)
            } else {
                filter.tied_ok(r, job.s)
            };
            if pass {
                hits += job.keep_holding(moved);
            }
            pass
        });
        // Then the robots to look at that had no job: both parts to compute.
        for &s in &to_look {
            if !had.marked(s) && filter.passes(&held, s) {
                jobs.push(TransferJob::new(r, s));
            }
        }
        self.near = to_look;
        self.stats.cache_hits += hits;
        let block = super::book::JobBlock {
            key: k,
            ends,
            holder: h,
            span: q - p,
            jobs,
        };
        self.book.blocks.push(block);
    }

    /// The joining robots [`Auction::block_for`] looks at for an item at `pts`, in robot order,
    /// into `out`. A block made `afresh`: the robots the plan index finds near the item
    /// (`indexed`), else all `robots`. A kept block: the robots that changed since the last
    /// round, or of them only those that grew when the filters read `places_only` (see
    /// [`Auction::block_for`]); when more than [`CHANGED_SCAN_MAX`] did (every moving robot
    /// reports before a request), those the index finds near the item instead, the same ones
    /// once the filters have passed them (the index returns a superset of the robots the
    /// budget admits).
    fn robots_to_look(
        &mut self,
        pts: &[Option<(f64, f64)>; 2],
        (moved, places_only): (&Moved, bool),
        (afresh, indexed): (bool, bool),
        robots: usize,
        out: &mut Vec<RobotIdx>,
    ) {
        out.clear();
        let kept = if places_only {
            &moved.grown
        } else {
            &moved.changed
        };
        match (afresh, indexed) {
            (true, true) => self.legs.near(pts, out),
            (true, false) => out.extend(0..robots),
            (false, true) if kept.list().len() > CHANGED_SCAN_MAX => {
                self.legs.near(pts, out);
                out.retain(|&s| kept.has(s));
            }
            (false, _) => out.extend_from_slice(kept.list()),
        }
    }

    /// Computes the parts of this round's transfer bids that last round's jobs did not answer,
    /// on the rayon pool when there are enough of them, into their jobs. What a bid shares with
    /// every other bid for the same item and holder ([`Holder`], computed once per round) is
    /// computed once; both parts of a bid are searched in one pass. False (the run
    /// interrupted: [`super::book::BidBook::finish`] drops the blocks) when the deadline passed
    /// before every part was computed.
    fn compute_transfer_bids(&mut self, sc: &Scenario, sched: &Schedule) -> bool {
        let book = &mut self.book;
        let holders = &book.round_holders;
        let mut todo: Vec<(&mut TransferJob, &Option<Holder>)> = Vec::new();
        for block in &mut book.blocks {
            let h = &*holders[block.holder];
            for j in &mut block.jobs {
                let missing = j.missing() as u64;
                if missing > 0 {
                    self.stats.cache_misses += missing;
                    self.stats.transfer_parts += missing;
                    todo.push((j, h));
                }
            }
        }
        // On a pool of one thread the split only costs.
        let parallel =
            self.opts.parallel && todo.len() >= PARALLEL_MIN && rayon::current_num_threads() > 1;
        let deadline = &self.deadline;
        let done = if parallel {
            let limit = self.max_handover_wait.map(|t| t.0);
            let (evals, done) = todo
                .par_iter_mut()
                .map_init(
                    || Worker::take(limit),
                    |w, (j, h)| {
                        if deadline.passed() {
                            return (0, false);
                        }
                        let before = w.ev.evaluations;
                        let out = search_parts(sc, sched, &mut w.ev, &mut w.ws, j, h);
                        j.fill(out);
                        (w.ev.evaluations - before, true)
                    },
                )
                .reduce(|| (0, true), |a, b| (a.0 + b.0, a.1 && b.1));
            self.ev.evaluations += evals;
            done
        } else {
            let (ev, ws) = (&mut self.ev, &mut self.ws);
            todo.iter_mut().all(|(j, h)| {
                if deadline.passed() {
                    return false;
                }
                let out = search_parts(sc, sched, ev, ws, j, h);
                j.fill(out);
                true
            })
        };
        if !done {
            self.interrupted = true;
        }
        done
    }
}

/// The missing parts of job `j` (holder side `h`), searched in one pass with `ev` and `ws`,
/// each with the robots whose plans it read.
fn search_parts(
    sc: &Scenario,
    sched: &Schedule,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    j: &TransferJob,
    h: &Option<Holder>,
) -> ByPart<Option<PartBid>> {
    let want = PartKind::BOTH.map(|k| j.parts[k].is_none());
    ev.begin_reads(sched.plans.len());
    let bids = match h {
        Some(h) => best_transfer_parts(sc, sched, h, j.s, ev, ws, want, true),
        None => {
            ev.note_read(j.r);
            [None, None]
        }
    };
    // Both parts come from one pass, so they read the same plans.
    let reads: Reads = ev.reads.iter().copied().collect();
    let mut out = ByPart([None, None]);
    for ((k, bid), wanted) in PartKind::BOTH.into_iter().zip(bids).zip(want) {
        if wanted {
            out[k] = Some(PartBid {
                bid: bid.map(Arc::new),
                reads: reads.clone(),
            });
        }
    }
    out
}
