//! The one request validator (`baton::online::validate`) under its two judges: the planner
//! answers every well-formed request (an item too large for the fleet is rejected, with the
//! reason) and the server refuses what a person got wrong, naming the field.

mod common;

use baton::online::validate::{self, Judge, RequestError};
use baton::online::{Planner, PlannerConfig};
use baton::units::Time;
use common::{item, robot, ItemExt, ScenarioBuilder};

fn line() -> baton::model::Scenario {
    let b = ScenarioBuilder::grid(4, 1).soft();
    let (a, d) = (b.at(0, 0), b.at(3, 0));
    b.robot(robot("r1", a))
        .item(item("seed", a, d, 0.0, 100.0))
        .build()
}

#[test]
fn the_planner_rejects_an_item_larger_than_every_robot_with_the_reason() {
    let sc = line();
    let (a, d) = (sc.items[0].pickup, sc.items[0].dropoff);
    let mut empty = sc.clone();
    empty.items.clear();
    let mut planner = Planner::new(empty, PlannerConfig::default(), Time::ZERO);
    let big = item("big", a, d, 0.0, 100.0).sized(3);
    assert_eq!(
        validate::request(planner.scenario(), Time::ZERO, &big, Judge::Planner),
        Ok(())
    );
    let decision = planner
        .request(big)
        .expect("a well-formed request is answered");
    assert!(!decision.accepted);
    let why = decision.reason.expect("a rejection says why");
    assert!(why.contains("exceeds the capacity"), "{why}");
}

#[test]
fn the_server_refuses_the_same_item_naming_its_size() {
    let sc = line();
    let (a, d) = (sc.items[0].pickup, sc.items[0].dropoff);
    let big = item("big", a, d, 0.0, 100.0).sized(3);
    let err = validate::request(&sc, Time::ZERO, &big, Judge::Server).unwrap_err();
    assert_eq!(
        err,
        RequestError::Size {
            size: 3,
            largest: 1
        }
    );
    assert_eq!(err.field(), "size");
}

#[test]
fn a_past_soft_window_is_planned_late_by_the_planner_and_refused_by_the_server() {
    let sc = line();
    let (a, d) = (sc.items[0].pickup, sc.items[0].dropoff);
    let late = item("late", a, d, 0.0, 5.0);
    let now = Time(10.0);
    assert_eq!(validate::request(&sc, now, &late, Judge::Planner), Ok(()));
    let err = validate::request(&sc, now, &late, Judge::Server).unwrap_err();
    assert_eq!(err.field(), "latest");
}

#[test]
fn a_size_of_zero_is_refused_by_both() {
    let sc = line();
    let (a, d) = (sc.items[0].pickup, sc.items[0].dropoff);
    let none = item("none", a, d, 0.0, 100.0).sized(0);
    for judge in [Judge::Planner, Judge::Server] {
        let err = validate::request(&sc, Time::ZERO, &none, judge).unwrap_err();
        assert_eq!(err.field(), "size");
    }
}

#[test]
fn the_planner_refuses_an_id_it_knows_from_the_scenario_or_an_earlier_request() {
    // The planner keeps the ids in a set instead of scanning every item: the same answers.
    let sc = line();
    let (a, d) = (sc.items[0].pickup, sc.items[0].dropoff);
    let mut planner = Planner::new(sc, PlannerConfig::default(), Time::ZERO);
    let again = item("seed", a, d, 0.0, 100.0);
    assert_eq!(
        planner.request(again).map(|d| d.accepted),
        Err(RequestError::DuplicateItem { id: "seed".into() })
    );
    let fresh = planner
        .request(item("m2", a, d, 0.0, 100.0))
        .expect("a new id");
    assert!(fresh.accepted);
    // The route an accepted request reports is the one in the plans.
    assert_eq!(fresh.robots, planner.route_of(fresh.item).0);
    assert_eq!(
        planner
            .request(item("m2", a, d, 0.0, 100.0))
            .map(|d| d.accepted),
        Err(RequestError::DuplicateItem { id: "m2".into() })
    );
    // A refused request is not remembered: a bad one, then the same id well-formed.
    let bad = item("m3", a, d, 50.0, 10.0);
    assert!(planner.request(bad).is_err());
    assert!(planner.request(item("m3", a, d, 0.0, 100.0)).is_ok());
}
