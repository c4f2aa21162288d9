//! The four replanning cases of Section V, each on a small scenario with a known right answer,
//! run through the simulator so the planner only learns what robots report; every executed
//! history must pass the independent checker.

use baton::check::check_history;
use baton::format::plan::{ActionKindWire, PlanFile};
use baton::format::read_scenario;
use baton::model::Scenario;
use baton::online::{Event, PlannerConfig};
use baton::units::Time;
use baton_sim::faults::parse_faults;
use baton_sim::sim::{simulate, SimConfig, SimOutcome};
use serde_json::json;

/// A scenario on a `w × h` grid from robot and item JSON.
fn scenario(
    w: u32,
    h: u32,
    windows: &str,
    robots: serde_json::Value,
    items: serde_json::Value,
) -> Scenario {
    let v = json!({
        "format": "baton-scenario/1",
        "map": { "kind": "grid", "width": w, "height": h },
        "params": { "windows": windows, "k_late": 50, "distance_cost": 1, "transfer_cost": 4 },
        "robots": robots,
        "items": items,
    });
    read_scenario(&v.to_string()).expect("test scenario is valid")
}

fn robot(id: &str, start: &str, end: Option<&str>, speed: f64) -> serde_json::Value {
    json!({ "id": id, "start": start, "end": end, "capacity": 3, "speed": speed, "budget": 5 })
}

fn item(
    id: &str,
    pickup: &str,
    dropoff: &str,
    earliest: f64,
    latest: f64,
    release: f64,
) -> serde_json::Value {
    json!({ "id": id, "pickup": pickup, "dropoff": dropoff, "earliest": earliest, "latest": latest, "release": release })
}

fn run(sc: &Scenario, faults: &str, cfg: PlannerConfig) -> SimOutcome {
    let faults = parse_faults(faults, sc).expect("test faults are valid");
    let out = simulate(
        sc,
        &SimConfig {
            planner: cfg,
            report_interval: Time(0.5),
            seed: 7,
            faults,
            improve_per_minute: 0.0,
        },
    );
    assert!(!out.timed_out, "simulation did not finish");
    let report = check_history(sc, &out.history);
    assert!(report.is_valid(), "history invalid:\n{report}");
    out
}

/// Robot that performed an action of `kind` on `item`, with its time.
fn who(h: &PlanFile, kind: ActionKindWire, item: &str) -> Option<(String, f64)> {
    h.robots.iter().find_map(|r| {
        r.actions
            .iter()
            .find(|a| a.kind == kind && a.item.as_deref() == Some(item))
            .map(|a| (r.id.clone(), a.time))
    })
}

fn cfg() -> PlannerConfig {
    PlannerConfig {
        delay_threshold: Time(3.0),
        dead_timeout: Time(2.0),
        ..PlannerConfig::default()
    }
}

#[test]
fn new_item_mid_run_goes_to_the_nearer_robot_after_its_release() {
    let sc = scenario(
        10,
        0,
        "soft",
        json!([
            robot("r0", "0,0", Some("0,0"), 1.0),
            robot("r1", "10,0", Some("10,0"), 1.0)
        ]),
        json!([
            item("a", "1,0", "3,0", 0.0, 100.0, 0.0),
            item("b", "8,0", "6,0", 0.0, 100.0, 5.0)
        ]),
    );
    let out = run(&sc, "{}", cfg());
    let h = &out.history;
    assert_eq!(h.summary.delivered, 2);
    let (ra, _) = who(h, ActionKindWire::Deliver, "a").unwrap();
    let (rb, tb) = who(h, ActionKindWire::Retrieve, "b").unwrap();
    assert_eq!(ra, "r0");
    assert_eq!(rb, "r1", "b lies next to r1");
    assert!(
        tb >= 5.0,
        "b was picked up at {tb}, before it was requested"
    );
    // Known optimum: r0 drives 0→1→3→0 (6), r1 drives 10→8→6→10 (8).
    assert!(
        (h.summary.distance - 14.0).abs() < 1e-9,
        "distance {}",
        h.summary.distance
    );
    assert_eq!(out.latencies.len(), 2);
}

#[test]
fn cancellation_before_pickup_removes_the_item() {
    let sc = scenario(
        10,
        0,
        "soft",
        json!([robot("r0", "0,0", Some("0,0"), 1.0)]),
        json!([item("c", "9,0", "5,0", 20.0, 30.0, 0.0)]),
    );
    let faults = json!({ "cancellations": [{ "item": "c", "at": 3 }] }).to_string();
    let out = run(&sc, &faults, cfg());
    let h = &out.history;
    assert_eq!(h.cancelled, vec!["c".to_string()]);
    assert!(who(h, ActionKindWire::Retrieve, "c").is_none());
    assert_eq!(h.summary.delivered, 0);
    // The robot turned back: 3 blocks out, 3 back.
    assert!(
        (h.summary.distance - 6.0).abs() < 1e-9,
        "distance {}",
        h.summary.distance
    );
}

#[test]
fn cancellation_after_pickup_returns_the_item_to_its_pickup() {
    let sc = scenario(
        10,
        0,
        "soft",
        json!([robot("r0", "0,0", Some("0,0"), 1.0)]),
        json!([item("d", "1,0", "9,0", 0.0, 50.0, 0.0)]),
    );
    let faults = json!({ "cancellations": [{ "item": "d", "at": 4 }] }).to_string();
    let out = run(&sc, &faults, cfg());
    let h = &out.history;
    assert_eq!(h.cancelled, vec!["d".to_string()]);
    let (_, t_pick) = who(h, ActionKindWire::Retrieve, "d").unwrap();
    let ret = h.robots[0]
        .actions
        .iter()
        .find(|a| a.kind == ActionKindWire::Return)
        .expect("a return");
    assert_eq!(ret.location.as_deref(), Some("1,0"));
    assert!(ret.time > t_pick);
    assert!(who(h, ActionKindWire::Deliver, "d").is_none());
}

#[test]
fn delayed_robot_loses_the_items_it_does_not_hold() {
    // r0 is next to both pickups but every edge it drives takes 10 extra minutes.
    let sc = scenario(
        10,
        0,
        "soft",
        json!([
            robot("r0", "0,0", Some("0,0"), 1.0),
            robot("r1", "6,0", Some("6,0"), 1.0)
        ]),
        json!([
            item("e", "1,0", "2,0", 0.0, 40.0, 0.0),
            item("f", "3,0", "4,0", 0.0, 40.0, 0.0)
        ]),
    );
    let faults = json!({ "delay": { "probability": 1.0, "min": 10, "max": 10, "robots": ["r0"] } })
        .to_string();
    let out = run(&sc, &faults, cfg());
    let delayed = out
        .events
        .iter()
        .any(|(_, e)| matches!(e, Event::Delayed { robot: 0 }));
    assert!(delayed, "the planner did not notice r0's delay");
    let h = &out.history;
    assert_eq!(h.summary.delivered, 2, "both items still delivered");
    let (rf, _) = who(h, ActionKindWire::Deliver, "f").unwrap();
    assert_eq!(
        rf, "r1",
        "the item r0 had not reached was re-auctioned to r1"
    );
}

/// Two robots whose routes cross at (5,5); an item picked on one route and dropped on the other
/// is handed over at the crossing (Fig. 2 of the paper).
fn crossing() -> Scenario {
    scenario(
        10,
        10,
        "soft",
        json!([
            robot("r0", "0,5", Some("10,5"), 1.0),
            robot("r1", "5,10", Some("5,0"), 1.0),
            robot("r2", "0,0", Some("0,0"), 1.0)
        ]),
        json!([item("x", "1,5", "5,1", 0.0, 100.0, 0.0)]),
    )
}

#[test]
fn a_transfer_at_the_crossing_is_planned_and_executed() {
    let sc = crossing();
    let out = run(&sc, "{}", cfg());
    let h = &out.history;
    assert_eq!(h.summary.transfers, 1);
    let send = h.robots[0]
        .actions
        .iter()
        .find(|a| a.kind == ActionKindWire::TransferSend)
        .unwrap();
    assert_eq!(send.location.as_deref(), Some("5,5"));
    assert_eq!(who(h, ActionKindWire::Deliver, "x").unwrap().0, "r1");
    // Both robots drive straight to their stations: 10 + 10, plus one transfer.
    assert!(
        (h.summary.cost - 24.0).abs() < 1e-9,
        "cost {}",
        h.summary.cost
    );
}

#[test]
fn dead_robot_due_to_receive_a_transfer_is_replanned_around() {
    // Fig. 5: the robot that was to receive and deliver dies before the hand-over.
    let sc = crossing();
    let faults = json!({ "deaths": [{ "robot": "r1", "at": 1 }] }).to_string();
    let out = run(&sc, &faults, cfg());
    let h = &out.history;
    assert!(out
        .events
        .iter()
        .any(|(_, e)| matches!(e, Event::Dead { robot: 1 })));
    assert_eq!(h.robots[1].died_at, Some(1.0));
    assert!(h.lost.is_empty(), "r1 held nothing");
    assert_eq!(h.summary.transfers, 0);
    assert_eq!(
        who(h, ActionKindWire::Deliver, "x").unwrap().0,
        "r0",
        "r0 delivers the item itself"
    );
}

#[test]
fn dead_robot_loses_what_it_holds_and_its_other_items_are_replanned() {
    let sc = scenario(
        10,
        0,
        "soft",
        json!([
            robot("r0", "0,0", Some("0,0"), 1.0),
            robot("r1", "10,0", Some("10,0"), 1.0)
        ]),
        json!([
            item("g", "1,0", "9,0", 0.0, 100.0, 0.0),
            item("h", "2,0", "8,0", 30.0, 100.0, 0.0)
        ]),
    );
    // r0 picks g up at t = 1 and dies at t = 1.5 holding it; h was also r0's to fetch later.
    let faults = json!({ "deaths": [{ "robot": "r0", "at": 1.5 }] }).to_string();
    let out = run(&sc, &faults, cfg());
    let h = &out.history;
    assert_eq!(h.lost, vec!["g".to_string()]);
    assert_eq!(who(h, ActionKindWire::Deliver, "h").unwrap().0, "r1");
    assert!(out
        .events
        .iter()
        .any(|(_, e)| matches!(e, Event::Lost { .. })));
}

#[test]
fn runs_replay_exactly_and_later_requests_do_not_change_the_past() {
    let base = baton_sim::generate::paper_grid(&baton_sim::generate::GridSpec::paper(30, 10), 3);
    let faults = r#"{ "delay": { "probability": 0.2, "min": 1, "max": 3 } }"#;
    let a = run(&base, faults, cfg());
    let b = run(&base, faults, cfg());
    assert_eq!(a.history, b.history, "same seed, same history");
    // Change every request released after t: the history before t must not move.
    let t = 15.0;
    let mut changed = base.clone();
    for it in changed.items.iter_mut().filter(|it| it.release.0 > t) {
        std::mem::swap(&mut it.pickup, &mut it.dropoff);
    }
    let c = run(&changed, faults, cfg());
    for (ra, rc) in a.history.robots.iter().zip(&c.history.robots) {
        let before = |r: &baton::format::plan::RobotPlan| {
            r.actions
                .iter()
                .filter(|e| e.time < t)
                .cloned()
                .collect::<Vec<_>>()
        };
        assert_eq!(before(ra), before(rc), "robot {} before {t}", ra.id);
    }
}
