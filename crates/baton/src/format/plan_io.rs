//! `baton-plan/1` files: building one from a schedule, writing it, and reading it back with every
//! structural problem reported at once. Whether a plan is *correct* for a scenario is the
//! checker's business ([`crate::check`]); this reader only checks that the file is well formed.

use super::bounds::{MAX_EXACT_INT, MAX_ITEMS, MAX_ROBOTS, PLAN_TIME_LIMIT, PLAN_TOTAL_LIMIT};
use super::decode::{check_format, idx, parse, Obj, Sink};
use super::error::{code, FormatError};
use super::plan::{ActionEntry, ActionKindWire, PlanFile, RobotPlan, Summary, PLAN_FORMAT};
use crate::model::{Scenario, WindowKind};
use crate::schedule::{ActionKind, Schedule};
use crate::tol;
use serde_json::Value;
use std::collections::HashMap;

/// Tolerance for calling a delivery late, so rounding in the time computation is not lateness
/// (absolute, [`tol::REL`] seconds).
const LATE_EPS: f64 = tol::REL;

/// Converts a planner schedule (times and costs already computed) into a plan file.
pub fn plan_file(sc: &Scenario, sched: &Schedule) -> PlanFile {
    let item_id = |m: usize| sc.items.get(m).map(|it| it.id.clone());
    let robot_id = |r: usize| sc.robots.get(r).map(|ro| ro.id.clone());
    let mut summary = Summary::default();
    let mut robots = Vec::with_capacity(sched.plans.len());
    for plan in &sched.plans {
        summary.cost += plan.cost.0;
        summary.distance += plan.dist.0;
        summary.lateness += plan.lateness.0;
        summary.robots_used += usize::from(plan.is_used());
        let mut actions = Vec::with_capacity(plan.actions.len());
        for (i, a) in plan.actions.iter().enumerate() {
            // Times are the planner's; NaN (written as null) marks a plan whose times were never
            // computed, which the reader then rejects instead of inventing a time.
            let time = plan.times.get(i).map_or(f64::NAN, |t| t.0);
            match a.kind {
                ActionKind::TransferSend => summary.transfers += 1,
                ActionKind::Deliver => {
                    summary.delivered += 1;
                    let late = a.item.and_then(|m| sc.items.get(m)).is_some_and(|it| {
                        let soft = it.windows.unwrap_or(sc.params.windows) == WindowKind::Soft;
                        soft && time > it.latest.0 + LATE_EPS
                    });
                    summary.late_items += usize::from(late);
                }
                _ => {}
            }
            actions.push(ActionEntry {
                id: Some(a.id),
                kind: kind_wire(a.kind),
                item: a.item.and_then(item_id),
                partner: a.partner.and_then(robot_id),
                location: a.loc.map(|n| sc.map.name(n)),
                time,
                duration: a.dur.0,
                carried: a.carried,
            });
        }
        robots.push(RobotPlan {
            id: robot_id(plan.robot).unwrap_or_default(),
            actions,
            died_at: None,
        });
    }
    summary.rejected = sched.rejected.len();
    PlanFile {
        format: PLAN_FORMAT.to_string(),
        robots,
        rejected: sched
            .rejected
            .iter()
            .filter_map(|r| item_id(r.item))
            .collect(),
        lost: Vec::new(),
        cancelled: Vec::new(),
        summary,
    }
}

fn kind_wire(k: ActionKind) -> ActionKindWire {
    match k {
        ActionKind::Start => ActionKindWire::Start,
        ActionKind::Retrieve => ActionKindWire::Retrieve,
        ActionKind::Deliver => ActionKindWire::Deliver,
        ActionKind::TransferSend => ActionKindWire::TransferSend,
        ActionKind::TransferReceive => ActionKindWire::TransferReceive,
        ActionKind::End => ActionKindWire::End,
        ActionKind::Return => ActionKindWire::Return,
    }
}

/// Writes a plan file as pretty-printed JSON.
pub fn write_plan(p: &PlanFile) -> String {
    // Plain structs with string keys: serializing cannot fail.
    serde_json::to_string_pretty(p).unwrap_or_default()
}

/// Reads a `baton-plan/1` file (a plan or an executed history).
///
/// # Errors
/// Every structural problem at once: syntax, `format`, missing or mistyped fields, actions
/// without the item, partner or location their kind needs, duplicate robot ids.
pub fn read_plan(json: &str) -> Result<PlanFile, FormatError> {
    let mut sink = Sink::default();
    let got = read(json, &mut sink);
    sink.finish(got, "plan")
}

fn read(json: &str, sink: &mut Sink) -> Option<PlanFile> {
    let value = parse(json, sink)?;
    let root = Obj::new(&value, String::new(), "a plan", sink)?;
    if !check_format(&root, PLAN_FORMAT, sink) {
        return None;
    }
    let robots = root
        .objects("robots", true, "a robot plan", sink)
        .filter(|l| root.count("robots", l.len(), MAX_ROBOTS, "robots", sink));
    let mut seen: HashMap<&str, usize> = HashMap::new();
    let mut out = Vec::new();
    for (i, o) in robots.iter().flatten().enumerate() {
        let Some(o) = o else { continue };
        let id = o.id("id", true, sink);
        if let Some(id) = id {
            if let Some(first) = seen.get(id) {
                let reason = format!("robot id \"{id}\" already has a plan at robots[{first}]");
                sink.push(
                    code::DUPLICATE_ID,
                    &o.at("id"),
                    reason,
                    "give each robot one entry",
                );
            } else {
                seen.insert(id, i);
            }
        }
        let actions = o
            .objects("actions", true, "an action", sink)
            .unwrap_or_default();
        let actions: Vec<_> = actions
            .iter()
            .map(|a| a.as_ref().and_then(|a| action(a, sink)))
            .collect();
        let died_at = o.within(
            "died_at",
            false,
            PLAN_TIME_LIMIT,
            "a plan's time bound",
            sink,
        );
        out.push(RobotPlan {
            id: id.unwrap_or_default().to_string(),
            actions: actions.into_iter().flatten().collect(),
            died_at,
        });
    }
    let rejected = ids(&root, "rejected", sink);
    let lost = ids(&root, "lost", sink);
    let cancelled = ids(&root, "cancelled", sink);
    let summary = summary(&root, sink);
    Some(PlanFile {
        format: PLAN_FORMAT.to_string(),
        robots: out,
        rejected,
        lost,
        cancelled,
        summary: summary?,
    })
}

const KINDS: &str =
    "\"start\", \"retrieve\", \"deliver\", \"transfer_send\", \"transfer_receive\", \"visit\", \"return\", \"end\"";

fn action(o: &Obj<'_>, sink: &mut Sink) -> Option<ActionEntry> {
    let id = o.whole("id", false, 0, MAX_EXACT_INT, sink);
    let kind = o.word::<ActionKindWire>("kind", true, KINDS, sink);
    let item = o.str("item", false, sink).map(str::to_string);
    let partner = o.str("partner", false, sink).map(str::to_string);
    let location = o.str("location", false, sink).map(str::to_string);
    let time = o.within("time", true, PLAN_TIME_LIMIT, "a plan's time bound", sink);
    let duration = o.non_negative("duration", false, PLAN_TIME_LIMIT, sink);
    let carried = o.bool("carried", false, sink);
    if let Some(kind) = kind {
        use ActionKindWire as K;
        let needs_item = !matches!(kind, K::Start | K::Visit | K::End);
        let needs_partner = matches!(kind, K::TransferSend | K::TransferReceive);
        // Present but mistyped fields already have a `wrong_type` error.
        let mut need = |k: &str, what: &str| {
            if o.value(k).is_none() {
                let reason = format!("a `{}` action needs `{k}`", kind_name(kind));
                sink.push(
                    code::MISSING_FIELD,
                    &o.at(k),
                    reason,
                    format!("add `{k}`: {what}"),
                );
            }
        };
        if needs_item {
            need("item", "the id of the item it moves");
        }
        if needs_partner {
            need("partner", "the id of the other robot");
        }
        if kind != K::End {
            need(
                "location",
                "the node where it happens (only an End may be null)",
            );
        }
    }
    Some(ActionEntry {
        id,
        kind: kind?,
        item,
        partner,
        location,
        time: time?,
        duration: duration.unwrap_or(0.0),
        carried: carried.unwrap_or(false),
    })
}

fn kind_name(k: ActionKindWire) -> String {
    serde_json::to_value(k)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// An optional array of item ids.
fn ids(root: &Obj<'_>, k: &str, sink: &mut Sink) -> Vec<String> {
    let base = root.at(k);
    let mut out = Vec::new();
    let list = root
        .array(k, false, sink)
        .filter(|l| root.count(k, l.len(), MAX_ITEMS, "item ids", sink))
        .unwrap_or_default();
    for (i, v) in list.iter().enumerate() {
        match v {
            Value::String(s) => out.push(s.clone()),
            other => {
                let reason = format!(
                    "an item id must be a string, found {}",
                    super::decode::type_name(other)
                );
                sink.push(
                    code::WRONG_TYPE,
                    &idx(&base, i),
                    reason,
                    "write the item id in quotes",
                );
            }
        }
    }
    out
}

fn summary(root: &Obj<'_>, sink: &mut Sink) -> Option<Summary> {
    let o = root.object("summary", true, "the summary", sink)?;
    let count = |k: &str, max: usize, sink: &mut Sink| {
        o.whole(k, true, 0, max as u64, sink).map(|n| n as usize)
    };
    let total = "a plan's total bound";
    let cost = o.within("cost", true, PLAN_TOTAL_LIMIT, total, sink);
    let distance = o.non_negative("distance", true, PLAN_TOTAL_LIMIT, sink);
    let lateness = o.non_negative("lateness", true, PLAN_TOTAL_LIMIT, sink);
    let late_items = count("late_items", MAX_ITEMS, sink);
    let transfers = count("transfers", u32::MAX as usize, sink);
    let delivered = count("delivered", MAX_ITEMS, sink);
    let rejected = count("rejected", MAX_ITEMS, sink);
    let robots_used = count("robots_used", MAX_ROBOTS, sink);
    Some(Summary {
        cost: cost?,
        distance: distance?,
        lateness: lateness?,
        late_items: late_items?,
        transfers: transfers?,
        delivered: delivered?,
        rejected: rejected?,
        robots_used: robots_used?,
    })
}
