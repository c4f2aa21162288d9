//! The schedule improver on random small scenarios, judged by the independent checker:
//! - its plans are valid, with and without transfers;
//! - it never returns a worse schedule: no item served before is dropped, no fewer rejected
//!   items are served, and at equal service the cost does not rise;
//! - a budget in iterations with a seed replays exactly;
//! - an online planner improving between requests keeps a valid schedule.

mod common;

use baton::auction::{solve, AuctionOptions};
use baton::delta::Evaluator;
use baton::improve::{improve, Budget, ImproveOptions};
use baton::insert::best_insertion;
use baton::model::{Item, ItemIdx, Scenario};
use baton::online::{Planner, PlannerConfig};
use baton::schedule::Schedule;
use baton::units::Time;
use common::{
    describe, hand_schedule, item, no_transfers, report, robot, scenarios, GenOpts, ItemExt,
    RobotExt, ScenarioBuilder, Step,
};
use proptest::prelude::*;

fn planned(sc: &Scenario, s: &Schedule) -> Vec<ItemIdx> {
    (0..sc.items.len()).filter(|&m| s.is_planned(m)).collect()
}

fn run(sc: &Scenario, transfers: bool, seed: u64, iters: u64) -> (Schedule, Schedule) {
    let opts = if transfers {
        AuctionOptions::default()
    } else {
        no_transfers()
    };
    let (before, _) = solve(sc, opts);
    let mut after = before.clone();
    improve(
        sc,
        &mut after,
        Budget::Iterations(iters),
        ImproveOptions { transfers, seed },
    );
    (before, after)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn improved_plans_are_valid_and_never_worse(
        sc in scenarios(GenOpts::default()),
        transfers in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let (before, after) = run(&sc, transfers, seed, 40);
        let rep = report(&sc, &after);
        prop_assert!(rep.is_valid(), "{rep}plan:{}", describe(&sc, &after));
        // The planner's cost is the checker's.
        prop_assert!((rep.summary.cost - after.cost().0).abs() <= 1e-6 * after.cost().0.abs().max(1.0));
        let (pb, pa) = (planned(&sc, &before), planned(&sc, &after));
        prop_assert!(pb.iter().all(|m| pa.contains(m)), "an item was dropped");
        prop_assert_eq!(after.rejected.len(), sc.items.len() - pa.len());
        if pa.len() == pb.len() {
            prop_assert!(after.cost().0 <= before.cost().0 + 1e-9 * before.cost().0.abs().max(1.0),
                "cost rose from {} to {}", before.cost().0, after.cost().0);
        }
    }

    #[test]
    fn busy_schedules_with_hand_overs_stay_valid(
        sc in scenarios(GenOpts::busy()),
        seed in 0u64..1000,
    ) {
        let (before, after) = run(&sc, true, seed, 25);
        let rep = report(&sc, &after);
        prop_assert!(rep.is_valid(), "{rep}plan:{}", describe(&sc, &after));
        prop_assert!(planned(&sc, &after).len() >= planned(&sc, &before).len());
    }

    #[test]
    fn a_seeded_iteration_budget_replays_exactly(
        sc in scenarios(GenOpts::default()),
        seed in 0u64..1000,
    ) {
        let (_, a) = run(&sc, true, seed, 20);
        let (_, b) = run(&sc, true, seed, 20);
        prop_assert_eq!(a.cost(), b.cost());
        for (p, q) in a.plans.iter().zip(&b.plans) {
            prop_assert_eq!(&p.actions, &q.actions);
        }
    }

    #[test]
    fn online_improvement_between_requests_keeps_the_schedule_valid(
        sc in scenarios(GenOpts::default()),
        seed in 0u64..1000,
    ) {
        prop_assume!(sc.robots.iter().all(|r| r.carrying.is_empty()));
        let mut empty = sc.clone();
        empty.items.clear();
        let mut planner = Planner::new(empty, PlannerConfig::default(), Time::ZERO);
        for it in &sc.items {
            // The generator draws some windows a live request may not have.
            if planner.request(it.clone()).is_err() {
                continue;
            }
            let before = planner.schedule().cost();
            planner.improve(Budget::Iterations(10), seed);
            prop_assert!(planner.schedule().cost().0 <= before.0 + 1e-9 * before.0.abs().max(1.0));
            planner.verify().expect("consistent schedule");
        }
        let rep = report(planner.scenario(), planner.schedule());
        prop_assert!(rep.is_valid(), "{rep}");
    }
}

#[test]
fn route_elimination_saves_a_robot() {
    // Two robots at 0 on a line, 100 per robot used, each carrying one of two items that go the
    // same way: 18 + 16 blocks and 200. One robot of capacity 2 can carry both in 18 blocks.
    let b = ScenarioBuilder::grid(10, 0)
        .hard()
        .params(|p| p.robot_fixed_cost = 100.0);
    let n: Vec<_> = (0..10).map(|x| b.at(x, 0)).collect();
    let sc = b
        .robot(robot("A", n[0]).ends(n[0]).cap(2))
        .robot(robot("B", n[0]).ends(n[0]).cap(2))
        .item(item("m", n[1], n[9], 0.0, 50.0))
        .item(item("k", n[2], n[8], 0.0, 50.0))
        .build();
    let mut sched = hand_schedule(
        &sc,
        &[
            vec![Step::Get(0), Step::Put(0)],
            vec![Step::Get(1), Step::Put(1)],
        ],
    )
    .expect("no deadlock");
    assert_eq!(sched.cost().0, 234.0);
    let stats = improve(
        &sc,
        &mut sched,
        Budget::Iterations(50),
        ImproveOptions::default(),
    );
    let rep = report(&sc, &sched);
    assert!(rep.is_valid(), "{rep}");
    assert_eq!(rep.summary.robots_used, 1, "{}", describe(&sc, &sched));
    // 0 → 1 → 2 → 8 → 9 → 0: 18 blocks, one robot.
    assert_eq!(sched.cost().0, 118.0);
    assert!(stats.improvements >= 1);
}

/// Found by `busy_schedules_with_hand_overs_stay_valid`: a robot carrying an item from the start
/// hands it over where it waits for its partner, and the wait must not make a later hard-window
/// delivery of the same robot late.
#[test]
fn a_wait_for_a_hand_over_never_breaks_a_later_hard_window() {
    let b = ScenarioBuilder::grid(1, 2).soft().params(|p| {
        p.k_late = 4.0;
        p.distance_cost = 0.5;
        p.transfer_cost = 0.0;
        p.retrieve_duration = Time(0.0);
        p.deliver_duration = Time(1.0);
        p.transfer_duration = Time(0.0);
    });
    let m3 = Item {
        dropoff_earliest: Some(Time(5.5)),
        ..item("m3", 1, 1, 0.0, 0.0)
    };
    let sc = b
        .robot(robot("r0", 0).moving_at(1.5).within(1.0))
        .robot(robot("r1", 1).ends(4).moving_at(0.5).within(1.0))
        .robot(robot("r2", 1).moving_at(1.5).within(1.0).holding(4))
        .item(item("m0", 2, 3, 0.0, 4.0))
        .item(item("m1", 0, 0, 0.0, 0.0))
        .item(item("m2", 0, 2, 2.0, 7.5).hard())
        .item(m3)
        .item(item("m4", 2, 0, 3.0, 203.0).soft())
        .build();
    for seed in 0..50 {
        let (before, after) = run(&sc, true, seed, 25);
        let rep = report(&sc, &before);
        assert!(
            rep.is_valid(),
            "auction, {rep}plan:{}",
            describe(&sc, &before)
        );
        let rep = report(&sc, &after);
        assert!(
            rep.is_valid(),
            "seed {seed}: {rep}plan:{}",
            describe(&sc, &after)
        );
    }
}

#[test]
fn the_ejection_pool_empties_a_route_no_single_insertion_can() {
    // Three robots of capacity 1 at 0 on the line 0..12, 100 per robot used, hard windows:
    // x 2 → 3 and z 8 → 9 from 10 (by 11.5), w 3 → 2 from 13 (by 14.5), y 6 → 7 from 14 (by
    // 15.5). x and z exclude each other (one robot cannot serve both in time), so do w and y,
    // and w and z. Given A: x, y; B: z; C: w, no robot can take another's whole route by plain
    // insertions (w fits neither after y nor after z; x and z fit nowhere but their own
    // robots), but two robots suffice: x, w and z, y. The first iteration is an ejection-pool
    // attempt, whichever route it picks.
    let b = ScenarioBuilder::grid(13, 0)
        .hard()
        .params(|p| p.robot_fixed_cost = 100.0);
    let n: Vec<_> = (0..13).map(|x| b.at(x, 0)).collect();
    let sc = ["A", "B", "C"]
        .iter()
        .fold(b, |b, id| b.robot(robot(id, n[0]).ends(n[0]).cap(1)))
        .item(item("x", n[2], n[3], 10.0, 11.5))
        .item(item("z", n[8], n[9], 10.0, 11.5))
        .item(item("w", n[3], n[2], 13.0, 14.5))
        .item(item("y", n[6], n[7], 14.0, 15.5))
        .build();
    let start = hand_schedule(
        &sc,
        &[
            vec![Step::Get(0), Step::Put(0), Step::Get(3), Step::Put(3)],
            vec![Step::Get(1), Step::Put(1)],
            vec![Step::Get(2), Step::Put(2)],
        ],
    )
    .expect("no deadlock");
    let rep = report(&sc, &start);
    assert!(rep.is_valid(), "{rep}");
    assert_eq!(rep.summary.robots_used, 3);
    // No plain insertion empties C (w fits neither A nor B), nor B (z fits neither A nor C).
    let (mut ev, mut scratch) = (Evaluator::default(), Vec::new());
    for (m, robots) in [(2, [0, 1]), (1, [0, 2])] {
        for r in robots {
            let ins = best_insertion(&sc, &start, r, m, &mut ev, &mut scratch);
            assert!(ins.is_none(), "item {m} fits robot {r}");
        }
    }
    for seed in 0..20 {
        let mut sched = start.clone();
        let stats = improve(
            &sc,
            &mut sched,
            Budget::Iterations(1),
            ImproveOptions {
                transfers: false,
                seed,
            },
        );
        let rep = report(&sc, &sched);
        assert!(rep.is_valid(), "seed {seed}: {rep}");
        assert_eq!(rep.summary.delivered, 4);
        assert_eq!(
            (stats.ejection_attempts, stats.ejection_successes),
            (1, 1),
            "seed {seed}"
        );
        assert_eq!(
            rep.summary.robots_used,
            2,
            "seed {seed}: {}",
            describe(&sc, &sched)
        );
    }
}
