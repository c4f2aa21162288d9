//! The schedule improver: ruin and recreate within a budget.
//!
//! Each iteration takes a copy of the current schedule, removes some items (every action on
//! them, transfers included) and puts them back with the planner's own machinery: cheapest or
//! regret insertion ([`crate::insert`]), then — when hand-overs are allowed, or an item fits
//! nowhere alone — the auction's transfer and joint bids ([`crate::auction`]). Which items:
//! - **related** (Shaw): a random seed and the items nearest to it in pickup, dropoff and
//!   window; then items related to those;
//! - **random**;
//! - **a route**: every item of one robot;
//! - **route elimination** (when robots have a fixed cost): every item of the robot serving the
//!   fewest, which may not take them back; success saves a robot.
//!
//! With a fixed cost per robot, some iterations instead try to empty a robot through an
//! **ejection pool** (`eject.rs`): its items are placed one at a time, each taking the place of
//! an item of another robot when it fits nowhere, the displaced item going into the pool, until
//! the pool empties or the attempt gives up (after a stretch of steps without progress, with a
//! shake of related items now and then). They get about half the work while they succeed,
//! less as they keep failing, but at least about a fifth while failures are near misses
//! (`EjectionShare`).
//!
//! A candidate that leaves a removed item unplanned is dropped. Candidates are accepted by
//! simulated annealing on (items unserved, cost), the temperature cooling over the budget, and
//! the best schedule seen is kept: [`Improver::improve`] never returns a worse schedule than it
//! was given. Randomness comes from a seeded ChaCha generator and a budget may be counted in
//! iterations, so a run is reproducible from its seed.
//!
//! **Versions.** Candidates bump plan versions from one counter that only grows, and the
//! schedule handed back carries it, so a version names one plan content across every candidate:
//! the bid caches (here and in the caller's auction) stay sound.
//!
//! **Reading order.** [`Improver::improve`] (the annealing loop) → `Improver::iteration` (one
//! ruin and recreate) → `ruin.rs` (which items to take out) → `recreate.rs` (how to put them
//! back).

mod eject;
mod recreate;
mod ruin;

pub use recreate::joint_floor;

use crate::auction::{Auction, AuctionOptions};
use crate::deadline::Deadline;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{remove_items, Evaluator};
use crate::schedule::{Action, Schedule};
use crate::stn::Stn;
use crate::tol;
use crate::transfer::TransferScratch;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ruin::{layout, Layout, Ruin};
use std::time::{Duration, Instant};

/// How long the improver may work.
///
/// **The guarantee.** A time budget `d` holds to within max(10 % of `d`, 0.2 s) plus the time
/// of one step between two checks of the deadline: the improver checks it between iterations
/// and hands it down ([`crate::deadline`]) to every loop of an iteration (each item's
/// insertions, each transfer bid, each pair of robots' joint bid), and an iteration cut short
/// is thrown away whole. The best schedule found until then is returned. An iteration budget
/// never interrupts an iteration, so it gives the same result from the same seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budget {
    /// A number of ruin-and-recreate iterations (reproducible).
    Iterations(u64),
    /// Wall-clock time.
    Time(Duration),
}

impl Budget {
    /// The deadline of a time budget starting now; never for an iteration budget.
    pub fn deadline(self) -> Deadline {
        match self {
            Budget::Iterations(_) => Deadline::never(),
            Budget::Time(d) => Deadline::within(d),
        }
    }
}

/// Switches of the improver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImproveOptions {
    /// Allow transfer and joint bids when putting items back.
    pub transfers: bool,
    /// Seed of the random generator.
    pub seed: u64,
}

impl Default for ImproveOptions {
    fn default() -> Self {
        ImproveOptions {
            transfers: true,
            seed: 1,
        }
    }
}

/// Counters, cumulative over the improver's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImproveStats {
    /// Ruin-and-recreate iterations.
    pub iterations: u64,
    /// Candidates that served every removed item.
    pub feasible: u64,
    /// Candidates accepted as the current schedule.
    pub accepted: u64,
    /// Candidates better than the best so far.
    pub improvements: u64,
    /// Robots emptied by route elimination.
    pub routes_emptied: u64,
    /// Iterations the deadline cut short (thrown away).
    pub cut_short: u64,
    /// Route eliminations tried through the ejection pool (each one iteration).
    pub ejection_attempts: u64,
    /// Of those, the ones that emptied their robot.
    pub ejection_successes: u64,
    /// Items taken from the ejection pool, over every attempt.
    pub ejection_steps: u64,
}

/// How the improver shares its work between route elimination by the ejection pool and the
/// other ruins, work counted in insertions priced ([`Evaluator`]'s `evaluations`, so the share
/// is reproducible): an attempt is due when its debt — each attempt's insertions, weighted by
/// 2^f for the f attempts that had failed in a row before it (at most [`MAX_BACKOFF`]) — does
/// not exceed the insertions the other iterations priced. While attempts succeed they get
/// about half the work, much less once they keep failing (the fleet is then at the smallest
/// the search reaches, and the work is better spent on distance).
///
/// **Near misses.** A failed attempt whose pool got down to a few items (`eject::near_miss`)
/// raises the weight to at most [`NEAR_BACKOFF`], not [`MAX_BACKOFF`]: the fleet is likely not
/// at its smallest yet, and more attempts are the way there. Measured on Li & Lim's lr211
/// (`--improve 10`, seeds 1–7): with every failure backing off to 1/64, 3 vehicles where 2 are
/// best known on most seeds, the attempts nearly all near misses; with this rule (and the
/// longer attempts and shakes of `eject.rs`) 2 vehicles on 5 of 7 seeds. An attempt that
/// cannot succeed (one robot fewer than the windows allow) leaves most of its route in the
/// pool and backs off as before, so once the fleet is at its smallest the work goes back to
/// distance.
#[derive(Default)]
struct EjectionShare {
    debt: u64,
    other: u64,
    failures: u64,
}

/// The most weight failed attempts put on the ejection pool's work.
const MAX_BACKOFF: u64 = 64;

/// The most weight after a failed attempt that was a near miss (see [`EjectionShare`]): the
/// attempts then get at least about a fifth of the work.
const NEAR_BACKOFF: u64 = 4;

impl EjectionShare {
    fn due(&self) -> bool {
        self.debt <= self.other
    }

    /// Books an attempt that priced `work` insertions: whether it `emptied` its robot, and
    /// whether it failed `near` to doing so.
    fn attempted(&mut self, work: u64, emptied: bool, near: bool) {
        self.debt += work.max(1) * (1u64 << self.failures).min(MAX_BACKOFF);
        let most = if near { NEAR_BACKOFF } else { MAX_BACKOFF };
        self.failures = if emptied {
            0
        } else {
            (self.failures + 1).min(most.ilog2() as u64)
        };
    }
}

/// Ordering key of a schedule: fewer items unserved first, then cost.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key {
    unserved: usize,
    cost: f64,
}

impl Key {
    fn better(self, other: Key) -> bool {
        self.unserved < other.unserved
            || (self.unserved == other.unserved && self.cost < other.cost - tol::slack(other.cost))
    }
}

/// The improver's state: its random generator, scratch space and an auction of its own (with
/// its bid cache), kept across calls so an online planner improves a little between requests.
#[derive(Clone, Debug)]
pub struct Improver {
    /// Switches.
    pub opts: ImproveOptions,
    /// Counters.
    pub stats: ImproveStats,
    /// Wall time from the start of the latest call to the best schedule it found (zero when
    /// it found none better than the one it was given). A time, not a counter: kept out of
    /// [`ImproveStats`], which two runs from one seed and iteration budget share.
    pub best_after: Duration,
    rng: ChaCha8Rng,
    auction: Auction,
    ev: Evaluator,
    stn: Stn,
    ws: TransferScratch,
    scratch: Vec<Action>,
    /// When the current call must stop ([`Improver::improve_until`]).
    deadline: Deadline,
}

/// The lowest starting temperature, so a schedule of cost zero still anneals.
const MIN_TEMPERATURE: f64 = 1e-9;

/// The smallest divisor in a ratio (a zero budget or a zero spread of relatedness).
const MIN_DIVISOR: f64 = 1e-12;

/// How far into `budget` iteration `i` (counted from 0), started at `started`, is: from 0 to
/// 1, or `None` when the budget is spent.
fn budget_fraction(budget: Budget, i: u64, started: Instant) -> Option<f64> {
    match budget {
        Budget::Iterations(n) => (i < n).then(|| i as f64 / n as f64),
        Budget::Time(d) => {
            let e = started.elapsed();
            (e < d).then(|| e.as_secs_f64() / d.as_secs_f64().max(MIN_DIVISOR))
        }
    }
}

fn used_robots(sched: &Schedule) -> usize {
    sched.plans.iter().filter(|p| p.is_used()).count()
}

impl Improver {
    /// A new improver.
    pub fn new(opts: ImproveOptions) -> Self {
        let auction = Auction::new(AuctionOptions {
            transfers: opts.transfers,
            joint: opts.transfers,
            cache: true,
            parallel: true,
        });
        Improver {
            opts,
            stats: ImproveStats::default(),
            best_after: Duration::ZERO,
            rng: ChaCha8Rng::seed_from_u64(opts.seed),
            auction,
            ev: Evaluator::default(),
            stn: Stn::default(),
            ws: TransferScratch::default(),
            scratch: Vec::new(),
            deadline: Deadline::never(),
        }
    }

    /// Improves `sched` within `budget`: [`Improver::improve_until`] with the budget's own
    /// deadline ([`Budget::deadline`]).
    pub fn improve(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        budget: Budget,
        movable: &dyn Fn(ItemIdx) -> bool,
        extra: &[ItemIdx],
    ) -> Vec<RobotIdx> {
        self.improve_until(sc, sched, budget, movable, extra, &budget.deadline())
    }

    /// Improves `sched` within `budget`. `movable` says which planned items may be taken out and
    /// put back (online: those no robot has begun to move); `extra` lists unplanned items to try
    /// to serve as well (offline: the rejected ones; a schedule serving more of them is better
    /// whatever its cost). `sched` is replaced only by a better schedule (fewer unserved, or
    /// equal and cheaper); its version and id counters always move on. Returns the robots whose
    /// plans changed (none when nothing better was found).
    ///
    /// Stops at the end of the budget or soon after `deadline` passes, whichever comes first
    /// (an iteration the deadline interrupts is thrown away; see [`Budget`]).
    pub fn improve_until(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        budget: Budget,
        movable: &dyn Fn(ItemIdx) -> bool,
        extra: &[ItemIdx],
        deadline: &Deadline,
    ) -> Vec<RobotIdx> {
        let started = Instant::now();
        self.deadline = deadline.clone();
        let key = |s: &Schedule| Key {
            unserved: extra.iter().filter(|&&m| !s.is_planned(m)).count(),
            cost: s.cost().0,
        };
        let base_key = key(sched);
        let mut best: Option<(Schedule, Key)> = None;
        let mut cur = sched.clone();
        let mut cur_key = base_key;
        let (mut next_id, mut next_version) = (sched.next_id, sched.next_version);
        // Temperature: a schedule 2 % worse (in cost without fixed costs) is accepted with
        // probability 1/2 at first, a thousandth of that at the end.
        let plain = |s: &Schedule| {
            (s.cost().0 - sc.params.robot_fixed_cost * used_robots(s) as f64).max(0.0)
        };
        let t0 = (0.02 * plain(sched) / std::f64::consts::LN_2).max(MIN_TEMPERATURE);
        let mut i: u64 = 0;
        self.best_after = Duration::ZERO;
        let mut share = EjectionShare::default();
        while let Some(frac) = budget_fraction(budget, i, started) {
            if self.deadline.passed() {
                break;
            }
            i += 1;
            self.stats.iterations += 1;
            let lay = layout(&cur, movable);
            if lay.movable.is_empty() && extra.iter().all(|&m| cur.is_planned(m)) {
                break;
            }
            let mut cand = cur.clone();
            cand.next_id = next_id;
            cand.next_version = next_version;
            let ok = self.step(sc, &mut cand, &lay, extra, &mut share);
            next_id = next_id.max(cand.next_id);
            next_version = next_version.max(cand.next_version);
            if ok == Some(false) {
                continue;
            }
            if ok.is_none() {
                self.stats.cut_short += 1;
                break;
            }
            self.stats.feasible += 1;
            let k = key(&cand);
            let temp = t0 * (1e-3f64).powf(frac);
            if !self.accepts(k, cur_key, temp) {
                continue;
            }
            self.stats.accepted += 1;
            let best_key = best.as_ref().map_or(base_key, |b| b.1);
            if k.better(best_key) {
                self.stats.improvements += 1;
                self.best_after = started.elapsed();
                best = Some((cand.clone(), k));
            }
            cur = cand;
            cur_key = k;
        }
        self.deadline = Deadline::never();
        install_best(sched, best.map(|b| b.0), next_id, next_version)
    }

    /// One iteration on `cand`: a route elimination by the ejection pool when one is due
    /// ([`EjectionShare`]) and some robot can be emptied, else a ruin and recreate. As
    /// `Improver::iteration`: false when it failed, `None` when the deadline cut it short.
    fn step(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        lay: &Layout,
        extra: &[ItemIdx],
        share: &mut EjectionShare,
    ) -> Option<bool> {
        let eject = (sc.params.robot_fixed_cost > 0.0 && share.due())
            .then(|| self.route_to_eject(cand, lay))
            .flatten();
        let work = self.ev.evaluations;
        let Some(r) = eject else {
            let ok = self.iteration(sc, cand, lay, extra);
            share.other += (self.ev.evaluations - work).max(1);
            return ok;
        };
        self.stats.ejection_attempts += 1;
        let (ok, smallest) = self.eject_route(sc, cand, lay, r);
        let near = eject::near_miss(smallest, lay.routes[r].0.len());
        share.attempted(self.ev.evaluations - work, ok == Some(true), near);
        if ok == Some(true) {
            self.stats.ejection_successes += 1;
            self.stats.routes_emptied += 1;
        }
        ok
    }

    /// Simulated annealing: a candidate with fewer items unserved is taken, one with more is
    /// not; at equal service a cheaper one is taken and a dearer one with probability
    /// `exp(-Δcost / temp)` (the generator is drawn only then).
    fn accepts(&mut self, k: Key, cur: Key, temp: f64) -> bool {
        if k.unserved != cur.unserved {
            k.unserved < cur.unserved
        } else {
            let d = k.cost - cur.cost;
            d < 0.0 || self.rng.gen::<f64>() < (-d / temp).exp()
        }
    }

    /// One ruin and recreate on `cand`; false when a removed item could not be put back,
    /// `None` when the deadline cut it short.
    fn iteration(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        lay: &Layout,
        extra: &[ItemIdx],
    ) -> Option<bool> {
        let Ruin { gone, closed } = self.ruin(sc, cand, lay);
        if !remove_items(sc, cand, &gone, &mut self.stn) {
            return Some(false);
        }
        let was_active = closed.map(|r| cand.plans[r].active);
        if let Some(r) = closed {
            cand.plans[r].active = false;
        }
        let mut pending: Vec<ItemIdx> = gone.clone();
        pending.extend(
            extra
                .iter()
                .copied()
                .filter(|&m| !gone.contains(&m) && !cand.is_planned(m)),
        );
        let before_rejected = cand.rejected.len();
        self.put_back(sc, cand, &mut pending)?;
        if let (Some(r), Some(a)) = (closed, was_active) {
            cand.plans[r].active = a;
        }
        cand.rejected.truncate(before_rejected);
        let mut rejected = std::mem::take(&mut cand.rejected);
        rejected.retain(|rej| !cand.is_planned(rej.item));
        cand.rejected = rejected;
        let ok = gone.iter().all(|&m| cand.is_planned(m));
        if ok && closed.is_some() && !cand.plans[closed.unwrap()].is_used() {
            self.stats.routes_emptied += 1;
        }
        Some(ok)
    }
}

/// Improves an offline schedule (every planned item movable; rejected items retried) within
/// `budget`; the schedule is replaced only by a better one.
pub fn improve(
    sc: &Scenario,
    sched: &mut Schedule,
    budget: Budget,
    opts: ImproveOptions,
) -> ImproveStats {
    let extra: Vec<ItemIdx> = sched.rejected.iter().map(|r| r.item).collect();
    let mut imp = Improver::new(opts);
    imp.improve(sc, sched, budget, &|_| true, &extra);
    imp.stats
}

/// Puts the improver's best schedule (if any) in place of `sched`, with the id and version
/// counters moved on past everything the run handed out either way; the robots whose plans
/// changed.
fn install_best(
    sched: &mut Schedule,
    best: Option<Schedule>,
    next_id: u64,
    next_version: u64,
) -> Vec<RobotIdx> {
    let changed = match best {
        Some(mut b) => {
            let changed = (0..b.plans.len())
                .filter(|&r| b.plans[r].version != sched.plans[r].version)
                .collect();
            b.next_id = next_id;
            b.next_version = next_version;
            *sched = b;
            changed
        }
        None => Vec::new(),
    };
    sched.next_id = sched.next_id.max(next_id);
    sched.next_version = sched.next_version.max(next_version);
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The debt one more attempt of `work` insertions adds.
    fn weight(share: &mut EjectionShare, emptied: bool, near: bool) -> u64 {
        let before = share.debt;
        share.attempted(10, emptied, near);
        (share.debt - before) / 10
    }

    #[test]
    fn failures_back_off_to_max_near_misses_to_near_backoff() {
        let mut share = EjectionShare::default();
        let far: Vec<u64> = (0..9).map(|_| weight(&mut share, false, false)).collect();
        assert_eq!(far, [1, 2, 4, 8, 16, 32, 64, 64, 64]);
        // After a run of far misses, a near miss brings the weight down to NEAR_BACKOFF.
        let near: Vec<u64> = (0..4).map(|_| weight(&mut share, false, true)).collect();
        assert_eq!(
            near,
            [MAX_BACKOFF, NEAR_BACKOFF, NEAR_BACKOFF, NEAR_BACKOFF]
        );
        // A success resets it.
        assert_eq!(weight(&mut share, true, false), NEAR_BACKOFF);
        assert_eq!(weight(&mut share, false, false), 1);
    }
}
