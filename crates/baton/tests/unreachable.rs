//! Robots the planner cannot hear through no fault of their own (`Planner::set_unreachable`):
//! while marked, neither their silence nor their lateness is judged; once reachable again they
//! are judged only on time from then on (with the slack given), and `resume` clears every mark.

mod common;

use baton::online::{Event, Planner, PlannerConfig};
use baton::units::Time;
use common::{item, robot, ScenarioBuilder};

fn cfg(dead: f64, delay: f64) -> PlannerConfig {
    PlannerConfig {
        dead_timeout: Time(dead),
        delay_threshold: Time(delay),
        ..PlannerConfig::default()
    }
}

fn died(evs: &[Event], r: usize) -> bool {
    evs.iter()
        .any(|e| matches!(e, Event::Dead { robot } if *robot == r))
}

fn delayed(evs: &[Event], r: usize) -> bool {
    evs.iter()
        .any(|e| matches!(e, Event::Delayed { robot } if *robot == r))
}

/// Two robots on a line of four nodes, no items.
fn two_robots(c: PlannerConfig) -> Planner {
    let b = ScenarioBuilder::grid(4, 1).soft();
    let a = b.at(0, 0);
    let sc = b.robot(robot("r1", a)).robot(robot("r2", a)).build();
    Planner::new(sc, c, Time::ZERO)
}

#[test]
fn an_unreachable_robot_is_not_declared_dead_and_is_judged_again_once_reachable() {
    let mut p = two_robots(cfg(10.0, 5.0));
    p.set_unreachable(0, true, Time::ZERO);
    assert!(p.is_unreachable(0) && !p.is_unreachable(1));
    // Both silent past the timeout: only the reachable one dies.
    let evs = p.advance(Time(20.0), &[]);
    assert!(!died(&evs, 0), "{evs:?}");
    assert!(died(&evs, 1), "{evs:?}");
    let evs = p.advance(Time(30.0), &[]);
    assert!(p.is_alive(0), "{evs:?}");
    // Reachable again at 30 with 2 s of slack: silent from 32 on, dead only after 42.
    p.set_unreachable(0, false, Time(2.0));
    assert!(!p.is_unreachable(0));
    let evs = p.advance(Time(41.0), &[]);
    assert!(!died(&evs, 0) && p.is_alive(0), "{evs:?}");
    let evs = p.advance(Time(43.0), &[]);
    assert!(died(&evs, 0), "{evs:?}");
}

#[test]
fn marking_a_reachable_robot_reachable_changes_nothing() {
    let mut p = two_robots(cfg(10.0, 5.0));
    p.advance(Time(8.0), &[]);
    // Not marked: saying it is reachable must not excuse its silence.
    p.set_unreachable(0, false, Time(100.0));
    let evs = p.advance(Time(11.0), &[]);
    assert!(died(&evs, 0), "{evs:?}");
}

#[test]
fn an_unreachable_robot_is_not_delayed_and_its_lateness_counts_from_when_it_is_reachable() {
    let b = ScenarioBuilder::grid(4, 1).soft();
    let (a, c) = (b.at(0, 0), b.at(2, 0));
    let d = b.at(3, 0);
    let sc = b.robot(robot("r1", a)).build();
    let mut p = Planner::new(sc, cfg(1000.0, 5.0), Time::ZERO);
    let dec = p.request(item("m", c, d, 0.0, 100.0)).unwrap();
    assert!(dec.accepted);
    // The control: a planner that can hear the robot finds it late by now.
    let mut heard = p.clone();
    assert!(delayed(&heard.advance(Time(50.0), &[]), 0));
    p.set_unreachable(0, true, Time::ZERO);
    let evs = p.advance(Time(50.0), &[]);
    assert!(!delayed(&evs, 0), "{evs:?}");
    // Reachable at 50 (no slack): 2 s later it is 2 s late, within the threshold; 10 s later
    // it is late.
    p.set_unreachable(0, false, Time::ZERO);
    let evs = p.advance(Time(52.0), &[]);
    assert!(!delayed(&evs, 0), "{evs:?}");
    let evs = p.advance(Time(60.0), &[]);
    assert!(delayed(&evs, 0), "{evs:?}");
}

#[test]
fn resume_clears_every_mark() {
    let mut p = two_robots(cfg(10.0, 5.0));
    p.set_unreachable(0, true, Time::ZERO);
    p.set_unreachable(1, true, Time::ZERO);
    p.resume(Time(5.0), Time(1.0));
    assert!(!p.is_unreachable(0) && !p.is_unreachable(1));
    // Judged from 6 on: dead after 16.
    assert!(!died(&p.advance(Time(15.0), &[]), 0));
    assert!(died(&p.advance(Time(17.0), &[]), 0));
}

#[test]
fn the_same_calls_give_the_same_planner() {
    let run = || {
        let mut p = two_robots(cfg(10.0, 5.0));
        let mut evs = Vec::new();
        p.set_unreachable(1, true, Time::ZERO);
        evs.extend(p.advance(Time(12.0), &[]));
        p.set_unreachable(1, false, Time(1.0));
        evs.extend(p.advance(Time(30.0), &[]));
        (
            evs,
            p.is_alive(0),
            p.is_alive(1),
            format!("{:?}", p.schedule()),
        )
    };
    assert_eq!(run(), run());
}
