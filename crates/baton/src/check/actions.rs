//! Per-action rules of one robot's plan: locations, durations, time windows, and travel
//! feasibility between consecutive actions.

use super::resolve::{Act, Loc, Run};
use super::{close, geq, leq, Ctx, Rule};
use crate::format::plan::ActionKindWire;
use crate::model::WindowKind;
use crate::units::Time;

/// Checks every action of a run, then every consecutive pair.
pub(super) fn check_run(ctx: &mut Ctx<'_>, run: &Run<'_>) {
    for a in &run.acts {
        location(ctx, run, a);
        duration(ctx, run, a);
        window(ctx, run, a);
    }
    travel(ctx, run);
}

fn location(ctx: &mut Ctx<'_>, run: &Run<'_>, a: &Act<'_>) {
    use ActionKindWire::*;
    let sc = ctx.sc;
    let Loc::Node(here) = a.loc else { return };
    let expect = |node, what: &str| {
        (here != node).then(|| format!("must be at the item's {what} {}", sc.map.name(node)))
    };
    let problem = match (a.kind, a.item) {
        (Retrieve, Some(m)) if !a.carried => expect(sc.items[m].pickup, "pickup"),
        (Return, Some(m)) => expect(sc.items[m].pickup, "pickup"),
        (Deliver, Some(m)) => expect(sc.items[m].dropoff, "dropoff"),
        (TransferSend | TransferReceive, _) => match &sc.transfer_points {
            Some(points) if !points.contains(&here) => Some(format!(
                "{} is not one of the scenario's transfer points",
                sc.map.name(here)
            )),
            _ => None,
        },
        _ => None,
    };
    if let Some(what) = problem {
        ctx.at(Rule::Location, run, a, what);
    }
}

fn duration(ctx: &mut Ctx<'_>, run: &Run<'_>, a: &Act<'_>) {
    use ActionKindWire::*;
    if !a.dur.is_finite() {
        return;
    }
    if a.dur < 0.0 {
        ctx.at(
            Rule::Duration,
            run,
            a,
            format!("negative duration {}", a.dur),
        );
        return;
    }
    let sc = ctx.sc;
    let expected: Option<Time> = match (a.kind, a.item) {
        (Start | End, _) => Some(Time::ZERO),
        (Retrieve, Some(_)) if a.carried => Some(Time::ZERO),
        (Retrieve, Some(m)) => Some(sc.retrieve_duration(m)),
        (Deliver, Some(m)) => Some(sc.deliver_duration(m)),
        (TransferSend | TransferReceive, _) => Some(sc.params.transfer_duration),
        // Visits and returns take whatever time they took.
        _ => None,
    };
    if let Some(expected) = expected {
        if !close(a.dur, expected.0) {
            ctx.at(
                Rule::Duration,
                run,
                a,
                format!(
                    "duration {} but the scenario prescribes {}",
                    a.dur, expected.0
                ),
            );
        }
    }
}

fn window(ctx: &mut Ctx<'_>, run: &Run<'_>, a: &Act<'_>) {
    let (Some(m), true) = (a.item, a.timed) else {
        return;
    };
    if a.carried && a.kind == ActionKindWire::Retrieve {
        return; // aboard already: its pickup happened before this plan
    }
    let sc = ctx.sc;
    let item = &sc.items[m];
    // Histories do not enforce upper bounds (see the module documentation).
    let hard = sc.window_kind(m) == WindowKind::Hard && !ctx.history();
    let t = a.time;
    if !geq(t, item.earliest.0) {
        ctx.at(
            Rule::Window,
            run,
            a,
            format!(
                "at {t}, before item {}'s earliest time {}",
                item.id, item.earliest.0
            ),
        );
    }
    match a.kind {
        ActionKindWire::Retrieve => {
            if let Some(latest) = item.pickup_latest.filter(|_| hard) {
                if !leq(t, latest.0) {
                    ctx.at(
                        Rule::Window,
                        run,
                        a,
                        format!(
                            "at {t}, after item {}'s pickup_latest {}",
                            item.id, latest.0
                        ),
                    );
                }
            }
        }
        ActionKindWire::Deliver => {
            if let Some(from) = item.dropoff_earliest {
                if !geq(t, from.0) {
                    ctx.at(
                        Rule::Window,
                        run,
                        a,
                        format!(
                            "at {t}, before item {}'s dropoff_earliest {}",
                            item.id, from.0
                        ),
                    );
                }
            }
            if hard && !leq(t, item.latest.0) {
                ctx.at(
                    Rule::Window,
                    run,
                    a,
                    format!(
                        "at {t}, after item {}'s latest time {} (hard window)",
                        item.id, item.latest.0
                    ),
                );
            }
        }
        _ => {}
    }
}

/// `b.time ≥ a.time + a.duration + dist(a, b) / speed` for each consecutive pair.
fn travel(ctx: &mut Ctx<'_>, run: &Run<'_>) {
    let speed = ctx.sc.robots[run.robot].speed;
    for w in run.acts.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if !a.timed || !b.timed {
            continue;
        }
        let Some(d) = Loc::leg(ctx, run.robot, a.loc, b.loc) else {
            continue;
        };
        let drive = d.over(speed).0;
        let ready = a.time + a.dur + drive;
        if !geq(b.time, ready) {
            let why = if d.0.is_finite() {
                format!(
                    "starts at {} but the robot cannot be there before {ready} (action {} ends at \
                     {}, then {} to drive at speed {speed})",
                    b.time,
                    a.pos,
                    a.time + a.dur,
                    d.0
                )
            } else {
                format!("unreachable from the location of action {}", a.pos)
            };
            ctx.at(Rule::Travel, run, b, why);
        }
    }
}
