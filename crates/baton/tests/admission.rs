//! The admission limit (`PlannerConfig::max_waiting_per_robot`): a request is rejected at once
//! while the items accepted and not yet picked up number the limit per working robot; such a
//! rejection changes no plan, and the limit follows pickups, deaths and decommissioning.

mod common;

use baton::check::{check, check_with, CheckOptions, Rule};
use baton::format::plan_file;
use baton::online::{ItemState, Planner, PlannerConfig, RobotState};
use baton::schedule::ActionKind;
use baton::units::Time;
use common::{item, robot, ScenarioBuilder};

fn planner(limit: Option<usize>) -> Planner {
    planner_with(limit, 1e6)
}

fn planner_with(limit: Option<usize>, dead_timeout: f64) -> Planner {
    let b = ScenarioBuilder::grid(6, 1).soft();
    let a = b.at(0, 0);
    let sc = b.robot(robot("r1", a)).robot(robot("r2", a)).build();
    let cfg = PlannerConfig {
        max_waiting_per_robot: limit,
        dead_timeout: Time(dead_timeout),
        delay_threshold: Time(1e6),
        ..PlannerConfig::default()
    };
    Planner::new(sc, cfg, Time::ZERO)
}

/// Requests item `id` from the node at x = `from` to x = `to` (soft window).
fn ask(p: &mut Planner, id: &str, from: u32, to: u32) -> baton::online::Decision {
    let b = ScenarioBuilder::grid(6, 1);
    let now = p.now().0;
    p.request(item(id, b.at(from, 0), b.at(to, 0), now, now + 100.0))
        .expect("a valid request")
}

/// The checker passes the plan when told it was made under an admission limit; without being
/// told, it finds exactly the items `refused` rejected against the rules, and nothing else.
fn assert_valid_under_admission(p: &Planner, refused: &[&str]) {
    let file = plan_file(p.scenario(), p.schedule());
    let opts = CheckOptions {
        admission: true,
        ..CheckOptions::default()
    };
    let rep = check_with(p.scenario(), &file, opts);
    assert!(rep.is_valid(), "{rep}");
    let plain = check(p.scenario(), &file);
    let mut flagged: Vec<&str> = plain
        .violations
        .iter()
        .map(|v| {
            assert_eq!(v.rule, Rule::Accounting, "{plain}");
            v.item.as_deref().expect("names the item")
        })
        .collect();
    flagged.sort_unstable();
    assert_eq!(flagged, refused, "{plain}");
}

/// The waiting count the planner keeps, against a scan of every item's state.
fn assert_count_matches_states(p: &Planner) {
    let n = p.scenario().items.len();
    let scanned = (0..n)
        .filter(|&m| matches!(p.item_state(m), ItemState::Planned))
        .count();
    assert_eq!(p.waiting(), scanned);
}

#[test]
fn a_request_past_the_limit_is_rejected_at_once_and_changes_no_plan() {
    let mut p = planner(Some(2));
    for i in 0..4 {
        let d = ask(&mut p, &format!("m{i}"), 1 + i % 3, 5);
        assert!(d.accepted, "request {i} within the limit: {d:?}");
    }
    assert_eq!(p.waiting(), 4);
    let before = p.schedule().clone();
    let d = ask(&mut p, "m4", 2, 4);
    assert!(!d.accepted);
    let reason = d.reason.expect("a rejection says why");
    assert!(reason.contains("saturated"), "{reason}");
    assert!(
        reason.contains("4 accepted requests are waiting")
            && reason.contains("2 working robots (2 each)")
    );
    assert!(d.revised.is_empty(), "{:?}", d.revised);
    for (a, b) in p.schedule().plans.iter().zip(&before.plans) {
        assert_eq!(a.actions, b.actions);
        assert_eq!(a.version, b.version);
    }
    assert!(matches!(p.item_state(4), ItemState::Rejected(_)));
    assert_count_matches_states(&p);
    assert_valid_under_admission(&p, &["m4"]);
}

#[test]
fn without_a_limit_the_same_requests_are_all_accepted() {
    let mut p = planner(None);
    for i in 0..5 {
        assert!(ask(&mut p, &format!("m{i}"), 1 + i % 3, 5).accepted);
    }
    assert_eq!(p.waiting(), 5);
}

#[test]
fn a_pickup_makes_room_and_a_robot_taken_out_of_service_takes_its_share_away() {
    let mut p = planner(Some(1));
    // Both at x = 0; items picked up there.
    assert!(ask(&mut p, "m0", 0, 3).accepted);
    assert!(ask(&mut p, "m1", 0, 4).accepted);
    assert!(!ask(&mut p, "m2", 1, 4).accepted);
    assert_valid_under_admission(&p, &["m2"]);
    // The robot whose plan picks m0 up reports doing it.
    let (r, id) = p
        .schedule()
        .plans
        .iter()
        .enumerate()
        .find_map(|(r, plan)| {
            plan.actions
                .iter()
                .find(|a| a.item == Some(0) && a.kind == ActionKind::Retrieve)
                .map(|a| (r, a.id))
        })
        .expect("m0 is planned");
    let at = p.scenario().items[0].pickup;
    p.advance(
        Time(1.0),
        &[RobotState {
            robot: r,
            at,
            ready_at: Time(1.0),
            done: vec![id],
        }],
    );
    assert_eq!(p.item_state(0), &ItemState::Held(r));
    assert_eq!(p.waiting(), 1);
    assert_count_matches_states(&p);
    assert!(ask(&mut p, "m3", 1, 4).accepted, "a pickup made room");
    assert!(!ask(&mut p, "m4", 1, 4).accepted);
    // The other robot leaves service: one working robot, a limit of 1, and 2 waiting (its
    // items re-planned onto the robot that is left).
    let other = 1 - r;
    p.decommission(other);
    assert_eq!(p.waiting(), 2);
    assert_count_matches_states(&p);
    let d = ask(&mut p, "m5", 2, 5);
    assert!(!d.accepted);
    assert!(d.reason.unwrap().contains("1 working robot (1 each)"));
    // (Past a report, plans start from where robots are, which the scenario does not say:
    // the checker is not asked about them.)
    let in_a_plan = |m| {
        p.schedule()
            .plans
            .iter()
            .any(|plan| plan.actions.iter().any(|a| a.item == Some(m)))
    };
    assert!(!in_a_plan(5) && in_a_plan(3));
}

#[test]
fn a_dead_robot_takes_its_share_away() {
    let mut p = planner_with(Some(1), 10.0);
    assert!(ask(&mut p, "m0", 1, 3).accepted);
    // r2 keeps reporting where it is; r1 falls silent and is declared dead.
    let at = p.scenario().robots[1].start;
    let alive = |t: f64| RobotState {
        robot: 1,
        at,
        ready_at: Time(t),
        done: Vec::new(),
    };
    p.advance(Time(8.0), &[alive(8.0)]);
    p.advance(Time(15.0), &[alive(15.0)]);
    assert!(!p.is_alive(0) && p.is_alive(1));
    assert_eq!(p.waiting(), 1);
    assert_count_matches_states(&p);
    let d = ask(&mut p, "m1", 2, 4);
    assert!(!d.accepted, "1 waiting for 1 working robot: {d:?}");
    assert!(d.reason.unwrap().contains("1 working robot (1 each)"));
}
