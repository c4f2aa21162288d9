//! One request in the middle of the paper's online run (Section VI-B: 240 items, 80 robots):
//! the planner is taken from a seeded simulation just before the k-th request, and each
//! iteration answers that request on a clone of it (cloning is not timed). This is the
//! per-request planning latency of the experiment, measured one request at a time, with the
//! planner's bid cache as the run left it.
//!
//! Before the groups run, the candidate evaluations and cache hit rate of each request are
//! printed with the cache on and off.

use baton::auction::AuctionStats;
use baton::online::Planner;
use baton_sim::generate::{paper_grid, GridSpec};
use baton_sim::sim::{snapshot_before, SimConfig};
use criterion::{BatchSize, Criterion};
use std::hint::black_box;
use std::time::Duration;

const SEED: u64 = 1;
const AT: [usize; 4] = [60, 120, 180, 239];

fn counts(before: AuctionStats, after: AuctionStats) -> (u64, u64, u64, u64) {
    (
        after.rounds - before.rounds,
        after.evaluations - before.evaluations,
        after.cache_hits - before.cache_hits,
        after.cache_misses - before.cache_misses,
    )
}

fn main() {
    let sc = paper_grid(&GridSpec::paper(240, 80), SEED);
    let mut snaps = Vec::new();
    for k in AT {
        for transfers in [false, true] {
            let mut cfg = SimConfig::default();
            cfg.planner.auction.transfers = transfers;
            cfg.planner.auction.joint = transfers;
            let (planner, item) =
                snapshot_before(&sc, &cfg, k).expect("the run makes 240 requests");
            snaps.push((k, transfers, planner, item));
        }
    }
    println!("one request of the online run (240 items, 80 robots, seed {SEED}):");
    for (k, transfers, planner, item) in &snaps {
        let live = (0..planner.scenario().items.len())
            .filter(|&m| {
                matches!(
                    planner.item_state(m),
                    baton::online::ItemState::Planned | baton::online::ItemState::Held(_)
                )
            })
            .count();
        for cache in [true, false] {
            let mut p: Planner = planner.clone();
            p.set_cache(cache);
            let before = p.auction_stats();
            p.request(item.clone()).expect("valid request");
            let (rounds, evals, hits, misses) = counts(before, p.auction_stats());
            println!(
                "  request {k:3} ({live:3} live items), transfers {:5}, cache {:3}: {rounds} rounds, \
                 {evals} candidate evaluations, {} bids, {hits} cache hits ({:.1}%)",
                transfers,
                if cache { "on" } else { "off" },
                hits + misses,
                100.0 * hits as f64 / (hits + misses).max(1) as f64
            );
        }
    }
    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("online_request");
    g.sample_size(30).measurement_time(Duration::from_secs(5));
    for (k, transfers, planner, item) in &snaps {
        let label = format!(
            "{}/{k}",
            if *transfers {
                "transfers"
            } else {
                "no_transfers"
            }
        );
        g.bench_function(label, |b| {
            b.iter_batched(
                || planner.clone(),
                |mut p| {
                    black_box(p.request(item.clone()).expect("valid request"));
                    p
                },
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
    c.final_summary();
}
