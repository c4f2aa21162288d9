//! The insertion floor (`auction::insertion_floor`, docs/transfer-bounds.md, InsertionFloor)
//! never exceeds the bid it bounds: on random grid scenarios, built one request at a time with
//! transfers (so plans are tied, carry items and start late), every robot's cheapest insertion
//! of every item not yet placed costs at least the robot's floor for it.

mod common;

use baton::auction::{insertion_floor, Auction, AuctionOptions, PlanSummary};
use baton::delta::Evaluator;
use baton::insert::best_insertion;
use baton::map::MapKind;
use baton::model::{ItemIdx, Scenario};
use baton::schedule::Schedule;
use baton::stn::refresh_all;
use common::{describe, scenarios, GenOpts};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Every robot's bid for every item of `todo` against its floor on `sched`.
fn floors_hold(sc: &Scenario, sched: &Schedule, todo: &[ItemIdx]) -> Result<(), TestCaseError> {
    let mut ev = Evaluator::default();
    let mut seq = Vec::new();
    for &m in todo {
        for (r, plan) in sched.plans.iter().enumerate() {
            let floor = insertion_floor(sc, &PlanSummary::of(sc, plan), m);
            if let Some(bid) = best_insertion(sc, sched, r, m, &mut ev, &mut seq) {
                prop_assert!(
                    bid.delta.0 >= floor,
                    "robot {r} item {m}: bid {} below its floor {floor}\n{}",
                    bid.delta.0,
                    describe(sc, sched)
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(common::proptest_config(1024))]

    #[test]
    fn insertion_floor_bounds_every_bid(sc in scenarios(GenOpts::busy()), transfers in any::<bool>()) {
        // The floor's distance part is for grids only (the auction uses it on grids only).
        if sc.map.kind() != MapKind::Grid {
            return Ok(());
        }
        let opts = AuctionOptions { transfers, joint: transfers, ..AuctionOptions::default() };
        let mut auction = Auction::new(opts);
        let mut sched = Schedule::empty(&sc);
        refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
        let aboard: Vec<ItemIdx> = sc.robots.iter().flat_map(|r| r.carrying.clone()).collect();
        let mut order = aboard.clone();
        order.extend((0..sc.items.len()).filter(|m| !aboard.contains(m)));
        for (i, &m) in order.iter().enumerate() {
            floors_hold(&sc, &sched, &order[i..])?;
            auction.run(&sc, &mut sched, &mut vec![m]);
        }
    }
}
