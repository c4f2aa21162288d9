//! Algorithm 1: the auction.
//!
//! Each round, every robot places its single cheapest bid: inserting an unassigned item
//! ([`crate::insert`]), or — as the joining robot s — splitting an item another robot r
//! transports ([`crate::transfer`]; valid only when it lowers total cost). Bids are taken
//! cheapest first; a bid is applied unless its item or any plan it reads (the changed robots and
//! everything linked to them through transfers) was already changed this round, in which case it
//! is dropped and re-evaluated next round. Rounds repeat until no robot has a valid bid. Under
//! hard windows an item no robot can serve alone may still be taken by a joint bid (one robot
//! retrieves, another delivers); otherwise it is rejected with the reason.
//!
//! **Fixed cost per robot** (fewest vehicles first, as in Li & Lim's PDPTW): the *fleet rule*.
//! A round applies only bids of robots already in use, and of the insertion bids only one: the
//! item of greatest regret ([`REGRET_K`]: how much dearer its next-best robots are, a new route
//! counting as the next option and no option at all as more than any), so items only one route
//! can take are placed before the others fill it. Only when no robot in use can take anything
//! does one more robot join, seeded with the pending item farthest from every route in use (for
//! the first, the farthest from the depot). [`solve`] adds route elimination and resale by
//! re-auction (see there). Without a fixed cost the auction is exactly Algorithm 1.
//!
//! **Bid cache.** A bid depends only on the plans it reads; [`crate::stn::refresh`] bumps the
//! version of every plan whose actions or times change, so a bid cached with the versions of its
//! robots is reused until one of them changes.

use crate::insert::{best_insertion, carried_delivery_move, insertion_move, Insertion};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, custody, Evaluator, Move, MoveKind};
use crate::schedule::{Action, ActionKind, Rejection, Schedule};
use crate::stn::Stn;
use crate::transfer::{
    best_joint, best_transfer_parts, holder_side, within_budget, Holder, TransferScratch,
};
use crate::units::{Cost, Time};
use rayon::prelude::*;
use smallvec::SmallVec;
use std::cell::RefCell;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Arc;

/// Switches of the auction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AuctionOptions {
    /// Transfer bids on planned items (Algorithm 1, line 7).
    pub transfers: bool,
    /// Joint bids for items no single robot can serve (hard windows).
    pub joint: bool,
    /// Reuse bids whose plans have not changed.
    pub cache: bool,
    /// Compute transfer bids on the rayon thread pool (same results, sooner on idle cores).
    pub parallel: bool,
}

impl Default for AuctionOptions {
    fn default() -> Self {
        AuctionOptions {
            transfers: true,
            joint: true,
            cache: true,
            parallel: true,
        }
    }
}

/// Which planned items receive transfer bids in a round (Algorithm 1, line 7).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TransferScope {
    /// Every planned item with every other robot, every round: the paper's rule.
    #[default]
    All,
    /// Only pairs of robots at least one of which this run of the auction placed an item on
    /// (its insertions and joint bids, with the robots tied to them whose times moved). A
    /// transfer between two plans the request left alone did not pay when the last request
    /// ended; only the robots' progress since could make it pay. A hand-over the run makes
    /// does not widen the scope (else each would bring in two more robots' every pair, and a
    /// busy fleet's rounds run on robot after robot). The work per request then grows with the
    /// robots its items land on, not with the live set: the fleet server's default.
    Touched,
}

/// Counters, cumulative over the auction's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AuctionStats {
    /// Rounds run.
    pub rounds: u64,
    /// Candidate evaluations (position pairs on chains, networks solved otherwise).
    pub evaluations: u64,
    /// Bids served from the cache.
    pub cache_hits: u64,
    /// Bids computed.
    pub cache_misses: u64,
    /// Insertions applied.
    pub inserts: u64,
    /// Transfers applied.
    pub transfers: u64,
    /// Joint bids applied.
    pub joints: u64,
}

impl AuctionStats {
    fn add(&mut self, o: &AuctionStats) {
        self.rounds += o.rounds;
        self.evaluations += o.evaluations;
        self.cache_hits += o.cache_hits;
        self.cache_misses += o.cache_misses;
        self.inserts += o.inserts;
        self.transfers += o.transfers;
        self.joints += o.joints;
    }
}

/// A fast hasher for the packed integer keys of the bid cache.
#[derive(Default)]
struct KeyHasher(u64);
impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x517c_c1b7_2722_0a95);
        }
    }
    fn write_u64(&mut self, x: u64) {
        // splitmix64's finalizer: every input bit reaches the low bits (bucket) and the high bits
        // (tag) that the table uses.
        let mut z = (self.0 ^ x).wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        self.0 = z ^ (z >> 31);
    }
}
type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<KeyHasher>>;

/// The plans a bid was computed from, with their versions: the bid holds while they do. Bids
/// read two or three plans, so they are kept inline.
type Deps = SmallVec<[(RobotIdx, u64); 4]>;

/// Whether every plan a bid read still has the version it read (its tail version for the tail
/// part of a transfer bid).
fn deps_hold(sched: &Schedule, deps: &Deps, tail: bool) -> bool {
    deps.iter().all(|&(x, v)| {
        let p = &sched.plans[x];
        v == if tail { p.tail_version } else { p.version }
    })
}

#[derive(Clone, Debug)]
struct InsEntry {
    deps: Deps,
    bid: Option<Insertion>,
}

/// One part (head or tail, see [`crate::transfer::Part`]) of a transfer bid: the best move of
/// that part, shared since most are looked at and not applied, and the plans it read (with their
/// versions for the head part, their tail versions for the tail part).
#[derive(Clone, Debug)]
struct PartBid {
    bid: Option<Arc<Move>>,
    deps: Deps,
    /// The robots of `deps` as a bit set (see [`robot_mask`]).
    mask: u128,
}

/// The robots of `deps` as a bit set, or all ones when one of them is past bit 127 (then the
/// versions are compared instead).
fn robot_mask(deps: &Deps) -> u128 {
    deps.iter()
        .try_fold(0u128, |m, &(x, _)| (x < 128).then(|| m | 1 << x))
        .unwrap_or(u128::MAX)
}

/// A cached transfer bid: both parts, shared with the round's jobs (a clone is a count).
type Parts = [Option<Arc<PartBid>>; 2];

/// The cached transfer bids of one item and its holder, by joining robot: one lookup serves
/// the holder's whole row of pairs, which lie together in memory.
type TrRow = Vec<Parts>;

/// The transfer bids of one round for one item and holder (`key(m, r)`, and its holder side's
/// index in the round's list), one per joining robot
/// that passed the filters (in robot order, but for the robots that changed since the round
/// before, which come last).
type JobBlock = (u64, usize, Vec<TransferJob>);

/// One transfer bid to place: item `m` held by `r`, joining robot `s`, and its parts once known.
#[derive(Clone, Debug)]
struct TransferJob {
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    parts: Parts,
    /// Each part's [`PartBid::mask`], kept here so that checking a part kept from the last
    /// round reads nothing behind its pointer.
    masks: [u128; 2],
}

/// The masks of `parts`.
fn part_masks(parts: &Parts) -> [u128; 2] {
    [0, 1].map(|k| parts[k].as_ref().map_or(0, |p| p.mask))
}

impl TransferJob {
    /// The better of the two parts (tail on a tie), with the plans both read.
    fn result(&self, sched: &Schedule) -> Option<(Arc<Move>, Deps)> {
        let [head, tail] = &self.parts;
        let hb = head.as_ref().and_then(|p| p.bid.as_ref());
        let tb = tail.as_ref().and_then(|p| p.bid.as_ref());
        let best = match (hb, tb) {
            (Some(h), Some(t)) => Some(if h.delta < t.delta { h } else { t }),
            (h, t) => h.or(t),
        }?;
        // The tail part's deps hold tail versions; conflicts are checked on robots changed in
        // this round, so the robots are what matters here.
        let deps = self
            .parts
            .iter()
            .flatten()
            .flat_map(|p| p.deps.iter())
            .map(|&(x, _)| (x, sched.plans[x].version))
            .collect();
        Some((best.clone(), deps))
    }
}

/// The parts of a cached transfer bid that still hold (the tail part against tail versions),
/// each counted in `hits`.
fn holding_parts(sched: &Schedule, cached: Option<&Parts>, hits: &mut u64) -> Parts {
    let mut parts = [None, None];
    for (k, part) in cached.into_iter().flatten().enumerate() {
        if let Some(pb) = part
            .as_ref()
            .filter(|pb| deps_hold(sched, &pb.deps, k == 1))
        {
            *hits += 1;
            parts[k] = Some(Arc::clone(pb));
        }
    }
    parts
}

thread_local! {
    /// The scratch space of a thread computing bids for [`Auction`], kept between calls:
    /// fresh buffers for every call cost more than the bids themselves on small rounds.
    static WORKER: RefCell<Option<Scratch>> = const { RefCell::new(None) };
}

/// A worker thread's evaluator, transfer scratch and insertion scratch.
type Scratch = (Evaluator, TransferScratch, Vec<Action>);

/// A thread's scratch space while it computes bids, handed back to the thread when dropped.
struct Worker {
    ev: Evaluator,
    ws: TransferScratch,
    seq: Vec<Action>,
}

impl Worker {
    /// The thread's scratch space (new if it has none), with the auction's wait bound.
    fn take(max_handover_wait: Option<f64>) -> Self {
        let (mut ev, ws, seq) = WORKER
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
        let kept = (
            std::mem::take(&mut self.ev),
            std::mem::take(&mut self.ws),
            std::mem::take(&mut self.seq),
        );
        // A thread being torn down has no slot left; its scratch goes with it.
        let _ = WORKER.try_with(|w| *w.borrow_mut() = Some(kept));
    }
}

/// The plans `ev` read since its reads began, with their versions: a bid's dependencies.
fn reads_of(ev: &Evaluator, sched: &Schedule) -> Deps {
    ev.reads
        .iter()
        .map(|&x| (x, sched.plans[x].version))
        .collect()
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
    if sc.window_kind(m) == crate::model::WindowKind::Hard {
        ev.max_handover_wait = None;
    }
    let bid = best_insertion(sc, sched, r, m, ev, seq);
    ev.max_handover_wait = limit;
    (bid, reads_of(ev, sched))
}

/// Fewest bids to compute before the work is spread over threads.
const PARALLEL_MIN: usize = 64;
/// The same for insertion bids into plans tied by hand-overs.
const PARALLEL_INSERT_MIN: usize = 16;

/// Bid owned by one robot this round, with the plans it read.
#[derive(Clone, Debug)]
enum Bid {
    Insert(RobotIdx, ItemIdx, Insertion, Deps),
    Other(Arc<Move>, Deps),
}

impl Bid {
    fn cost(&self) -> Cost {
        match self {
            Bid::Insert(_, _, ins, _) => ins.delta,
            Bid::Other(mv, _) => mv.delta,
        }
    }
}

/// The auction's state: scratch space and bid caches, kept across calls so an online planner
/// reuses bids between requests.
#[derive(Clone, Debug, Default)]
pub struct Auction {
    /// Switches.
    pub opts: AuctionOptions,
    /// Which planned items receive transfer bids.
    pub scope: TransferScope,
    /// Most transfer bids one run ([`Auction::run`]) looks at, over all its rounds: the pairs
    /// left after the cheap filters count (cache hits included, so the count and the outcome
    /// do not depend on the cache), in their usual order; past the budget a round keeps the
    /// first ones, and later rounds place the run's items by insertion and joint bids alone.
    /// `None`: no limit, the paper's auction. A bound on the work a fleet server does for one
    /// request or report when the live set is large and plans are linked by many hand-overs;
    /// deterministic, so replaying a log gives the same schedule.
    pub transfer_budget: Option<u64>,
    /// Most robots one group of plans tied together by planned hand-overs may hold after a
    /// transfer bid (see [`tie_groups`]): a transfer between two robots of different groups
    /// whose sizes add up to more is not bid. `None`: no limit, the paper's auction.
    ///
    /// Every evaluation walks the part of a tied group downstream of the change, so the cost
    /// of a bid grows with the group. In a busy fleet that plans a hand-over at almost every
    /// meeting, unbounded groups grow to most of the fleet (20–40 of 80 robots in the server's
    /// load benchmark) and each bid walks them; the bound keeps the work per bid flat. Joint
    /// bids (an item no single robot can serve in time) are not bounded: they decide whether
    /// a request is accepted at all. Deterministic: the groups are those of the schedule.
    pub max_tied: Option<usize>,
    /// Longest a robot may be planned to stand at a meeting point waiting for its partner, in
    /// a hand-over a transfer bid creates ([`Evaluator::max_handover_wait`]); `None`: no
    /// limit, the paper's auction. The cost of a schedule does not price a robot's idle time,
    /// so in a saturated stream of requests the auction happily plans a robot to wait ten
    /// minutes for a partner when it has nothing else planned yet, and the requests that come
    /// meanwhile find it busy waiting. Joint bids are not bounded (they decide whether a
    /// request is accepted at all).
    pub max_handover_wait: Option<Time>,
    /// Counters.
    pub stats: AuctionStats,
    ev: Evaluator,
    stn: Stn,
    ws: TransferScratch,
    scratch: Vec<crate::schedule::Action>,
    ins_cache: FastMap<u64, InsEntry>,
    /// [`Auction::insertion_bids`]' buffer, kept between rounds.
    ins_bids: Vec<(RobotIdx, Option<Insertion>, Deps)>,
    /// Transfer bids by `key(m, r)`: item and holder. Rows of pairs no longer in custody
    /// are dropped at the start of each round, so the cache holds the live items only.
    tr_cache: FastMap<u64, TrRow>,
    /// The last round's transfer bids (see [`Auction::rounds`]) by item and holder, and —
    /// when they are the last run's final round, still valid for the schedule it left — the
    /// plan versions they were made against (empty otherwise).
    blocks: Vec<JobBlock>,
    prev_versions: Vec<(u64, u64)>,
    /// The round before's blocks while a round makes its own (a buffer).
    old_blocks: Vec<JobBlock>,
    /// What a transfer bid for an item shares with every joining robot, by `key(m, r)`, with
    /// the plans it read and their versions: recomputed only when one of them changed.
    holder_cache: FastMap<u64, (Arc<Option<Holder>>, Deps)>,
    /// Transfer bids looked at in the current run (against `transfer_budget`).
    run_jobs: u64,
    /// With a fixed cost per robot: how many robots to bring into use before any item is
    /// inserted into a route, each seeded like a robot joining the fleet (farthest from every
    /// route in use), so the regret rounds fill that many routes in parallel. 0: robots join one
    /// at a time, only when no robot in use can take anything.
    pub open_routes: usize,
}

/// A cache key of an item and a robot: the item in bits 40 and up.
#[inline]
fn key(m: ItemIdx, r: RobotIdx) -> u64 {
    ((m as u64) << 40) ^ r as u64
}

impl Auction {
    /// A new auction with the given options.
    pub fn new(opts: AuctionOptions) -> Self {
        Auction {
            opts,
            ..Default::default()
        }
    }

    /// The temporal-network scratch space, for callers that refresh plans themselves.
    pub fn stn(&mut self) -> &mut Stn {
        &mut self.stn
    }

    /// Runs Algorithm 1 on `sched` until no robot has a valid bid. `pending` holds the items to
    /// insert; on return it holds nothing: each was inserted, or rejected (hard windows only)
    /// and listed in the returned rejections (also appended to `sched.rejected`).
    pub fn run(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
    ) -> Vec<Rejection> {
        // Called from outside the rayon pool, the run itself goes onto a pool thread: the
        // pool's threads that wait for work after a parallel step spin for a while, and on a
        // machine with as many cores as the pool has threads they would compete with the
        // calling thread's serial steps. Insertion-only runs are too short to pay the handoff.
        if self.opts.parallel
            && self.opts.transfers
            && rayon::current_thread_index().is_none()
            && rayon::current_num_threads() > 1
        {
            return rayon::scope(|_| self.run_here(sc, sched, pending));
        }
        self.run_here(sc, sched, pending)
    }

    fn run_here(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
    ) -> Vec<Rejection> {
        self.ev.max_handover_wait = self.max_handover_wait.map(|t| t.0);
        // Robots this run changed (for `TransferScope::Touched`).
        let mut touched: Vec<RobotIdx> = Vec::new();
        self.run_jobs = 0;
        if self.ins_cache.len() > pending.len() * sched.plans.len() {
            // Insertion bids of items placed in earlier runs are never read again.
            let mut items = pending.clone();
            items.sort_unstable();
            self.ins_cache
                .retain(|&k, _| items.binary_search(&((k >> 40) as ItemIdx)).is_ok());
        }
        // Items aboard at the start with no Deliver yet get one first: they cannot be refused.
        pending.retain(|&m| {
            let holder = sched.plans.iter().position(|p| {
                p.actions.iter().any(|a| a.item == Some(m) && a.carried)
                    && !p.actions.iter().any(|a| {
                        a.item == Some(m)
                            && matches!(
                                a.kind,
                                ActionKind::Deliver | ActionKind::TransferSend | ActionKind::Return
                            )
                    })
            });
            match holder {
                Some(r) => {
                    let mv = carried_delivery_move(sc, sched, r, m, &mut self.ev);
                    if let Ok(refreshed) = apply(sc, sched, &mv, &mut self.stn) {
                        touched.extend(refreshed);
                    }
                    false
                }
                None => true,
            }
        });
        let mut rejected = Vec::new();
        loop {
            self.rounds(sc, sched, pending, &mut touched);
            if pending.is_empty() {
                break;
            }
            // No robot can serve what is left on its own: try hand-overs, then reject.
            let mut progressed = false;
            if self.opts.joint {
                if let Some(mv) = self.best_joint_any(sc, sched, pending) {
                    if let Ok(refreshed) = apply(sc, sched, &mv, &mut self.stn) {
                        touched.extend(refreshed);
                        pending.retain(|&m| m != mv.item);
                        self.stats.joints += 1;
                        progressed = true;
                    }
                }
            }
            if !progressed {
                for m in pending.drain(..) {
                    let rej = Rejection {
                        item: m,
                        reason: rejection_reason(sc, m),
                    };
                    sched.rejected.push(rej.clone());
                    rejected.push(rej);
                }
                break;
            }
        }
        self.stats.evaluations = self.ev.evaluations;
        rejected
    }

    fn rounds(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
        touched_list: &mut Vec<RobotIdx>,
    ) {
        let nr = sched.plans.len();
        let mut touched = vec![false; nr];
        for &r in touched_list.iter() {
            touched[r] = true;
        }
        let scoped = self.scope == TransferScope::Touched;
        let mut best: Vec<Option<Bid>> = vec![None; nr];
        let mut changed = vec![false; nr];
        let mut custody_list: Vec<(ItemIdx, RobotIdx)> = Vec::new();
        let mut holders: Vec<Arc<Option<Holder>>> = Vec::new();
        // This round's transfer bids by item and holder, kept in place into the next round
        // where neither robot changed since, and last round's while this round's are made; the
        // buffers are kept between calls.
        let mut blocks = std::mem::take(&mut self.blocks);
        let mut old_blocks = std::mem::take(&mut self.old_blocks);
        let mut at: FastMap<u64, usize> = FastMap::default();
        let mut changed_list: Vec<RobotIdx> = Vec::new();
        let mut stale: Vec<bool> = Vec::new();
        let mut first = true;
        // The plans' (version, tail version) when the bids in `blocks` were last looked at.
        let mut seen = std::mem::take(&mut self.prev_versions);
        // The last run's final round still stands for the plans whose versions have not moved
        // since: the first round treats those as unchanged, as later rounds do. Only with the
        // paper's rules (the scope and the budget depend on the run).
        if self.opts.cache
            && self.scope == TransferScope::All
            && self.transfer_budget.is_none()
            && seen.len() == nr
        {
            for (x, c) in changed.iter_mut().enumerate() {
                *c = sched.plans[x].version != seen[x].0;
            }
            first = false;
        } else {
            blocks.clear();
            seen.clear();
        }
        // Whether `blocks` holds bids of this run's latest round.
        let mut prev_fresh;
        // Fixed cost per robot: the fleet rule, which needs every item's bids.
        let fleet = sc.params.robot_fixed_cost > 0.0;
        let mut item_bids: Vec<ItemBids> = Vec::new();
        loop {
            self.stats.rounds += 1;
            best.iter_mut().for_each(|b| *b = None);
            item_bids.clear();
            // Line 5: insertion bids for unassigned items. Only plans tied by hand-overs make
            // them dear (priced through the network of their group; a chain's every position
            // pair is checked in O(1), faster than a handoff to another thread): with enough of
            // those, the bids the cache does not answer are computed on the pool.
            let spread = self.opts.parallel
                && rayon::current_num_threads() > 1
                && sched.plans.iter().filter(|p| p.active && p.linked).count()
                    >= PARALLEL_INSERT_MIN;
            for &m in pending.iter() {
                let mut ib = ItemBids::default();
                let mut bids = std::mem::take(&mut self.ins_bids);
                if spread {
                    self.insertion_bids(sc, sched, m, &mut bids);
                } else {
                    bids.clear();
                    for r in (0..nr).filter(|&r| sched.plans[r].active) {
                        let (bid, deps) = self.insertion_bid(sc, sched, r, m);
                        bids.push((r, bid, deps));
                    }
                }
                for (r, bid, deps) in bids.drain(..) {
                    if let Some(ins) = bid {
                        if fleet {
                            ib.note(sched, Bid::Insert(r, m, ins, deps.clone()));
                        }
                        offer(&mut best[r], Bid::Insert(r, m, ins, deps));
                    }
                }
                self.ins_bids = bids;
                if fleet {
                    item_bids.push(ib);
                }
            }
            // Line 7: transfer bids for planned items, owned by the joining robot.
            // Past the budget: no more transfer bids in this run.
            let within = self.transfer_budget.is_none_or(|b| self.run_jobs < b);
            prev_fresh = false;
            if self.opts.transfers && within {
                prev_fresh = true;
                custody_list.clear();
                for (r, p) in sched.plans.iter().enumerate() {
                    for a in &p.actions {
                        if let Some(m) = a.item {
                            // Once per item and holder (an item may come back to a robot
                            // that handed it on; its bids are for its first custody).
                            if matches!(a.kind, ActionKind::Retrieve | ActionKind::TransferReceive)
                                && custody(&p.actions, m).is_some()
                                && !custody_list
                                    .iter()
                                    .rev()
                                    .take_while(|&&(_, x)| x == r)
                                    .any(|&(x, _)| x == m)
                            {
                                custody_list.push((m, r));
                            }
                        }
                    }
                }
                if self.opts.cache
                    && (self.tr_cache.len() > custody_list.len()
                        || self.holder_cache.len() > custody_list.len())
                {
                    // Rows of items delivered or handed on are never read again.
                    let mut live: Vec<u64> = custody_list.iter().map(|&(m, r)| key(m, r)).collect();
                    live.sort_unstable();
                    self.tr_cache.retain(|k, _| live.binary_search(k).is_ok());
                    self.holder_cache
                        .retain(|k, _| live.binary_search(k).is_ok());
                }
                // Cheap filters and cache lookups in order; the bids left to compute are
                // computed (in parallel when worth it), then every bid is offered in item and
                // holder order (an item and holder's bids each go to a different joining
                // robot, so their own order does not matter), and results never depend on the
                // cache or on threads. After the first round, a pair of robots neither of
                // which changed keeps last round's outcome in place (the filters read only
                // their two plans; a part that read a changed plan is recomputed).
                let boxes = plan_boxes(sc, sched);
                // The robots whose plan (and whose plan's tail) changed since the last look,
                // against which the bids kept from then are checked; the look is now.
                let mut moved = [0u128; 2];
                for (x, p) in sched.plans.iter().enumerate().take(128) {
                    if let Some(&(v, tv)) = seen.get(x) {
                        moved[0] |= u128::from(p.version != v) << x;
                        moved[1] |= u128::from(p.tail_version != tv) << x;
                    } else {
                        moved = [u128::MAX; 2];
                    }
                }
                seen.clear();
                seen.extend(sched.plans.iter().map(|p| (p.version, p.tail_version)));
                let groups = self.max_tied.map(|cap| (cap, tie_groups(sched)));
                // Whether a hand-over between r and s would keep the tie groups within bounds,
                // and whether the pair may place a bid at all this round.
                let tied_ok = |r: RobotIdx, s: RobotIdx| {
                    groups.as_ref().is_none_or(|(cap, (group, size))| {
                        let (a, b) = (group[r], group[s]);
                        a == b || size[a] + size[b] <= *cap
                    })
                };
                let allowed = |r: RobotIdx, s: RobotIdx| {
                    s != r && (!scoped || touched[r] || touched[s]) && tied_ok(r, s)
                };
                std::mem::swap(&mut old_blocks, &mut blocks);
                blocks.clear();
                at.clear();
                changed_list.clear();
                changed_list.extend((0..nr).filter(|&x| changed[x]));
                // Robots whose pairs kept from last round are looked at afresh.
                stale.clear();
                stale.extend((0..nr).map(|x| changed[x] || !sched.plans[x].active));
                holders.clear();
                for (i, &(m, r)) in custody_list.iter().enumerate() {
                    let acts = &sched.plans[r].actions;
                    let Some((p, q)) = custody(acts, m) else {
                        continue;
                    };
                    let ends = [acts[p].loc, acts[q].loc];
                    let pts = ends.map(|e| e.map(|n| sc.map.coords(n)));
                    // No joining robot can make a transfer of m pay: no bids to place.
                    let cached = self
                        .holder_cache
                        .get(&key(m, r))
                        .filter(|(_, deps)| self.opts.cache && deps_hold(sched, deps, false));
                    let holder = match cached {
                        Some((h, _)) => Arc::clone(h),
                        None => {
                            self.ev.begin_reads(nr);
                            let h = Arc::new(holder_side(sc, sched, m, r, &mut self.ev));
                            // `hopeless` reads r's plan too.
                            self.ev.note_read(r);
                            if self.opts.cache {
                                let deps = self.reads(sched);
                                self.holder_cache.insert(key(m, r), (Arc::clone(&h), deps));
                            }
                            h
                        }
                    };
                    if holder
                        .as_ref()
                        .as_ref()
                        .is_some_and(|h| h.hopeless(sc, sched))
                    {
                        continue;
                    }
                    let h = holders.len();
                    holders.push(holder);
                    let holder = &*holders[h];
                    // Whether m had bids last round depended on the plans its holder side
                    // read (hopeless or not): when one of them changed, every pair is looked
                    // at afresh (the bid cache still answers the parts that hold).
                    let fresh = changed[r]
                        || holder
                            .as_ref()
                            .is_some_and(|h| h.reads().iter().any(|&x| changed[x]));
                    let k = key(m, r);
                    // Last round's block of this item and holder: usually where it was.
                    let found = if old_blocks.get(i).is_some_and(|b| b.0 == k) {
                        Some(i)
                    } else {
                        if at.is_empty() {
                            at.extend(old_blocks.iter().enumerate().map(|(j, b)| (b.0, j)));
                        }
                        at.get(&k).copied()
                    };
                    let mut jobs =
                        found.map_or_else(Vec::new, |j| std::mem::take(&mut old_blocks[j].2));
                    let row = if self.opts.cache {
                        self.tr_cache.get(&k)
                    } else {
                        None
                    };
                    // The filters, then the cache, for a pair looked at afresh.
                    let mut hits = 0;
                    let look = |s: RobotIdx, jobs: &mut Vec<TransferJob>, hits: &mut u64| {
                        if !allowed(r, s) || !sched.plans[s].active {
                            return;
                        }
                        // The box test is cheaper than the budget test, which is cheaper than
                        // a cache lookup.
                        let far = boxes
                            .as_ref()
                            .is_some_and(|b| b.far(s, pts, sc.robots[s].budget.0));
                        if !far && within_budget(sc, sched, s, ends) {
                            let cached = row.and_then(|row| row.get(s));
                            let parts = holding_parts(sched, cached, hits);
                            let masks = part_masks(&parts);
                            jobs.push(TransferJob {
                                m,
                                r,
                                s,
                                parts,
                                masks,
                            });
                        }
                    };
                    if first || fresh || !self.opts.cache {
                        jobs.clear();
                        for s in 0..nr {
                            look(s, &mut jobs, &mut hits);
                        }
                    } else {
                        // After the first round, a pair of robots neither of which changed
                        // keeps last round's outcome in place (the filters read only their two
                        // plans); each part is checked against the versions it was cached
                        // under (the tail part's tail versions: a Start that moved leaves
                        // it): none of its robots moved since last round's look. A pair
                        // whose joining robot changed is looked at afresh.
                        // (The scope cannot have changed for a pair of robots neither of which
                        // changed: a robot comes into it when its plan changes.)
                        jobs.retain_mut(|job| {
                            let s = job.s;
                            if stale[s] || !tied_ok(r, s) {
                                return false;
                            }
                            for (k, part) in job.parts.iter_mut().enumerate() {
                                let mask = job.masks[k];
                                let holds = if mask != u128::MAX {
                                    part.is_some() && mask & moved[k] == 0
                                } else {
                                    part.as_ref()
                                        .is_some_and(|p| deps_hold(sched, &p.deps, k == 1))
                                };
                                if holds {
                                    hits += 1;
                                } else {
                                    *part = None;
                                }
                            }
                            true
                        });
                        for &s in &changed_list {
                            look(s, &mut jobs, &mut hits);
                        }
                    }
                    self.stats.cache_hits += hits;
                    blocks.push((k, h, jobs));
                }
                // What last round's bids this round did not take is not needed again; dropped
                // now, the cache's stale parts are held by nothing and their allocations reused.
                old_blocks.clear();
                if let Some(b) = self.transfer_budget {
                    // The first bids in order, up to the budget (the same whatever the cache:
                    // by joining robot within a block).
                    let mut left = b.saturating_sub(self.run_jobs) as usize;
                    for (_, _, jobs) in &mut blocks {
                        if jobs.len() > left {
                            jobs.sort_unstable_by_key(|j| j.s);
                            jobs.truncate(left);
                        }
                        left -= jobs.len();
                    }
                }
                self.run_jobs += blocks.iter().map(|b| b.2.len() as u64).sum::<u64>();
                self.compute_transfer_bids(sc, sched, &mut blocks, &holders);
                for job in blocks.iter().flat_map(|b| &b.2) {
                    if let Some((mv, deps)) = job.result(sched) {
                        offer(&mut best[job.s], Bid::Other(mv, deps));
                    }
                }
            }
            first = false;
            // Lines 11-17: winners cheapest first, conflicting bids dropped.
            let mut bids: Vec<Bid> = best.iter_mut().filter_map(Option::take).collect();
            if bids.is_empty() {
                break;
            }
            bids.sort_by(|a, b| a.cost().0.total_cmp(&b.cost().0));
            if fleet {
                self.fleet_rule(sc, sched, &mut item_bids, &mut bids);
            }
            changed.iter_mut().for_each(|c| *c = false);
            let mut items_done: Vec<ItemIdx> = Vec::new();
            let mut applied = 0;
            for bid in bids {
                let (mv, deps) = match bid {
                    Bid::Insert(r, m, ins, deps) => (insertion_move(sc, sched, r, m, &ins), deps),
                    Bid::Other(mv, deps) => {
                        // A cached tail move never read the Start (nor the Retrieves of what is
                        // aboard, which sit at Start), which may have moved since: use today's.
                        let mut mv = Move::clone(&mv);
                        for (x, seq) in &mut mv.changes {
                            let cur = &sched.plans[*x].actions;
                            let n = crate::insert::fixed_prefix(cur) + 1;
                            seq[..n].copy_from_slice(&cur[..n]);
                        }
                        (mv, deps)
                    }
                };
                // A bid that read a plan changed this round is stale: dropped, re-bid next round.
                if items_done.contains(&mv.item) || deps.iter().any(|&(x, _)| changed[x]) {
                    continue;
                }
                // Two hand-overs won in one round may each join two groups within the bound
                // and together exceed it: the bound holds against the schedule as it is now.
                if mv.kind == MoveKind::Transfer && self.joins_too_many(sched, &mv) {
                    continue;
                }
                if let Ok(refreshed) = apply(sc, sched, &mv, &mut self.stn) {
                    // The scope grows with the robots the run's items land on, not with the
                    // hand-overs it makes: each would bring in another robot's every pair, and
                    // the rounds could run on through the fleet.
                    let widens = mv.kind != MoveKind::Transfer;
                    for r in refreshed {
                        changed[r] = true;
                        if widens && !touched[r] {
                            touched[r] = true;
                            touched_list.push(r);
                        }
                    }
                    items_done.push(mv.item);
                    applied += 1;
                    if mv.kind != MoveKind::Transfer {
                        pending.retain(|&m| m != mv.item);
                        // Its insertion bids are never read again.
                        for x in 0..nr {
                            self.ins_cache.remove(&key(mv.item, x));
                        }
                    }
                    match mv.kind {
                        MoveKind::Insert => self.stats.inserts += 1,
                        MoveKind::Transfer => self.stats.transfers += 1,
                        MoveKind::Joint => self.stats.joints += 1,
                    }
                }
            }
            if applied == 0 {
                break;
            }
        }
        if prev_fresh {
            // The final round changed nothing: its bids stand for the schedule as left, and
            // `seen` holds the versions they were looked at under.
            self.prev_versions = seen;
        } else {
            blocks.clear();
        }
        self.blocks = blocks;
        self.old_blocks = old_blocks;
    }

    /// Whether applying transfer `mv` would tie groups of plans into one larger than
    /// [`Auction::max_tied`].
    fn joins_too_many(&self, sched: &Schedule, mv: &Move) -> bool {
        let Some(cap) = self.max_tied else {
            return false;
        };
        let (group, size) = tie_groups(sched);
        let mut seen: Vec<usize> = mv.changes.iter().map(|(x, _)| group[*x]).collect();
        seen.sort_unstable();
        seen.dedup();
        seen.len() > 1 && seen.iter().map(|&g| size[g]).sum::<usize>() > cap
    }

    fn reads(&self, sched: &Schedule) -> Deps {
        reads_of(&self.ev, sched)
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
            if let Some(e) = self.ins_cache.get(&key(m, r)) {
                if deps_hold(sched, &e.deps, false) {
                    self.stats.cache_hits += 1;
                    return Some((e.bid, e.deps.clone()));
                }
            }
        }
        self.stats.cache_misses += 1;
        None
    }

    fn cache_insertion(&mut self, r: RobotIdx, m: ItemIdx, bid: Option<Insertion>, deps: &Deps) {
        if self.opts.cache {
            self.ins_cache.insert(
                key(m, r),
                InsEntry {
                    deps: deps.clone(),
                    bid,
                },
            );
        }
    }

    /// Robot `r`'s insertion bid for item `m`, with the plans it read: from the cache when
    /// those still hold, else computed and cached.
    fn insertion_bid(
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
        out: &mut Vec<(RobotIdx, Option<Insertion>, Deps)>,
    ) {
        out.clear();
        let mut todo: Vec<usize> = Vec::new();
        for r in (0..sched.plans.len()).filter(|&r| sched.plans[r].active) {
            match self.cached_insertion(sched, r, m) {
                Some((bid, deps)) => out.push((r, bid, deps)),
                None => {
                    todo.push(out.len());
                    out.push((r, None, Deps::new()));
                }
            }
        }
        if todo.len() >= PARALLEL_INSERT_MIN {
            let robots: Vec<RobotIdx> = todo.iter().map(|&i| out[i].0).collect();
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
                out[i].1 = bid;
                out[i].2 = deps;
            }
        } else {
            for &i in &todo {
                let (bid, deps) =
                    insertion_for(sc, sched, out[i].0, m, &mut self.ev, &mut self.scratch);
                out[i].1 = bid;
                out[i].2 = deps;
            }
        }
        for &i in &todo {
            let (r, bid, ref deps) = out[i];
            self.cache_insertion(r, m, bid, deps);
        }
    }

    /// Computes the parts of the transfer bids in `blocks` that the cache did not answer, on the rayon
    /// pool when there are enough of them, and caches them. What a bid shares with every other
    /// bid for the same item and holder ([`Holder`], in `holders`, computed once per round) is
    /// computed once; both parts of a bid are searched in one pass.
    fn compute_transfer_bids(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        blocks: &mut [JobBlock],
        holders: &[Arc<Option<Holder>>],
    ) {
        let nr = sched.plans.len();
        // (block, job in it, holder)
        let mut todo: Vec<(usize, usize, usize)> = Vec::new();
        for (b, &(_, h, ref jobs)) in blocks.iter().enumerate() {
            for (i, j) in jobs.iter().enumerate() {
                let missing = j.parts.iter().filter(|p| p.is_none()).count();
                if missing == 0 {
                    continue;
                }
                self.stats.cache_misses += missing as u64;
                todo.push((b, i, h));
            }
        }
        let one =
            |ev: &mut Evaluator, ws: &mut TransferScratch, j: &TransferJob, h: &Option<Holder>| {
                let want = [j.parts[0].is_none(), j.parts[1].is_none()];
                ev.begin_reads(nr);
                let bids = match h {
                    Some(h) => best_transfer_parts(sc, sched, h, j.s, ev, ws, want, true),
                    None => {
                        ev.note_read(j.r);
                        [None, None]
                    }
                };
                let mut out: [Option<PartBid>; 2] = [None, None];
                for (k, bid) in bids.into_iter().enumerate() {
                    if want[k] {
                        let deps = ev
                            .reads
                            .iter()
                            .map(|&x| {
                                let p = &sched.plans[x];
                                (x, if k == 0 { p.version } else { p.tail_version })
                            })
                            .collect();
                        let mask = robot_mask(&deps);
                        out[k] = Some(PartBid {
                            bid: bid.map(Arc::new),
                            deps,
                            mask,
                        });
                    }
                }
                out
            };
        // On a pool of one thread the split only costs.
        let parallel =
            self.opts.parallel && todo.len() >= PARALLEL_MIN && rayon::current_num_threads() > 1;
        let results: Vec<[Option<PartBid>; 2]> = if parallel {
            let blocks_ref = &*blocks;
            let limit = self.max_handover_wait.map(|t| t.0);
            let (results, evals): (Vec<_>, Vec<u64>) = todo
                .par_iter()
                .map_init(
                    || Worker::take(limit),
                    |w, &(b, i, h)| {
                        let before = w.ev.evaluations;
                        let out = one(&mut w.ev, &mut w.ws, &blocks_ref[b].2[i], &holders[h]);
                        (out, w.ev.evaluations - before)
                    },
                )
                .unzip();
            self.ev.evaluations += evals.iter().sum::<u64>();
            results
        } else {
            let mut ev = std::mem::take(&mut self.ev);
            let mut ws = std::mem::take(&mut self.ws);
            let out = todo
                .iter()
                .map(|&(b, i, h)| one(&mut ev, &mut ws, &blocks[b].2[i], &holders[h]))
                .collect();
            self.ev = ev;
            self.ws = ws;
            out
        };
        // Jobs of one item and holder are contiguous: one row lookup each.
        let mut row: Option<(u64, &mut TrRow)> = None;
        for (&(b, i, _), res) in todo.iter().zip(results) {
            let j = &mut blocks[b].2[i];
            let k = key(j.m, j.r);
            if self.opts.cache && row.as_ref().is_none_or(|(rk, _)| *rk != k) {
                let new = self
                    .tr_cache
                    .entry(k)
                    .or_insert_with(|| vec![[None, None]; nr]);
                row = Some((k, new));
            }
            for (c, part) in res.into_iter().enumerate() {
                let Some(pb) = part else {
                    continue;
                };
                j.masks[c] = pb.mask;
                let pb = match row.as_mut() {
                    Some((_, row)) => {
                        if row.len() <= j.s {
                            row.resize(nr, [None, None]); // a robot joined since
                        }
                        let slot = &mut row[j.s][c];
                        // The stale part it replaces is usually held by nothing else: its
                        // allocation is reused.
                        match slot.as_mut().and_then(Arc::get_mut) {
                            Some(old) => *old = pb,
                            None => *slot = Some(Arc::new(pb)),
                        }
                        slot.clone()
                    }
                    None => Some(Arc::new(pb)),
                };
                j.parts[c] = pb;
            }
        }
    }

    fn best_joint_any(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        pending: &[ItemIdx],
    ) -> Option<Move> {
        let nr = sched.plans.len();
        let mut best: Option<Move> = None;
        let limit = self.ev.max_handover_wait.take();
        for &m in pending {
            for r in (0..nr).filter(|&r| sched.plans[r].active) {
                for s in (0..nr).filter(|&s| sched.plans[s].active) {
                    if let Some(mv) = best_joint(sc, sched, m, r, s, &mut self.ev, &mut self.ws) {
                        if best.as_ref().is_none_or(|b| mv.delta < b.delta) {
                            best = Some(mv);
                        }
                    }
                }
            }
        }
        self.ev.max_handover_wait = limit;
        best
    }

    /// Forgets every cached bid (after the map or the scenario changed under the schedule).
    pub fn clear_cache(&mut self) {
        self.ins_cache.clear();
        self.tr_cache.clear();
        self.holder_cache.clear();
        self.blocks.clear();
        self.prev_versions.clear();
    }
}

/// The groups of robots whose plans are tied together by planned hand-overs (a transfer's two
/// halves tie their robots; ties chain): for each robot the index of its group, and each
/// group's size. A robot with no hand-over planned is a group of its own.
pub fn tie_groups(sched: &Schedule) -> (Vec<usize>, Vec<usize>) {
    let n = sched.plans.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for (r, p) in sched.plans.iter().enumerate() {
        for a in &p.actions {
            if let Some(s) = a.partner.filter(|&s| s < n) {
                let (x, y) = (root(&mut parent, r), root(&mut parent, s));
                if x != y {
                    parent[x.max(y)] = x.min(y);
                }
            }
        }
    }
    let mut size = vec![0; n];
    let group: Vec<usize> = (0..n).map(|r| root(&mut parent, r)).collect();
    for &g in &group {
        size[g] += 1;
    }
    (group, size)
}

/// Bounding boxes of every robot's planned path, on maps where a path stays in the box of its
/// legs' ends and the distance to a box bounds the distance to anything in it: grids (L1) and
/// point sets (L2). A robot whose box is further than its budget from both ends of an item's
/// portion cannot be within budget of its path.
struct PlanBoxes {
    l1: bool,
    boxes: Vec<Option<(f64, f64, f64, f64)>>,
}

impl PlanBoxes {
    fn far(&self, s: RobotIdx, pts: [Option<(f64, f64)>; 2], budget: f64) -> bool {
        let Some((x0, x1, y0, y1)) = self.boxes[s] else {
            return false;
        };
        pts.iter().flatten().all(|&(x, y)| {
            let dx = (x0 - x).max(x - x1).max(0.0);
            let dy = (y0 - y).max(y - y1).max(0.0);
            let d = if self.l1 { dx + dy } else { dx.hypot(dy) };
            d > budget * (1.0 + 1e-12) + 1e-12
        })
    }
}

fn plan_boxes(sc: &Scenario, sched: &Schedule) -> Option<PlanBoxes> {
    let l1 = match sc.map.kind() {
        crate::map::MapKind::Grid => true,
        crate::map::MapKind::Euclidean => false,
        crate::map::MapKind::Graph => return None,
    };
    let grow = |b: Option<(f64, f64, f64, f64)>, (x, y): (f64, f64)| {
        Some(match b {
            None => (x, x, y, y),
            Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
        })
    };
    let boxes = sched
        .plans
        .iter()
        .map(|p| {
            p.actions
                .iter()
                .filter_map(|a| a.loc)
                .map(|n| sc.map.coords(n))
                .fold(None, grow)
        })
        .collect();
    Some(PlanBoxes { l1, boxes })
}

/// Regret-k of the fleet rule: an item's regret sums how much dearer its 2nd to k-th best
/// options are than its best (chosen on half of Li & Lim's 100-task set; 2–5 differ little).
pub const REGRET_K: usize = 3;

/// Whether a bid brings a robot not yet in use into the fleet.
fn idle_bid(sched: &Schedule, b: &Bid) -> bool {
    match b {
        Bid::Insert(r, ..) => !sched.plans[*r].is_used(),
        Bid::Other(mv, _) => mv.changes.iter().any(|(x, _)| !sched.plans[*x].is_used()),
    }
}

/// One pending item's insertion bids in a round, for the fleet rule: the costs of the robots
/// in use, its cheapest bid among them, and its cheapest bid from a robot not yet in use (a new
/// route, fixed cost included).
#[derive(Default)]
struct ItemBids {
    used: SmallVec<[f64; 8]>,
    best: Option<Bid>,
    idle: Option<Bid>,
}

impl ItemBids {
    fn note(&mut self, sched: &Schedule, b: Bid) {
        if idle_bid(sched, &b) {
            offer(&mut self.idle, b);
        } else {
            self.used.push(b.cost().0);
            offer(&mut self.best, b);
        }
    }

    /// The item's regret-k: `(options missing, Σ (c_j − c_1))` over its 2nd to k-th cheapest
    /// robots in use; a missing one counts as the new route's bid, or, when no robot not yet in
    /// use can take it either, as one more missing option (ranked above any sum).
    fn regret(&mut self) -> Option<(usize, f64, f64)> {
        self.best.as_ref()?;
        self.used.sort_by(f64::total_cmp);
        let c1 = self.used[0];
        let mut none = 0;
        let mut sum = 0.0;
        for j in 1..REGRET_K {
            match self
                .used
                .get(j)
                .copied()
                .or(self.idle.as_ref().map(|b| b.cost().0))
            {
                Some(c) => sum += c - c1,
                None => none += 1,
            }
        }
        Some((none, sum, c1))
    }
}

impl Auction {
    /// The fleet rule (a fixed cost per robot): of `bids`, the round keeps the transfer bids of
    /// robots in use, after the insertion bid of the item of greatest regret (ties: the cheaper,
    /// then the earlier pending). When fewer robots are in use than [`Auction::open_routes`], or
    /// no robot in use bids at all, the round's only bid is instead the one that brings one more
    /// robot in ([`seed_bid`]).
    fn fleet_rule(
        &self,
        sc: &Scenario,
        sched: &Schedule,
        items: &mut [ItemBids],
        bids: &mut Vec<Bid>,
    ) {
        let used = sched.plans.iter().filter(|p| p.is_used()).count();
        bids.retain(|b| matches!(b, Bid::Other(..)) && !idle_bid(sched, b));
        if used < self.open_routes {
            if let Some(b) = seed_bid(sc, items) {
                *bids = vec![b];
                return;
            }
        }
        let mut pick: Option<((usize, f64, f64), usize)> = None;
        for (i, ib) in items.iter_mut().enumerate() {
            let Some(key) = ib.regret() else { continue };
            let better = pick.is_none_or(|(p, _)| {
                key.0 > p.0 || (key.0 == p.0 && (key.1 > p.1 || (key.1 == p.1 && key.2 < p.2)))
            });
            if better {
                pick = Some((key, i));
            }
        }
        if let Some((_, i)) = pick {
            let win = items[i]
                .best
                .take()
                .expect("an item with a regret has a bid");
            bids.insert(0, win);
        } else if bids.is_empty() {
            bids.extend(seed_bid(sc, items));
        }
    }
}

/// The bid that brings one more robot into use: the pending item whose cheapest bid — from the
/// robots in use, or from a new route less its fixed cost — is dearest (the farthest from every
/// route in use; with none in use, from the robots' starts), by the robot not yet in use that
/// starts it cheapest. Near items are easy to fit into routes later, far ones are not.
fn seed_bid(sc: &Scenario, items: &mut [ItemBids]) -> Option<Bid> {
    let fixed = sc.params.robot_fixed_cost;
    let mut seed: Option<(f64, usize)> = None;
    for (i, ib) in items.iter().enumerate() {
        let Some(idle) = &ib.idle else { continue };
        let c = ib
            .used
            .iter()
            .copied()
            .fold(idle.cost().0 - fixed, f64::min);
        if seed.is_none_or(|(best, _)| c > best) {
            seed = Some((c, i));
        }
    }
    seed.and_then(|(_, i)| items[i].idle.take())
}

impl Auction {
    /// Route elimination by re-auction (offline, a fixed cost per robot): the robot with the
    /// fewest items puts them all back on sale and only the other robots in use may bid (no
    /// robot joins); when they take every one at a lower total cost (a robot's fixed cost
    /// saved) the robot leaves the fleet, otherwise it keeps its route and the next smallest
    /// tries. Until no route can be emptied. Routes linked by transfers stay as they are.
    pub fn empty_routes(&mut self, sc: &Scenario, sched: &mut Schedule) {
        loop {
            let mut order: Vec<(usize, RobotIdx)> = sched
                .plans
                .iter()
                .enumerate()
                .filter(|(_, p)| p.active && p.is_used() && !p.linked)
                .map(|(r, p)| (own_items(p).len(), r))
                .collect();
            order.sort_unstable();
            let emptied = order.iter().any(|&(_, r)| {
                let items = own_items(&sched.plans[r]);
                !items.is_empty() && self.resale(sc, sched, &items)
            });
            if !emptied {
                break;
            }
        }
    }

    /// Resale (offline, a fixed cost per robot): each planned item in turn is put back on sale
    /// to the robots in use, its own included; it moves when the schedule gets cheaper. Passes
    /// repeat until one moves nothing (at most `RESELL_PASSES`). An item left alone on its
    /// robot that another takes empties that route.
    pub fn resell(&mut self, sc: &Scenario, sched: &mut Schedule) {
        for _ in 0..RESELL_PASSES {
            let mut moved = false;
            for m in 0..sc.items.len() {
                let movable = sched
                    .plans
                    .iter()
                    .any(|p| p.active && !p.linked && own_items(p).contains(&m));
                if movable && self.resale(sc, sched, &[m]) {
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
    }

    /// Takes `items` out of `sched` and auctions them again (insertion bids only) among the
    /// robots still in use; keeps the result when every item found a robot and the schedule is
    /// cheaper. Returns whether it did.
    fn resale(&mut self, sc: &Scenario, sched: &mut Schedule, items: &[ItemIdx]) -> bool {
        let mut cand = sched.clone();
        let mut ok = crate::moves::remove_items(sc, &mut cand, items, &mut self.stn);
        if ok {
            let active: Vec<bool> = cand.plans.iter().map(|p| p.active).collect();
            for p in &mut cand.plans {
                p.active &= p.is_used();
            }
            let opts = self.opts;
            self.opts.transfers = false;
            self.opts.joint = false;
            let mut pending = items.to_vec();
            ok = self.run(sc, &mut cand, &mut pending).is_empty();
            self.opts = opts;
            for (p, a) in cand.plans.iter_mut().zip(active) {
                p.active = a;
            }
        }
        let before = sched.cost().0;
        if ok && cand.cost().0 < before - 1e-9 * before.abs().max(1.0) {
            *sched = cand;
            true
        } else {
            // The bid cache has seen the candidate's versions: never reuse them.
            sched.next_id = sched.next_id.max(cand.next_id);
            sched.next_version = sched.next_version.max(cand.next_version);
            false
        }
    }
}

/// The items a plan serves alone (Retrieve and Deliver its own, none aboard at its start).
fn own_items(p: &crate::schedule::Plan) -> Vec<ItemIdx> {
    p.actions
        .iter()
        .filter(|a| a.kind == ActionKind::Retrieve && !a.carried)
        .filter_map(|a| a.item)
        .collect()
}

fn offer(slot: &mut Option<Bid>, bid: Bid) {
    if slot.as_ref().is_none_or(|b| bid.cost() < b.cost()) {
        *slot = Some(bid);
    }
}

/// The numbers behind the rejection "cannot be delivered by …": the item's deadline and the
/// earliest time any robot could deliver it directly. A rejection carries only its sentence
/// (`Rejection::reason`, `ItemState::Rejected`); [`TooLate::from_reason`] reads the numbers
/// back out of it, so a caller that knows the wall clock (the server) can say them in clock
/// times. `sentence` and `from_reason` are the two halves of one format and are tested together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TooLate {
    /// The item's `latest`.
    pub deadline: Time,
    /// The earliest delivery any robot could make, going straight for the item.
    pub earliest: Time,
}

impl TooLate {
    const HEAD: &'static str = "cannot be delivered by ";
    const MIDDLE: &'static str = ": the earliest any robot could deliver it is ";

    /// The library's sentence: "cannot be delivered by 1296.26…: the earliest any robot could
    /// deliver it is 1389.262" (the deadline in full, so it reads back exactly).
    pub fn sentence(&self) -> String {
        format!(
            "{}{}{}{:.3}",
            Self::HEAD,
            self.deadline,
            Self::MIDDLE,
            self.earliest.0
        )
    }

    /// The numbers of a reason that contains [`TooLate::sentence`] (also after a prefix such as
    /// "no longer feasible: "); `None` for any other reason.
    pub fn from_reason(reason: &str) -> Option<TooLate> {
        let rest = &reason[reason.find(Self::HEAD)? + Self::HEAD.len()..];
        let (deadline, earliest) = rest.split_once(Self::MIDDLE)?;
        Some(TooLate {
            deadline: Time(deadline.parse().ok()?),
            earliest: Time(earliest.trim_end().parse().ok()?),
        })
    }
}

/// Why no robot could take item `m`, in words for the requester.
pub fn rejection_reason(sc: &Scenario, m: ItemIdx) -> String {
    let it = &sc.items[m];
    let map = &*sc.map;
    let max_cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(0);
    if it.size > max_cap {
        return format!(
            "size {} exceeds every robot's capacity (largest {max_cap})",
            it.size
        );
    }
    let direct = sc
        .robots
        .iter()
        .map(|r| {
            let reach = r.available_from + map.dist(r.start, it.pickup).over(r.speed);
            let pick = reach.max(it.earliest) + sc.retrieve_duration(m);
            pick + map.dist(it.pickup, it.dropoff).over(r.speed)
        })
        .fold(crate::units::Time::INFINITY, crate::units::Time::min);
    if !direct.is_finite() {
        return "no robot can reach the pickup and the dropoff on this map".to_string();
    }
    if direct.0 > it.latest.0 + 1e-9 {
        let late = TooLate {
            deadline: it.latest,
            earliest: direct,
        };
        return late.sentence();
    }
    "no robot, alone or with a hand-over, can fit it into its schedule without missing a hard time window or exceeding its capacity".to_string()
}

/// Fleet sizes below the first construction's that [`solve`] also opens in parallel (a fixed
/// cost per robot): one and two fewer (chosen on half of Li & Lim's 100-task set).
pub const FEWER_ROUTES_TRIED: usize = 2;

/// Most passes of [`Auction::resell`] (each moves at least one item or is the last; on Li & Lim's
/// 100-task set a handful suffice).
const RESELL_PASSES: usize = 100;

/// Plans every item of a scenario offline (all known at time 0): Algorithm 1 from empty plans.
///
/// With a fixed cost per robot (fewest vehicles first) this is the auction under the fleet rule
/// (see the module documentation), followed by two re-auctions on the robots in use:
/// [`Auction::empty_routes`] (a route's items put back on sale to the others) and
/// [`Auction::resell`] (each item put back on sale). With `m` the robots that schedule uses,
/// the auction then runs again opening `m`, `m − 1`, … `m − FEWER_ROUTES_TRIED` routes at once
/// ([`Auction::open_routes`]: seeded farthest apart, then filled by regret in parallel), each
/// followed by the same re-auctions, and the cheapest schedule (fewest rejections first) is
/// returned. Deterministic. Without a fixed cost: Algorithm 1 alone, as in the paper.
pub fn solve(sc: &Scenario, opts: AuctionOptions) -> (Schedule, AuctionStats) {
    let (mut sched, mut stats) = construct(sc, opts, 0);
    if sc.params.robot_fixed_cost > 0.0 {
        let m = sched.plans.iter().filter(|p| p.is_used()).count();
        for fewer in 0..=FEWER_ROUTES_TRIED.min(m.saturating_sub(1)) {
            let (cand, st) = construct(sc, opts, m - fewer);
            stats.add(&st);
            let key = |s: &Schedule| (s.rejected.len(), s.cost().0);
            if key(&cand) < key(&sched) {
                sched = cand;
            }
        }
    }
    (sched, stats)
}

/// One construction of [`solve`]: the auction from empty plans, `open_routes` robots brought
/// into use first; with a fixed cost per robot, then the re-auctions.
fn construct(sc: &Scenario, opts: AuctionOptions, open_routes: usize) -> (Schedule, AuctionStats) {
    let mut sched = Schedule::empty(sc);
    let mut auction = Auction::new(opts);
    auction.open_routes = open_routes;
    crate::stn::refresh_all(sc, &mut sched, &mut auction.stn).expect("empty plans have no cycles");
    let mut pending: Vec<ItemIdx> = (0..sc.items.len()).collect();
    auction.run(sc, &mut sched, &mut pending);
    if sc.params.robot_fixed_cost > 0.0 {
        auction.open_routes = 0;
        auction.empty_routes(sc, &mut sched);
        auction.resell(sc, &mut sched);
    }
    (sched, auction.stats)
}

#[cfg(test)]
mod too_late_tests {
    use super::TooLate;
    use crate::units::Time;

    #[test]
    fn the_sentence_reads_back_into_its_numbers() {
        let late = TooLate {
            deadline: Time(1296.2620627880096),
            earliest: Time(1389.262),
        };
        let s = late.sentence();
        assert_eq!(
            s,
            "cannot be delivered by 1296.2620627880096: the earliest any robot could deliver it is 1389.262"
        );
        assert_eq!(TooLate::from_reason(&s), Some(late));
        let prefixed = format!("no longer feasible: {s}");
        assert_eq!(TooLate::from_reason(&prefixed), Some(late));
        assert_eq!(
            TooLate::from_reason("size 3 exceeds every robot's capacity"),
            None
        );
        assert_eq!(
            TooLate::from_reason(
                "cannot be delivered by soon: the earliest any robot could deliver it is later"
            ),
            None
        );
    }
}
