//! The fleet rule (a fixed cost per robot).

mod common;

use baton::auction::{solve, Auction};
use baton::delta::Evaluator;
use baton::insert::{best_insertion, insertion_move};
use baton::model::Scenario;
use baton::moves::apply;
use baton::schedule::Schedule;
use baton::stn::{refresh_all, Stn};
use common::{describe, item, no_transfers, report, robot, RobotExt, ScenarioBuilder};

/// Robots used by cheapest insertion: the cheapest insertion into a robot in use each step, and
/// a new robot (seeded with the farthest item) only when none can take anything.
fn cheapest_insertion_robots(sc: &Scenario) -> (usize, usize) {
    let mut sched = Schedule::empty(sc);
    let mut stn = Stn::default();
    refresh_all(sc, &mut sched, &mut stn).unwrap();
    let mut ev = Evaluator::default();
    let mut scratch = Vec::new();
    let mut pending: Vec<usize> = (0..sc.items.len()).collect();
    loop {
        let mut best: Option<(f64, usize, usize, baton::insert::Insertion)> = None;
        for used in [true, false] {
            for &m in &pending {
                for r in 0..sc.robots.len() {
                    if sched.plans[r].is_used() != used {
                        continue;
                    }
                    if let Some(ins) = best_insertion(sc, &sched, r, m, &mut ev, &mut scratch) {
                        let c = if used { ins.delta.0 } else { -ins.delta.0 };
                        if best.is_none_or(|b| c < b.0) {
                            best = Some((c, m, r, ins));
                        }
                    }
                }
            }
            if best.is_some() {
                break;
            }
        }
        let Some((_, m, r, ins)) = best else { break };
        let mv = insertion_move(sc, &sched, r, m, &ins);
        apply(sc, &mut sched, &mv, &mut stn).unwrap();
        pending.retain(|&x| x != m);
    }
    (
        sched.plans.iter().filter(|p| p.is_used()).count(),
        pending.len(),
    )
}

/// Robots a scenario's plan uses, checking it is valid and serves every item.
fn robots_used(sc: &Scenario, sched: &Schedule) -> usize {
    let rep = report(sc, sched);
    assert!(rep.is_valid(), "{rep}");
    assert!(sched.rejected.is_empty(), "{:?}", sched.rejected);
    assert_eq!(rep.summary.delivered, sc.items.len());
    rep.summary.robots_used
}

/// The auction alone (no re-auctions): [`Auction::run`] from empty plans.
fn auction_only(sc: &Scenario) -> Schedule {
    let mut sched = Schedule::empty(sc);
    let mut auction = Auction::new(no_transfers());
    refresh_all(sc, &mut sched, auction.stn()).unwrap();
    auction.run(sc, &mut sched, &mut (0..sc.items.len()).collect());
    sched
}

/// Three robots of capacity `cap` at 0 of the line 0..12, back at 0, 100 per robot used, hard
/// windows; items `(pickup, dropoff, earliest, latest)`.
fn line(cap: u32, items: &[(u32, u32, f64, f64)]) -> Scenario {
    let b = ScenarioBuilder::grid(13, 0)
        .hard()
        .params(|p| p.robot_fixed_cost = 100.0);
    let depot = b.at(0, 0);
    let mut b = ["A", "B", "C"]
        .iter()
        .fold(b, |b, id| b.robot(robot(id, depot).ends(depot).cap(cap)));
    for (i, &(p, d, e, l)) in items.iter().enumerate() {
        let (p, d) = (b.at(p, 0), b.at(d, 0));
        b = b.item(item(&format!("i{i}"), p, d, e, l));
    }
    b.build()
}

#[test]
fn regret_fills_one_route_where_cheapest_insertion_needs_two() {
    // a: 1 → 3 in [7, 32], b: 8 → 6 in [6, 23], c: 11 → 7 in [8, 23]; capacity 1. Both seed c
    // (farthest): 0 → 11 → 7 → 0. Cheapest insertion then puts a first, at no extra distance
    // (0 → 1 → 3 → 11 → 7, waiting for a until 7), after which b fits nowhere before 23: a
    // second robot. The fleet rule's regret counts a new route as each item's next option: b's
    // (116 against an insertion of 2) is dearer to fall back on than a's (106 against 0), so b
    // goes first (after c, delivered at 18) and a still fits at the end (delivered at 25).
    let sc = line(
        1,
        &[(1, 3, 7.0, 32.0), (8, 6, 6.0, 23.0), (11, 7, 8.0, 23.0)],
    );
    assert_eq!(cheapest_insertion_robots(&sc), (2, 0));
    let sched = auction_only(&sc);
    assert_eq!(robots_used(&sc, &sched), 1, "{}", describe(&sc, &sched));
    // 0 → 11 → 7 → 8 → 6 → 1 → 3 → 0: 28 blocks.
    assert_eq!(sched.cost().0, 128.0);
    let (sched, _) = solve(&sc, no_transfers());
    assert_eq!(robots_used(&sc, &sched), 1);
    assert_eq!(sched.cost().0, 128.0);
}

#[test]
fn solve_re_auctions_into_fewer_routes_than_the_auction() {
    // a: 8 → 4 in [3, 22], b: 9 → 12 in [8, 29], c: 2 → 7 in [5, 24]; capacity 1. The auction
    // alone (and cheapest insertion) leaves two routes; solve's later steps (parallel opening,
    // route elimination, resale) find one.
    let sc = line(
        1,
        &[(8, 4, 3.0, 22.0), (9, 12, 8.0, 29.0), (2, 7, 5.0, 24.0)],
    );
    assert_eq!(cheapest_insertion_robots(&sc), (2, 0));
    assert_eq!(robots_used(&sc, &auction_only(&sc)), 2);
    let (sched, _) = solve(&sc, no_transfers());
    assert_eq!(robots_used(&sc, &sched), 1, "{}", describe(&sc, &sched));
}

#[test]
fn without_a_fixed_cost_solve_is_the_auction_alone() {
    // The same items with no price per robot: solve adds nothing to Algorithm 1.
    for items in [
        [(1, 3, 7.0, 32.0), (8, 6, 6.0, 23.0), (11, 7, 8.0, 23.0)],
        [(8, 4, 3.0, 22.0), (9, 12, 8.0, 29.0), (2, 7, 5.0, 24.0)],
    ] {
        let mut sc = line(1, &items);
        sc.params.robot_fixed_cost = 0.0;
        let (sched, _) = solve(&sc, no_transfers());
        let alone = auction_only(&sc);
        assert_eq!(sched.cost(), alone.cost());
        for (p, q) in sched.plans.iter().zip(&alone.plans) {
            let kinds = |p: &baton::schedule::Plan| {
                p.actions
                    .iter()
                    .map(|a| (a.kind, a.item))
                    .collect::<Vec<_>>()
            };
            assert_eq!(kinds(p), kinds(q));
        }
    }
}
