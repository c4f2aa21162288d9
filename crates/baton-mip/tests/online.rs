//! The MIP re-solved at every request inside the simulator: on a scenario with an item aboard
//! at the start and requests released while robots carry items, every request is answered by an
//! optimal solve, the executed history passes the checker, and every item aboard a robot is
//! delivered by that robot.

use baton::check::check_history;
use baton::format::plan::ActionKindWire as K;
use baton::format::read_scenario;
use baton_mip::{MipOptions, MipReplanner, Status};
use baton_sim::sim::{simulate_with, SimConfig};
use std::sync::Arc;

#[test]
fn online_mip_keeps_items_aboard_with_their_robot() {
    let path = format!(
        "{}/../../examples/tiny-grid.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let sc = read_scenario(&std::fs::read_to_string(&path).expect("example")).expect("scenario");
    let replanner = Arc::new(MipReplanner::new(MipOptions::default()));
    let out = simulate_with(&sc, &SimConfig::default(), Some(replanner.clone()));
    assert!(!out.timed_out);
    let rep = check_history(&sc, &out.history);
    assert!(rep.is_valid(), "{rep}");
    // One solve per request released during the run (the item aboard at the start is known).
    let records = replanner.records();
    let released = sc.items.len() - sc.robots.iter().map(|r| r.carrying.len()).sum::<usize>();
    assert_eq!(records.len(), released);
    assert!(
        records.iter().all(|r| r.status == Some(Status::Optimal)),
        "{records:?}"
    );
    // Each item is retrieved and delivered by one robot: no hand-overs, nothing moved between
    // robots once picked up.
    assert_eq!(out.history.summary.transfers, 0);
    for it in &sc.items {
        let by = |kind: K| {
            out.history
                .robots
                .iter()
                .filter(|r| {
                    r.actions
                        .iter()
                        .any(|a| a.kind == kind && a.item.as_deref() == Some(&*it.id))
                })
                .map(|r| r.id.clone())
                .collect::<Vec<_>>()
        };
        let (got, gave) = (by(K::Retrieve), by(K::Deliver));
        assert_eq!(got.len(), 1, "{}: retrieved by {got:?}", it.id);
        assert_eq!(
            got, gave,
            "{}: retrieved by {got:?}, delivered by {gave:?}",
            it.id
        );
    }
}
