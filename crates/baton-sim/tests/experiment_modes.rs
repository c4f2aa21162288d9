//! The experiment's arms on random small grids, under both readings of the window: every
//! online history and every offline plan (auction, improved) passes the independent checker,
//! and the lower bound is never above any arm's cost.

use baton::auction::{solve, AuctionOptions};
use baton::check::{check, check_history};
use baton::format::plan_file;
use baton::improve::{improve, Budget, ImproveOptions};
use baton::model::{Scenario, WindowKind};
use baton_sim::bound::lower_bound;
use baton_sim::generate::{paper_grid, GridSpec, WindowReading};
use baton_sim::sim::{simulate, SimConfig};
use proptest::prelude::*;

fn scenario(items: usize, robots: usize, delivery: bool, hard: bool, seed: u64) -> Scenario {
    let spec = GridSpec {
        size: 8,
        min_separation: 2,
        windows: if hard {
            WindowKind::Hard
        } else {
            WindowKind::Soft
        },
        window: if hard { 25.0 } else { 10.0 },
        reading: if delivery {
            WindowReading::Delivery
        } else {
            WindowReading::PickupAndDelivery
        },
        ..GridSpec::paper(items, robots)
    };
    paper_grid(&spec, seed)
}

/// The checker's cost of every arm: online and offline, with and without transfers, and the
/// offline plans improved; each result must be valid.
fn arm_costs(sc: &Scenario, seed: u64) -> Result<Vec<(String, f64)>, TestCaseError> {
    let mut costs = Vec::new();
    for transfers in [true, false] {
        let mut cfg = SimConfig {
            seed,
            ..SimConfig::default()
        };
        cfg.planner.auction.transfers = transfers;
        cfg.planner.auction.joint = transfers;
        let out = simulate(sc, &cfg);
        let report = check_history(sc, &out.history);
        prop_assert!(
            report.is_valid(),
            "online {transfers}: {:?}",
            report.violations
        );
        prop_assert!(!out.timed_out);
        costs.push((format!("online {transfers}"), report.summary.cost));

        let opts = AuctionOptions {
            transfers,
            joint: transfers,
            ..AuctionOptions::default()
        };
        let (mut sched, _) = solve(sc, opts);
        for arm in ["offline", "improved"] {
            if arm == "improved" {
                let io = ImproveOptions { transfers, seed };
                improve(sc, &mut sched, Budget::Iterations(15), io);
            }
            let report = check(sc, &plan_file(sc, &sched));
            prop_assert!(
                report.is_valid(),
                "{arm} {transfers}: {:?}",
                report.violations
            );
            costs.push((format!("{arm} {transfers}"), report.summary.cost));
        }
    }
    Ok(costs)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn every_arm_is_valid_and_costs_at_least_the_bound(
        seed in 0u64..10_000,
        items in 1usize..9,
        robots in 1usize..5,
        delivery in any::<bool>(),
        hard in prop::bool::weighted(0.25),
    ) {
        let sc = scenario(items, robots, delivery, hard, seed);
        let bound = lower_bound(&sc);
        prop_assert!(bound.is_finite() && bound > 0.0);
        for (arm, cost) in arm_costs(&sc, seed)? {
            prop_assert!(cost + 1e-9 * cost.max(1.0) >= bound, "{arm}: {cost} < bound {bound}");
        }
    }
}

#[test]
fn the_readings_share_places_and_window_starts() {
    let a = scenario(12, 3, false, false, 5);
    let b = scenario(12, 3, true, false, 5);
    assert_eq!(a.robots, b.robots);
    for (x, y) in a.items.iter().zip(&b.items) {
        assert_eq!(
            (x.pickup, x.dropoff, x.latest, x.release),
            (y.pickup, y.dropoff, y.latest, y.release)
        );
        // Pickup and delivery: the trip in [m_S, m_S + 10]. Delivery: pickup once requested,
        // delivery in [m_S, m_S + 10].
        assert_eq!(x.dropoff_earliest, None);
        assert_eq!(y.earliest, y.release);
        assert_eq!(y.dropoff_earliest, Some(x.earliest));
        assert_eq!(x.release.0, (x.earliest.0 - 30.0).max(0.0));
    }
    // The delivery reading's floor on lateness is no larger: the trip may start earlier.
    assert!(lower_bound(&b) <= lower_bound(&a));
}
