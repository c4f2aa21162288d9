//! A car's answers to states that a real vehicle sends around a `cancelOrder`.

use super::*;
use crate::config::{FleetConfig, Vehicle};
use baton::map::GraphMap;
use baton_server::wire::{PlanAction, PlanView};

/// a — b — c — d, 10 m apart.
fn corridor() -> GraphMap {
    crate::test_support::corridor(&["a", "b", "c", "d"])
}

fn fleet() -> FleetConfig {
    FleetConfig {
        map_id: "m".into(),
        allowed_deviation: 0.5,
        vehicles: Vec::new(),
    }
}

fn car() -> Car {
    let v = Vehicle {
        robot: "r".into(),
        interface: "uagv".into(),
        manufacturer: "x".into(),
        serial: "s".into(),
        pick: Vec::new(),
        drop: Vec::new(),
    };
    Car::new(v, 0, "boot")
}

/// A plan from node `from`: its Start there, then `actions`.
fn plan_from(from: &str, revision: u64, actions: Vec<PlanAction>) -> PlanView {
    let mut start = action(1, "start", from, "");
    start.item = None;
    let mut all = vec![start];
    all.extend(actions);
    PlanView {
        robot: "r".into(),
        revision,
        now: 0.0,
        map_revision: 0,
        active: true,
        alive: true,
        held: Vec::new(),
        paused: false,
        actions: all,
    }
}

fn action(id: u64, kind: &str, at: &str, item: &str) -> PlanAction {
    PlanAction {
        id,
        kind: kind.into(),
        item: Some(item.into()),
        partner: None,
        location: Some(at.into()),
        time: 0.0,
        not_before: 0.0,
        duration: 3.0,
        partner_ready: false,
    }
}

use crate::test_support::state;

fn orders(out: &[Outgoing]) -> Vec<&crate::messages::Order> {
    out.iter()
        .filter_map(|m| match m {
            Outgoing::Order(o) => Some(o),
            Outgoing::Instant(_) => None,
        })
        .collect()
}

fn instants(out: &[Outgoing]) -> Vec<String> {
    out.iter()
        .filter_map(|m| match m {
            Outgoing::Instant(i) => Some(i.instant_actions[0].action_type.clone()),
            Outgoing::Order(_) => None,
        })
        .collect()
}

#[test]
fn a_pick_the_vehicle_ran_after_its_order_was_cancelled_is_put_back_where_it_was_picked() {
    let (map, fleet) = (corridor(), fleet());
    let mut c = car();
    let first = plan_from(
        "a",
        1,
        vec![
            action(7, "retrieve", "b", "m7"),
            action(8, "deliver", "d", "m7"),
        ],
    );
    c.state = Some(state(1, "", "a", 0, 0.0, &[]));
    let out = c.drive(&first, &map, &fleet, 0.0).unwrap();
    let o = orders(&out)[0].clone();
    assert!(
        o.nodes
            .iter()
            .any(|n| n.actions.iter().any(|a| a.action_id == "a7.1")),
        "{}",
        serde_json::to_string(&o).unwrap()
    );

    // Re-planned: the item goes to another robot. The vehicle is on its way to b.
    let mut st = state(
        2,
        &o.order_id,
        "a",
        0,
        5.0,
        &[("a7.1", ActionStatus::Waiting)],
    );
    st.driving = true;
    c.state = Some(st);
    let out = c
        .drive(&plan_from("a", 2, Vec::new()), &map, &fleet, 1.0)
        .unwrap();
    assert_eq!(instants(&out), ["cancelOrder"]);
    let cancel = c.cancel.clone().unwrap().0;

    // It arrived at b and ran the pick although the cancel said otherwise.
    c.state = Some(state(
        3,
        &o.order_id,
        "b",
        2,
        10.0,
        &[
            (&cancel, ActionStatus::Finished),
            ("a7.1", ActionStatus::Finished),
        ],
    ));
    // Nothing goes out until the vehicle has settled.
    assert!(c
        .drive(&plan_from("a", 2, Vec::new()), &map, &fleet, 2.0)
        .unwrap()
        .is_empty());
    std::thread::sleep(SETTLE + Duration::from_millis(50));
    let out = c
        .drive(&plan_from("a", 2, Vec::new()), &map, &fleet, 3.0)
        .unwrap();
    let undo = orders(&out);
    assert_eq!(undo.len(), 1, "{out:?}");
    let acts: Vec<(&str, &str, &str)> = undo[0]
        .nodes
        .iter()
        .flat_map(|n| {
            n.actions.iter().map(move |a| {
                (
                    n.node_id.as_str(),
                    a.action_type.as_str(),
                    a.action_id.as_str(),
                )
            })
        })
        .collect();
    assert_eq!(acts, [("b", "drop", "u7.2")]);
    assert!(undo[0].nodes.iter().all(|n| n.node_id == "b"));

    // Until the undo is done nothing else goes out; then the car is free again.
    let undo_id = undo[0].order_id.clone();
    c.state = Some(state(
        4,
        &undo_id,
        "b",
        2,
        10.0,
        &[("u7.2", ActionStatus::Running)],
    ));
    let next = plan_from(
        "a",
        3,
        vec![
            action(9, "retrieve", "c", "m9"),
            action(10, "deliver", "d", "m9"),
        ],
    );
    assert!(c.drive(&next, &map, &fleet, 4.0).unwrap().is_empty());
    c.state = Some(state(
        5,
        &undo_id,
        "b",
        2,
        10.0,
        &[("u7.2", ActionStatus::Finished)],
    ));
    let out = c.drive(&next, &map, &fleet, 5.0).unwrap();
    let o = orders(&out);
    assert_eq!(o.len(), 1, "{out:?}");
    assert_ne!(o[0].order_id, undo_id);
    assert_eq!(o[0].nodes[0].node_id, "b");
}

#[test]
fn a_cancel_waits_for_actions_about_to_start_and_is_not_needed_once_they_are_done() {
    let (map, fleet) = (corridor(), fleet());
    let mut c = car();
    let first = plan_from(
        "b",
        1,
        vec![
            action(7, "retrieve", "a", "m7"),
            action(8, "deliver", "d", "m7"),
        ],
    );
    c.state = Some(state(1, "", "b", 0, 10.0, &[]));
    let out = c.drive(&first, &map, &fleet, 0.0).unwrap();
    let o = orders(&out)[0].clone();
    let at_a = o
        .nodes
        .iter()
        .find(|n| !n.actions.is_empty())
        .unwrap()
        .sequence_id;
    // Standing at a with the pick waiting to start: a re-plan does not cancel yet.
    c.state = Some(state(
        2,
        &o.order_id,
        "a",
        at_a,
        0.0,
        &[("a7.1", ActionStatus::Waiting)],
    ));
    assert!(c
        .drive(&plan_from("b", 2, Vec::new()), &map, &fleet, 1.0)
        .unwrap()
        .is_empty());
    assert!(c.cancel.is_none());
    // Begun (and recorded by the server): the cancel waits for it.
    c.state = Some(state(
        3,
        &o.order_id,
        "a",
        at_a,
        0.0,
        &[("a7.1", ActionStatus::Running)],
    ));
    c.reported.begun.insert(7, 1.0);
    assert!(c
        .drive(&plan_from("b", 2, Vec::new()), &map, &fleet, 2.0)
        .unwrap()
        .is_empty());
    c.state = Some(state(
        4,
        &o.order_id,
        "a",
        at_a,
        0.0,
        &[("a7.1", ActionStatus::Finished)],
    ));
    // Done there, the old base is used up: the re-plan needs no cancel at all.
    let out = c
        .drive(&plan_from("b", 2, Vec::new()), &map, &fleet, 3.0)
        .unwrap();
    assert!(instants(&out).is_empty(), "{out:?}");
    assert!(c.cancel.is_none());
}

/// The virtual AGV of vda-5050-lib stops at b and reports `driving: false` once with its last
/// node still a. The server places it at b (its position), so its plan starts at b; the car
/// must read the vehicle the same way and keep the order (it cancelled it before, every time).
#[test]
fn a_vehicle_that_stopped_at_the_next_node_before_naming_it_keeps_its_order() {
    let (map, fleet) = (corridor(), fleet());
    let mut c = car();
    let work = || {
        vec![
            action(7, "retrieve", "c", "m7"),
            action(8, "deliver", "d", "m7"),
        ]
    };
    c.state = Some(state(1, "", "a", 0, 0.0, &[]));
    let out = c
        .drive(&plan_from("a", 1, work()), &map, &fleet, 0.0)
        .unwrap();
    let o = orders(&out)[0].clone();
    let mut st = state(
        2,
        &o.order_id,
        "a",
        0,
        4.0,
        &[("a7.1", ActionStatus::Waiting)],
    );
    st.driving = true;
    c.state = Some(st);
    // Driving to b: the server's plan starts at b.
    assert!(c
        .drive(&plan_from("b", 2, work()), &map, &fleet, 1.0)
        .unwrap()
        .is_empty());

    // At b (x = 10), still naming a; the server's plan starts at b now.
    c.state = Some(state(
        3,
        &o.order_id,
        "a",
        0,
        10.0,
        &[("a7.1", ActionStatus::Waiting)],
    ));
    let out = c
        .drive(&plan_from("b", 3, work()), &map, &fleet, 2.0)
        .unwrap();
    assert!(instants(&out).is_empty(), "{out:?}");
    assert!(c.cancel.is_none());
}
