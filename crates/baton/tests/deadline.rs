//! Deadlines inside long steps ([`baton::deadline`]), measured in checks, not seconds:
//! - a deadline stops the improver in the middle of its budget, with a valid schedule no worse
//!   than the one it was given, and cuts at most one iteration short;
//! - a deadline that never passes gives exactly the iteration budget's result;
//! - an auction the deadline interrupts says so, and leaves no bid behind that would change
//!   its next run;
//! - the improver's floor on joint bids (`joint_floor`) is never above a joint bid;
//! - joint bids, over a large fleet seconds per robot, are priced with a check before each
//!   pair of robots, in the improver and in the auction;
//! - the online planner's idle-time improver stops at a deadline like the offline one.

mod common;

use baton::auction::{solve, Auction, AuctionOptions};
use baton::deadline::Deadline;
use baton::improve::{joint_floor, Budget, ImproveOptions, Improver};
use baton::model::{ItemIdx, Scenario};
use baton::moves::{remove_items, Evaluator};
use baton::online::{Planner, PlannerConfig};
use baton::schedule::Schedule;
use baton::stn::Stn;
use baton::transfer::{best_joint, TransferScratch};
use baton::units::Time;
use common::{describe, item, report, robot, scenarios, GenOpts, RobotExt, ScenarioBuilder};
use proptest::prelude::*;

fn offline_improver(
    sc: &Scenario,
    seed: u64,
    budget: Budget,
    deadline: &Deadline,
) -> (Schedule, Schedule, Improver) {
    let (before, _) = solve(sc, AuctionOptions::default());
    let mut after = before.clone();
    let mut imp = Improver::new(ImproveOptions {
        transfers: true,
        seed,
    });
    let extra: Vec<ItemIdx> = after.rejected.iter().map(|r| r.item).collect();
    imp.improve_until(sc, &mut after, budget, &|_| true, &extra, deadline);
    (before, after, imp)
}

fn same_plans(a: &Schedule, b: &Schedule) -> bool {
    a.cost() == b.cost()
        && a.plans
            .iter()
            .zip(&b.plans)
            .all(|(p, q)| p.actions == q.actions)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_deadline_stops_the_improver_early_with_a_valid_schedule(
        sc in scenarios(GenOpts::busy()),
        seed in 0u64..1000,
        checks in 0u64..400,
    ) {
        let budget = Budget::Iterations(100_000);
        let (before, after, imp) =
            offline_improver(&sc, seed, budget, &Deadline::after_checks(checks));
        // Every iteration checks the deadline at least once: the budget is never reached.
        prop_assert!(imp.stats.iterations <= checks + 1, "{:?}", imp.stats);
        prop_assert!(imp.stats.cut_short <= 1);
        let rep = report(&sc, &after);
        prop_assert!(rep.is_valid(), "{rep}plan:{}", describe(&sc, &after));
        prop_assert!(after.rejected.len() <= before.rejected.len());
        if after.rejected.len() == before.rejected.len() {
            prop_assert!(after.cost().0 <= before.cost().0 + 1e-9 * before.cost().0.abs().max(1.0));
        }
    }

    #[test]
    fn a_deadline_that_never_passes_changes_nothing(
        sc in scenarios(GenOpts::busy()),
        seed in 0u64..1000,
    ) {
        let budget = Budget::Iterations(15);
        let (_, a, ia) = offline_improver(&sc, seed, budget, &Deadline::never());
        let (_, b, ib) = offline_improver(&sc, seed, budget, &Deadline::after_checks(u64::MAX));
        prop_assert!(same_plans(&a, &b));
        prop_assert_eq!(ia.stats, ib.stats);
        prop_assert_eq!(ia.stats.cut_short, 0);
    }

    #[test]
    fn an_interrupted_auction_forgets_its_half_made_round(
        sc in scenarios(GenOpts::busy()),
        checks in 0u64..60,
    ) {
        let opts = AuctionOptions { parallel: false, ..AuctionOptions::default() };
        let fresh = || {
            let mut s = Schedule::empty(&sc);
            let mut a = Auction::new(opts);
            baton::stn::refresh_all(&sc, &mut s, a.stn()).expect("empty plans");
            (s, a)
        };
        let (mut cut, mut auction) = fresh();
        let mut pending: Vec<ItemIdx> = (0..sc.items.len()).collect();
        let out = auction.run_until(&sc, &mut cut, &mut pending, &Deadline::after_checks(checks));
        if out.is_some() {
            // Not cut short: its kept bids are for `cut`'s plan versions, nothing to compare.
            return Ok(());
        }
        prop_assert!(cut.rejected.is_empty(), "nothing is rejected when cut short");
        // The same auction on a fresh schedule gives what a fresh auction gives.
        let (mut again, _) = fresh();
        let (mut reference, mut other) = fresh();
        let mut p1: Vec<ItemIdx> = (0..sc.items.len()).collect();
        let mut p2 = p1.clone();
        auction.run(&sc, &mut again, &mut p1);
        other.run(&sc, &mut reference, &mut p2);
        prop_assert!(same_plans(&again, &reference), "{}\nvs\n{}", describe(&sc, &again), describe(&sc, &reference));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// Guards `baton::improve::joint_floor`: no joint bid for an item taken out of a solved
    /// schedule costs less than the floor of its two robots.
    #[test]
    fn joint_bids_never_cost_less_than_their_floor(sc in scenarios(GenOpts::busy())) {
        let (sched, _) = solve(&sc, AuctionOptions::default());
        let mut ev = Evaluator::default();
        let mut ws = TransferScratch::default();
        let mut stn = Stn::default();
        for m in (0..sc.items.len()).filter(|&m| sched.is_planned(m)).take(3) {
            let mut without = sched.clone();
            if !remove_items(&sc, &mut without, &[m], &mut stn) {
                continue;
            }
            for r in 0..sc.robots.len() {
                for s in (0..sc.robots.len()).filter(|&s| s != r) {
                    if let Some(mv) = best_joint(&sc, &without, m, r, s, &mut ev, &mut ws) {
                        let floor = joint_floor(&sc, &without, r, s);
                        prop_assert!(mv.delta.0 >= floor, "joint bid {} below its floor {floor}", mv.delta.0);
                    }
                }
            }
        }
    }
}

/// Six robots on a crossing, hard windows; item m (1,5) → (5,9) due at 7 is served only by a
/// hand-over between the fast robot B and one of the slow ones (A alone delivers at 9, B alone
/// at 8.5; see `joint_bid_serves_what_no_single_robot_can` in tests/transfers.rs).
fn crossing_only_a_joint_bid_serves() -> Scenario {
    let b = ScenarioBuilder::grid(10, 10).hard();
    let (a0, a1, b0, b1) = (b.at(0, 5), b.at(10, 5), b.at(5, 0), b.at(5, 10));
    let (p, d) = (b.at(1, 5), b.at(5, 9));
    let mut b = b.robot(robot("B", b0).ends(b1).moving_at(2.0));
    for k in 0..5 {
        b = b.robot(robot(&format!("A{k}"), a0).ends(a1));
    }
    b.item(item("m", p, d, 0.0, 7.0)).build()
}

/// How many checks `deadline` (made by `Deadline::after_checks(u64::MAX)`) has answered.
fn checks_made(deadline: &Deadline) -> u64 {
    u64::MAX - deadline.checks_left().expect("a counting deadline")
}

#[test]
fn the_auction_checks_the_deadline_before_each_pair_of_robots_joint_bid() {
    let sc = crossing_only_a_joint_bid_serves();
    let n = sc.robots.len() as u64;
    let mut sched = Schedule::empty(&sc);
    let opts = AuctionOptions {
        parallel: false,
        ..AuctionOptions::default()
    };
    let mut auction = Auction::new(opts);
    baton::stn::refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
    let deadline = Deadline::after_checks(u64::MAX);
    let mut pending = vec![0];
    let out = auction.run_until(&sc, &mut sched, &mut pending, &deadline);
    assert_eq!(out.map(|r| r.len()), Some(0), "{}", describe(&sc, &sched));
    assert_eq!(auction.stats.joints, 1);
    // The joint search over every ordered pair of the n robots asks before each.
    assert!(
        checks_made(&deadline) >= n * (n - 1),
        "{} checks",
        checks_made(&deadline)
    );
}

#[test]
fn the_improver_checks_the_deadline_before_each_pair_of_robots_joint_bid() {
    let sc = crossing_only_a_joint_bid_serves();
    let n = sc.robots.len() as u64;
    let iterations = 24;
    let deadline = Deadline::after_checks(u64::MAX);
    let (before, after, imp) = offline_improver(&sc, 7, Budget::Iterations(iterations), &deadline);
    assert!(before.rejected.is_empty() && after.rejected.is_empty());
    assert_eq!(imp.stats.iterations, iterations);
    assert_eq!(imp.stats.cut_short, 0);
    // Every iteration takes m out, and only a joint bid puts it back: whichever way the
    // iteration recreates (regret then the auction, one by one with joint bids, or the auction
    // alone), the joint bids of every pair of robots that may carry it are priced, each after
    // a check (the improver's joint floor skips none: no insertion serves m).
    assert!(
        checks_made(&deadline) >= iterations * n * (n - 1),
        "{} checks in {iterations} iterations",
        checks_made(&deadline)
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    /// Issue 21: `Planner::improve` in idle time holds a deadline as the offline improver
    /// does: it stops soon after the deadline passes (no more iterations than checks), cuts at
    /// most one iteration short, and leaves a consistent, valid schedule no dearer than before,
    /// on which the planner takes the next request.
    #[test]
    fn the_online_improver_stops_at_a_deadline(
        sc in scenarios(GenOpts::busy()),
        seed in 0u64..1000,
        checks in 0u64..300,
    ) {
        prop_assume!(sc.robots.iter().all(|r| r.carrying.is_empty()) && sc.items.len() >= 2);
        let mut empty = sc.clone();
        empty.items.clear();
        let mut planner = Planner::new(empty, PlannerConfig::default(), Time::ZERO);
        let (first, last) = sc.items.split_at(sc.items.len() - 1);
        for it in first {
            let _ = planner.request(it.clone());
        }
        let before = planner.schedule().cost();
        let deadline = Deadline::after_checks(checks);
        planner.improve_until(Budget::Iterations(100_000), seed, &deadline);
        let stats = planner.improve_stats().expect("the improver ran");
        prop_assert!(stats.iterations <= checks + 1, "{stats:?}");
        prop_assert!(stats.cut_short <= 1, "{stats:?}");
        prop_assert!(planner.schedule().cost().0 <= before.0 + 1e-9 * before.0.abs().max(1.0));
        planner.verify().expect("consistent schedule");
        let _ = planner.request(last[0].clone());
        planner.verify().expect("consistent schedule after the next request");
        let rep = report(planner.scenario(), planner.schedule());
        prop_assert!(rep.is_valid(), "{rep}");
    }
}
