//! Random small scenarios with random faults: every executed history passes the checker, and
//! every accepted item is delivered, or lost with a dead robot, or cancelled — never dropped.

use baton::check::check_history;
use baton::format::plan::ActionKindWire;
use baton::model::{TransferChooser, WindowKind};
use baton::online::PlannerConfig;
use baton::units::Time;
use baton_sim::faults::{Delay, FaultSpec};
use baton_sim::generate::{paper_grid, GridSpec};
use baton_sim::sim::{simulate, SimConfig};
use proptest::prelude::*;
use std::collections::HashSet;

fn spec(items: usize, robots: usize, hard: bool, meeting: bool) -> GridSpec {
    GridSpec {
        size: 8,
        min_separation: 2,
        windows: if hard {
            WindowKind::Hard
        } else {
            WindowKind::Soft
        },
        chooser: if meeting {
            TransferChooser::Meeting
        } else {
            TransferChooser::Paper
        },
        window: if hard { 25.0 } else { 10.0 },
        ..GridSpec::paper(items, robots)
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn histories_are_valid_and_nothing_accepted_is_dropped(
        seed in 0u64..10_000,
        items in 1usize..12,
        robots in 1usize..5,
        hard in any::<bool>(),
        meeting in any::<bool>(),
        transfers in any::<bool>(),
        delay_p in 0.0f64..0.5,
        death in proptest::option::of((0usize..5, 0.0f64..20.0)),
        cancel in proptest::option::of((0usize..12, 0.0f64..20.0)),
        improve in any::<bool>(),
    ) {
        let sc = paper_grid(&spec(items, robots, hard, meeting), seed);
        let mut faults = FaultSpec {
            delay: Some(Delay { probability: delay_p, min: Time(0.5), max: Time(4.0), robots: None }),
            ..FaultSpec::default()
        };
        if let Some((r, t)) = death {
            faults.deaths.push((r % robots, Time(t)));
        }
        if let Some((m, t)) = cancel {
            faults.cancellations.push((m % items, Time(t)));
        }
        let mut planner = PlannerConfig { delay_threshold: Time(3.0), dead_timeout: Time(2.0), ..PlannerConfig::default() };
        planner.auction.transfers = transfers;
        planner.auction.joint = transfers;
        // Half the runs bid transfers only between robots the request changed.
        if seed % 2 == 1 {
            planner.transfer_scope = baton::auction::TransferScope::Touched;
        }
        // Idle-time improvement: 1200 iterations a simulated minute, 10 per report tick.
        let improve_per_minute = if improve { 1200.0 } else { 0.0 };
        let out = simulate(
            &sc,
            &SimConfig { planner, report_interval: Time(0.5), seed, faults, improve_per_minute },
        );
        prop_assert!(!out.timed_out, "the run did not finish");
        let h = &out.history;
        let report = check_history(&sc, h);
        prop_assert!(report.is_valid(), "{}", report);
        // Every item ends exactly one way; nothing accepted silently disappears.
        let delivered: HashSet<String> = h
            .robots
            .iter()
            .flat_map(|r| r.actions.iter())
            .filter(|a| a.kind == ActionKindWire::Deliver)
            .filter_map(|a| a.item.clone())
            .collect();
        for it in &sc.items {
            let ends = [
                delivered.contains(&it.id),
                h.rejected.contains(&it.id),
                h.lost.contains(&it.id),
                h.cancelled.contains(&it.id),
            ];
            prop_assert_eq!(ends.iter().filter(|&&e| e).count(), 1, "item {} ends {:?}", it.id, ends);
        }
        if !hard && death.is_none() {
            prop_assert!(h.rejected.is_empty(), "soft windows never reject while robots work");
        }
        prop_assert!((report.summary.cost - h.summary.cost).abs() <= 1e-9 * h.summary.cost.abs().max(1.0));
    }
}
