//! Properties of zones on random zoned scenarios (grids split into two overlapping column
//! bands, `common::zoned_scenarios`), judged by the independent checker:
//! - no zoned robot ever acts outside its zone, in a plan or in an executed history of the
//!   simulator;
//! - every item whose retrieving robot may not visit its dropoff reaches it through hand-overs,
//!   each at a node both robots of the hand-over may visit;
//! - every plan passes the checker (zone rule included), and its cost is the checker's;
//! - on three bands in a row (`common::band_split`), items that cross two bands go through
//!   chains of hand-overs and the plans and executed histories still pass the checker.

mod common;

use baton::auction::{solve, AuctionOptions};
use baton::check::check_history;
use baton::format::plan::ActionKindWire;
use baton::model::Scenario;
use baton::model::WindowKind;
use baton::schedule::{ActionKind, Schedule};
use baton_sim::generate::{paper_grid, GridSpec};
use baton_sim::sim::{simulate, SimConfig};
use common::{band_split, close, describe, report, zone_split, zoned_scenarios, GenOpts};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// No zoned robot acts outside its zone; every hand-over is at a node both robots may visit;
/// an item its retriever cannot deliver itself was handed over.
fn zones_kept(sc: &Scenario, sched: &Schedule) -> Result<(), TestCaseError> {
    for (r, p) in sched.plans.iter().enumerate() {
        for a in &p.actions {
            prop_assert!(
                sc.may_visit(r, a.loc),
                "robot {} at {:?} outside its zone\n{}",
                sc.robots[r].id,
                a.loc,
                describe(sc, sched)
            );
            if a.kind == ActionKind::TransferSend {
                let partner = a.partner.expect("a send has a partner");
                prop_assert!(
                    sc.may_visit(partner, a.loc),
                    "hand-over outside the receiver's zone"
                );
            }
        }
    }
    for m in 0..sc.items.len() {
        let retriever = sched.plans.iter().position(|p| {
            p.actions
                .iter()
                .any(|a| a.item == Some(m) && a.kind == ActionKind::Retrieve)
        });
        let Some(r) = retriever else { continue };
        if !sc.may_visit(r, Some(sc.items[m].dropoff)) {
            prop_assert!(
                common::transfers_of(sched, m) >= 1,
                "item m{m} crosses zones without a hand-over\n{}",
                describe(sc, sched)
            );
        }
    }
    Ok(())
}

/// The simulator's own scenarios (the paper's grid on 8×8, as its property tests use), to be
/// zoned.
fn small_grid(items: usize, robots: usize, hard: bool) -> GridSpec {
    GridSpec {
        size: 8,
        min_separation: 2,
        windows: if hard {
            WindowKind::Hard
        } else {
            WindowKind::Soft
        },
        window: if hard { 25.0 } else { 10.0 },
        ..GridSpec::paper(items, robots)
    }
}

proptest! {
    #![proptest_config(common::proptest_config(512))]

    #[test]
    fn plans_stay_in_their_zones_and_pass_the_checker(
        sc in zoned_scenarios(GenOpts::default()),
        cache in any::<bool>(),
    ) {
        // (Without transfers a cross-zone item cannot be served at all: a soft one would be
        // rejected, which no valid plan does, so only the transfer arm is judged here.)
        let opts = AuctionOptions { cache, ..AuctionOptions::default() };
        let (sched, _) = solve(&sc, opts);
        let rep = report(&sc, &sched);
        prop_assert!(rep.is_valid(), "{rep}\n{}", describe(&sc, &sched));
        zones_kept(&sc, &sched)?;
        let (own, checked) = (sched.cost().0, rep.summary.cost);
        prop_assert!(close(own, checked, 1e-9), "planner {own} vs checker {checked}");
    }

    #[test]
    fn busy_zoned_schedules_hand_over_at_shared_nodes(sc in zoned_scenarios(GenOpts::busy())) {
        let (sched, _) = solve(&sc, AuctionOptions::default());
        let rep = report(&sc, &sched);
        prop_assert!(rep.is_valid(), "{rep}\n{}", describe(&sc, &sched));
        zones_kept(&sc, &sched)?;
        prop_assert!(close(sched.cost().0, rep.summary.cost, 1e-9));
    }
}

proptest! {
    #![proptest_config(common::proptest_config(256))]

    /// Three bands in a row (`common::band_split`): items from the west band to the east one
    /// go through a chain of hand-overs when no unbound robot can carry them; every plan is
    /// valid, keeps its zones, and costs what the checker says.
    #[test]
    fn chains_across_three_zones_keep_their_zones_and_pass_the_checker(
        seed in 0u64..10_000,
        items in 1usize..10,
        robots in 3usize..7,
        hard in any::<bool>(),
        cuts in (0..16u32, 0..16u32),
        picks in prop::collection::vec(0..4u8, 8),
    ) {
        let sc = band_split(paper_grid(&small_grid(items, robots, hard), seed), cuts, &picks);
        let (sched, _) = solve(&sc, AuctionOptions::default());
        let rep = report(&sc, &sched);
        prop_assert!(rep.is_valid(), "{rep}\n{}\n{:?}", describe(&sc, &sched), sched.rejected);
        zones_kept(&sc, &sched)?;
        prop_assert!(close(sched.cost().0, rep.summary.cost, 1e-9));
        // Executed too: the simulator's history stays valid.
        let out = simulate(&sc, &SimConfig::default());
        prop_assert!(!out.timed_out, "the simulation timed out");
        let rep = check_history(&sc, &out.history);
        prop_assert!(rep.is_valid(), "{rep}");
    }
}

proptest! {
    #![proptest_config(common::proptest_config(128))]

    #[test]
    fn executed_histories_stay_in_their_zones(
        seed in 0u64..10_000,
        items in 1usize..10,
        robots in 2usize..5,
        hard in any::<bool>(),
        cut in 0..16u32,
        overlap in 0..2u32,
        picks in prop::collection::vec(0..3u8, 8),
    ) {
        let sc = zone_split(paper_grid(&small_grid(items, robots, hard), seed), cut, overlap, &picks);
        let out = simulate(&sc, &SimConfig::default());
        prop_assert!(!out.timed_out, "the simulation timed out");
        let rep = check_history(&sc, &out.history);
        prop_assert!(rep.is_valid(), "{rep}");
        for rp in &out.history.robots {
            let r = sc.robot_index(&rp.id).expect("a robot of the scenario");
            for a in &rp.actions {
                if a.kind == ActionKindWire::End && a.location.is_none() {
                    continue;
                }
                let n = a.location.as_deref().and_then(|l| sc.map.node(l));
                prop_assert!(
                    sc.may_visit(r, n),
                    "robot {} at {:?} outside its zone in the history",
                    rp.id,
                    a.location
                );
            }
        }
    }
}
