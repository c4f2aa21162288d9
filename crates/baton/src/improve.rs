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
//! A candidate that leaves a removed item unplanned is dropped. Candidates are accepted by
//! simulated annealing on (items unserved, cost), the temperature cooling over the budget, and
//! the best schedule seen is kept: [`Improver::improve`] never returns a worse schedule than it
//! was given. Randomness comes from a seeded ChaCha generator and a budget may be counted in
//! iterations, so a run is reproducible from its seed.
//!
//! **Versions.** Candidates bump plan versions from one counter that only grows, and the
//! schedule handed back carries it, so a version names one plan content across every candidate:
//! the bid caches (here and in the caller's auction) stay sound.

use crate::auction::{Auction, AuctionOptions};
use crate::insert::{best_insertion, insertion_move};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, remove_items, Evaluator};
use crate::schedule::{Action, ActionKind, Schedule};
use crate::stn::Stn;
use crate::transfer::{best_joint, TransferScratch};
use crate::units::Cost;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// How long the improver may work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budget {
    /// A number of ruin-and-recreate iterations (reproducible).
    Iterations(u64),
    /// Wall-clock time.
    Time(Duration),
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
            || (self.unserved == other.unserved
                && self.cost < other.cost - 1e-9 * other.cost.abs().max(1.0))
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
    rng: ChaCha8Rng,
    auction: Auction,
    ev: Evaluator,
    stn: Stn,
    ws: TransferScratch,
    scratch: Vec<Action>,
}

/// What the items of a schedule look like to the improver.
struct Layout {
    /// Planned items that may be moved.
    movable: Vec<ItemIdx>,
    /// Per robot, its movable items (by Retrieve), and whether it holds any it cannot give up.
    routes: Vec<(Vec<ItemIdx>, bool)>,
}

fn layout(sched: &Schedule, movable: &dyn Fn(ItemIdx) -> bool) -> Layout {
    let mut items = Vec::new();
    let mut routes = Vec::with_capacity(sched.plans.len());
    for p in &sched.plans {
        let mut mine = Vec::new();
        let mut fixed = false;
        for a in &p.actions {
            let Some(m) = a.item else { continue };
            let can = !a.carried && a.kind != ActionKind::Return && movable(m);
            if !can {
                fixed = true;
            } else if matches!(a.kind, ActionKind::Retrieve) {
                mine.push(m);
            }
        }
        items.extend_from_slice(&mine);
        routes.push((mine, fixed));
    }
    // An item whose Retrieve is movable but whose later part is not (carried elsewhere) is
    // excluded: removal takes every action of an item.
    let blocked: Vec<ItemIdx> = sched
        .plans
        .iter()
        .flat_map(|p| p.actions.iter())
        .filter(|a| a.carried || a.kind == ActionKind::Return)
        .filter_map(|a| a.item)
        .collect();
    items.retain(|m| !blocked.contains(m));
    items.sort_unstable();
    for (r, _) in &mut routes {
        r.retain(|m| !blocked.contains(m));
    }
    Layout {
        movable: items,
        routes,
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
            rng: ChaCha8Rng::seed_from_u64(opts.seed),
            auction,
            ev: Evaluator::default(),
            stn: Stn::default(),
            ws: TransferScratch::default(),
            scratch: Vec::new(),
        }
    }

    /// Improves `sched` within `budget`. `movable` says which planned items may be taken out and
    /// put back (online: those no robot has begun to move); `extra` lists unplanned items to try
    /// to serve as well (offline: the rejected ones; a schedule serving more of them is better
    /// whatever its cost). `sched` is replaced only by a better schedule (fewer unserved, or
    /// equal and cheaper); its version and id counters always move on. Returns the robots whose
    /// plans changed (none when nothing better was found).
    pub fn improve(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        budget: Budget,
        movable: &dyn Fn(ItemIdx) -> bool,
        extra: &[ItemIdx],
    ) -> Vec<RobotIdx> {
        let started = Instant::now();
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
        let t0 = (0.02 * plain(sched) / std::f64::consts::LN_2).max(1e-9);
        let mut i: u64 = 0;
        loop {
            let frac = match budget {
                Budget::Iterations(n) => {
                    if i >= n {
                        break;
                    }
                    i as f64 / n as f64
                }
                Budget::Time(d) => {
                    let e = started.elapsed();
                    if e >= d {
                        break;
                    }
                    e.as_secs_f64() / d.as_secs_f64().max(1e-12)
                }
            };
            i += 1;
            self.stats.iterations += 1;
            let lay = layout(&cur, movable);
            if lay.movable.is_empty() && extra.iter().all(|&m| cur.is_planned(m)) {
                break;
            }
            let mut cand = cur.clone();
            cand.next_id = next_id;
            cand.next_version = next_version;
            let ok = self.iteration(sc, &mut cand, &lay, extra);
            next_id = next_id.max(cand.next_id);
            next_version = next_version.max(cand.next_version);
            if !ok {
                continue;
            }
            self.stats.feasible += 1;
            let k = key(&cand);
            let temp = t0 * (1e-3f64).powf(frac);
            let accept = if k.unserved != cur_key.unserved {
                k.unserved < cur_key.unserved
            } else {
                let d = k.cost - cur_key.cost;
                d < 0.0 || self.rng.gen::<f64>() < (-d / temp).exp()
            };
            if !accept {
                continue;
            }
            self.stats.accepted += 1;
            let best_key = best.as_ref().map_or(base_key, |b| b.1);
            if k.better(best_key) {
                self.stats.improvements += 1;
                best = Some((cand.clone(), k));
            }
            cur = cand;
            cur_key = k;
        }
        let changed = match best {
            Some((mut b, _)) => {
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

    /// One ruin and recreate on `cand`; false when a removed item could not be put back.
    fn iteration(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        lay: &Layout,
        extra: &[ItemIdx],
    ) -> bool {
        let n = lay.movable.len();
        let fixed_cost = sc.params.robot_fixed_cost > 0.0;
        let used: Vec<RobotIdx> = (0..cand.plans.len())
            .filter(|&r| !lay.routes[r].0.is_empty())
            .collect();
        let mut closed: Option<RobotIdx> = None;
        let mut gone: Vec<ItemIdx> = Vec::new();
        let op = self.rng.gen::<f64>();
        if n > 0 {
            let lo = n.min(4);
            let hi = ((0.4 * n as f64) as usize).clamp(lo, 40.max(lo));
            let k = self.rng.gen_range(lo..=hi);
            if fixed_cost && used.len() >= 2 && op < 0.25 {
                // Route elimination: the smallest route (or one of the three smallest).
                let mut by_size: Vec<RobotIdx> =
                    used.iter().copied().filter(|&r| !lay.routes[r].1).collect();
                by_size.sort_by_key(|&r| (lay.routes[r].0.len(), r));
                if !by_size.is_empty() {
                    let pick = if self.rng.gen_bool(0.6) {
                        0
                    } else {
                        self.rng.gen_range(0..by_size.len().min(3))
                    };
                    let r = by_size[pick];
                    gone.extend_from_slice(&lay.routes[r].0);
                    closed = Some(r);
                    // A few related items elsewhere make room.
                    let more = self.rng.gen_range(0..=k / 2);
                    if more > 0 {
                        let seed = gone[self.rng.gen_range(0..gone.len())];
                        self.related(sc, &lay.movable, seed, more + gone.len(), &mut gone);
                    }
                }
            }
            if gone.is_empty() {
                if op < 0.55 || used.is_empty() {
                    let seed = lay.movable[self.rng.gen_range(0..n)];
                    gone.push(seed);
                    self.related(sc, &lay.movable, seed, k, &mut gone);
                } else if op < 0.8 {
                    let mut pool = lay.movable.clone();
                    pool.shuffle(&mut self.rng);
                    gone.extend_from_slice(&pool[..k]);
                } else {
                    let r = used[self.rng.gen_range(0..used.len())];
                    gone.extend_from_slice(&lay.routes[r].0);
                }
            }
        }
        if !remove_items(sc, cand, &gone, &mut self.stn) {
            return false;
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
        // Without hand-overs: regret or cheapest insertion. With them: that half the time; a
        // quarter, items one by one, each by the cheaper of its best insertion and its best
        // joint bid (an item only a hand-over can serve gets it before the others fill the
        // robots); a quarter, the auction alone, so transfer bids compete with insertions.
        // The auction's transfer rounds look at every planned item, the dearest step by far:
        // after the other ways they run on a quarter of the iterations (and whenever an item is
        // left over, for its joint bid or its rejection).
        let way = self.rng.gen::<f64>();
        let by_auction = self.opts.transfers && way >= 0.75;
        if !self.opts.transfers || way < 0.5 {
            self.recreate(sc, cand, &mut pending);
        } else if !by_auction {
            self.recreate_joint(sc, cand, &mut pending);
        }
        if by_auction || !pending.is_empty() || (self.opts.transfers && self.rng.gen_bool(0.25)) {
            self.auction.run(sc, cand, &mut pending);
        }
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
        ok
    }

    /// Puts `pending` back in a random order, each item by the cheapest of its insertions and
    /// joint bids over every pair of robots. Items neither can place stay in `pending`.
    fn recreate_joint(&mut self, sc: &Scenario, sched: &mut Schedule, pending: &mut Vec<ItemIdx>) {
        pending.shuffle(&mut self.rng);
        let nr = sched.plans.len();
        let mut left = Vec::new();
        for &m in pending.iter() {
            let mut best: Option<crate::moves::Move> = None;
            for r in (0..nr).filter(|&r| sched.plans[r].active) {
                if let Some(ins) = best_insertion(sc, sched, r, m, &mut self.ev, &mut self.scratch)
                {
                    if best.as_ref().is_none_or(|b| ins.delta < b.delta) {
                        best = Some(insertion_move(sc, sched, r, m, &ins));
                    }
                }
                for s in (0..nr).filter(|&s| s != r && sched.plans[s].active) {
                    if let Some(mv) = best_joint(sc, sched, m, r, s, &mut self.ev, &mut self.ws) {
                        if best.as_ref().is_none_or(|b| mv.delta < b.delta) {
                            best = Some(mv);
                        }
                    }
                }
            }
            let placed = best.is_some_and(|mv| apply(sc, sched, &mv, &mut self.stn).is_ok());
            if !placed {
                left.push(m);
            }
        }
        *pending = left;
    }

    /// Appends to `out` items related to `seed` (Shaw: near in pickup, dropoff and window),
    /// randomised toward the most related, until it holds `k`.
    fn related(
        &mut self,
        sc: &Scenario,
        pool: &[ItemIdx],
        seed: ItemIdx,
        k: usize,
        out: &mut Vec<ItemIdx>,
    ) {
        let map = &*sc.map;
        let mut rest: Vec<ItemIdx> = pool.iter().copied().filter(|m| !out.contains(m)).collect();
        if !out.contains(&seed) {
            out.push(seed);
        }
        let mut scored: Vec<(f64, f64, ItemIdx)> = Vec::new();
        while out.len() < k && !rest.is_empty() {
            let from = out[self.rng.gen_range(0..out.len())];
            let a = &sc.items[from];
            scored.clear();
            for &m in &rest {
                let b = &sc.items[m];
                let d = map.dist(a.pickup, b.pickup).0 + map.dist(a.dropoff, b.dropoff).0;
                let t = (a.earliest.0 - b.earliest.0).abs() + (a.latest.0 - b.latest.0).abs();
                scored.push((d, t, m));
            }
            let dmax = scored.iter().map(|s| s.0).fold(0.0, f64::max).max(1e-12);
            let tmax = scored
                .iter()
                .map(|s| s.1)
                .filter(|t| t.is_finite())
                .fold(0.0, f64::max)
                .max(1e-12);
            let mut rel: Vec<(f64, ItemIdx)> = scored
                .iter()
                .map(|&(d, t, m)| {
                    let t = if t.is_finite() { t / tmax } else { 1.0 };
                    (d / dmax + t, m)
                })
                .collect();
            rel.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let y: f64 = self.rng.gen();
            let idx = ((y.powi(6) * rel.len() as f64) as usize).min(rel.len() - 1);
            let m = rel[idx].1;
            out.push(m);
            rest.retain(|&x| x != m);
        }
    }

    /// Puts `pending` back one item at a time: cheapest insertion in a random order, or regret
    /// (the item whose best and second-best robots differ most first), with a little noise on
    /// some iterations. Items no robot can take alone stay in `pending`.
    fn recreate(&mut self, sc: &Scenario, sched: &mut Schedule, pending: &mut Vec<ItemIdx>) {
        let nr = sched.plans.len();
        pending.shuffle(&mut self.rng);
        if self.rng.gen_bool(0.3) {
            // Hardest first: earliest deadline.
            pending.sort_by(|&a, &b| sc.items[a].latest.0.total_cmp(&sc.items[b].latest.0));
        }
        let regret = self.rng.gen_bool(0.5);
        let noise = if self.rng.gen_bool(0.3) { 0.1 } else { 0.0 };
        // Insertion deltas per (item, robot), recomputed for robots a move changed.
        let mut table: Vec<Vec<Option<(Cost, crate::insert::Insertion)>>> =
            vec![vec![None; nr]; pending.len()];
        let mut stale = vec![true; nr];
        let mut known = vec![vec![false; nr]; pending.len()];
        let mut left: Vec<usize> = (0..pending.len()).collect();
        while !left.is_empty() {
            for &j in &left {
                let m = pending[j];
                for r in 0..nr {
                    if known[j][r] && !stale[r] {
                        continue;
                    }
                    known[j][r] = true;
                    table[j][r] = if sched.plans[r].active {
                        best_insertion(sc, sched, r, m, &mut self.ev, &mut self.scratch).map(
                            |ins| {
                                let f = if noise > 0.0 {
                                    1.0 + noise * (2.0 * self.rng.gen::<f64>() - 1.0)
                                } else {
                                    1.0
                                };
                                (Cost(ins.delta.0 * f), ins)
                            },
                        )
                    } else {
                        None
                    };
                }
            }
            stale.iter_mut().for_each(|s| *s = false);
            // The item to place now and its robot.
            let choice = if regret {
                let mut pick: Option<(f64, usize, RobotIdx)> = None;
                for (li, &j) in left.iter().enumerate() {
                    let mut b1: Option<(f64, RobotIdx)> = None;
                    let mut b2 = f64::INFINITY;
                    for (r, cell) in table[j].iter().enumerate() {
                        if let Some((c, _)) = *cell {
                            match b1 {
                                Some((c1, _)) if c.0 >= c1 => b2 = b2.min(c.0),
                                _ => {
                                    if let Some((c1, _)) = b1 {
                                        b2 = b2.min(c1);
                                    }
                                    b1 = Some((c.0, r));
                                }
                            }
                        }
                    }
                    if let Some((c1, r)) = b1 {
                        // Items with a single option come first; then the largest regret.
                        let reg = if b2.is_finite() { b2 - c1 } else { f64::MAX };
                        if pick.is_none_or(|(p, _, _)| reg > p) {
                            pick = Some((reg, li, r));
                        }
                    }
                }
                pick.map(|(_, li, r)| (li, r))
            } else {
                left.iter().enumerate().find_map(|(li, &j)| {
                    let mut b: Option<(f64, RobotIdx)> = None;
                    for (r, cell) in table[j].iter().enumerate() {
                        if let Some((c, _)) = *cell {
                            if b.is_none_or(|(bc, _)| c.0 < bc) {
                                b = Some((c.0, r));
                            }
                        }
                    }
                    b.map(|(_, r)| (li, r))
                })
            };
            let Some((li, r)) = choice else { break };
            let j = left[li];
            let m = pending[j];
            let ins = table[j][r].expect("chosen insertion").1;
            let mv = insertion_move(sc, sched, r, m, &ins);
            match apply(sc, sched, &mv, &mut self.stn) {
                Ok(refreshed) => {
                    // An insertion into a linked plan read its partners' plans too: every
                    // robot tied to a changed one is re-evaluated.
                    let mut tied = Vec::new();
                    for x in refreshed {
                        crate::stn::component(sched, x, &mut tied);
                    }
                    for x in tied {
                        stale[x] = true;
                    }
                    left.remove(li);
                }
                Err(_) => {
                    table[j][r] = None;
                }
            }
        }
        let rest: Vec<ItemIdx> = left.iter().map(|&j| pending[j]).collect();
        *pending = rest;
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
