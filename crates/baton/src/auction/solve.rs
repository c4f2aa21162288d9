//! The offline entry point: [`solve`] plans every item of a scenario from empty plans, with the
//! fleet rule and the re-auctions when robots have a fixed cost.

use super::{Auction, AuctionOptions, AuctionStats};
use crate::model::{ItemIdx, Scenario};
use crate::schedule::Schedule;

/// Fleet sizes below the first construction's that [`solve`] also opens in parallel (a fixed
/// cost per robot): one and two fewer (chosen on half of Li & Lim's 100-task set).
pub const FEWER_ROUTES_TRIED: usize = 2;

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
