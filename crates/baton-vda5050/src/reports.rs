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

/// Where a vehicle is in its order, its state's `lastNodeId`, `lastNodeSequenceId` and
/// `driving` reconciled with its position ([`spot`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// The node it stands at, or the node it left.
    pub node: NodeId,
    /// That node's sequence id in the order (as the vehicle counts it).
    pub seq: u32,
    /// Between `node` and the order's next node (driving, or stopped on the edge).
    pub on_edge: bool,
    /// When on an edge: the next node and the distance still to drive to it.
    pub next: Option<(NodeId, f64)>,
}

/// Where the vehicle is (see [`Spot`]); `None` when it names no node of the map and stands
/// near none.
///
/// Driving: on the edge from its last node to the order's next one. Standing: at its last
/// node, unless its position says otherwise. A vehicle may stop at a node and report
/// `driving: false` before it updates `lastNodeId` to that node (the virtual AGV of
/// `vda-5050-lib` does, for one state, on every arrival), or stop on an edge (paused,
/// blocked): taking either for "standing at the last node now" claims a place it left long
/// ago, and the next state, at the node it really reached, reads as an impossible jump. So a
/// standing vehicle whose position is off its last node is at the next node when it is there
/// (its sequence id the next one's), else still on the edge to it. The order's next node is
/// the one sent, unless the state is of an order before the one sent last (a vehicle reports
/// the old order until it takes the new one, with the old order's sequence ids): then the next
/// node is the one in the vehicle's own `nodeStates`; and a sequence id that is not the last
/// node's in the order sent (the old order's, reported once under the new order's id) names
/// no next node. The report ([`read`]) and
/// the order decisions (the bridge's progress) both read the vehicle through this, so they
/// agree on where it is.
pub fn spot(st: &State, map: &dyn Map, book: &OrderBook) -> Option<Spot> {
    let last = map.node(&st.last_node_id).or_else(|| nearest(st, map))?;
    let seq = st.last_node_sequence_id;
    // The order's next node: from what was sent when the state is of the order sent last,
    // else (a state of the order before, still in flight) from the vehicle's own node states.
    let next = if book.order_id.as_deref() == Some(st.order_id.as_str()) {
        // A vehicle that has just taken a new order may still report the old order's last
        // sequence id under the new order's id: only a sequence id the order gave `last` counts.
        let ours = book.nodes.iter().any(|n| n.seq == seq && n.node == last);
        book.nodes
            .iter()
            .find(|n| ours && n.seq == seq + 2)
            .map(|n| n.node)
    } else {
        st.node_states
            .iter()
            .find(|n| n.sequence_id == seq + 2)
            .and_then(|n| map.node(&n.node_id))
    }
    .filter(|&n| n != last);
    // The distance from the vehicle's position to node `n`, when it knows its position.
    let off = |n: NodeId| {
        let p = st
            .agv_position
            .as_ref()
            .filter(|p| p.position_initialized)?;
        let (x, y) = map.coords(n);
        Some((p.x - x).hypot(p.y - y))
    };
    let near = |n: NodeId| off(n).is_none_or(|d| d <= NEAREST_NODE_RADIUS);
    let standing = |node: NodeId, seq: u32| Spot {
        node,
        seq,
        on_edge: false,
        next: None,
    };
    let Some(next) = next else {
        // No order to say where it went: at the node it stands by, if not its last.
        let here = if near(last) {
            last
        } else {
            nearest(st, map).unwrap_or(last)
        };
        return Some(standing(here, seq));
    };
    if !st.driving && near(last) {
        return Some(standing(last, seq));
    }
    if !st.driving && near(next) {
        return Some(standing(next, seq + 2));
    }
    Some(Spot {
        node: last,
        seq,
        on_edge: true,
        next: Some((next, off(next).unwrap_or_else(|| map.dist(last, next).0))),
    })
}

/// Where the vehicle is, as a report places it: (node, driving, the node it left, when it is
/// there and free). On an edge it is at the next node no sooner than the rest of the edge at
/// its speed.
fn place(st: &State, cx: &Context<'_>) -> Option<(NodeId, bool, Option<NodeId>, f64)> {
    let s = spot(st, cx.map, cx.book)?;
    let Some((next, rest)) = s.next else {
        return Some((s.node, false, None, cx.now));
    };
    let speed = if cx.speed > 0.0 { cx.speed } else { 1.0 };
    Some((next, true, Some(s.node), cx.now + rest / speed))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orders::SentNode;
    use crate::test_support::state;
    use baton::map::GraphMap;

    /// a — b — c, 10 m apart.
    fn corridor() -> GraphMap {
        crate::test_support::corridor(&["a", "b", "c"])
    }

    /// An order a → b → c, all released.
    fn book() -> OrderBook {
        OrderBook {
            order_id: Some("o".into()),
            update_id: 0,
            orders_made: 1,
            nodes: (0..3)
                .map(|n| SentNode {
                    node: n,
                    seq: 2 * n,
                    released: true,
                    actions: Vec::new(),
                    arrival: false,
                })
                .collect(),
        }
    }

    /// The report read from a state whose last node is `a` (sequence 0), at `x`, at speed 2
    /// and server time 100.
    fn report_at(x: f64, driving: bool, initialized: bool) -> ReportSpec {
        report_of(x, driving, initialized, |_| {})
    }

    /// As [`report_at`], with the state changed by `edit` first.
    fn report_of(
        x: f64,
        driving: bool,
        initialized: bool,
        edit: impl Fn(&mut State),
    ) -> ReportSpec {
        let map = corridor();
        let plan = PlanView {
            robot: "r".into(),
            revision: 1,
            now: 100.0,
            map_revision: 0,
            active: true,
            alive: true,
            paused: false,
            held: Vec::new(),
            actions: Vec::new(),
        };
        let (book, reported) = (book(), Reported::default());
        let mut st = state(1, "o", "a", 0, x, &[]);
        st.driving = driving;
        if let Some(p) = st.agv_position.as_mut() {
            p.position_initialized = initialized;
        }
        edit(&mut st);
        let cx = Context {
            robot: "r",
            plan: &plan,
            map: &map,
            book: &book,
            reported: &reported,
            speed: 2.0,
            now: 100.0,
            stamped: 100.0,
        };
        read(&st, &cx).report.expect("placed")
    }

    #[test]
    fn a_vehicle_at_its_last_node_stands_there() {
        let r = report_at(0.3, false, true);
        assert_eq!((r.at.as_str(), r.moving, r.from), ("a", false, None));
    }

    /// The virtual AGV of vda-5050-lib stops at b and says `driving: false` once before it
    /// names b its last node: it stands at b, not at a (which it left five seconds ago).
    #[test]
    fn a_vehicle_stopped_at_the_next_node_stands_there_before_it_names_it() {
        let r = report_at(10.0, false, true);
        assert_eq!((r.at.as_str(), r.moving), ("b", false));
    }

    /// Stopped half-way along a → b: still on that edge, at b no sooner than the rest of it.
    #[test]
    fn a_vehicle_stopped_on_an_edge_is_on_that_edge() {
        let r = report_at(4.0, false, true);
        assert_eq!((r.at.as_str(), r.moving), ("b", true));
        assert_eq!(r.from.as_deref(), Some("a"));
        assert!((r.ready_at - 103.0).abs() < 1e-9, "{}", r.ready_at);
    }

    #[test]
    fn a_driving_vehicle_arrives_after_the_rest_of_its_edge() {
        let r = report_at(4.0, true, true);
        assert_eq!((r.at.as_str(), r.moving), ("b", true));
        assert!((r.ready_at - 103.0).abs() < 1e-9, "{}", r.ready_at);
    }

    /// A position the vehicle has not initialized says nothing: standing at its last node,
    /// driving the whole edge.
    #[test]
    fn an_uninitialized_position_is_not_believed() {
        let r = report_at(10.0, false, false);
        assert_eq!((r.at.as_str(), r.moving), ("a", false));
        let r = report_at(4.0, true, false);
        assert_eq!((r.at.as_str(), r.moving), ("b", true));
        assert!((r.ready_at - 105.0).abs() < 1e-9, "{}", r.ready_at);
    }

    /// A state of the order before the one sent last carries that order's sequence ids: the
    /// next node is the one the vehicle lists, never the new order's node of that number.
    #[test]
    fn a_state_of_the_previous_order_is_read_with_its_own_nodes() {
        let old = |st: &mut State| st.order_id = "old".into();
        let r = report_of(4.0, true, true, old);
        assert_eq!(
            (r.at.as_str(), r.moving),
            ("a", false),
            "the new order's seq 2 is not its"
        );
        let r = report_of(4.0, true, true, |st| {
            old(st);
            st.node_states = vec![serde_json::from_value(
                serde_json::json!({"nodeId": "b", "sequenceId": 2, "released": true}),
            )
            .unwrap()];
        });
        assert_eq!(
            (r.at.as_str(), r.moving, r.from.as_deref()),
            ("b", true, Some("a"))
        );
    }

    /// The virtual AGV reports the new order's id with the old order's last sequence id for
    /// one state: that sequence id says nothing about the new order.
    #[test]
    fn a_sequence_id_the_order_did_not_give_that_node_names_no_next_node() {
        let r = report_of(14.0, true, true, |st| {
            st.last_node_id = "b".into();
            st.last_node_sequence_id = 0; // in the order, seq 0 is a, not b
        });
        assert_eq!((r.at.as_str(), r.moving), ("b", false));
    }
}
