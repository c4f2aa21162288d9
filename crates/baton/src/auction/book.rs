//! The bid book: every bid the auction keeps from one round to the next, and from one run to
//! the next ([`BidBook`]).
//!
//! Read the invariant on [`BidBook`] first; the methods are the steps of a round that touch the
//! book, in the order a round calls them: [`BidBook::resume`] (start of a run),
//! [`BidBook::list_custody`], [`BidBook::prune`], [`BidBook::begin_round`],
//! [`BidBook::holder_for`] and [`BidBook::take_old_block`] (per item and holder),
//! [`BidBook::cut_to_budget`], [`BidBook::finish`] (end of a run).

use super::cache::{
    deps_hold, key, key_item, Deps, FastMap, Moved, PartKind, PlanRead, TransferJob,
};
use super::filters::{reach_shrank, start_place, TieGroups};
use crate::insert::Insertion;
use crate::map::NodeId;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{custody, Evaluator};
use crate::schedule::{ActionKind, Schedule};
use crate::transfer::{holder_side, Holder};
use std::sync::Arc;

/// A cached insertion bid of one robot for one item, with the plans it read.
#[derive(Clone, Debug)]
pub(super) struct InsEntry {
    /// The plans the bid read.
    pub deps: Deps,
    /// The cheapest insertion, if any is feasible.
    pub bid: Option<Insertion>,
}

/// What a transfer bid for an item shares with every joining robot, with the plans it read.
#[derive(Clone, Debug)]
pub(super) struct HolderEntry {
    /// The holder's side ([`crate::transfer::holder_side`]); `None`: no custody to split.
    pub side: Arc<Option<Holder>>,
    /// The plans it read.
    pub deps: Deps,
}

/// An item in a robot's custody this round: it receives transfer bids (Algorithm 1, line 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Custody {
    /// The item.
    pub item: ItemIdx,
    /// The robot that transports it (from its Retrieve or TransferReceive on).
    pub holder: RobotIdx,
}

/// A plan's two versions, and the place of its Start, when the kept transfer bids were last
/// looked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct PlanVersions {
    /// [`crate::schedule::Plan::version`].
    pub plan: u64,
    /// [`crate::schedule::Plan::tail_version`].
    pub tail: u64,
    /// [`crate::schedule::Plan::route_version`].
    pub route: u64,
    /// Where its Start and the items it carried were ([`start_place`]).
    pub start: Option<NodeId>,
    /// Whether the robot took bids ([`crate::schedule::Plan::active`]).
    pub active: bool,
    /// Its tie group and the group's size ([`TieGroups::tie`]) under the bound on ties, else
    /// `None`.
    pub tie: Option<(usize, usize)>,
}

/// The transfer bids of one round for one item and holder, one per joining robot that passed
/// the filters: those that had a job in the round before first, in their order there, then
/// the others in robot order. The order does not change the outcome: each bid of a block goes
/// to a different joining robot, and a cut to the budget sorts the block it falls in.
#[derive(Clone, Debug)]
pub(super) struct JobBlock {
    /// `key(item, holder)`.
    pub key: u64,
    /// Where the holder acquires and releases the item (the filters' view of the holder).
    pub ends: [Option<NodeId>; 2],
    /// Its holder side's index in [`BidBook::round_holders`].
    pub holder: usize,
    /// The holder's legs from acquiring the item to releasing it (where a hand-over can go).
    pub span: usize,
    /// The bids, by joining robot.
    pub jobs: Vec<TransferJob>,
}

/// The work of one transfer bid's search, for [`super::Auction::transfer_work_budget`]: the
/// holder's legs in the item's portion (`span`) times the square of the joining robot's plan
/// length (`s_len`). The search tries a hand-over on each such leg against each of the joining
/// robot's legs, and for each the release (or pickup) positions on its plan after it, so this
/// is the number of candidates it may price, up to a constant; the bounds skip most of them,
/// but it is what grows when plans get long. At least 1, so no bid is free.
pub(super) fn job_work(span: usize, s_len: usize) -> u64 {
    ((span.max(1) as u64) * (s_len as u64).pow(2)).max(1)
}

/// The key an old block is left with once taken (no item and robot have it).
const TAKEN: u64 = u64::MAX;

/// What [`BidBook::take_old_block`] hands back of last round's block.
pub(super) struct OldBlock {
    /// [`JobBlock::ends`].
    pub ends: [Option<NodeId>; 2],
    /// Its jobs.
    pub jobs: Vec<TransferJob>,
}

/// Every bid the auction keeps between rounds and between runs.
///
/// **Invariant** (between two rounds, and between runs):
/// 1. Each cache entry (`insertions`, `holders`) is keyed by `key(item, robot)` and stores the
///    plans it read with the versions it read ([`Deps`]). An entry is *used* only while
///    [`deps_hold`]; a stale entry is never read, only overwritten or pruned.
/// 2. `blocks` are the latest transfer round's bids: one [`JobBlock`] per entry of `custody`
///    that was not hopeless, in custody order, keys distinct; `block.holder` indexes
///    `round_holders`; every job of a block has the block's item and holder and a distinct
///    joining robot. Once the round's parts are computed every job has both parts, each
///    computed for the plans' versions in `seen` (tail versions for a tail part): the kept
///    blocks are the transfer bids' cache, and a kept part is used only while the plans it
///    read have not moved since ([`TransferJob::keep_holding`]).
/// 3. `seen` holds the plans' versions when `blocks` were made. Between runs it is empty unless
///    `blocks` are the final round of the last run (which changed nothing), so they still
///    stand for the schedule it left wherever those versions have not moved.
/// 4. `old_blocks` is empty outside a transfer round (from [`BidBook::begin_round`] to
///    [`BidBook::end_blocks`]); it and `by_key` are buffers kept for their allocations.
#[derive(Clone, Debug, Default)]
pub(super) struct BidBook {
    /// Insertion bids by `key(item, robot)`.
    pub insertions: FastMap<u64, InsEntry>,
    /// Holder sides by `key(item, holder)`: recomputed only when a plan one read changed.
    pub holders: FastMap<u64, HolderEntry>,
    /// This round's items in custody, in plan order.
    pub custody: Vec<Custody>,
    /// This round's holder sides that are not hopeless (indexed by [`JobBlock::holder`]).
    pub round_holders: Vec<Arc<Option<Holder>>>,
    /// The latest transfer round's bids.
    pub blocks: Vec<JobBlock>,
    /// The round before's blocks while a round makes its own.
    old_blocks: Vec<JobBlock>,
    /// `old_blocks`' indices by key, built when a block is not where it was.
    by_key: FastMap<u64, usize>,
    /// The plans' versions when `blocks` were made.
    seen: Vec<PlanVersions>,
}

impl BidBook {
    /// Start of a run of rounds. When `carry` (the paper's rules, cache on) and `seen` covers
    /// every plan, the last run's final round stands: marks in `changed` the robots whose plan
    /// moved since and returns true. Otherwise forgets the kept round and returns false.
    pub fn resume(&mut self, sched: &Schedule, carry: bool, changed: &mut [bool]) -> bool {
        if carry && self.seen.len() == sched.plans.len() {
            for (x, c) in changed.iter_mut().enumerate() {
                *c = sched.plans[x].version != self.seen[x].plan;
            }
            true
        } else {
            self.blocks.clear();
            self.seen.clear();
            false
        }
    }

    /// End of a run of rounds: keeps the final round's blocks when `looked` (that round made
    /// them and changed nothing), else forgets them.
    pub fn finish(&mut self, looked: bool) {
        if !looked {
            self.blocks.clear();
            self.seen.clear();
        }
    }

    /// Forgets every bid.
    pub fn clear(&mut self) {
        self.insertions.clear();
        self.holders.clear();
        self.blocks.clear();
        self.seen.clear();
    }

    /// Lists the items in custody: once per item and holder (an item may come back to a robot
    /// that handed it on; its bids are for its first custody).
    pub fn list_custody(&mut self, sched: &Schedule) {
        self.custody.clear();
        for (r, p) in sched.plans.iter().enumerate() {
            for a in &p.actions {
                let Some(m) = a.item else { continue };
                if matches!(a.kind, ActionKind::Retrieve | ActionKind::TransferReceive)
                    && custody(&p.actions, m).is_some()
                    && !self
                        .custody
                        .iter()
                        .rev()
                        .take_while(|c| c.holder == r)
                        .any(|c| c.item == m)
                {
                    self.custody.push(Custody { item: m, holder: r });
                }
            }
        }
    }

    /// Drops the holder sides of items no longer in custody (delivered or handed on): they are
    /// never read again.
    pub fn prune(&mut self) {
        let n = self.custody.len();
        if self.holders.len() > n {
            let mut live: Vec<u64> = self.custody.iter().map(|c| key(c.item, c.holder)).collect();
            live.sort_unstable();
            self.holders.retain(|k, _| live.binary_search(k).is_ok());
        }
    }

    /// Drops the insertion bids of items not in `pending` when there are more entries than
    /// pending pairs: bids of items placed in earlier runs are never read again.
    pub fn prune_insertions(&mut self, pending: &[ItemIdx], robots: usize) {
        if self.insertions.len() > pending.len() * robots {
            let mut items = pending.to_vec();
            items.sort_unstable();
            self.insertions
                .retain(|&k, _| items.binary_search(&key_item(k)).is_ok());
        }
    }

    /// Forgets item `m`'s insertion bids (it is placed): by key, or, when the book holds fewer
    /// bids than there are robots (one item online, its bids from a few robots), by a pass
    /// over them.
    pub fn forget_insertions(&mut self, m: ItemIdx, robots: usize) {
        if self.insertions.len() < robots {
            self.insertions.retain(|&k, _| key_item(k) != m);
            return;
        }
        for x in 0..robots {
            self.insertions.remove(&key(m, x));
        }
    }

    /// Start of a transfer round: the robots whose plan (resp. plan tail) changed since the
    /// kept blocks were made, into `moved` (every robot without a record), with those of them
    /// whose places moved marked relocated (another route, or the Start or what it carries
    /// elsewhere) and those whose plan may pass a filter it failed then listed as grown (all
    /// but the robots whose route is the same and whose Start stayed or moved within its first
    /// leg: see [`reach_shrank`]); the kept blocks become `old_blocks`, and the versions now
    /// are recorded. Under the bound on ties (`ties`, the schedule's groups now), a robot whose
    /// group or its size changed is listed as changed too, its plan moved or not: a hand-over
    /// made or undone between two other robots changes the groups of every robot tied to them.
    pub fn begin_round(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        ties: Option<&TieGroups>,
        moved: &mut Moved,
    ) {
        let tie_of = |x: RobotIdx| ties.map(|t| t.tie(x));
        let robots = sched.plans.len();
        if self.seen.len() == robots {
            moved.clear(robots);
            for (x, (p, v)) in sched.plans.iter().zip(&self.seen).enumerate() {
                let head = p.version != v.plan;
                let tail = p.tail_version != v.tail;
                if head {
                    moved.mark(PartKind::Head, x);
                }
                if tail {
                    moved.mark(PartKind::Tail, x);
                }
                // A robot back in service may pass every filter, its version unmoved or not.
                let revived = p.active && !v.active;
                if !(head || tail || revived || tie_of(x) != v.tie) {
                    continue;
                }
                moved.changed.push(x);
                let same_route = p.route_version == v.route && !revived;
                if !same_route || v.start.is_none() || start_place(p) != v.start {
                    moved.relocated.push(x);
                }
                if !same_route || !reach_shrank(sc, p, v.start) {
                    moved.grown.push(x);
                }
            }
        } else {
            moved.all(robots);
        }
        self.seen.clear();
        self.seen
            .extend(sched.plans.iter().enumerate().map(|(x, p)| PlanVersions {
                plan: p.version,
                tail: p.tail_version,
                route: p.route_version,
                start: start_place(p),
                active: p.active,
                tie: tie_of(x),
            }));
        std::mem::swap(&mut self.old_blocks, &mut self.blocks);
        self.blocks.clear();
        self.by_key.clear();
        self.round_holders.clear();
    }

    /// End of making a round's blocks: what last round's bids this round did not take is not
    /// needed again; dropped now, the cache's stale parts are held by nothing and their
    /// allocations reused.
    pub fn end_blocks(&mut self) {
        self.old_blocks.clear();
    }

    /// Item `m`'s holder side on robot `r` (from the cache while the plans it read hold, else
    /// computed with `ev` and cached), pushed to `round_holders`; its index there, or `None`
    /// when no joining robot can make a transfer of m pay.
    pub fn holder_for(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        m: ItemIdx,
        r: RobotIdx,
        ev: &mut Evaluator,
        cache: bool,
    ) -> Option<usize> {
        let cached = self
            .holders
            .get(&key(m, r))
            .filter(|e| cache && deps_hold(sched, &e.deps));
        let side = match cached {
            Some(e) => Arc::clone(&e.side),
            None => {
                ev.begin_reads(sched.plans.len());
                let side = Arc::new(holder_side(sc, sched, m, r, ev));
                // `hopeless` reads r's plan too.
                ev.note_read(r);
                if cache {
                    let deps = reads_of(ev, sched);
                    let side = Arc::clone(&side);
                    self.holders.insert(key(m, r), HolderEntry { side, deps });
                }
                side
            }
        };
        if side
            .as_ref()
            .as_ref()
            .is_some_and(|h| h.hopeless(sc, sched))
        {
            return None;
        }
        self.round_holders.push(side);
        Some(self.round_holders.len() - 1)
    }

    /// Last round's block for custody entry `i` with key `k` (usually where it was; `None`
    /// when it had none): its ends and its jobs, taken out of `old_blocks`.
    pub fn take_old_block(&mut self, i: usize, k: u64) -> Option<OldBlock> {
        let found = if self.old_blocks.get(i).is_some_and(|b| b.key == k) {
            Some(i)
        } else {
            if self.by_key.is_empty() {
                let keys = self.old_blocks.iter().enumerate().map(|(j, b)| (b.key, j));
                self.by_key.extend(keys);
            }
            let blocks = &self.old_blocks;
            self.by_key.get(&k).copied().filter(|&j| blocks[j].key == k)
        };
        found.map(|j| {
            let b = &mut self.old_blocks[j];
            // Taken once: a key found again finds nothing.
            b.key = TAKEN;
            OldBlock {
                ends: b.ends,
                jobs: std::mem::take(&mut b.jobs),
            }
        })
    }

    /// Keeps the first jobs in block order (by joining robot within a block where the cut
    /// falls), the same whatever the cache: at most `left` of them, of at most `work` in all
    /// ([`job_work`]). Returns the work kept.
    pub fn cut_to_budget(&mut self, sched: &Schedule, mut left: usize, mut work: u64) -> u64 {
        let mut kept = 0;
        for b in &mut self.blocks {
            let w = |j: &TransferJob| job_work(b.span, sched.plans[j.s].actions.len());
            let all: u64 = b.jobs.iter().map(w).sum();
            if b.jobs.len() > left || all > work {
                b.jobs.sort_unstable_by_key(|j| j.s);
                let mut n = 0;
                let mut sum = 0;
                for wj in b.jobs.iter().map(w) {
                    if n == left || sum + wj > work {
                        break;
                    }
                    n += 1;
                    sum += wj;
                }
                b.jobs.truncate(n);
                left = 0;
                work = 0;
                kept += sum;
            } else {
                left -= b.jobs.len();
                work -= all;
                kept += all;
            }
        }
        kept
    }

    /// The jobs of this round's blocks, in block order.
    pub fn jobs(&self) -> impl Iterator<Item = &TransferJob> {
        self.blocks.iter().flat_map(|b| &b.jobs)
    }
}

/// The plans `ev` read since its reads began, with their versions: a bid's dependencies.
pub(super) fn reads_of(ev: &Evaluator, sched: &Schedule) -> Deps {
    ev.reads
        .iter()
        .map(|&x| PlanRead {
            robot: x,
            version: sched.plans[x].version,
        })
        .collect()
}

#[cfg(test)]
#[path = "book_tests.rs"]
mod tests;
