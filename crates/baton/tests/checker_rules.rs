//! The independent checker, rule by rule: one valid plan (with a transfer and a carried item),
//! then one defect per rule, each of which must be reported as exactly that rule; then executed
//! histories (visits, returns, dead robots, lost and cancelled items).

use baton::check::{check, check_history, Report, Rule, Violation};
use baton::format::plan::{
    ActionEntry, ActionKindWire as K, PlanFile, RobotPlan, Summary, PLAN_FORMAT,
};
use baton::map::{GridMap, Map};
use baton::model::{Item, Params, Robot, Scenario, WindowKind};
use baton::units::{Dist, Time};
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------
// Builders
// ---------------------------------------------------------------------------------------------

/// A 10×10-block grid with unit blocks: node `"x,y"`, Manhattan distances.
fn grid() -> GridMap {
    GridMap::new(10, 10, 1.0)
}

fn node(name: &str) -> u32 {
    grid().node(name).expect("node on the test grid")
}

fn robot(id: &str, start: &str, end: Option<&str>) -> Robot {
    Robot {
        id: id.into(),
        start: node(start),
        end: end.map(node),
        capacity: 2,
        speed: 1.0,
        budget: Dist(5.0),
        available_from: Time::ZERO,
        end_latest: None,
        carrying: vec![],
        zone: None,
    }
}

fn item(id: &str, pickup: &str, dropoff: &str, earliest: f64, latest: f64) -> Item {
    Item::new(
        id,
        node(pickup),
        node(dropoff),
        Time(earliest),
        Time(latest),
    )
}

fn scenario(params: Params, robots: Vec<Robot>, items: Vec<Item>) -> Scenario {
    Scenario {
        map: Arc::new(grid()),
        transfer_points: None,
        stations: Vec::new(),
        params,
        robots,
        items,
    }
}

fn entry(kind: K, item: Option<&str>, loc: Option<&str>, time: f64) -> ActionEntry {
    ActionEntry {
        id: None,
        kind,
        item: item.map(str::to_owned),
        partner: None,
        location: loc.map(str::to_owned),
        time,
        duration: 0.0,
        carried: false,
    }
}

fn start(loc: &str, t: f64) -> ActionEntry {
    entry(K::Start, None, Some(loc), t)
}
fn end(loc: Option<&str>, t: f64) -> ActionEntry {
    entry(K::End, None, loc, t)
}
fn retrieve(m: &str, loc: &str, t: f64) -> ActionEntry {
    entry(K::Retrieve, Some(m), Some(loc), t)
}
fn carried(m: &str, loc: &str, t: f64) -> ActionEntry {
    ActionEntry {
        carried: true,
        ..retrieve(m, loc, t)
    }
}
fn deliver(m: &str, loc: &str, t: f64) -> ActionEntry {
    entry(K::Deliver, Some(m), Some(loc), t)
}
fn send(m: &str, to: &str, loc: &str, t: f64) -> ActionEntry {
    ActionEntry {
        partner: Some(to.into()),
        ..entry(K::TransferSend, Some(m), Some(loc), t)
    }
}
fn receive(m: &str, from: &str, loc: &str, t: f64) -> ActionEntry {
    ActionEntry {
        partner: Some(from.into()),
        ..entry(K::TransferReceive, Some(m), Some(loc), t)
    }
}
fn visit(loc: &str, t: f64) -> ActionEntry {
    entry(K::Visit, None, Some(loc), t)
}
fn give_back(m: &str, loc: &str, t: f64) -> ActionEntry {
    entry(K::Return, Some(m), Some(loc), t)
}

/// `.dur(x)` on an action entry.
trait WithDuration {
    fn dur(self, d: f64) -> Self;
}
impl WithDuration for ActionEntry {
    fn dur(self, d: f64) -> Self {
        ActionEntry {
            duration: d,
            ..self
        }
    }
}

fn plan_of(id: &str, actions: Vec<ActionEntry>) -> RobotPlan {
    RobotPlan {
        id: id.into(),
        actions,
        died_at: None,
    }
}

fn file(robots: Vec<RobotPlan>, summary: Summary) -> PlanFile {
    PlanFile {
        format: PLAN_FORMAT.into(),
        robots,
        summary,
        ..PlanFile::default()
    }
}

/// The actions of one robot, to edit in place.
fn actions<'a>(plan: &'a mut PlanFile, robot: &str) -> &'a mut Vec<ActionEntry> {
    &mut plan
        .robots
        .iter_mut()
        .find(|r| r.id == robot)
        .expect("robot has a plan")
        .actions
}

/// Rewrites the file's summary to the recomputed one, for defects that also change the totals
/// (so that only the defect under test is reported).
fn resync(sc: &Scenario, plan: &mut PlanFile) {
    plan.summary = check(sc, plan).summary;
}

/// Asserts the report is invalid and every violation is of `rule`; returns them.
fn only(report: &Report, rule: Rule) -> Vec<Violation> {
    assert!(
        !report.is_valid(),
        "expected a {rule} violation, got a valid report"
    );
    assert!(
        report.violations.iter().all(|v| v.rule == rule),
        "expected only {rule} violations, got:\n{report}"
    );
    report.violations.clone()
}

/// Asserts some violation is about `robot` (and `item`, when given), naming them in its message.
fn names(vs: &[Violation], robot: Option<&str>, item: Option<&str>) {
    let named = |want: Option<&str>, got: Option<&str>, message: &str| match want {
        None => true,
        Some(w) => got == Some(w) && message.contains(w),
    };
    let hit = vs.iter().any(|v| {
        named(robot, v.robot.as_deref(), &v.message) && named(item, v.item.as_deref(), &v.message)
    });
    assert!(
        hit,
        "no violation names robot {robot:?} and item {item:?}: {vs:#?}"
    );
}

// ---------------------------------------------------------------------------------------------
// The valid plan
// ---------------------------------------------------------------------------------------------

/// r1 (station 0,0, carrying c) picks a up at 1,0, drops c at 2,0 and hands a to r2 at 3,0;
/// r2 (no station) delivers a at 5,5 three time units late (soft window).
fn fixture_scenario() -> Scenario {
    let params = Params {
        transfer_duration: Time(0.5),
        robot_fixed_cost: 10.0,
        ..Params::default()
    };
    let mut r1 = robot("r1", "0,0", Some("0,0"));
    r1.carrying = vec![1];
    let r2 = Robot {
        capacity: 1,
        ..robot("r2", "5,0", None)
    };
    let items = vec![
        item("a", "1,0", "5,5", 0.0, 8.0),
        item("c", "9,9", "2,0", 0.0, 100.0),
    ];
    scenario(params, vec![r1, r2], items)
}

fn fixture_summary() -> Summary {
    Summary {
        // distance 15 + K_late 50 · lateness 3 + 4 per transfer + 10 per robot used
        cost: 15.0 + 150.0 + 4.0 + 20.0,
        distance: 15.0,
        lateness: 3.0,
        late_items: 1,
        transfers: 1,
        delivered: 2,
        rejected: 0,
        robots_used: 2,
    }
}

fn fixture_plan() -> PlanFile {
    let r1 = plan_of(
        "r1",
        vec![
            start("0,0", 0.0),
            carried("c", "0,0", 0.0),
            retrieve("a", "1,0", 1.0),
            deliver("c", "2,0", 2.0),
            send("a", "r2", "3,0", 3.0).dur(0.5),
            end(Some("0,0"), 8.0),
        ],
    );
    let r2 = plan_of(
        "r2",
        vec![
            start("5,0", 0.0),
            receive("a", "r1", "3,0", 3.0).dur(0.5),
            deliver("a", "5,5", 11.0),
            end(None, 12.0),
        ],
    );
    file(vec![r1, r2], fixture_summary())
}

#[test]
fn valid_plan_with_transfer_and_carried_item_passes_with_exact_summary() {
    let sc = fixture_scenario();
    let report = check(&sc, &fixture_plan());
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary, fixture_summary());
}

#[test]
fn valid_plan_is_also_a_valid_history() {
    let report = check_history(&fixture_scenario(), &fixture_plan());
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary, fixture_summary());
}

#[test]
fn rules_display_as_snake_case() {
    assert_eq!(Rule::TransferMatch.to_string(), "transfer_match");
    assert_eq!(Rule::Format.to_string(), "format");
    assert_eq!(Rule::Accounting.to_string(), "accounting");
}

// ---------------------------------------------------------------------------------------------
// One defect per rule
// ---------------------------------------------------------------------------------------------

#[test]
fn format_wrong_tag() {
    let mut plan = fixture_plan();
    plan.format = "baton-plan/0".into();
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Format);
    assert!(vs[0].message.contains("baton-plan/0"));
}

#[test]
fn format_visit_in_a_plan() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r2").insert(3, visit("5,5", 11.0));
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Format);
    names(&vs, Some("r2"), None);
    assert_eq!(vs[0].action, Some(3));
}

#[test]
fn framing_unknown_robot() {
    let mut plan = fixture_plan();
    plan.robots
        .push(plan_of("ghost", vec![start("0,0", 0.0), end(None, 0.0)]));
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Framing);
    names(&vs, Some("ghost"), None);
}

#[test]
fn framing_end_after_end_latest() {
    let mut sc = fixture_scenario();
    sc.robots[0].end_latest = Some(Time(7.0));
    let vs = only(&check(&sc, &fixture_plan()), Rule::Framing);
    names(&vs, Some("r1"), None);
    assert_eq!(vs[0].action, Some(5));
}

#[test]
fn framing_start_in_the_middle() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r2").insert(3, start("5,5", 11.0));
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Framing);
    names(&vs, Some("r2"), None);
    assert_eq!(vs[0].action, Some(3));
}

#[test]
fn carried_flag_on_a_deliver() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r1")[3].carried = true;
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Carried);
    names(&vs, Some("r1"), Some("c"));
}

#[test]
fn carried_retrieve_of_an_item_the_robot_does_not_carry() {
    let mut sc = fixture_scenario();
    sc.robots[0].carrying.clear();
    let vs = only(&check(&sc, &fixture_plan()), Rule::Carried);
    names(&vs, Some("r1"), Some("c"));
}

#[test]
fn travel_too_fast() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r1")[2].time = 0.5; // 1 block from 0,0 at speed 1 takes 1
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Travel);
    names(&vs, Some("r1"), Some("a"));
    assert_eq!(vs[0].action, Some(2));
}

#[test]
fn travel_within_tolerance_is_accepted() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r1")[2].time = 1.0 - 1e-12;
    assert!(check(&fixture_scenario(), &plan).is_valid());
}

#[test]
fn location_transfer_outside_the_transfer_points() {
    let mut sc = fixture_scenario();
    sc.transfer_points = Some(vec![node("4,0")]);
    let vs = only(&check(&sc, &fixture_plan()), Rule::Location);
    assert_eq!(vs.len(), 2, "both halves: {vs:#?}");
    names(&vs, Some("r1"), Some("a"));
    names(&vs, Some("r2"), Some("a"));
}

#[test]
fn location_unknown_node() {
    // A history may pass through nodes; this one names a node the map does not have.
    let mut plan = fixture_plan();
    actions(&mut plan, "r2").insert(3, visit("nowhere", 11.0));
    let vs = only(&check_history(&fixture_scenario(), &plan), Rule::Location);
    names(&vs, Some("r2"), None);
    assert!(vs[0].message.contains("nowhere"));
}

#[test]
fn duration_wrong_deliver_duration() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r2")[2].duration = 0.5; // the scenario's deliver duration is 0
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Duration);
    names(&vs, Some("r2"), Some("a"));
}

#[test]
fn transfer_halves_at_different_times() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r2")[1].time = 2.5; // still reachable, still in time to deliver at 11
    let vs = only(&check(&fixture_scenario(), &plan), Rule::TransferMatch);
    names(&vs, Some("r1"), Some("a"));
    assert!(vs[0].message.contains("r2"));
}

#[test]
fn station_receive_once_the_send_is_done_passes() {
    // At a station the item waits: r2 takes it half a unit after r1 has put it down.
    let mut sc = fixture_scenario();
    sc.stations = vec![node("3,0")];
    let mut plan = fixture_plan();
    actions(&mut plan, "r2")[1].time = 3.5; // send at 3 + its duration 0.5
    let report = check(&sc, &plan);
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary, fixture_summary());
}

#[test]
fn station_receive_before_the_send_is_done() {
    // Simultaneous halves are not enough at a station: the send must be done first.
    let mut sc = fixture_scenario();
    sc.stations = vec![node("3,0")];
    let vs = only(&check(&sc, &fixture_plan()), Rule::TransferMatch);
    names(&vs, Some("r1"), Some("a"));
    assert!(vs[0].message.contains("station"), "{}", vs[0].message);
}

#[test]
fn station_hand_to_hand_is_fine_in_an_executed_history() {
    // Both robots there at once: what the simulator executes at a station, valid as a history
    // (the plan above is not).
    let mut sc = fixture_scenario();
    sc.stations = vec![node("3,0")];
    let report = baton::check::check_history(&sc, &fixture_plan());
    assert_eq!(report.of_rule(Rule::TransferMatch).count(), 0, "{report}");
}

#[test]
fn station_elsewhere_keeps_halves_simultaneous() {
    // A station at another node changes nothing here.
    let mut sc = fixture_scenario();
    sc.stations = vec![node("4,0")];
    let mut plan = fixture_plan();
    actions(&mut plan, "r2")[1].time = 3.5;
    let vs = only(&check(&sc, &plan), Rule::TransferMatch);
    names(&vs, Some("r1"), Some("a"));
}

#[test]
fn transfer_send_without_its_receive() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r2").remove(1);
    let report = check(&fixture_scenario(), &plan);
    let vs: Vec<Violation> = report.of_rule(Rule::TransferMatch).cloned().collect();
    assert_eq!(vs.len(), 1, "{report}");
    names(&vs, Some("r1"), Some("a"));
    assert!(vs[0].message.contains("r2"));
    // r2 then delivers an item it never received.
    names(
        &report.of_rule(Rule::Route).cloned().collect::<Vec<_>>(),
        Some("r2"),
        Some("a"),
    );
}

/// The fixture, with a passed r1 → r2 → r1 → r2 (three transfers of the same item).
fn back_and_forth() -> (Scenario, PlanFile) {
    let sc = fixture_scenario();
    let mut plan = fixture_plan();
    {
        let r1 = actions(&mut plan, "r1");
        r1.insert(5, receive("a", "r2", "3,0", 3.5).dur(0.5));
        r1.insert(6, send("a", "r2", "3,0", 4.0).dur(0.5));
    }
    {
        let r2 = actions(&mut plan, "r2");
        r2.insert(2, send("a", "r1", "3,0", 3.5).dur(0.5));
        r2.insert(3, receive("a", "r1", "3,0", 4.0).dur(0.5));
        r2[4].time = 12.0; // leaves slack after the last hand-over
    }
    resync(&sc, &mut plan);
    (sc, plan)
}

#[test]
fn repeated_transfers_of_one_item_match_in_order() {
    let (sc, plan) = back_and_forth();
    let report = check(&sc, &plan);
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary.transfers, 3);
    assert_eq!(report.summary.lateness, 4.0);
}

#[test]
fn repeated_transfers_report_the_pair_that_disagrees() {
    let (sc, mut plan) = back_and_forth();
    actions(&mut plan, "r2")[3].time = 4.25; // the second r1 → r2 hand-over
    let report = check(&sc, &plan);
    let vs = only(&report, Rule::TransferMatch);
    assert_eq!(vs.len(), 1, "{report}");
    assert_eq!(
        (vs[0].robot.as_deref(), vs[0].action),
        (Some("r1"), Some(6))
    );
    assert!(vs[0].message.contains("4.25") && vs[0].message.contains("r2"));
}

#[test]
fn route_unknown_item() {
    let mut plan = fixture_plan();
    actions(&mut plan, "r2").insert(3, retrieve("ghost", "5,5", 11.0));
    let vs = only(&check(&fixture_scenario(), &plan), Rule::Route);
    names(&vs, Some("r2"), Some("ghost"));
}

#[test]
fn route_item_delivered_twice() {
    let sc = fixture_scenario();
    let mut plan = fixture_plan();
    actions(&mut plan, "r2").insert(3, deliver("a", "5,5", 11.0));
    resync(&sc, &mut plan);
    let vs = only(&check(&sc, &plan), Rule::Route);
    names(&vs, Some("r2"), Some("a"));
}

#[test]
fn route_send_of_an_item_the_robot_no_longer_holds() {
    // r1 hands a to r2 a second time, after it already gave it away.
    let sc = fixture_scenario();
    let mut plan = fixture_plan();
    actions(&mut plan, "r1").insert(5, send("a", "r2", "3,0", 3.5).dur(0.5));
    actions(&mut plan, "r2").insert(2, receive("a", "r1", "3,0", 3.5).dur(0.5));
    resync(&sc, &mut plan); // two transfers now
    let vs = only(&check(&sc, &plan), Rule::Route);
    names(&vs, Some("r1"), Some("a"));
    assert!(vs
        .iter()
        .any(|v| v.robot.as_deref() == Some("r1") && v.action == Some(5)));
}

#[test]
fn capacity_exceeded() {
    let mut sc = fixture_scenario();
    sc.robots[0].capacity = 1; // r1 holds c and a between times 1 and 2
    let vs = only(&check(&sc, &fixture_plan()), Rule::Capacity);
    names(&vs, Some("r1"), Some("a"));
}

#[test]
fn window_retrieve_before_earliest() {
    let mut sc = fixture_scenario();
    sc.items[0].earliest = Time(2.0); // r1 retrieves a at 1
    let vs = only(&check(&sc, &fixture_plan()), Rule::Window);
    names(&vs, Some("r1"), Some("a"));
}

#[test]
fn window_hard_deadline_missed_in_a_plan() {
    let mut sc = fixture_scenario();
    sc.items[0].windows = Some(WindowKind::Hard); // delivered at 11, latest 8
    let mut plan = fixture_plan();
    resync(&sc, &mut plan); // hard lateness is not priced in a plan
    let vs = only(&check(&sc, &plan), Rule::Window);
    names(&vs, Some("r2"), Some("a"));
}

#[test]
fn accounting_item_neither_delivered_nor_rejected() {
    let mut sc = fixture_scenario();
    sc.items.push(item("b", "7,7", "8,8", 0.0, 20.0));
    let vs = only(&check(&sc, &fixture_plan()), Rule::Accounting);
    names(&vs, None, Some("b"));
}

#[test]
fn accounting_soft_item_rejected_while_delivered() {
    let sc = fixture_scenario();
    let mut plan = fixture_plan();
    plan.rejected = vec!["a".into(), "nope".into()];
    resync(&sc, &mut plan);
    let vs = only(&check(&sc, &plan), Rule::Accounting);
    assert_eq!(vs.len(), 3, "{vs:#?}"); // unknown id, soft rejected, both delivered and rejected
    names(&vs, None, Some("a"));
    names(&vs, None, Some("nope"));
}

#[test]
fn cost_summary_differs() {
    let sc = fixture_scenario();
    let mut plan = fixture_plan();
    plan.summary.distance = 16.0;
    let report = check(&sc, &plan);
    let vs = only(&report, Rule::Cost);
    assert_eq!(vs.len(), 1);
    assert!(vs[0].message.contains("distance") && vs[0].message.contains("16"));
    assert!(vs[0].message.contains("15"));
    assert_eq!(report.summary, fixture_summary());
}

#[test]
fn cost_within_relative_tolerance_is_accepted() {
    let sc = fixture_scenario();
    let mut plan = fixture_plan();
    plan.summary.cost *= 1.0 + 1e-12;
    assert!(check(&sc, &plan).is_valid());
    plan.summary.late_items = 2; // counts compare exactly
    only(&check(&sc, &plan), Rule::Cost);
}

// ---------------------------------------------------------------------------------------------
// Executed histories
// ---------------------------------------------------------------------------------------------

/// r1 delivers a (hard window, one unit late through delays), passing 1,2; picks up b, which is
/// cancelled, and returns it. r2 picks up d, passes 6,3 and dies at 5 holding it. e is cancelled
/// before anyone touched it.
fn history_scenario() -> Scenario {
    let r1 = robot("r1", "0,0", Some("0,0"));
    let r2 = robot("r2", "5,0", None);
    let a = Item {
        windows: Some(WindowKind::Hard),
        ..item("a", "1,0", "3,2", 0.0, 4.0)
    };
    let items = vec![
        a,
        item("b", "4,2", "9,9", 0.0, 50.0),
        item("d", "6,0", "9,0", 0.0, 50.0),
        item("e", "0,5", "0,9", 0.0, 50.0),
    ];
    scenario(Params::default(), vec![r1, r2], items)
}

fn history_summary() -> Summary {
    Summary {
        cost: 16.0 + 50.0, // distance 12 + 4, K_late · 1
        distance: 16.0,
        lateness: 1.0,
        late_items: 1,
        transfers: 0,
        delivered: 1,
        rejected: 0,
        robots_used: 2,
    }
}

fn history() -> PlanFile {
    let r1 = plan_of(
        "r1",
        vec![
            start("0,0", 0.0),
            retrieve("a", "1,0", 1.0),
            visit("1,2", 3.0),
            deliver("a", "3,2", 5.0),
            retrieve("b", "4,2", 6.0),
            give_back("b", "4,2", 7.0),
            end(Some("0,0"), 13.0),
        ],
    );
    let r2 = RobotPlan {
        died_at: Some(5.0),
        ..plan_of(
            "r2",
            vec![
                start("5,0", 0.0),
                retrieve("d", "6,0", 1.0),
                visit("6,3", 4.0),
            ],
        )
    };
    PlanFile {
        lost: vec!["d".into()],
        cancelled: vec!["b".into(), "e".into()],
        ..file(vec![r1, r2], history_summary())
    }
}

#[test]
fn valid_history_with_dead_robot_lost_item_visit_and_return() {
    let report = check_history(&history_scenario(), &history());
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.summary, history_summary());
}

#[test]
fn history_dead_robot_holding_an_item_not_listed_as_lost() {
    let mut h = history();
    h.lost.clear();
    let vs = only(&check_history(&history_scenario(), &h), Rule::Accounting);
    names(&vs, Some("r2"), Some("d"));
}

#[test]
fn history_return_of_an_item_that_was_not_cancelled() {
    let mut h = history();
    h.cancelled = vec!["e".into()];
    let vs = only(&check_history(&history_scenario(), &h), Rule::Accounting);
    names(&vs, Some("r1"), Some("b"));
}

#[test]
fn history_action_after_death() {
    let mut h = history();
    actions(&mut h, "r2")[2].time = 6.0; // died at 5
    let vs = only(&check_history(&history_scenario(), &h), Rule::Framing);
    names(&vs, Some("r2"), None);
}

#[test]
fn history_dead_robot_with_an_end() {
    let mut h = history();
    actions(&mut h, "r2").push(end(None, 5.0));
    let vs = only(&check_history(&history_scenario(), &h), Rule::Framing);
    names(&vs, Some("r2"), None);
}

#[test]
fn history_held_at_end_by_a_live_robot() {
    let mut h = history();
    actions(&mut h, "r1").remove(5); // b is never returned
                                     // b is aboard r1 at its end (route); it is still cancelled, so accounting is satisfied.
    let vs = only(&check_history(&history_scenario(), &h), Rule::Route);
    names(&vs, Some("r1"), Some("b"));
}

#[test]
fn history_fields_are_format_errors_in_a_plan() {
    let report = check(&history_scenario(), &history());
    assert!(report.of_rule(Rule::Format).count() >= 5, "{report}"); // 2 visits, return, died_at, lost
    assert!(report
        .of_rule(Rule::Format)
        .any(|v| v.message.contains("died_at")));
}
