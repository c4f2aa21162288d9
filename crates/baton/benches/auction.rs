//! One online auction on a busy fleet: the cost of taking one more request.
//!
//! The snapshot is the paper's large simulated problem (Section VI-B), made by `baton_sim`'s
//! generator (a dev-dependency: benches link the ordinary `baton` library, so the cycle
//! baton → baton-sim → baton is only in the dev graph, which Cargo allows): a 30×30 grid,
//! 80 robots with stations at least 5 blocks from their starts, r_C = 3, r_B = 5, one block per
//! minute, soft windows, K_late 50, 1 per block, 4 per transfer, windows of 10 minutes starting
//! uniformly in [0, 5/4·N]. The first N − 1 items are planned without transfers; each iteration
//! then runs the auction for the last item on a fresh clone of that schedule (cloning is not
//! timed).
//!
//! - `insert_only/{40,240}`: the auction without transfer or joint bids.
//! - `with_transfers/cold/40`: every round, insertion and transfer bids, with a fresh auction
//!   (empty bid cache), on the same snapshot: the new item and every transfer the 40 planned
//!   items still admit.
//! - `with_transfers/cold/40-planned-with-transfers`: the same on a snapshot planned with
//!   transfers, so only what the new item changes is left to do.
//! - `with_transfers/warm/40-planned-with-transfers`: the same snapshot, each iteration on a copy
//!   of the auction that planned it (its bid cache as that left it, copying not timed): the
//!   online case, where the planner keeps its auction between requests.
//!
//! Before the groups run, the candidate evaluations and cache hit rate of one with-transfers
//! auction are printed with the cache on and off, and the spread of the warm auction over
//! single timed runs (mean, median, p99, slowest), for the worst case Criterion's means hide.

use baton::auction::{Auction, AuctionOptions, AuctionStats};
use baton::model::{ItemIdx, Scenario};
use baton::schedule::Schedule;
use baton::stn::{refresh_all, Stn};
use baton_sim::generate::GridSpec;
use criterion::{BatchSize, Criterion};
use std::hint::black_box;
use std::time::{Duration, Instant};

const ROBOTS: usize = 80;
const SEED: u64 = 7;

/// The paper's grid scenario with `items` items and [`ROBOTS`] robots, from the simulator's own
/// generator (its release times, which the planner does not read, are the only thing the
/// benchmark does not use).
fn paper_grid(items: usize, seed: u64) -> Scenario {
    baton_sim::generate::paper_grid(&GridSpec::paper(items, ROBOTS), seed)
}

fn no_transfers() -> AuctionOptions {
    AuctionOptions {
        transfers: false,
        joint: false,
        cache: true,
        ..AuctionOptions::default()
    }
}

/// A scenario of `planned + 1` items with the first `planned` planned by an auction with
/// `opts`; the last item is the new request.
fn snapshot(planned: usize, opts: AuctionOptions) -> Snapshot {
    let sc = paper_grid(planned + 1, SEED);
    let mut sched = Schedule::empty(&sc);
    refresh_all(&sc, &mut sched, &mut Stn::default()).expect("empty plans");
    let mut pending: Vec<ItemIdx> = (0..planned).collect();
    Auction::new(opts).run(&sc, &mut sched, &mut pending);
    (sc, sched, planned)
}

/// [`snapshot`] with transfers, and the auction that planned it.
fn warm_snapshot(planned: usize) -> (Snapshot, Auction) {
    let sc = paper_grid(planned + 1, SEED);
    let mut sched = Schedule::empty(&sc);
    refresh_all(&sc, &mut sched, &mut Stn::default()).expect("empty plans");
    let mut pending: Vec<ItemIdx> = (0..planned).collect();
    let mut auction = Auction::new(AuctionOptions::default());
    auction.run(&sc, &mut sched, &mut pending);
    ((sc, sched, planned), auction)
}

/// Scenario, schedule of all items but the last, and the last item.
type Snapshot = (Scenario, Schedule, ItemIdx);

fn one_auction(sc: &Scenario, sched: &Schedule, m: ItemIdx, opts: AuctionOptions) -> AuctionStats {
    let mut sched = sched.clone();
    let mut auction = Auction::new(opts);
    auction.run(sc, &mut sched, &mut vec![m]);
    auction.stats
}

fn print_stats(what: &str, (sc, sched, m): &Snapshot) {
    println!("one with-transfers auction for one new item on {what}:");
    for cache in [true, false] {
        let s = one_auction(
            sc,
            sched,
            *m,
            AuctionOptions {
                cache,
                ..AuctionOptions::default()
            },
        );
        let bids = s.cache_hits + s.cache_misses;
        println!(
            "  cache {:3}: {} rounds, {} candidate evaluations, {} bids, {} cache hits ({:.1}%), \
             {} inserts, {} transfers",
            if cache { "on" } else { "off" },
            s.rounds,
            s.evaluations,
            bids,
            s.cache_hits,
            100.0 * s.cache_hits as f64 / bids.max(1) as f64,
            s.inserts,
            s.transfers
        );
    }
}

/// Runs of the warm auction timed one by one, for its spread and worst case (Criterion reports
/// means of batches).
const SPREAD_RUNS: usize = 1000;

/// Mean, median, 99th percentile and slowest of [`SPREAD_RUNS`] warm auctions, each on a fresh
/// copy of the snapshot and of the auction that planned it (copying not timed).
fn print_spread(((sc, sched, m), auction): &(Snapshot, Auction)) {
    let mut us: Vec<f64> = (0..SPREAD_RUNS)
        .map(|_| {
            let (mut s, mut a) = (sched.clone(), auction.clone());
            let t0 = Instant::now();
            black_box(a.run(sc, &mut s, &mut vec![*m]));
            t0.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    us.sort_by(f64::total_cmp);
    let at = |q: f64| us[((us.len() - 1) as f64 * q).round() as usize];
    println!(
        "  warm, {SPREAD_RUNS} runs timed one by one: mean {:.0} µs, median {:.0} µs, p99 {:.0} µs, \
         slowest {:.0} µs",
        us.iter().sum::<f64>() / us.len() as f64,
        at(0.5),
        at(0.99),
        at(1.0)
    );
}

fn bench(
    c: &mut Criterion,
    small: &Snapshot,
    big: &Snapshot,
    online: &Snapshot,
    warm: &(Snapshot, Auction),
) {
    let mut g = c.benchmark_group("insert_only");
    for (label, (sc, sched, m)) in [("40", small), ("240", big)] {
        g.bench_function(label, |b| {
            b.iter_batched(
                || sched.clone(),
                |mut s| {
                    let mut auction = Auction::new(no_transfers());
                    black_box(auction.run(sc, &mut s, &mut vec![*m]));
                    s
                },
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();

    let mut g = c.benchmark_group("with_transfers");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    for (label, (sc, sched, m)) in [
        ("cold/40", small),
        ("cold/40-planned-with-transfers", online),
    ] {
        g.bench_function(label, |b| {
            b.iter_batched(
                || sched.clone(),
                |mut s| {
                    let mut auction = Auction::new(AuctionOptions::default());
                    black_box(auction.run(sc, &mut s, &mut vec![*m]));
                    s
                },
                BatchSize::SmallInput,
            )
        });
    }
    let ((sc, sched, m), auction) = warm;
    g.bench_function("warm/40-planned-with-transfers", |b| {
        b.iter_batched(
            || (sched.clone(), auction.clone()),
            |(mut s, mut a)| {
                black_box(a.run(sc, &mut s, &mut vec![*m]));
                (s, a)
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn main() {
    let small = snapshot(40, no_transfers());
    let big = snapshot(240, no_transfers());
    let online = snapshot(40, AuctionOptions::default());
    let warm = warm_snapshot(40);
    print_stats("the 40-item snapshot planned without transfers", &small);
    print_stats("the 40-item snapshot planned with transfers", &online);
    {
        let ((sc, sched, m), auction) = &warm;
        let (mut s, mut a) = (sched.clone(), auction.clone());
        let before = a.stats;
        a.run(sc, &mut s, &mut vec![*m]);
        let hits = a.stats.cache_hits - before.cache_hits;
        let bids = hits + a.stats.cache_misses - before.cache_misses;
        println!(
            "  with the auction that planned it (warm cache): {} rounds, {} candidate \
             evaluations, {bids} bids, {hits} cache hits ({:.1}%)",
            a.stats.rounds - before.rounds,
            a.stats.evaluations - before.evaluations,
            100.0 * hits as f64 / bids.max(1) as f64
        );
    }
    print_spread(&warm);
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c, &small, &big, &online, &warm);
    c.final_summary();
}
