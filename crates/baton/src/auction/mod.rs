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
//! **Where to start.** [`Auction::run`], then the round loop `Auction::rounds` below, which
//! follows the paper's Algorithm 1 line by line:
//!
//! | paper | here |
//! |---|---|
//! | 1: `bids_r ← ∞` | `Round::start` (every robot's best bid cleared) |
//! | 2: `assigned_m` | `pending` holds the unassigned items; `book::BidBook::list_custody` the assigned ones |
//! | 3–5: insertion bids `bid(m, r, insert(r_plan, m))` | `Auction::insertion_round` (`bids.rs`) |
//! | 6–8: transfer bids `tbid(m, r₁, r₂, insert_transfer(…))` | `Auction::transfer_round` (`transfer_bids.rs`) |
//! | 11–18: each robot's lowest bid wins, conflicting bids cancelled | `Auction::award` (`winners.rs`; `Auction::fleet_rule` in `fleet.rs` first) |
//! | 19–21: repeat while a bid won | the `loop` of `Auction::rounds` |
//!
//! The files: `book.rs` the bid book (every bid kept between rounds, with its invariant),
//! `cache.rs` what a kept bid records (the plans it read), `filters.rs` the cheap pair filters
//! and [`tie_groups`], `fleet.rs` the fleet rule, `resale.rs` the re-auctions,
//! `solve.rs` the offline entry [`solve`], `rejection.rs` [`rejection_reason`] and [`TooLate`].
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
//! robots is reused until one of them changes (see `book::BidBook`).

mod bids;
mod book;
mod cache;
mod filters;
mod fleet;
mod locality;
mod nearest;
mod rejection;
mod resale;
mod solve;
mod transfer_bids;
mod winners;

pub use filters::tie_groups;
pub use fleet::REGRET_K;
pub use nearest::{insertion_floor, PlanSummary};
pub use rejection::{rejection_reason, TooLate};
pub use solve::{solve, FEWER_ROUTES_TRIED};

use crate::deadline::Deadline;
use crate::insert::carried_delivery_move;
use crate::map::MapKind;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, Evaluator};
use crate::schedule::{Action, ActionKind, Rejection, Schedule};
use crate::stn::Stn;
use crate::transfer::TransferScratch;
use crate::units::Time;
use bids::{RobotBids, RobotInsertion};
use book::BidBook;
use fleet::ItemBids;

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
    /// Transfer bid parts computed (counted in `cache_misses` too).
    pub transfer_parts: u64,
    /// Insertions applied.
    pub inserts: u64,
    /// Transfers applied.
    pub transfers: u64,
    /// Joint bids applied.
    pub joints: u64,
    /// Empty relays collapsed into one hand-over ([`crate::relay`]).
    pub relays_collapsed: u64,
    /// Runs that stopped asking for transfer bids after [`Auction::idle_round_cap`] rounds in
    /// a row that placed no item (0 unless a bid was wrong: see [`IDLE_ROUND_CAP`]).
    pub transfers_cut: u64,
}

impl AuctionStats {
    /// Adds `o`'s counts to these.
    fn add(&mut self, o: &AuctionStats) {
        self.rounds += o.rounds;
        self.evaluations += o.evaluations;
        self.cache_hits += o.cache_hits;
        self.cache_misses += o.cache_misses;
        self.transfer_parts += o.transfer_parts;
        self.inserts += o.inserts;
        self.transfers += o.transfers;
        self.joints += o.joints;
        self.relays_collapsed += o.relays_collapsed;
        self.transfers_cut += o.transfers_cut;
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
    /// Most transfer-search work one run looks at, over all its rounds, in the units of
    /// [`book::job_work`] (about the candidates a bid's search may price: it grows with the
    /// square of the joining robot's plan). Cut like [`Auction::transfer_budget`], which counts
    /// every bid as one whatever the plans: at 25 items per robot a single bid costs a thousand
    /// short ones, and 300 of them held a server's engine up for seconds. `None`: no limit.
    pub transfer_work_budget: Option<u64>,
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
    /// Asks every robot of the fleet about every item in custody in a transfer round, instead
    /// of the robots the plan index ([`locality`]) finds near the item, and every robot for its
    /// insertion bid in a one-item run without transfers, instead of the cheapest floor first
    /// until no other can win ([`nearest`]): the same outcome, more work. Tests compare the two.
    pub scan_all_pairs: bool,
    /// Most rounds in a row that apply bids but place no item, before the run stops asking for
    /// transfer bids; `None`: [`IDLE_ROUND_CAP`].
    pub idle_round_cap: Option<u64>,
    /// Counters.
    pub stats: AuctionStats,
    /// Where each robot's plan goes, for the transfer rounds (see [`locality`]).
    legs: locality::LegIndex,
    /// The robots [`locality::LegIndex::near`] found for one item, kept between items.
    near: Vec<RobotIdx>,
    /// The robots that moved since the kept transfer blocks were made, kept between rounds.
    moved: cache::Moved,
    /// The plans' bounding boxes for the pair filters, kept between rounds.
    boxes: filters::PlanBoxes,
    /// The joining robots that had a job in last round's block, for the block being made.
    old_jobs: cache::RobotMarks,
    /// Every robot's plan summary for the insertion floors (see [`nearest`]).
    summaries: nearest::Summaries,
    /// The insertion floors of one item's robots, kept between items.
    floors: Vec<(f64, RobotIdx)>,
    /// The robots a round's transfer bids may change, by flag (see [`nearest`]), kept between
    /// rounds.
    exposed: Vec<bool>,
    /// Empty relays not worth collapsing, as [`crate::relay::collapse_empty_relays`] keeps
    /// them between runs.
    relays_tried: Vec<(RobotIdx, u64, u64)>,
    ev: Evaluator,
    stn: Stn,
    ws: TransferScratch,
    scratch: Vec<Action>,
    /// Every bid kept between rounds and between runs.
    book: BidBook,
    /// `Auction::insertion_round`'s buffer, kept between rounds.
    ins_bids: Vec<RobotInsertion>,
    /// The buffers of [`Round`], kept between runs.
    round_bufs: RoundBuffers,
    /// Transfer bids looked at in the current run (against `transfer_budget`).
    run_jobs: u64,
    /// Their work (against `transfer_work_budget`).
    run_work: u64,
    /// With a fixed cost per robot: how many robots to bring into use before any item is
    /// inserted into a route, each seeded like a robot joining the fleet (farthest from every
    /// route in use), so the regret rounds fill that many routes in parallel. 0: robots join one
    /// at a time, only when no robot in use can take anything.
    pub open_routes: usize,
    /// When [`Auction::run_until`] must stop (never for [`Auction::run`]).
    deadline: Deadline,
    /// The deadline passed during this run: it stopped with work left.
    interrupted: bool,
}

/// Rounds in a row that apply bids and place no item, before a run stops asking for transfer
/// bids. Such rounds apply transfers only, and each applied transfer lowers the schedule's cost
/// by its bid's gain, so a run with exact bids cannot go on for ever; but a wrong bid (a stale
/// cache entry, say) can win again and again. Past the cap the run goes on with insertion bids
/// alone, each of which places an item, so it ends, with every pending item placed or
/// refused as before and a valid schedule. [`AuctionStats::transfers_cut`] counts it, tests
/// assert it stays 0, and `baton simulate` and `baton solve` say so when it is not.
pub const IDLE_ROUND_CAP: u64 = 10_000;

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

    /// Forgets every cached bid (after the map or the scenario changed under the schedule).
    pub fn clear_cache(&mut self) {
        self.book.clear();
        self.summaries = nearest::Summaries::default();
        self.legs = locality::LegIndex::default();
        self.boxes = filters::PlanBoxes::default();
    }

    /// Brings what the auction keeps of the plans of `robots` (those whose versions moved)
    /// up to date after robots reported: the summaries behind the insertion floors
    /// ([`nearest`]). Only where they are read and only an optimisation: a
    /// run reads a summary afresh wherever its plan's version moved, so skipping this call
    /// changes no bid; making it while the reported plans are fresh in memory saves the next
    /// request from reading every plan.
    pub fn plans_reported(&mut self, sc: &Scenario, sched: &Schedule, robots: &[RobotIdx]) {
        if !self.scan_all_pairs && sc.map.kind() == MapKind::Grid {
            self.summaries.update(sc, sched, robots);
        }
    }

    /// [`Auction::run`] that stops soon after `deadline` passes: it is checked before each
    /// item's insertion bids, each transfer bid and each pair of robots' joint bid. `None` when
    /// it stopped: `sched` may then hold some of `pending` placed and the rest still in `pending`
    /// (nothing rejected); throw both away. The bid cache is forgotten then (the round it was
    /// making is incomplete), so a later run gives what it would have given anyway.
    pub fn run_until(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
        deadline: &Deadline,
    ) -> Option<Vec<Rejection>> {
        self.deadline = deadline.clone();
        let out = self.run(sc, sched, pending);
        self.deadline = Deadline::never();
        if self.interrupted {
            self.book.clear();
            return None;
        }
        Some(out)
    }

    /// Whether the run must stop (the deadline passed now or earlier in the run).
    fn stop(&mut self) -> bool {
        self.interrupted = self.interrupted || self.deadline.passed();
        self.interrupted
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

    /// [`Auction::run`] on the calling thread: the rounds, then a joint bid for what no robot
    /// can serve alone and the rounds again, until nothing is pending or nothing can be placed
    /// (the rest rejected).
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
        self.run_work = 0;
        self.interrupted = false;
        self.book.prune_insertions(pending, sched.plans.len());
        self.deliver_carried_first(sc, sched, pending, &mut touched);
        let mut rejected = Vec::new();
        loop {
            self.rounds(sc, sched, pending, &mut touched);
            if pending.is_empty() || self.interrupted {
                break;
            }
            // No robot can serve what is left on its own: try hand-overs, then reject.
            if self.opts.joint && self.place_joint(sc, sched, pending, &mut touched) {
                continue;
            }
            if self.interrupted {
                break;
            }
            // With every robot dead or decommissioned, that is the reason, whatever the map.
            let none_working = sched.plans.iter().all(|p| !p.active);
            for m in pending.drain(..) {
                let reason = if none_working {
                    "no working robot is left to carry it: every robot is dead or decommissioned"
                        .to_string()
                } else {
                    rejection_reason(sc, m)
                };
                let rej = Rejection { item: m, reason };
                sched.rejected.push(rej.clone());
                rejected.push(rej);
            }
            break;
        }
        // A run the deadline stopped is thrown away whole: no relay is worth collapsing in it.
        if self.opts.transfers && !self.interrupted {
            let tried = &mut self.relays_tried;
            self.stats.relays_collapsed +=
                crate::relay::collapse_empty_relays(sc, sched, &mut self.stn, tried) as u64;
        }
        self.stats.evaluations = self.ev.evaluations;
        rejected
    }

    /// Items aboard at the start with no Deliver yet get one first: they cannot be refused.
    /// Removes them from `pending`.
    fn deliver_carried_first(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
        touched: &mut Vec<RobotIdx>,
    ) {
        pending.retain(|&m| {
            // Carried Retrieves sit right after the Start (a schedule invariant).
            let holder = sched.plans.iter().position(|p| {
                p.actions
                    .iter()
                    .skip(1)
                    .take_while(|a| a.carried)
                    .any(|a| a.item == Some(m))
                    && !p.actions.iter().any(|a| {
                        a.item == Some(m)
                            && matches!(
                                a.kind,
                                ActionKind::Deliver | ActionKind::TransferSend | ActionKind::Return
                            )
                    })
            });
            let Some(r) = holder else {
                return true;
            };
            let mv = carried_delivery_move(sc, sched, r, m, &mut self.ev);
            if let Ok(refreshed) = apply(sc, sched, &mv, &mut self.stn) {
                touched.extend(refreshed);
            }
            false
        });
    }

    /// Applies the cheapest joint bid for any pending item; whether there was one to apply.
    fn place_joint(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
        touched: &mut Vec<RobotIdx>,
    ) -> bool {
        let joint = self.best_joint_any(sc, sched, pending);
        // Zones no pair bridges: a chain of hand-overs through robots in between.
        let Some(mv) = joint.or_else(|| self.best_chain_any(sc, sched, pending)) else {
            return false;
        };
        let Ok(refreshed) = apply(sc, sched, &mv, &mut self.stn) else {
            return false;
        };
        touched.extend(refreshed);
        pending.retain(|&m| m != mv.item);
        self.stats.joints += 1;
        true
    }

    /// Algorithm 1's rounds (lines 1–21) until no robot has a valid bid; `touched` gains the
    /// robots the run's insertions change (for [`TransferScope::Touched`]).
    ///
    /// The last run's final round still stands for the plans whose versions have not moved
    /// since: the first round treats those as unchanged, as later rounds do (only with the
    /// paper's rules: the scope and the budget depend on the run).
    fn rounds(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
        touched: &mut Vec<RobotIdx>,
    ) {
        let bufs = std::mem::take(&mut self.round_bufs);
        let mut round = Round::new(sc, sched, touched, bufs);
        let carry = self.opts.cache
            && self.scope == TransferScope::All
            && self.transfer_budget.is_none()
            && self.transfer_work_budget.is_none();
        round.first = !self.book.resume(sched, carry, &mut round.changed);
        // Whether the book's transfer blocks are this run's latest round's.
        let mut looked;
        // Rounds in a row that applied bids and placed no item.
        let mut idle = 0;
        let cap = self.idle_round_cap.unwrap_or(IDLE_ROUND_CAP);
        loop {
            self.stats.rounds += 1;
            // Line 1: no robot has a bid yet.
            round.start();
            // Lines 6–8: transfer bids for the planned items, owned by the joining robot. They
            // come first so that the insertion bids can tell which robots they may change.
            looked = self.transfer_round(sc, sched, &mut round);
            round.first = false;
            // Lines 3–5: insertion bids for the unassigned items.
            self.insertion_round(sc, sched, pending, &mut round);
            if self.stop() {
                break;
            }
            // Lines 11–18: winners cheapest first, conflicting bids dropped.
            let before = pending.len();
            let applied = self.award(sc, sched, pending, &mut round, touched);
            // Lines 19–21: repeat while a bid won.
            if applied == 0 {
                break;
            }
            idle = if pending.len() < before { 0 } else { idle + 1 };
            if idle > cap && !round.transfers_cut {
                round.transfers_cut = true;
                self.stats.transfers_cut += 1;
            }
        }
        // The final round changed nothing: its bids stand for the schedule as left.
        self.book.finish(looked);
        self.round_bufs = round.into_buffers();
    }
}

/// The allocations of a [`Round`], kept between runs.
#[derive(Clone, Debug, Default)]
struct RoundBuffers {
    best: RobotBids,
    touched: Vec<bool>,
    changed: Vec<bool>,
}

/// What one call of [`Auction::rounds`] tracks from round to round, beside the bid book.
struct Round {
    /// Robots in the transfer scope (changed by this run's insertions and joint bids).
    touched: Vec<bool>,
    /// Robots whose plan the last round changed.
    changed: Vec<bool>,
    /// Each robot's cheapest bid this round.
    best: RobotBids,
    /// Under the fleet rule, each pending item's insertion bids this round.
    item_bids: Vec<ItemBids>,
    /// Whether no round of this run (nor a carried one) made the book's blocks yet.
    first: bool,
    /// This run asks for no more transfer bids ([`Auction::idle_round_cap`]).
    transfers_cut: bool,
    /// A fixed cost per robot: the fleet rule, which needs every item's bids.
    fleet: bool,
}

impl Round {
    /// The first round's state, `touched` the robots already in the scope, in buffers kept
    /// from an earlier run (allocations of a fleet's size each, which the allocator pays for
    /// dearly when a program holds many small ones).
    fn new(sc: &Scenario, sched: &Schedule, touched: &[RobotIdx], bufs: RoundBuffers) -> Self {
        let nr = sched.plans.len();
        let RoundBuffers {
            mut best,
            touched: mut in_scope,
            mut changed,
        } = bufs;
        best.reset(nr);
        for v in [&mut in_scope, &mut changed] {
            v.clear();
            v.resize(nr, false);
        }
        for &r in touched {
            in_scope[r] = true;
        }
        Round {
            touched: in_scope,
            changed,
            best,
            item_bids: Vec::new(),
            first: true,
            transfers_cut: false,
            fleet: sc.params.robot_fixed_cost > 0.0,
        }
    }

    /// The round's buffers, for the next run.
    fn into_buffers(self) -> RoundBuffers {
        RoundBuffers {
            best: self.best,
            touched: self.touched,
            changed: self.changed,
        }
    }

    /// Line 1 of Algorithm 1: no robot has a bid.
    fn start(&mut self) {
        self.best.clear();
        self.item_bids.clear();
    }
}
