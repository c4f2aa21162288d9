//! State becomes reports: a vehicle's `state` message read as the claims a REST robot makes
//! (`PUT /api/v1/robots/{id}/state`), which the server then checks by the same rules.
//!
//! | `state` field | report |
//! |---|---|
//! | `lastNodeId`, `driving` = false | `node`: standing there |
//! | `driving` = true | `position`: from `lastNodeId` to the order's next node, arriving after the rest of the edge (from `agvPosition`) at the robot's speed |
//! | `actionStates` `RUNNING`/`FINISHED` of a `pick` or `drop` | the plan action begun (a hand-over's `drop` only once `FINISHED`, which releases the receiver's pick) |
//! | `loads` | `held`; a mismatch with the server's record is an event |
//! | `errors` with `errorLevel` `FATAL` | the robot is out of service (declared dead) until the error clears |

use crate::messages::{ActionStatus, ErrorLevel, State};
use crate::orders::OrderBook;
use crate::route::PendingPick;
use baton::map::{Map, NodeId};
use baton_server::ops::ReportSpec;
use baton_server::wire::{PlanAction, PlanView};
use std::collections::BTreeMap;

/// The `actionId` of plan action `id` in the vehicle's order number `order_no`.
pub fn action_id(id: u64, order_no: u64) -> String {
    format!("a{id}.{order_no}")
}

/// The plan action of an `actionId` (`None`: not one of Baton's).
pub fn plan_id(action_id: &str) -> Option<u64> {
    let rest = action_id.strip_prefix('a')?;
    let (id, _order) = rest.split_once('.')?;
    id.parse().ok()
}

/// What the bridge remembers of one vehicle's reports.
#[derive(Clone, Debug, Default)]
pub struct Reported {
    /// Plan actions reported begun, with the server time first reported (a retry must give
    /// the same time).
    pub begun: BTreeMap<u64, f64>,
    /// Receivers' picks of recorded hand-overs, not finished yet.
    pub pending: Vec<PendingPick>,
    /// The last loads mismatch reported as an event (not repeated while unchanged).
    pub mismatch: Option<String>,
    /// Where and when the robot is free after the last action recorded as begun (its place,
    /// and its begin time plus its planned duration). See [`free_by`].
    pub free: Option<(NodeId, f64)>,
    /// Server time of the last report applied.
    pub last_applied: f64,
}

/// One state message read against the robot's plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// The report to apply (`None`: the position could not be placed on the map).
    pub report: Option<ReportSpec>,
    /// Hand-over drops finished in this state: (sender's `transfer_send` id, item).
    pub sends: Vec<(u64, String)>,
    /// Pending picks the vehicle has finished (their plan ids).
    pub picked: Vec<u64>,
    /// A FATAL error is active (its description).
    pub fatal: Option<String>,
    /// Where and when the robot is free after the actions begun, this state's included.
    pub free: Option<(NodeId, f64)>,
}

/// Everything [`read`] needs besides the message.
pub struct Context<'a> {
    /// The robot's id.
    pub robot: &'a str,
    /// Its plan.
    pub plan: &'a PlanView,
    /// The map.
    pub map: &'a dyn Map,
    /// What has been sent to it.
    pub book: &'a OrderBook,
    /// What has been reported of it.
    pub reported: &'a Reported,
    /// Its speed, map units per server second.
    pub speed: f64,
    /// Server time now.
    pub now: f64,
    /// Server time the state was stamped (its `timestamp`, clamped to now and to the last
    /// report): when what it shows began.
    pub stamped: f64,
}

/// Reads `st` as a report (see the module table).
pub fn read(st: &State, cx: &Context<'_>) -> Reading {
    let fatal = st
        .errors
        .iter()
        .find(|e| e.error_level == ErrorLevel::Fatal)
        .map(|e| {
            format!(
                "{}: {}",
                e.error_type,
                e.error_description.as_deref().unwrap_or("no description")
            )
        });
    let mut sends = Vec::new();
    let mut picked = Vec::new();
    let mut done: Vec<(u64, f64)> = Vec::new();
    let mut busy_until = cx.now;
    let mut free = cx.reported.free;
    for a in &st.action_states {
        let Some(id) = plan_id(&a.action_id) else {
            continue;
        };
        let begun = matches!(
            a.action_status,
            ActionStatus::Initializing | ActionStatus::Running | ActionStatus::Finished
        );
        let finished = a.action_status == ActionStatus::Finished;
        if cx.reported.pending.iter().any(|p| p.plan_id == id) {
            if finished {
                picked.push(id);
            }
            continue;
        }
        let Some(pa) = cx.plan.actions.iter().find(|p| p.id == id) else {
            continue; // begun and recorded already, or no longer planned
        };
        let report_it = match pa.kind.as_str() {
            "transfer_send" => finished,
            "transfer_receive" => false, // recorded with the send
            _ => begun,
        };
        if !report_it {
            continue;
        }
        let t = cx.reported.begun.get(&id).copied().unwrap_or(cx.stamped);
        if !finished {
            busy_until = busy_until.max(t + pa.duration);
        }
        if let Some(n) = pa.location.as_deref().and_then(|l| cx.map.node(l)) {
            free = Some((n, t + pa.duration));
        }
        if pa.kind == "transfer_send" {
            sends.push((id, pa.item.clone().unwrap_or_default()));
        }
        done.push((id, t));
    }
    // In plan order, as the server requires.
    done.sort_by_key(|(id, _)| position(cx.plan, *id));
    // Informational for the server, which keeps custody from the actions begun; a vehicle's
    // load ids are its own (see [`loads_mismatch`]).
    let held = cx.plan.held.clone();
    let report = place(st, cx).map(|(at, moving, from, ready)| ReportSpec {
        robot: cx.robot.to_string(),
        at: cx.map.name(at),
        moving,
        from: from.map(|f| cx.map.name(f)),
        ready_at: free_by(free, at, cx).max(if moving { ready } else { busy_until.max(ready) }),
        done: done.clone(),
        held,
    });
    Reading {
        report,
        sends,
        picked,
        fatal,
        free,
    }
}

/// The earliest time the robot can be at `at` and free, by the plan's own model: after its
/// last begun action (begin time plus planned duration) and the drive from there at its speed.
/// A vehicle's real pick or drop may be quicker than planned; reporting it free sooner would
/// make an executed history that the model (and the independent checker) calls impossible.
pub fn free_by(free: Option<(NodeId, f64)>, at: NodeId, cx: &Context<'_>) -> f64 {
    let Some((n, t)) = free else {
        return f64::NEG_INFINITY;
    };
    let speed = if cx.speed > 0.0 { cx.speed } else { 1.0 };
    t + cx.map.dist(n, at).0 / speed
}

fn position(plan: &PlanView, id: u64) -> usize {
    plan.actions
        .iter()
        .position(|a| a.id == id)
        .unwrap_or(usize::MAX)
}

/// Where the vehicle is: (node, driving, the node it left, when it is there and free).
fn place(st: &State, cx: &Context<'_>) -> Option<(NodeId, bool, Option<NodeId>, f64)> {
    let last = cx
        .map
        .node(&st.last_node_id)
        .or_else(|| nearest(st, cx.map))?;
    if !st.driving {
        return Some((last, false, None, cx.now));
    }
    // Driving: towards the order's node after the last one reached.
    let next = cx
        .book
        .nodes
        .iter()
        .find(|n| n.seq == st.last_node_sequence_id + 2)
        .map(|n| n.node)
        .filter(|&n| n != last);
    let Some(next) = next else {
        return Some((last, false, None, cx.now));
    };
    let (nx, ny) = cx.map.coords(next);
    let rest = match &st.agv_position {
        Some(p) => (p.x - nx).hypot(p.y - ny),
        None => cx.map.dist(last, next).0,
    };
    let speed = if cx.speed > 0.0 { cx.speed } else { 1.0 };
    Some((next, true, Some(last), cx.now + rest / speed))
}

/// Largest distance (map units) at which a vehicle that names no node of the map is taken to
/// stand at the nearest one.
pub const NEAREST_NODE_RADIUS: f64 = 1.0;

/// The map node nearest the vehicle's position, if within [`NEAREST_NODE_RADIUS`].
fn nearest(st: &State, map: &dyn Map) -> Option<NodeId> {
    let p = st.agv_position.as_ref()?;
    (0..map.len() as NodeId)
        .map(|n| {
            let (x, y) = map.coords(n);
            (n, (p.x - x).hypot(p.y - y))
        })
        .filter(|&(_, d)| d <= NEAREST_NODE_RADIUS)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(n, _)| n)
}

/// The number of loads the vehicle reports against the number of items the server believes
/// it holds (`plan`, after the report was applied), once no pick or drop is under way; pending
/// picks count as not aboard yet. `None` when they agree, or the vehicle does not report loads.
/// Counts, not ids: a vehicle names a load by what it reads off it (the virtual AGV of
/// `vda-5050-lib` by an RFID of its own), which Baton's item ids are not.
pub fn loads_mismatch(st: &State, plan: &PlanView, pending: &[PendingPick]) -> Option<String> {
    let loads = st.loads.as_ref()?;
    let busy = st.action_states.iter().any(|a| {
        matches!(
            a.action_status,
            ActionStatus::Running | ActionStatus::Initializing
        ) && a
            .action_type
            .as_deref()
            .is_some_and(|t| t == "pick" || t == "drop")
    });
    if busy {
        return None;
    }
    let expected: Vec<&str> = plan
        .held
        .iter()
        .map(String::as_str)
        .filter(|m| !pending.iter().any(|p| p.item == *m))
        .collect();
    (expected.len() != loads.len()).then(|| {
        format!(
            "the vehicle reports {} load(s); Baton's record says it holds {} ([{}])",
            loads.len(),
            expected.len(),
            expected.join(", ")
        )
    })
}

/// The receive half of the hand-over `send` of robot `sender` in `receiver`'s plan.
pub fn receive_of(receiver: &PlanView, sender: &str, item: &str) -> Option<PlanAction> {
    receiver
        .actions
        .iter()
        .find(|a| {
            a.kind == "transfer_receive"
                && a.item.as_deref() == Some(item)
                && a.partner.as_deref() == Some(sender)
        })
        .cloned()
}
