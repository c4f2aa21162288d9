//! Start/end framing of one robot's plan, and the `carried` retrieves right after its start.

use super::resolve::{Act, Loc, Run};
use super::{close, leq, Ctx, Rule};
use crate::format::plan::ActionKindWire;
use crate::map::NodeId;
use crate::model::ItemIdx;

/// Checks framing and carried items of one run.
pub(super) fn check_run(ctx: &mut Ctx<'_>, run: &Run<'_>) {
    let sc = ctx.sc;
    let robot = &sc.robots[run.robot];
    let Some(first) = run.acts.first() else {
        ctx.push(
            Rule::Framing,
            Some(run.id),
            None,
            None,
            format!(
                "robot {} has no actions (expected at least start and end)",
                run.id
            ),
        );
        return;
    };
    check_start(ctx, run, first);
    let last_pos = run.acts.len() - 1;
    match run.died_at {
        Some(t) => check_died(ctx, run, t),
        None => {
            let last = &run.acts[last_pos];
            if last.kind != ActionKindWire::End {
                ctx.at(
                    Rule::Framing,
                    run,
                    last,
                    "the last action must be end".into(),
                );
            } else {
                check_end(ctx, run, robot.end, robot.end_latest.map(|t| t.0));
            }
        }
    }
    for a in &run.acts {
        let misplaced = match a.kind {
            ActionKindWire::Start => a.pos != 0,
            ActionKindWire::End => a.pos != last_pos,
            _ => false,
        };
        if misplaced {
            ctx.at(
                Rule::Framing,
                run,
                a,
                "start and end may only begin and finish a plan".into(),
            );
        }
    }
    check_carried(ctx, run);
}

/// The first action must be a start at the robot's start node and availability time.
fn check_start(ctx: &mut Ctx<'_>, run: &Run<'_>, first: &Act<'_>) {
    let sc = ctx.sc;
    let robot = &sc.robots[run.robot];
    let start_name = sc.map.name(robot.start);
    if first.kind != ActionKindWire::Start {
        ctx.at(
            Rule::Framing,
            run,
            first,
            "the first action must be start".into(),
        );
    } else {
        if first.loc != Loc::Node(robot.start) && first.loc != Loc::Unknown {
            ctx.at(
                Rule::Framing,
                run,
                first,
                format!("start must be at the robot's start node {start_name}"),
            );
        }
        if first.timed && !close(first.time, robot.available_from.0) {
            ctx.at(
                Rule::Framing,
                run,
                first,
                format!(
                    "start at time {} but the robot is available from {}",
                    first.time, robot.available_from.0
                ),
            );
        }
    }
}

/// A robot that died has no end and nothing after its death.
fn check_died(ctx: &mut Ctx<'_>, run: &Run<'_>, t: f64) {
    for a in &run.acts {
        if a.kind == ActionKindWire::End {
            ctx.at(
                Rule::Framing,
                run,
                a,
                format!("a robot that died (at {t}) has no end"),
            );
        }
        if a.timed && !leq(a.time, t) {
            ctx.at(
                Rule::Framing,
                run,
                a,
                format!("happens at {} after the robot died at {t}", a.time),
            );
        }
    }
}

fn check_end(ctx: &mut Ctx<'_>, run: &Run<'_>, station: Option<NodeId>, latest: Option<f64>) {
    let end = &run.acts[run.acts.len() - 1];
    match (station, end.loc) {
        (None, Loc::Wild) | (_, Loc::Unknown) => {}
        (Some(n), Loc::Node(m)) if n == m => {}
        (Some(n), _) => {
            let name = ctx.sc.map.name(n);
            ctx.at(
                Rule::Framing,
                run,
                end,
                format!("end must be at the robot's station {name}"),
            );
        }
        (None, Loc::Node(_)) => ctx.at(
            Rule::Framing,
            run,
            end,
            "the robot has no station, so its end must be the wildcard (null)".into(),
        ),
    }
    // Histories do not enforce upper time bounds (see the module documentation).
    if let Some(latest) = latest.filter(|_| !ctx.history()) {
        if end.timed && !leq(end.time, latest) {
            ctx.at(
                Rule::Framing,
                run,
                end,
                format!(
                    "end at {} is after the robot's end_latest {latest}",
                    end.time
                ),
            );
        }
    }
}

/// Items aboard at the start: one leading `carried` retrieve each, at the start node and time.
fn check_carried(ctx: &mut Ctx<'_>, run: &Run<'_>) {
    let sc = ctx.sc;
    let robot = &sc.robots[run.robot];
    let leading_end = run
        .acts
        .iter()
        .skip(1)
        .position(|a| !(a.kind == ActionKindWire::Retrieve && a.carried))
        .map_or(run.acts.len(), |k| k + 1);
    let starts_right = run.acts[0].kind == ActionKindWire::Start;
    let mut found = Vec::new();
    for a in &run.acts {
        if !a.carried {
            continue;
        }
        if a.kind != ActionKindWire::Retrieve {
            ctx.at(
                Rule::Carried,
                run,
                a,
                "only a retrieve may be carried".into(),
            );
            continue;
        }
        if !starts_right || a.pos == 0 || a.pos >= leading_end {
            ctx.at(
                Rule::Carried,
                run,
                a,
                "a carried retrieve must come right after start (before any other action)".into(),
            );
            continue;
        }
        if let Some(m) = a.item {
            check_carried_item(ctx, run, a, m, &mut found);
        }
    }
    for &m in &robot.carrying {
        if !found.contains(&m) {
            let item = &sc.items[m].id;
            ctx.push(
                Rule::Carried,
                Some(run.id),
                Some(item),
                None,
                format!(
                    "robot {} carries item {item} at its start but has no carried retrieve of it \
                     right after start",
                    run.id
                ),
            );
        }
    }
}

/// One carried retrieve of item `m` in the right place: the robot carries `m`, it is the only
/// carried retrieve of `m`, and it happens at the start node and time.
fn check_carried_item(
    ctx: &mut Ctx<'_>,
    run: &Run<'_>,
    a: &Act<'_>,
    m: ItemIdx,
    found: &mut Vec<ItemIdx>,
) {
    let sc = ctx.sc;
    let robot = &sc.robots[run.robot];
    if !robot.carrying.contains(&m) {
        ctx.at(
            Rule::Carried,
            run,
            a,
            format!(
                "robot {} does not carry item {} at its start",
                run.id, sc.items[m].id
            ),
        );
    } else if found.contains(&m) {
        ctx.at(
            Rule::Carried,
            run,
            a,
            "item already has a carried retrieve".into(),
        );
    } else {
        found.push(m);
    }
    if a.loc != Loc::Node(robot.start) && a.loc != Loc::Unknown {
        ctx.at(
            Rule::Carried,
            run,
            a,
            format!(
                "a carried retrieve happens at the start node {}",
                sc.map.name(robot.start)
            ),
        );
    }
    if a.timed && !close(a.time, robot.available_from.0) {
        ctx.at(
            Rule::Carried,
            run,
            a,
            format!(
                "a carried retrieve happens at the start time {}",
                robot.available_from.0
            ),
        );
    }
}
