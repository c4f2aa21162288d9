//! The two CoBot examples of Section VI-A (`examples/cobot/`), run in the simulator.
//!
//! - (a) Fig. 4: the online auction with transfers drives less than the online MIP without
//!   transfers (re-solved at every request), both histories pass the checker, every item is
//!   delivered, and only the auction hands items over.
//! - (b) Fig. 5: the online plan after the five requests has two hand-overs to the robot that
//!   delivers three items; with that robot switched off at once the executed history passes the
//!   checker and every item it did not hold is delivered.

use baton::check::check_history;
use baton::format::plan::{ActionKindWire as K, PlanFile};
use baton::format::{plan_file, read_scenario};
use baton::model::Scenario;
use baton::units::Time;
use baton_mip::{MipOptions, MipReplanner, Status};
use baton_sim::faults::FaultSpec;
use baton_sim::sim::{simulate, simulate_with, snapshot_before, SimConfig};
use std::sync::Arc;

fn example(name: &str) -> Scenario {
    let path = format!("{}/../../examples/cobot/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    read_scenario(&text).unwrap_or_else(|e| panic!("{path}: {e:?}"))
}

fn delivered(h: &PlanFile) -> Vec<String> {
    h.robots
        .iter()
        .flat_map(|r| r.actions.iter())
        .filter(|a| a.kind == K::Deliver)
        .filter_map(|a| a.item.clone())
        .collect()
}

#[test]
fn cobot_a_auction_with_transfers_drives_less_than_the_online_mip() {
    let sc = example("cobot-a.json");
    let replanner = Arc::new(MipReplanner::new(MipOptions::default()));
    let cfg = SimConfig::default();
    let mip = simulate_with(&sc, &cfg, Some(replanner.clone()));
    let auction = simulate(&sc, &cfg);
    for (name, out) in [("MIP", &mip), ("auction", &auction)] {
        assert!(!out.timed_out, "{name} run did not finish");
        let rep = check_history(&sc, &out.history);
        assert!(rep.is_valid(), "{name} history: {rep}");
        assert_eq!(delivered(&out.history).len(), sc.items.len(), "{name}");
    }
    // Every request was answered by an optimal MIP solve, and none by the auction.
    let records = replanner.records();
    assert_eq!(records.len(), sc.items.len());
    assert!(
        records.iter().all(|r| r.status == Some(Status::Optimal)),
        "{records:?}"
    );
    assert_eq!(mip.history.summary.transfers, 0);
    assert!(auction.history.summary.transfers >= 1);
    assert!(
        auction.history.summary.distance < mip.history.summary.distance,
        "auction {} m, MIP {} m",
        auction.history.summary.distance,
        mip.history.summary.distance
    );
}

#[test]
fn cobot_b_after_the_deliverer_dies_every_item_it_did_not_hold_is_delivered() {
    let sc = example("cobot-b.json");
    let calm = SimConfig::default();
    let (mut planner, last) = snapshot_before(&sc, &calm, sc.items.len() - 1).expect("snapshot");
    planner.request(last).expect("last request");
    let planned = plan_file(planner.scenario(), planner.schedule());
    assert_eq!(planned.summary.transfers, 2, "the plan of Fig. 5(a)");
    let delivers = |r: usize| {
        planned.robots[r]
            .actions
            .iter()
            .filter(|a| a.kind == K::Deliver)
            .count()
    };
    let victim = (0..sc.robots.len())
        .max_by_key(|&r| delivers(r))
        .expect("robots");
    assert_eq!(delivers(victim), 3);
    let receives = planned.robots[victim]
        .actions
        .iter()
        .filter(|a| a.kind == K::TransferReceive)
        .count();
    assert_eq!(
        receives, 2,
        "both hand-overs go to the robot that delivers three"
    );

    let cfg = SimConfig {
        faults: FaultSpec {
            deaths: vec![(victim, Time(1.0))],
            ..FaultSpec::default()
        },
        ..SimConfig::default()
    };
    let out = simulate(&sc, &cfg);
    assert!(!out.timed_out);
    let h = &out.history;
    let rep = check_history(&sc, h);
    assert!(rep.is_valid(), "history: {rep}");
    assert_eq!(h.robots[victim].died_at, Some(1.0));
    let done = delivered(h);
    for it in &sc.items {
        if !h.lost.contains(&it.id) {
            assert!(done.contains(&it.id), "{} not delivered", it.id);
        }
    }
    // Nothing of the dead robot's was aboard it yet: all five arrive.
    assert!(h.lost.is_empty());
    assert_eq!(done.len(), sc.items.len());
}
