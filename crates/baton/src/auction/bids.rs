//! Algorithm 1, line 5: insertion bids for the unassigned items ([`Auction::insertion_round`]),
//! and the joint bids tried when no robot can serve what is left alone
//! ([`Auction::best_joint_any`]). Also what every kind of bid shares: [`Bid`], [`offer`] (a
//! robot keeps its cheapest bid) and the per-thread scratch space ([`Worker`]).

use super::book::{reads_of, InsEntry};
use super::cache::{deps_hold, key, Deps};
use super::fleet::ItemBids;
use super::{Auction, Round};
use crate::insert::{best_insertion, Insertion};
use crate::model::{ItemIdx, RobotIdx, Scenario, WindowKind};
use crate::moves::{Evaluator, Move};
use crate::schedule::{Action, Schedule};
use crate::transfer::{best_chain, best_joint, TransferScratch};
use crate::units::Cost;
use rayon::prelude::*;
use std::cell::RefCell;
use std::sync::Arc;

/// Fewest insertion bids (into plans tied by hand-overs) to compute before the work is spread
/// over threads.
const PARALLEL_INSERT_MIN: usize = 16;

/// A bid owned by one robot this round, with the plans it read.
#[derive(Clone, Debug)]
pub(super) enum Bid {
    /// Robot `robot` inserts item `item`.
    Insert {
        /// The robot that inserts.
        robot: RobotIdx,
        /// The item it inserts.
        item: ItemIdx,
        /// Where its Retrieve and Deliver go, and the cost change.
        ins: Insertion,
        /// The plans the bid read.
        deps: Deps,
    },
    /// A transfer bid's best part (its joining robot owns it).
    Transfer(Arc<Move>, Deps),
}

impl Bid {
    /// What the bid adds to the schedule's cost.
    pub fn cost(&self) -> Cost {
        match self {
            Bid::Insert { ins, .. } => ins.delta,
            Bid::Transfer(mv, _) => mv.delta,
        }
    }
}

/// Keeps `bid` in `slot` when it is cheaper than what `slot` holds.
pub(super) fn offer(slot: &mut Option<Bid>, bid: Bid) {
    if slot.as_ref().is_none_or(|b| bid.cost() < b.cost()) {
        *slot = Some(bid);
    }
}

/// Each robot's cheapest bid of a round, with the list of robots that have one, so that
/// clearing and collecting cost as many steps as there are bids, not robots.
#[derive(Clone, Debug, Default)]
pub(super) struct RobotBids {
    /// By robot; `None` for a robot without a bid.
    slots: Vec<Option<Bid>>,
    /// The robots whose slot holds a bid, in the order they first got one.
    filled: Vec<RobotIdx>,
}

impl RobotBids {
    /// No robot of `robots` has a bid (the allocation kept).
    pub fn reset(&mut self, robots: usize) {
        self.clear();
        self.slots.resize(robots, None);
    }

    /// Every robot's bid dropped.
    pub fn clear(&mut self) {
        for r in self.filled.drain(..) {
            self.slots[r] = None;
        }
    }

    /// Robot `r` keeps `bid` when it is cheaper than its bid so far ([`offer`]).
    pub fn offer(&mut self, r: RobotIdx, bid: Bid) {
        if self.slots[r].is_none() {
            self.filled.push(r);
        }
        offer(&mut self.slots[r], bid);
    }

    /// Whether robot `r` would keep a bid of cost `cost` ([`offer`]: cheaper than its bid so
    /// far, or its first).
    pub fn would_keep(&self, r: RobotIdx, cost: Cost) -> bool {
        self.slots[r].as_ref().is_none_or(|b| cost < b.cost())
    }

    /// The robots whose bid is a transfer bid, with its cost and the plans it read.
    pub fn transfers(&self) -> impl Iterator<Item = (RobotIdx, Cost, &Deps)> + '_ {
        self.filled
            .iter()
            .filter_map(|&r| match self.slots[r].as_ref() {
                Some(Bid::Transfer(mv, deps)) => Some((r, mv.delta, deps)),
                _ => None,
            })
    }

    /// Every bid, taken out, in robot order.
    pub fn take_all(&mut self) -> Vec<Bid> {
        self.filled.sort_unstable();
        let slots = &mut self.slots;
        self.filled
            .drain(..)
            .filter_map(|r| slots[r].take())
            .collect()
    }
}

/// One robot's insertion bid for an item, with the plans it read.
#[derive(Clone, Debug)]
pub(super) struct RobotInsertion {
    /// The robot.
    robot: RobotIdx,
    /// Its cheapest insertion, if any is feasible.
    bid: Option<Insertion>,
    /// The plans it read.
    deps: Deps,
}

impl RobotInsertion {
    /// Robot `robot`'s bid (if any) and the plans it read.
    pub(super) fn new(robot: RobotIdx, bid: Option<Insertion>, deps: Deps) -> Self {
        RobotInsertion { robot, bid, deps }
    }

    /// The robot.
    pub(super) fn robot(&self) -> RobotIdx {
        self.robot
    }
}

thread_local! {
    /// The scratch space of a thread computing bids for [`Auction`], kept between calls:
    /// fresh buffers for every call cost more than the bids themselves on small rounds.
    static WORKER: RefCell<Option<Scratch>> = const { RefCell::new(None) };
}

/// A worker thread's evaluator, transfer scratch and insertion scratch, as kept between calls.
#[derive(Default)]
struct Scratch {
    ev: Evaluator,
    ws: TransferScratch,
    seq: Vec<Action>,
}

/// A thread's scratch space while it computes bids, handed back to the thread when dropped.
pub(super) struct Worker {
    /// The evaluator.
    pub ev: Evaluator,
    /// Transfer search buffers.
    pub ws: TransferScratch,
    /// Insertion buffer.
    pub seq: Vec<Action>,
}

impl Worker {
    /// The thread's scratch space (new if it has none), with the auction's wait bound.
    pub fn take(max_handover_wait: Option<f64>) -> Self {
        let Scratch { mut ev, ws, seq } = WORKER
            .try_with(|w| w.borrow_mut().take())
            .ok()
            .flatten()
            .unwrap_or_default();
        ev.max_handover_wait = max_handover_wait;
        Worker { ev, ws, seq }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let kept = Scratch {
            ev: std::mem::take(&mut self.ev),
            ws: std::mem::take(&mut self.ws),
            seq: std::mem::take(&mut self.seq),
        };
        // A thread being torn down has no slot left; its scratch goes with it.
        let _ = WORKER.try_with(|w| *w.borrow_mut() = Some(kept));
    }
}

/// Robot `r`'s insertion bid for item `m`, computed with `ev`, and the plans it read. A
/// hard-window item is not refused for the waits its insertion makes at hand-overs.
fn insertion_for(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    m: ItemIdx,
    ev: &mut Evaluator,
    seq: &mut Vec<Action>,
) -> (Option<Insertion>, Deps) {
    ev.begin_reads(sched.plans.len());
    ev.note_read(r);
    let limit = ev.max_handover_wait;
    if sc.window_kind(m) == WindowKind::Hard {
        ev.max_handover_wait = None;
    }
    let bid = best_insertion(sc, sched, r, m, ev, seq);
    ev.max_handover_wait = limit;
    (bid, reads_of(ev, sched))
}

impl Auction {
    /// Every active robot's insertion bid for every pending item, offered to the robot (and,
    /// under the fleet rule, noted per item in `round.item_bids`). Only plans tied by
    /// hand-overs make them dear (priced through the network of their group; a chain's every
    /// position pair is checked in O(1), faster than a handoff to another thread): with enough
    /// of those, the bids the cache does not answer are computed on the pool.
    pub(super) fn insertion_round(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        pending: &[ItemIdx],
        round: &mut Round,
    ) {
        // Asked cheapest floor first, the few robots that could win need no spreading.
        let nearest = self.insertions_nearest_first(sc, pending, round);
        let spread = !nearest
            && self.opts.parallel
            && rayon::current_num_threads() > 1
            && sched.plans.iter().filter(|p| p.active && p.linked).count() >= PARALLEL_INSERT_MIN;
        for &m in pending {
            if self.stop() {
                return;
            }
            let mut ib = ItemBids::default();
            let mut bids = std::mem::take(&mut self.ins_bids);
            if spread {
                self.insertion_bids(sc, sched, m, &mut bids);
            } else if nearest {
                // Asked cheapest floor first: every bid that could win (see `nearest.rs`).
                self.nearest_insertions(sc, sched, m, round, &mut bids);
            } else {
                bids.clear();
                for r in (0..sched.plans.len()).filter(|&r| sched.plans[r].active) {
                    let (bid, deps) = self.insertion_bid(sc, sched, r, m);
                    bids.push(RobotInsertion {
                        robot: r,
                        bid,
                        deps,
                    });
                }
            }
            for RobotInsertion { robot, bid, deps } in bids.drain(..) {
                let Some(ins) = bid else { continue };
                if round.fleet {
                    let deps = deps.clone();
                    ib.note(
                        sched,
                        Bid::Insert {
                            robot,
                            item: m,
                            ins,
                            deps,
                        },
                    );
                }
                round.best.offer(
                    robot,
                    Bid::Insert {
                        robot,
                        item: m,
                        ins,
                        deps,
                    },
                );
            }
            self.ins_bids = bids;
            if round.fleet {
                round.item_bids.push(ib);
            }
        }
    }

    /// Robot `r`'s cached insertion bid for item `m`, if the plans it read still hold
    /// (counted as a hit; a miss is counted too).
    fn cached_insertion(
        &mut self,
        sched: &Schedule,
        r: RobotIdx,
        m: ItemIdx,
    ) -> Option<(Option<Insertion>, Deps)> {
        if self.opts.cache {
            if let Some(e) = self.book.insertions.get(&key(m, r)) {
                if deps_hold(sched, &e.deps) {
                    self.stats.cache_hits += 1;
                    return Some((e.bid, e.deps.clone()));
                }
            }
        }
        self.stats.cache_misses += 1;
        None
    }

    /// Caches robot `r`'s insertion bid for item `m` (with the cache on).
    fn cache_insertion(&mut self, r: RobotIdx, m: ItemIdx, bid: Option<Insertion>, deps: &Deps) {
        if self.opts.cache {
            let deps = deps.clone();
            self.book
                .insertions
                .insert(key(m, r), InsEntry { deps, bid });
        }
    }

    /// Robot `r`'s insertion bid for item `m`, with the plans it read: from the cache when
    /// those still hold, else computed and cached.
    pub(super) fn insertion_bid(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        r: RobotIdx,
        m: ItemIdx,
    ) -> (Option<Insertion>, Deps) {
        if let Some(hit) = self.cached_insertion(sched, r, m) {
            return hit;
        }
        let (bid, deps) = insertion_for(sc, sched, r, m, &mut self.ev, &mut self.scratch);
        self.cache_insertion(r, m, bid, &deps);
        (bid, deps)
    }

    /// Every active robot's insertion bid for item `m` into `out`, in robot order, as
    /// [`Auction::insertion_bid`] gives them, the ones the cache does not answer computed on
    /// the rayon pool when there are enough (the results never depend on it).
    fn insertion_bids(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        m: ItemIdx,
        out: &mut Vec<RobotInsertion>,
    ) {
        out.clear();
        let mut todo: Vec<usize> = Vec::new();
        for r in (0..sched.plans.len()).filter(|&r| sched.plans[r].active) {
            let (bid, deps) = self.cached_insertion(sched, r, m).unwrap_or_else(|| {
                todo.push(out.len());
                (None, Deps::new())
            });
            out.push(RobotInsertion {
                robot: r,
                bid,
                deps,
            });
        }
        if todo.len() >= PARALLEL_INSERT_MIN {
            let robots: Vec<RobotIdx> = todo.iter().map(|&i| out[i].robot).collect();
            let limit = self.ev.max_handover_wait;
            let (results, evals): (Vec<_>, Vec<u64>) = robots
                .par_iter()
                .map_init(
                    || Worker::take(limit),
                    |w, &r| {
                        let before = w.ev.evaluations;
                        let res = insertion_for(sc, sched, r, m, &mut w.ev, &mut w.seq);
                        (res, w.ev.evaluations - before)
                    },
                )
                .unzip();
            self.ev.evaluations += evals.iter().sum::<u64>();
            for (&i, (bid, deps)) in todo.iter().zip(results) {
                out[i].bid = bid;
                out[i].deps = deps;
            }
        } else {
            for &i in &todo {
                let (bid, deps) =
                    insertion_for(sc, sched, out[i].robot, m, &mut self.ev, &mut self.scratch);
                out[i].bid = bid;
                out[i].deps = deps;
            }
        }
        for &i in &todo {
            let RobotInsertion {
                robot,
                bid,
                ref deps,
            } = out[i];
            self.cache_insertion(robot, m, bid, deps);
        }
    }

    /// The cheapest joint bid (one robot retrieves, another delivers) for any pending item,
    /// hand-over waits unbounded (a joint bid decides whether a request is accepted at all).
    ///
    /// With [`Auction::transfer_work_budget`], the run's joint bids have an allowance of that
    /// much work of their own, each pair weighed as a transfer bid over the retrieving robot's
    /// whole plan ([`super::book::job_work`]); the pairs are then tried nearest first (the
    /// retrieving robot's Start to the pickup, then the delivering one's to the dropoff), and
    /// once the allowance is spent the best bid found so far stands. Deterministic, like the
    /// budget itself.
    pub(super) fn best_joint_any(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        pending: &[ItemIdx],
    ) -> Option<Move> {
        let limit = self.ev.max_handover_wait.take();
        let best = self.joint_pairs(sc, sched, pending);
        self.ev.max_handover_wait = limit;
        best
    }

    /// [`Auction::best_joint_any`]'s search over the pairs of active robots, each item's in
    /// turn; `None` when the run's deadline passed.
    fn joint_pairs(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        pending: &[ItemIdx],
    ) -> Option<Move> {
        let nr = sched.plans.len();
        let mut best: Option<Move> = None;
        let mut allowance = self.transfer_work_budget;
        for &m in pending {
            let mut rs: Vec<RobotIdx> = (0..nr).filter(|&x| sched.plans[x].active).collect();
            let mut ss = rs.clone();
            if allowance.is_some() {
                let from = |x: RobotIdx, to| {
                    let start = sched.plans[x].actions[0].loc.unwrap_or(to);
                    sc.map.dist(start, to).0
                };
                let nearest_first = |list: &mut [RobotIdx], to| {
                    list.sort_by(|&a, &b| from(a, to).total_cmp(&from(b, to)).then(a.cmp(&b)));
                };
                nearest_first(&mut rs, sc.items[m].pickup);
                nearest_first(&mut ss, sc.items[m].dropoff);
            }
            for &r in &rs {
                for &s in &ss {
                    // One robot's bids over a large fleet take seconds: checked per pair.
                    if self.stop() {
                        return None;
                    }
                    if let Some(left) = allowance.as_mut() {
                        let len = |x: RobotIdx| sched.plans[x].actions.len();
                        let w = super::book::job_work(len(r), len(s));
                        if w > *left {
                            return best;
                        }
                        *left -= w;
                    }
                    if let Some(mv) = best_joint(sc, sched, m, r, s, &mut self.ev, &mut self.ws) {
                        if best.as_ref().is_none_or(|b| mv.delta < b.delta) {
                            best = Some(mv);
                        }
                    }
                }
            }
        }
        best
    }

    /// The cheapest chain bid ([`best_chain`]) for any pending item when robots are bound to
    /// zones (without zones any two robots can meet, so a joint bid's pair always exists).
    pub(super) fn best_chain_any(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        pending: &[ItemIdx],
    ) -> Option<Move> {
        if !sc.has_zones() || self.stop() {
            return None;
        }
        let mut best: Option<Move> = None;
        for &m in pending {
            if self.stop() {
                return None;
            }
            if let Some(mv) = best_chain(sc, sched, m, &mut self.stn) {
                if best.as_ref().is_none_or(|b| mv.delta < b.delta) {
                    best = Some(mv);
                }
            }
        }
        best
    }
}
