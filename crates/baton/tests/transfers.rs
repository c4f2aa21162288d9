//! Transfers on hand-made scenarios with answers worked out by hand: when a hand-over pays, when
//! it must not happen (deadlock, a full receiver, a hard window), joint bids under hard windows,
//! an item relayed twice, and where the two transfer-point choosers meet.
//!
//! Unit costs unless stated: 1 per block, K_late 50, 4 per transfer, no durations.

mod common;

use baton::auction::{solve, Auction, AuctionOptions};
use baton::delta::Evaluator;
use baton::model::{Scenario, TransferChooser};
use baton::moves::{apply, seq_dist, NEW_LINK};
use baton::schedule::{Action, ActionKind, Schedule};
use baton::stn::Stn;
use baton::transfer::{best_transfer, Part, TransferScratch};
use baton::units::Time;
use common::{
    assert_valid, close, describe, even_robots_wait_until, hand_schedule, handover_waits, item,
    no_transfers, robot, rounds_and_moves, transfer_count, transfers_of, ItemExt, RobotExt,
    ScenarioBuilder, Step,
};

fn assert_cost(sched: &Schedule, want: f64, sc: &Scenario) {
    let got = sched.cost().0;
    assert!(
        close(got, want, 1e-9),
        "cost {got}, expected {want}; plan:{}",
        describe(sc, sched)
    );
}

/// The single transfer action of kind `kind` in the schedule: (robot, location, time).
fn transfer_at(sched: &Schedule, kind: ActionKind) -> Vec<(usize, u32, f64)> {
    sched
        .plans
        .iter()
        .flat_map(|p| {
            p.actions
                .iter()
                .zip(&p.times)
                .filter(|(a, _)| a.kind == kind)
                .map(move |(a, t)| (p.robot, a.loc.expect("transfers have a place"), t.0))
        })
        .collect()
}

/// The best transfer of `m` from `r` to `s` on a schedule, as `best_transfer` prices it.
fn transfer_bid(
    sc: &Scenario,
    sched: &Schedule,
    m: usize,
    r: usize,
    s: usize,
) -> Option<baton::moves::Move> {
    best_transfer(
        sc,
        sched,
        m,
        r,
        s,
        &mut Evaluator::default(),
        &mut TransferScratch::default(),
        Part::All,
    )
}

// ---------------------------------------------------------------------------------------------
// A hand-over that pays
// ---------------------------------------------------------------------------------------------

/// A 10×10 grid crossed by two robots: A west to east along y = 5, B south to north along x = 5.
/// Item m: pickup (2,5) on A's route, dropoff (5,8) on B's, due at 8 (soft).
fn crossing(b: ScenarioBuilder) -> ScenarioBuilder {
    let (a0, a1, b0, b1) = (b.at(0, 5), b.at(10, 5), b.at(5, 0), b.at(5, 10));
    let (p, d) = (b.at(2, 5), b.at(5, 8));
    b.robot(robot("A", a0).ends(a1))
        .robot(robot("B", b0).ends(b1))
        .item(item("m", p, d, 0.0, 8.0))
}

#[test]
fn crossing_routes_hand_the_item_over_once() {
    let sc = crossing(ScenarioBuilder::grid(10, 10)).build();
    // Without transfers A takes m: (0,5)→(2,5)→(5,8)→(10,5) is 2 + 6 + 8 = 16 blocks, on time
    // at 8 (B alone would arrive at 14, 6 late); B drives its 10: total 26.
    let (plain, _) = solve(&sc, no_transfers());
    assert_valid(&sc, &plain);
    assert_cost(&plain, 26.0, &sc);
    assert_eq!(transfer_count(&plain), 0);
    // With transfers A hands m to B where the routes cross, (5,5), at time 5 (both arrive then);
    // B delivers at 8. Both drive 10 blocks: 20 + one transfer 4 = 24, saving 2.
    let (with, stats) = solve(&sc, AuctionOptions::default());
    let rep = assert_valid(&sc, &with);
    assert_cost(&with, 24.0, &sc);
    assert_eq!(rep.summary.cost, 24.0);
    assert_eq!(rep.summary.transfers, 1);
    assert_eq!((stats.transfers, stats.joints), (1, 0));
    assert_eq!(
        transfer_at(&with, ActionKind::TransferSend),
        vec![(0, sc.map.node("5,5").unwrap(), 5.0)]
    );
    assert_eq!(plain.cost().0 - with.cost().0, 2.0);
}

#[test]
fn a_hand_over_that_costs_more_than_it_saves_is_not_made() {
    // The same crossing with a transfer price of 6: saving 6 blocks no longer pays for it.
    let sc = crossing(ScenarioBuilder::grid(10, 10))
        .params(|p| p.transfer_cost = 6.0)
        .build();
    let (with, stats) = solve(&sc, AuctionOptions::default());
    assert_valid(&sc, &with);
    assert_eq!(stats.transfers, 0);
    assert_cost(&with, 26.0, &sc);
}

// ---------------------------------------------------------------------------------------------
// Hand-overs that must not happen
// ---------------------------------------------------------------------------------------------

/// A line of 11 nodes. A drives 0 → 10, B drives 10 → 0, both of capacity `cap`. B picks x up at
/// 9 and hands it to A at 6; A delivers x at 10. A also carries y from 1 back to 0 before
/// meeting B. One transfer costs 1.
fn deadlock_scenario(cap: u32) -> Scenario {
    let b = ScenarioBuilder::grid(10, 0).params(|p| p.transfer_cost = 1.0);
    let n = |x| b.at(x, 0);
    let (a, bb) = (
        robot("A", n(0)).ends(n(10)).cap(cap),
        robot("B", n(10)).ends(n(0)).cap(cap),
    );
    let (x, y) = (
        item("x", n(9), n(10), 0.0, 100.0),
        item("y", n(1), n(0), 0.0, 100.0),
    );
    b.robot(a).robot(bb).item(x).item(y).build()
}

#[test]
fn a_transfer_that_would_deadlock_is_not_returned() {
    let (x, y, a, b) = (0, 1, 0, 1);
    // On a one-row grid node (x, 0) has id x.
    let n = |k: u32| k;
    let plans = [
        vec![
            Step::Get(y),
            Step::Put(y),
            Step::Recv(x, b, n(6), 1),
            Step::Put(x),
        ],
        vec![Step::Get(x), Step::Send(x, a, n(6), 1)],
    ];
    // Control: with room for two items, y can go to B at 6 right after x comes the other way
    // (A: receive x, send y; B: send x, receive y), saving the same 2 blocks: −1.
    let roomy = deadlock_scenario(2);
    let sched = hand_schedule(&roomy, &plans).expect("one hand-over, no cycle");
    let bid = transfer_bid(&roomy, &sched, y, a, b).expect("a hand-over at 6");
    assert!(close(bid.delta.0, -1.0, 1e-9), "{bid:?}");

    let sc = deadlock_scenario(1);
    let sched = hand_schedule(&sc, &plans).expect("one hand-over, no cycle");
    assert_valid(&sc, &sched);
    // A: 0→1→0→6→10 is 12 blocks, B: 10→9→6→0 is 10; one transfer at 1.
    assert_cost(&sched, 23.0, &sc);

    // The hand-over of y that would pay: A sends y to B at 1 on its way out, before it receives
    // x; B takes y after handing x over and drops it at 0 on its way home. A would drive 10 and
    // B 10, saving 2 blocks for one more transfer (1): −1. But A waits at 1 for B, and B waits
    // at 6 for A: a deadlock.
    let pa = &sched.plans[a].actions;
    let pb = &sched.plans[b].actions;
    let half = |kind, partner| Action {
        id: 0,
        kind,
        item: Some(y),
        partner: Some(partner),
        link: NEW_LINK,
        loc: Some(n(1)),
        dur: sc.params.transfer_duration,
        carried: false,
    };
    let a_seq = vec![
        pa[0],
        pa[1],
        half(ActionKind::TransferSend, b),
        pa[3],
        pa[4],
        pa[5],
    ];
    let b_seq = vec![
        pb[0],
        pb[1],
        pb[2],
        half(ActionKind::TransferReceive, a),
        pa[2],
        pb[3],
    ];
    let saved =
        (sched.plans[a].dist + sched.plans[b].dist - seq_dist(&sc, &a_seq) - seq_dist(&sc, &b_seq))
            .0;
    assert_eq!(saved, 2.0, "the deadlocked hand-over would save 2 blocks");
    let mut ev = Evaluator::default();
    assert_eq!(
        ev.delta(&sc, &sched, &[(a, &a_seq), (b, &b_seq)]),
        None,
        "the deadlocked candidate must be refused"
    );
    // Every other hand-over of y between A and B either deadlocks too or puts two items on a
    // robot of capacity 1, so none is returned.
    let bid = transfer_bid(&sc, &sched, y, a, b);
    assert!(bid.is_none(), "unexpected transfer: {bid:?}");

    // Transfer rounds on the schedule leave y with A and keep it valid.
    let mut sched = sched;
    Auction::new(AuctionOptions::default()).run(&sc, &mut sched, &mut vec![]);
    assert_valid(&sc, &sched);
    assert_eq!(transfers_of(&sched, y), 0, "{}", describe(&sc, &sched));
}

/// The crossing of the first test with m already planned on A, and B carrying z aboard from its
/// start to its station the whole way.
fn crossing_with_cargo(b_capacity: u32) -> Scenario {
    let b = ScenarioBuilder::grid(10, 10);
    let (a0, a1, b0, b1) = (b.at(0, 5), b.at(10, 5), b.at(5, 0), b.at(5, 10));
    let (p, d) = (b.at(2, 5), b.at(5, 8));
    b.robot(robot("A", a0).ends(a1))
        .robot(robot("B", b0).ends(b1).cap(b_capacity).holding(1))
        .item(item("m", p, d, 0.0, 8.0))
        .item(item("z", b1, b1, 0.0, 100.0))
        .build()
}

#[test]
fn no_transfer_to_a_full_robot() {
    for (cap, pays) in [(1, false), (2, true)] {
        let sc = crossing_with_cargo(cap);
        let sched = hand_schedule(&sc, &[vec![Step::Get(0), Step::Put(0)], vec![Step::Put(1)]])
            .expect("no transfers");
        assert_valid(&sc, &sched);
        assert_cost(&sched, 26.0, &sc);
        let bid = transfer_bid(&sc, &sched, 0, 0, 1);
        match (pays, bid) {
            (false, None) => {}
            (true, Some(mv)) => {
                // Room for m next to z: the hand-over at (5,5) of the first test, −2.
                assert!(close(mv.delta.0, -2.0, 1e-9), "{mv:?}");
            }
            (_, bid) => panic!("capacity {cap}: unexpected bid {bid:?}"),
        }
    }
}

/// The crossing with a transfer that takes 1 time unit and m due late (100); B also serves w,
/// (5,9) → (5,10), with a hard deadline `w_due`.
fn crossing_with_deadline(w_due: f64) -> Scenario {
    let b = ScenarioBuilder::grid(10, 10).params(|p| p.transfer_duration = baton::units::Time(1.0));
    let (a0, a1, b0, b1) = (b.at(0, 5), b.at(10, 5), b.at(5, 0), b.at(5, 10));
    let (p, d) = (b.at(2, 5), b.at(5, 8));
    let w = item("w", b.at(5, 9), b1, 0.0, w_due).hard();
    b.robot(robot("A", a0).ends(a1))
        .robot(robot("B", b0).ends(b1))
        .item(item("m", p, d, 0.0, 100.0))
        .item(w)
        .build()
}

#[test]
fn no_transfer_that_breaks_a_hard_window() {
    // B alone reaches (5,9) at 9 and delivers w at 10. Taking m at (5,5) holds B there for the
    // transfer's 1 unit (5 → 6), so m is dropped at (5,8) at 9 and w delivered at 11.
    for (due, pays) in [(10.0, false), (11.0, true)] {
        let sc = crossing_with_deadline(due);
        let sched = hand_schedule(
            &sc,
            &[
                vec![Step::Get(0), Step::Put(0)],
                vec![Step::Get(1), Step::Put(1)],
            ],
        )
        .expect("no transfers");
        assert_valid(&sc, &sched);
        assert_cost(&sched, 26.0, &sc);
        let bid = transfer_bid(&sc, &sched, 0, 0, 1);
        match (pays, bid) {
            (false, None) => {}
            (true, Some(mv)) => {
                assert!(close(mv.delta.0, -2.0, 1e-9), "{mv:?}");
                let mut sched = sched.clone();
                apply(&sc, &mut sched, &mv, &mut Stn::default()).expect("no cycle");
                let rep = assert_valid(&sc, &sched);
                assert_eq!(rep.summary.cost, 24.0);
            }
            (_, bid) => panic!("w due {due}: unexpected bid {bid:?}"),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Joint bids under hard windows
// ---------------------------------------------------------------------------------------------

#[test]
fn joint_bid_serves_what_no_single_robot_can() {
    // The crossing again, hard windows, B twice as fast. m: (1,5) → (5,9), due 7.
    // A alone delivers at 1 + 8 = 9; B alone at (9 + 8) / 2 = 8.5. A picks m up at 1, is at
    // (5,5) at 5 where B (there since 2.5) takes it and delivers at 5 + 4/2 = 7: on time.
    let b = ScenarioBuilder::grid(10, 10).hard();
    let (a0, a1, b0, b1) = (b.at(0, 5), b.at(10, 5), b.at(5, 0), b.at(5, 10));
    let (p, d) = (b.at(1, 5), b.at(5, 9));
    let sc = b
        .robot(robot("A", a0).ends(a1))
        .robot(robot("B", b0).ends(b1).moving_at(2.0))
        .item(item("m", p, d, 0.0, 7.0))
        .build();

    let (with, stats) = solve(&sc, AuctionOptions::default());
    let rep = assert_valid(&sc, &with);
    assert!(with.rejected.is_empty());
    assert_eq!((stats.joints, rep.summary.transfers), (1, 1));
    // Both drive their 10 blocks: 20 + one transfer 4.
    assert_cost(&with, 24.0, &sc);
    let deliver = with.plans[1]
        .actions
        .iter()
        .position(|a| a.kind == ActionKind::Deliver)
        .expect("B delivers");
    assert_eq!(with.plans[1].times[deliver].0, 7.0);

    let (without, _) = solve(&sc, no_transfers());
    assert_valid(&sc, &without);
    assert_eq!(without.rejected.len(), 1);
    let reason = &without.rejected[0].reason;
    assert!(
        reason.contains("8.500"),
        "the reason should give the earliest single-robot delivery: {reason}"
    );
    assert_cost(&without, 20.0, &sc);
}

// ---------------------------------------------------------------------------------------------
// Stations
// ---------------------------------------------------------------------------------------------

/// A line of 11 nodes, hand-overs only at 5. A starts at 0 and must be back there by 10; B starts
/// at 10 but only at time 8. m: 2 → 9, hard, due at 20. Alone, A cannot be home in time
/// (2 + 7 + 9 = 18) and B delivers at 8 + 8 + 7 = 23. Handed over at 5 simultaneously, A would
/// wait for B until 13 and be home at 18. With a locker at 5, A leaves m there at 5 and is home
/// at 10; B takes it at 13 and delivers at 17.
fn locker_line(station: bool) -> Scenario {
    // B's plan is the single node 10, so the hand-over point comes from the least-detour rule.
    let b = ScenarioBuilder::grid(10, 0)
        .hard()
        .params(|p| p.chooser = TransferChooser::Meeting);
    let n = |x| b.at(x, 0);
    let (a0, b0, p, d, x) = (n(0), n(10), n(2), n(9), n(5));
    let b = b
        .transfer_points(vec![x])
        .robot(robot("A", a0).ends(a0).end_by(10.0))
        .robot(robot("B", b0).ends(b0).available_at(8.0))
        .item(item("m", p, d, 0.0, 20.0));
    if station { b.stations(vec![x]) } else { b }.build()
}

#[test]
fn a_station_lets_the_item_wait_for_the_next_robot() {
    let sc = locker_line(true);
    let (sched, stats) = solve(&sc, AuctionOptions::default());
    let rep = assert_valid(&sc, &sched);
    assert!(sched.rejected.is_empty(), "{}", describe(&sc, &sched));
    assert_eq!((stats.joints, rep.summary.transfers), (1, 1));
    let x = sc.map.node("5,0").unwrap();
    assert_eq!(
        transfer_at(&sched, ActionKind::TransferSend),
        vec![(0, x, 5.0)]
    );
    assert_eq!(
        transfer_at(&sched, ActionKind::TransferReceive),
        vec![(1, x, 13.0)]
    );
    // A drives 10, B 5 + 4 + 1 = 10, one transfer 4.
    assert_cost(&sched, 24.0, &sc);
    let end_a = *sched.plans[0].times.last().unwrap();
    assert_eq!(end_a.0, 10.0);

    // Without the locker the hand-over is simultaneous and nobody can serve m.
    let plain = locker_line(false);
    let (sched, _) = solve(&plain, AuctionOptions::default());
    assert_valid(&plain, &sched);
    assert_eq!(sched.rejected.len(), 1);
}

#[test]
fn a_station_receive_waits_for_the_send_and_its_duration() {
    // The same line with hand-overs taking 2 per half and B available at once: B could be at 5
    // by 5, but it may only take m once A has put it down (5 + 2).
    let b = ScenarioBuilder::grid(10, 0)
        .hard()
        .params(|p| p.transfer_duration = baton::units::Time(2.0));
    let n = |x| b.at(x, 0);
    let (a0, b0, p, d, x) = (n(0), n(10), n(2), n(9), n(5));
    let sc = b
        .transfer_points(vec![x])
        .stations(vec![x])
        .robot(robot("A", a0).ends(a0).end_by(12.0))
        .robot(robot("B", b0).ends(b0).available_at(0.0).end_by(30.0))
        .item(item("m", p, d, 0.0, 30.0))
        .build();
    // A: Start(0) → Retrieve(2) → Send(5) → End(0); B: Start(10) → Receive(5) → Deliver(9) → End.
    let sched = hand_schedule(
        &sc,
        &[
            vec![Step::Get(0), Step::Send(0, 1, x, 1)],
            vec![Step::Recv(0, 0, x, 1), Step::Put(0)],
        ],
    )
    .expect("no deadlock");
    assert_eq!(
        transfer_at(&sched, ActionKind::TransferSend),
        vec![(0, x, 5.0)]
    );
    // Send at 5, done at 7: B, there since 5, receives at 7 and delivers at 7 + 2 + 4 = 13.
    assert_eq!(
        transfer_at(&sched, ActionKind::TransferReceive),
        vec![(1, x, 7.0)]
    );
    assert_eq!(sched.plans[1].times[2].0, 13.0);
    // A's latest send keeps it home by 12: 12 − 5 − 2 = 5, so the send cannot slip.
    assert_eq!(sched.plans[0].latest[2].0, 5.0);
    assert_valid(&sc, &sched);
    let _ = (p, d);
}

// ---------------------------------------------------------------------------------------------
// A relay
// ---------------------------------------------------------------------------------------------

#[test]
fn an_item_is_relayed_twice_along_a_line() {
    // A line of 31 nodes and three robots, each covering a third: A 0 → 10, B 10 → 20,
    // C 20 → 30. m goes from 0 to 30 and is due at 30 (soft), as fast as anyone could carry it.
    // On a one-row grid node (x, 0) has id x.
    let n = |x: u32| x;
    let sc = ScenarioBuilder::grid(30, 0)
        .robot(robot("A", n(0)).ends(n(10)))
        .robot(robot("B", n(10)).ends(n(20)))
        .robot(robot("C", n(20)).ends(n(30)))
        .item(item("m", n(0), n(30), 0.0, 30.0))
        .build();
    // Alone, A drives 0 → 30 → 10: 50 blocks, on time; B and C drive 10 each: 70.
    let (plain, _) = solve(&sc, no_transfers());
    assert_valid(&sc, &plain);
    assert_cost(&plain, 70.0, &sc);
    // Relayed: A hands m to B at 10 (at 10), B to C at 20 (at 20), C delivers at 30. Every robot
    // drives its own 10 blocks: 30 + two transfers 8.
    let (with, stats) = solve(&sc, AuctionOptions::default());
    let rep = assert_valid(&sc, &with);
    assert_eq!(transfers_of(&with, 0), 2, "{}", describe(&sc, &with));
    assert_eq!(stats.transfers, 2);
    assert_cost(&with, 38.0, &sc);
    assert_eq!(rep.summary.lateness, 0.0);
    let mut sends = transfer_at(&with, ActionKind::TransferSend);
    sends.sort_by(|x, y| x.2.total_cmp(&y.2));
    assert_eq!(sends, vec![(0, n(10), 10.0), (1, n(20), 20.0)]);
}

// ---------------------------------------------------------------------------------------------
// Transfer-point choosers
// ---------------------------------------------------------------------------------------------

#[test]
fn meeting_chooser_joins_parallel_routes_one_block_apart() {
    // A drives (0,0) → (6,0), B drives (4,1) → (10,1): the routes overlap for x in 4..6 but one
    // block apart, so the paper's chooser (routes must share a node) finds no hand-over point.
    // m goes from A's start to B's station, due at 11 (soft).
    let build = |chooser| {
        let b = ScenarioBuilder::grid(10, 1).params(|p| p.chooser = chooser);
        let (a0, a1, b0, b1) = (b.at(0, 0), b.at(6, 0), b.at(4, 1), b.at(10, 1));
        b.robot(robot("A", a0).ends(a1))
            .robot(robot("B", b0).ends(b1))
            .item(item("m", a0, b1, 0.0, 11.0))
            .build()
    };
    // Paper: A takes m itself, (0,0) → (10,1) → (6,0) = 16 blocks, delivering at 11; B 6: 22.
    let paper = build(TransferChooser::Paper);
    let (p, stats) = solve(&paper, AuctionOptions::default());
    assert_valid(&paper, &p);
    assert_eq!(stats.transfers, 0);
    assert_cost(&p, 22.0, &paper);
    // Meeting: one of the two drops one block to the other's route at x = 4 and back (2 blocks);
    // B delivers at 11: 6 + 6 + 2 + one transfer 4 = 18.
    let meeting = build(TransferChooser::Meeting);
    let (m, stats) = solve(&meeting, AuctionOptions::default());
    assert_valid(&meeting, &m);
    assert_eq!(stats.transfers, 1, "{}", describe(&meeting, &m));
    assert_cost(&m, 18.0, &meeting);
    let (_, x, t) = transfer_at(&m, ActionKind::TransferSend)[0];
    assert_eq!(meeting.map.coords(x).0, 4.0);
    assert!(t <= 5.0);
}

#[test]
fn on_a_point_map_only_transfer_points_are_used() {
    // Points: A's start and m's pickup p0 (0,0), A's station p1 (6,0), B's start p2 (4,2), B's
    // station and m's dropoff p3 (10,2), the best meeting place p4 (5,1), and p5 (7,1).
    let pts = [
        (0.0, 0.0),
        (6.0, 0.0),
        (4.0, 2.0),
        (10.0, 2.0),
        (5.0, 1.0),
        (7.0, 1.0),
    ];
    let build = |chooser, points: Option<Vec<u32>>| {
        let mut b = ScenarioBuilder::euclidean(&pts).params(|p| p.chooser = chooser);
        if let Some(points) = points {
            b = b.transfer_points(points);
        }
        b.robot(robot("A", 0).ends(1))
            .robot(robot("B", 2).ends(3))
            .item(item("m", 0, 3, 0.0, 11.0))
            .build()
    };
    let (r2, r10, r26, r50) = (2f64.sqrt(), 10f64.sqrt(), 26f64.sqrt(), 50f64.sqrt());
    // Alone, A drives p0 → p3 → p1 = √104 + √20 and delivers at √104 ≈ 10.2 (B alone would be
    // late); B drives 6.
    let alone = 104f64.sqrt() + 20f64.sqrt() + 6.0;
    // The paper's chooser needs a point on both straight legs: there is none.
    let sc = build(TransferChooser::Paper, None);
    let (s, stats) = solve(&sc, AuctionOptions::default());
    assert_valid(&sc, &s);
    assert_eq!(stats.transfers, 0);
    assert_cost(&s, alone, &sc);
    // Meeting, anywhere: at p4, A drives √26 + √2 and B √2 + √26, plus 4.
    let sc = build(TransferChooser::Meeting, None);
    let (s, _) = solve(&sc, AuctionOptions::default());
    assert_valid(&sc, &s);
    assert_eq!(transfer_at(&s, ActionKind::TransferSend)[0].1, 4);
    assert_cost(&s, 2.0 * (r26 + r2) + 4.0, &sc);
    // Meeting, transfers only at p5: A drives √50 + √2, B √10 + √10, plus 4 — still cheaper than
    // alone, and the checker confirms the place is a transfer point.
    let sc = build(TransferChooser::Meeting, Some(vec![5]));
    let (s, _) = solve(&sc, AuctionOptions::default());
    assert_valid(&sc, &s);
    let places: Vec<u32> = transfer_at(&s, ActionKind::TransferSend)
        .into_iter()
        .chain(transfer_at(&s, ActionKind::TransferReceive))
        .map(|(_, x, _)| x)
        .collect();
    assert_eq!(places, vec![5, 5]);
    assert_cost(&s, r50 + r2 + 2.0 * r10 + 4.0, &sc);
    assert!(s.cost().0 < alone);
}

#[test]
fn a_robot_joins_the_middle_of_a_hand_over() {
    // A line of 31 nodes. A drives 0 → 10, C 10 → 20, B 20 → 30. m goes from 0 to 30. In the
    // hand-made schedule A carries m to 20 and hands it to B there (A drives 0 → 20 → 10, 30
    // blocks). C can take over the middle: A hands m to C at 10, and C passes A's hand-over to B
    // on at 20 — the paper's insert_transfer moves r's TransferSend to s. A then drives 10,
    // C its own 10: −20 blocks for one more transfer (4): −16.
    let n = |x: u32| x;
    let sc = ScenarioBuilder::grid(30, 0)
        .robot(robot("A", n(0)).ends(n(10)))
        .robot(robot("B", n(20)).ends(n(30)))
        .robot(robot("C", n(10)).ends(n(20)))
        .item(item("m", n(0), n(30), 0.0, 100.0))
        .build();
    let (a, b, c) = (0, 1, 2);
    let sched = hand_schedule(
        &sc,
        &[
            vec![Step::Get(0), Step::Send(0, b, n(20), 1)],
            vec![Step::Recv(0, a, n(20), 1), Step::Put(0)],
            vec![],
        ],
    )
    .expect("one hand-over");
    assert_valid(&sc, &sched);
    // A 30, B 10, C 10, one transfer.
    assert_cost(&sched, 54.0, &sc);
    // The candidate by hand: A sends m to C at 10; C receives it and makes A's old hand-over to
    // B at 20. Priced with B's receive naming its new partner C, it is worth −16.
    let (pa, pb, pc) = (
        &sched.plans[a].actions,
        &sched.plans[b].actions,
        &sched.plans[c].actions,
    );
    let half = |kind, partner| Action {
        id: 0,
        kind,
        item: Some(0),
        partner: Some(partner),
        link: NEW_LINK,
        loc: Some(n(10)),
        dur: sc.params.transfer_duration,
        carried: false,
    };
    let a_seq = vec![pa[0], pa[1], half(ActionKind::TransferSend, c), pa[3]];
    let c_seq = vec![pc[0], half(ActionKind::TransferReceive, a), pa[2], pc[1]];
    let mut b_seq = pb.clone();
    b_seq[1].partner = Some(c);
    let by_hand = Evaluator::default().delta(&sc, &sched, &[(a, &a_seq), (c, &c_seq), (b, &b_seq)]);
    assert_eq!(by_hand.map(|d| d.0), Some(-16.0));
    let bid = transfer_bid(&sc, &sched, 0, a, c);
    let stale = Evaluator::default().delta(&sc, &sched, &[(a, &a_seq), (c, &c_seq)]);
    let Some(bid) = bid else {
        panic!(
            "best_transfer(m, A, C) found no hand-over. The candidate above, evaluated as \
             best_transfer does (only A and C changed, B's receive still naming A), prices as \
             {stale:?}: the moved TransferSend's mate is looked for in A's new sequence and not found"
        );
    };
    assert!(close(bid.delta.0, -16.0, 1e-9), "{bid:?}");
    let mut after = sched.clone();
    apply(&sc, &mut after, &bid, &mut Stn::default()).expect("no cycle");
    assert_valid(&sc, &after);
    assert_cost(&after, 38.0, &sc);
}

#[test]
fn a_robot_joins_the_middle_of_a_hand_over_by_taking_the_receive() {
    // The mirror image: A hands m to B at 10, so B drives 20 → 10 → 30 (30 blocks). C can take
    // B's receive over ("s retrieves" with r = B, s = C, the acquisition being a
    // TransferReceive): C takes m from A at 10 and hands it to B at 20. B then drives its own
    // 10 and C its own 10: −20 blocks for one more transfer: −16.
    let n = |x: u32| x;
    let sc = ScenarioBuilder::grid(30, 0)
        .robot(robot("A", n(0)).ends(n(10)))
        .robot(robot("B", n(20)).ends(n(30)))
        .robot(robot("C", n(10)).ends(n(20)))
        .item(item("m", n(0), n(30), 0.0, 100.0))
        .build();
    let (a, b, c) = (0, 1, 2);
    let sched = hand_schedule(
        &sc,
        &[
            vec![Step::Get(0), Step::Send(0, b, n(10), 1)],
            vec![Step::Recv(0, a, n(10), 1), Step::Put(0)],
            vec![],
        ],
    )
    .expect("one hand-over");
    assert_valid(&sc, &sched);
    assert_cost(&sched, 54.0, &sc);
    let bid = transfer_bid(&sc, &sched, 0, b, c).expect("C takes the middle third");
    assert!(close(bid.delta.0, -16.0, 1e-9), "{bid:?}");
    let mut after = sched.clone();
    apply(&sc, &mut after, &bid, &mut Stn::default()).expect("no cycle");
    assert_valid(&sc, &after);
    assert_cost(&after, 38.0, &sc);
}

#[test]
fn paper_chooser_takes_the_allowed_point_nearest_along_the_leg() {
    // A one-row grid of half-unit blocks; transfers only at nodes 7 and 8. For legs running
    // 10 → 0 the first allowed node along the way is 8 (1.0 from node 10; node 7 is 1.5 away).
    let map = std::sync::Arc::new(baton::map::GridMap::new(10, 0, 0.5));
    let sc = ScenarioBuilder::on(map)
        .transfer_points(vec![7, 8])
        .robot(robot("A", 10))
        .build();
    let mut out = Vec::new();
    baton::points::candidates(&sc, Some(10), Some(0), Some(10), Some(0), &mut out);
    assert_eq!(out, vec![8]);
}

/// A hard deadline after a hand-over bounds the partner's half of it too: when the sender takes
/// on a hard-window item after the hand-over, the receiver's latest time for the receive becomes
/// finite and its plan gets a new version (so bids cached on it are recomputed), and inserting
/// work before the receive that would push the sender past the deadline is refused.
#[test]
fn a_deadline_after_a_hand_over_binds_the_partner() {
    let b = ScenarioBuilder::grid(4, 0).hard();
    let n: Vec<_> = (0..5).map(|x| b.at(x, 0)).collect();
    let sc = b
        .robot(robot("S", n[1]).holding(0))
        .robot(robot("R", n[1]))
        .item(item("carried", n[1], n[4], 0.0, 100.0).soft())
        .item(item("due", n[2], n[3], 0.0, 4.0))
        .item(item("slow", n[0], n[0], 10.0, 100.0))
        .build();
    // S hands "carried" to R at once, where both stand; R delivers it.
    let mut sched = hand_schedule(
        &sc,
        &[
            vec![Step::Send(0, 1, n[1], 1)],
            vec![Step::Recv(0, 0, n[1], 1), Step::Put(0)],
        ],
    )
    .expect("no deadlock");
    let recv = sched.plans[1]
        .actions
        .iter()
        .position(|a| a.kind == ActionKind::TransferReceive)
        .unwrap();
    // Nothing bounds it (R's own delivery is soft).
    assert_eq!(sched.plans[1].latest[recv].0, f64::INFINITY);
    let version = sched.plans[1].version;
    // S then serves "due" (1 → 2 → 3, due by 4): the hand-over must happen by 2.
    let mut ev = Evaluator::default();
    let mut scratch = Vec::new();
    let ins = baton::insert::best_insertion(&sc, &sched, 0, 1, &mut ev, &mut scratch)
        .expect("S can serve it");
    let mv = baton::insert::insertion_move(&sc, &sched, 0, 1, &ins);
    apply(&sc, &mut sched, &mv, &mut Stn::default()).expect("feasible");
    assert!(
        (sched.plans[1].latest[recv].0 - 2.0).abs() < 1e-9,
        "{:?}",
        sched.plans[1].latest
    );
    assert_ne!(
        sched.plans[1].version, version,
        "R's plan must be re-versioned"
    );
    // R cannot first fetch "slow" (at 0, not before 10): the hand-over would wait for it.
    assert!(
        baton::insert::best_insertion(&sc, &sched, 1, 2, &mut ev, &mut scratch)
            .is_none_or(|i| i.after_pickup >= recv)
    );
}

/// Solves the scenario file offline with the bid cache and without; asserts the plan with it is
/// valid and both cost the same. Returns both.
fn same_with_and_without_cache(json: &str) -> (Schedule, Schedule) {
    let sc = baton::format::read_scenario(json).expect("valid scenario");
    let (on, _) = solve(&sc, AuctionOptions::default());
    let (off, _) = solve(
        &sc,
        AuctionOptions {
            cache: false,
            ..AuctionOptions::default()
        },
    );
    assert_valid(&sc, &on);
    assert_eq!(
        on.cost().0,
        off.cost().0,
        "{}\n{}",
        describe(&sc, &on),
        describe(&sc, &off)
    );
    (on, off)
}

/// Found by `medium_fleets` (cache on 98, off 93.5): an item with no transfer bids in one round
/// (no joining robot could make a hand-over of it pay, judged from its holder's chain through
/// other robots) must be looked at afresh when one of those robots changes, even though neither
/// its holder nor the joining robot did. The cache must never change the outcome.
#[test]
fn bids_for_an_item_come_back_when_its_holders_chain_changes() {
    let (on, off) = same_with_and_without_cache(include_str!("data/hopeless-holder-changes.json"));
    assert_eq!(transfer_count(&on), transfer_count(&off));
}

/// Item 0 of `sc` placed on its empty schedule by an auction `set` has configured: placed, and
/// the plan valid.
fn plan_first_item(sc: &Scenario, set: impl FnOnce(&mut Auction)) -> Schedule {
    let mut auction = Auction::new(AuctionOptions::default());
    set(&mut auction);
    let mut sched = Schedule::empty(sc);
    baton::stn::refresh_all(sc, &mut sched, &mut Stn::default()).unwrap();
    let rejected = auction.run(sc, &mut sched, &mut vec![0]);
    assert!(rejected.is_empty());
    assert_valid(sc, &sched);
    sched
}

/// A transfer budget bounds the bids a run looks at: with none left the auction makes no
/// hand-over (and still places the item), with enough it makes the same one as without a bound.
#[test]
fn a_transfer_budget_bounds_the_hand_overs_looked_at() {
    let sc = crossing(ScenarioBuilder::grid(10, 10)).build();
    let plan = |budget: Option<u64>| plan_first_item(&sc, |a| a.transfer_budget = budget);
    assert_eq!(transfer_count(&plan(Some(0))), 0);
    assert_cost(&plan(Some(0)), 26.0, &sc);
    assert_eq!(transfer_count(&plan(Some(100))), 1);
    assert_cost(&plan(Some(100)), 24.0, &sc);
    assert_cost(&plan(None), 24.0, &sc);
}

/// Found by `cache_changes_nothing` on a graph map with a one-way edge (cost 200 with the bid
/// cache, 189 without, before the fixes of plan versions and of last round's transfer reuse).
#[test]
fn a_graph_with_a_one_way_edge_plans_the_same_with_and_without_the_cache() {
    let (on, _) = same_with_and_without_cache(include_str!("data/graph-cache-on-off.json"));
    assert_eq!(on.cost().0, 189.0);
}

/// A bound on the robots tied together by hand-overs: at one robot per group no transfer can
/// tie two plans, so the item goes by insertion; at two the crossing's hand-over is made.
#[test]
fn a_bound_on_tied_robots_stops_a_hand_over_that_would_exceed_it() {
    let sc = crossing(ScenarioBuilder::grid(10, 10)).build();
    let plan = |max_tied: Option<usize>| plan_first_item(&sc, |a| a.max_tied = max_tied);
    let alone = plan(Some(1));
    assert_eq!(transfer_count(&alone), 0);
    assert_cost(&alone, 26.0, &sc);
    let paired = plan(Some(2));
    assert_eq!(transfer_count(&paired), 1);
    assert_cost(&paired, 24.0, &sc);
    let (group, size) = baton::auction::tie_groups(&paired);
    assert_eq!(group[0], group[1]);
    assert_eq!(size[group[0]], 2);
}

/// A bound on the wait at a hand-over. On the crossing with B available only at 2, A reaches
/// the meeting point at 5 and stands there until B arrives at 7: the hand-over still saves 2
/// blocks, and is made when a robot may wait 2, not when it may wait 1.
#[test]
fn a_bound_on_the_wait_at_a_hand_over_stops_a_longer_wait() {
    let b = ScenarioBuilder::grid(10, 10);
    let (a0, a1, b0, b1) = (b.at(0, 5), b.at(10, 5), b.at(5, 0), b.at(5, 10));
    let (p, d) = (b.at(2, 5), b.at(5, 8));
    let sc = b
        .robot(robot("A", a0).ends(a1))
        .robot(robot("B", b0).ends(b1).available_at(2.0))
        .item(item("m", p, d, 0.0, 20.0))
        .build();
    let plan = |wait: Option<f64>| plan_first_item(&sc, |a| a.max_handover_wait = wait.map(Time));
    let free = plan(None);
    assert_eq!(transfer_count(&free), 1);
    assert_cost(&free, 24.0, &sc);
    assert_eq!(
        handover_waits(&sc, &free)
            .iter()
            .map(|w| w.2)
            .fold(0.0, f64::max),
        2.0
    );
    let two = plan(Some(2.0));
    assert_eq!(transfer_count(&two), 1);
    assert_cost(&two, 24.0, &sc);
    let one = plan(Some(1.0));
    assert!(handover_waits(&sc, &one).iter().all(|w| w.2 <= 1.0 + 1e-9));
    assert_eq!(transfer_count(&one), 0);
    assert_cost(&one, 26.0, &sc);
}

/// The counters two runs that differ only in how many robots they ask for insertion bids
/// must share: the rounds and what was applied, and the transfer bid parts computed.
fn same_bids(s: &baton::auction::AuctionStats) -> ([u64; 5], u64) {
    (rounds_and_moves(s), s.transfer_parts)
}

/// The paper's grid, one request at a time in release order, with the transfer rounds asking
/// the robots the plan index finds near each item or every robot of the fleet (and the
/// insertion bids asked cheapest floor first or from every robot): the same plans and the same
/// transfer bids computed. The paper's budget
/// of 5 blocks on a 30 × 30 grid leaves most robots out of most items' queries, so the index
/// is exercised, unlike on the property tests' small maps.
#[test]
fn the_plan_index_changes_no_bid_on_the_paper_grid() {
    use baton_sim::generate::{paper_grid, GridSpec};
    for seed in 1..=2 {
        let sc = paper_grid(&GridSpec::paper(90, 30), seed);
        let mut order: Vec<usize> = (0..sc.items.len()).collect();
        order.sort_by(|&a, &b| sc.items[a].release.0.total_cmp(&sc.items[b].release.0));
        let run = |scan_all: bool, opts: AuctionOptions| {
            let mut auction = Auction::new(opts);
            auction.scan_all_pairs = scan_all;
            let mut sched = Schedule::empty(&sc);
            baton::stn::refresh_all(&sc, &mut sched, auction.stn()).unwrap();
            for &m in &order {
                auction.run(&sc, &mut sched, &mut vec![m]);
            }
            assert_valid(&sc, &sched);
            (sched, auction.stats)
        };
        let all = AuctionOptions::default();
        let ((indexed, with), (scanned, without)) = (run(false, all), run(true, all));
        assert_eq!(same_bids(&with), same_bids(&without), "seed {seed}");
        // The insertion bids are asked cheapest floor first with transfers too.
        assert!(
            with.cache_misses < without.cache_misses,
            "seed {seed}: {with:?} vs {without:?}"
        );
        assert_eq!(
            describe(&sc, &indexed),
            describe(&sc, &scanned),
            "seed {seed}"
        );
        assert!(
            with.transfers > 0,
            "seed {seed}: the grid should make hand-overs"
        );
        // Without transfers the insertion bids are asked nearest first: the same plans from
        // fewer bids computed.
        let ((near, asked), (every, all_asked)) =
            (run(false, no_transfers()), run(true, no_transfers()));
        assert_eq!(describe(&sc, &near), describe(&sc, &every), "seed {seed}");
        assert!(
            asked.cache_misses < all_asked.cache_misses,
            "seed {seed}: {asked:?} vs {all_asked:?}"
        );
    }
}

/// As `the_plan_index_changes_no_bid_on_the_paper_grid`, but with half the fleet changed
/// before every request, as online where every robot that moved reports just before it: each
/// even-numbered robot's Start moves to the request's release time (the robot waited there).
/// Items held by the unchanged robots keep their blocks, and their pairs with the many changed
/// robots are found through the plan index instead of the list of changed robots: the same
/// plans and transfer bids computed.
#[test]
fn the_plan_index_changes_no_bid_when_many_robots_changed() {
    use baton_sim::generate::{paper_grid, GridSpec};
    let sc = paper_grid(&GridSpec::paper(120, 60), 1);
    let mut order: Vec<usize> = (0..sc.items.len()).collect();
    order.sort_by(|&a, &b| sc.items[a].release.0.total_cmp(&sc.items[b].release.0));
    let run = |scan_all: bool| {
        let mut auction = Auction::new(AuctionOptions::default());
        auction.scan_all_pairs = scan_all;
        let mut sched = Schedule::empty(&sc);
        baton::stn::refresh_all(&sc, &mut sched, auction.stn()).unwrap();
        let mut moved = 0;
        for &m in &order {
            moved += even_robots_wait_until(&mut sched, sc.items[m].release);
            baton::stn::refresh_all(&sc, &mut sched, auction.stn()).unwrap();
            auction.run(&sc, &mut sched, &mut vec![m]);
        }
        // Not checked against the scenario: the robots' Starts are no longer its own.
        (sched, auction.stats, moved)
    };
    let ((indexed, with, moved), (scanned, without, _)) = (run(false), run(true));
    assert!(moved > 17 * order.len(), "few robots moved: {moved}");
    assert_eq!(same_bids(&with), same_bids(&without));
    assert_eq!(describe(&sc, &indexed), describe(&sc, &scanned));
    assert!(with.transfers > 0, "the grid should make hand-overs");
}

/// The bid cache online: the paper's grid simulated with every robot reporting every 2 time
/// units, so that Starts move on schedule under the cached tail parts of transfer bids, on
/// time and with random delays (robots late on their plans), cache on and off: the same
/// history, events, rounds and applied moves.
#[test]
fn the_cache_changes_no_bid_online() {
    use baton_sim::faults::{Delay, FaultSpec};
    use baton_sim::generate::{paper_grid, GridSpec};
    use baton_sim::sim::{simulate, SimConfig};
    let delays = FaultSpec {
        delay: Some(Delay {
            probability: 0.1,
            min: Time(1.0),
            max: Time(5.0),
            robots: None,
        }),
        ..FaultSpec::default()
    };
    for (seed, faults) in [(1, FaultSpec::default()), (2, delays)] {
        let sc = paper_grid(&GridSpec::paper(150, 50), seed);
        let run = |cache: bool| {
            let mut cfg = SimConfig {
                report_interval: Time(2.0),
                seed,
                faults: faults.clone(),
                ..SimConfig::default()
            };
            cfg.planner.auction.cache = cache;
            simulate(&sc, &cfg)
        };
        let (with, without) = (run(true), run(false));
        // All but the transfer parts computed, which the cache saves.
        assert_eq!(
            rounds_and_moves(&with.auction),
            rounds_and_moves(&without.auction),
            "seed {seed}"
        );
        assert!(
            with.history == without.history,
            "seed {seed}: histories differ"
        );
        assert!(with.events == without.events, "seed {seed}: events differ");
        let (on, off) = (with.auction, without.auction);
        // A stale bid that won over and over would trip the idle-round cap instead of
        // hanging the run: none did.
        assert_eq!((on.transfers_cut, off.transfers_cut), (0, 0), "seed {seed}");
        assert!(
            on.transfers > 0,
            "seed {seed}: the grid should make hand-overs"
        );
        assert!(
            on.transfer_parts < off.transfer_parts,
            "seed {seed}: {on:?} vs {off:?}"
        );
    }
}

/// The issue that asked for it: on the paper's grid (240 items, seed 3, offline) item m25 went
/// r51 → r79 → r48 with both hand-overs at node 17,17 at the same moment. The auction now
/// collapses such relays: none is left, and some were collapsed.
#[test]
fn the_paper_grids_empty_relays_are_collapsed() {
    use baton_sim::generate::{paper_grid, GridSpec};
    let sc = paper_grid(&GridSpec::paper(240, 80), 3);
    let (sched, stats) = solve(&sc, AuctionOptions::default());
    assert_valid(&sc, &sched);
    let left = baton::relay::empty_relays(&sched);
    assert!(left.is_empty(), "{left:?}");
    assert!(stats.relays_collapsed > 0, "{stats:?}");
}

/// Found by `transfer_bounds_skip_nothing_better_when_busy` (it hung CI): two empty relays
/// that share a robot, neither worth collapsing. Each failed try is undone, and the undo bumps
/// the plan versions the "tried" memo keyed on, so each relay re-armed the other and the
/// collapse loop never ended. The solve must end (a liveness guard: 60 s for what takes
/// milliseconds), with a valid plan, and every empty relay left must be one whose collapse
/// does not pay.
#[test]
fn relays_that_share_a_robot_are_not_retried_for_ever() {
    let sc = baton::format::read_scenario(include_str!("data/relay-ping-pong.json")).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let solver = sc.clone();
    std::thread::spawn(move || {
        let _ = tx.send(solve(&solver, AuctionOptions::default()).0);
    });
    let sched = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the solve did not end: the relay collapse loops");
    assert_valid(&sc, &sched);
    for relay in baton::relay::empty_relays(&sched) {
        let mut copy = sched.clone();
        let verdict = baton::relay::collapse(&sc, &mut copy, relay, &mut Stn::default());
        assert_ne!(
            verdict,
            baton::relay::Collapse::Done,
            "{relay:?} should have gone"
        );
    }
}

/// The idle-round cap ([`baton::auction::IDLE_ROUND_CAP`]) ends a run that keeps applying
/// transfers without placing an item, as a wrong bid winning over and over would. With the cap
/// at 0 (every round after a request's item is placed that still applies a hand-over trips
/// it), some runs are cut, and still every item of the paper's grid is placed and the plans
/// are valid; with the default cap no run trips it.
#[test]
fn the_idle_round_cap_ends_transfer_rounds_and_places_every_item() {
    use baton_sim::generate::{paper_grid, GridSpec};
    let sc = paper_grid(&GridSpec::paper(90, 30), 1);
    let mut order: Vec<usize> = (0..sc.items.len()).collect();
    order.sort_by(|&a, &b| sc.items[a].release.0.total_cmp(&sc.items[b].release.0));
    let run = |cap: Option<u64>| {
        let mut auction = Auction::new(AuctionOptions::default());
        auction.idle_round_cap = cap;
        let mut sched = Schedule::empty(&sc);
        baton::stn::refresh_all(&sc, &mut sched, auction.stn()).unwrap();
        for &m in &order {
            let mut pending = vec![m];
            auction.run(&sc, &mut sched, &mut pending);
            assert!(pending.is_empty());
        }
        assert_valid(&sc, &sched);
        assert!(sched.rejected.is_empty(), "soft windows reject nothing");
        auction.stats
    };
    let free = run(None);
    assert_eq!(free.transfers_cut, 0);
    assert!(free.transfers > 0, "the grid should make hand-overs");
    let cut = run(Some(0));
    assert!(cut.transfers_cut > 0, "{cut:?}");
}
