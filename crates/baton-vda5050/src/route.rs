//! A robot's plan as the stops of a VDA 5050 order: every hop of its route on the map, with the
//! `pick` and `drop` each planned action becomes, and where the robot must wait.
//!
//! | plan action | VDA 5050 node action | held (not released) while |
//! |---|---|---|
//! | `retrieve` | `pick` | the item's window has not opened (`not_before` after now) |
//! | `deliver`, `return` | `drop` | `not_before` after now |
//! | `transfer_send` | `drop` at the meeting node | the partner is not standing there (`partner_ready`) |
//! | `transfer_receive` | `pick` at the meeting node | the sender's `drop` has not finished |
//! | `start`, `end` | none (the route starts at Start's node, ends at End's station) | |
//!
//! VDA 5050 has no robot-to-robot action, so a hand-over is a `drop` by the sender and a `pick`
//! by the receiver at the meeting node. The plan's `transfer_receive` is recorded by the server
//! together with the sender's `transfer_send` (one report of either half records both), so the
//! bridge reports the send when the sender's drop has finished, and from then on keeps the
//! receiver's pick as a [`PendingPick`]: released at once, it no longer appears in the plan.

use baton::map::{Map, NodeId};
use baton_server::wire::PlanView;

/// What an AGV does at a stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handling {
    /// Take the load aboard.
    Pick,
    /// Put the load down.
    Drop,
}

impl Handling {
    /// The VDA 5050 `actionType`.
    pub fn action_type(self) -> &'static str {
        match self {
            Handling::Pick => "pick",
            Handling::Drop => "drop",
        }
    }
}

/// Why a stop's actions may not be released yet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hold {
    /// The item's window opens at this server time.
    Until(f64),
    /// A hand-over: the partner is not ready (not at the meeting node, or its drop is not
    /// finished).
    Partner,
}

/// One `pick` or `drop` of a stop, named by the plan action it performs.
#[derive(Clone, Debug, PartialEq)]
pub struct StopAction {
    /// The plan action's id (the VDA 5050 `actionId` is derived from it).
    pub plan_id: u64,
    /// `pick` or `drop`.
    pub handling: Handling,
    /// The item (the VDA 5050 `loadId`).
    pub item: String,
    /// The plan's action kind (`retrieve`, `transfer_send`, …).
    pub kind: String,
    /// Why it must wait, if it must.
    pub hold: Option<Hold>,
}

/// A node of the route, with what the robot does there (nothing for a node it passes).
#[derive(Clone, Debug, PartialEq)]
pub struct Stop {
    /// The map node.
    pub node: NodeId,
    /// The node actions, in plan order.
    pub actions: Vec<StopAction>,
}

impl Stop {
    /// Whether any action here must wait.
    pub fn held(&self) -> bool {
        self.actions.iter().any(|a| a.hold.is_some())
    }
}

/// A receiver's pick of a hand-over whose send the server has recorded: the plan no longer
/// lists it, but the load is on the floor at `node` until the receiver takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct PendingPick {
    /// The plan's `transfer_receive` action id.
    pub plan_id: u64,
    /// The item.
    pub item: String,
    /// The meeting node.
    pub node: NodeId,
}

/// The VDA 5050 handling of a plan action kind, `None` for Start and End.
pub fn handling_of(kind: &str) -> Option<Handling> {
    match kind {
        "retrieve" | "transfer_receive" => Some(Handling::Pick),
        "deliver" | "return" | "transfer_send" => Some(Handling::Drop),
        _ => None,
    }
}

/// Why a plan action must wait at server time `now`, if it must (see the module table).
pub fn hold_of(kind: &str, not_before: f64, partner_ready: bool, now: f64) -> Option<Hold> {
    match kind {
        "transfer_send" if !partner_ready => Some(Hold::Partner),
        // The receiver's pick waits for the sender's drop: the server records both halves
        // with the send, after which the pick is a [`PendingPick`].
        "transfer_receive" => Some(Hold::Partner),
        _ if not_before > now + NOT_BEFORE_SLACK => Some(Hold::Until(not_before)),
        _ => None,
    }
}

/// Server seconds by which an action's `not_before` may lie after now and still be released:
/// the time a state message and the order it answers take on the wire. A pick begun this
/// much early is within the server's clock tolerance for reports.
pub const NOT_BEFORE_SLACK: f64 = 0.5;

/// Why a route could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// An action's node is not on the map.
    #[error("action {action} is at {node:?}, which is not a node of the map")]
    UnknownNode {
        /// Plan action id.
        action: u64,
        /// Its location.
        node: String,
    },
    /// The map has no path between two consecutive places of the plan.
    #[error("no path on the map from {from} to {to}")]
    NoPath {
        /// From.
        from: String,
        /// To.
        to: String,
    },
}

/// The stops of `plan` at server time `now`: its Start's node first, then every hop of the
/// map's shortest path to each action's place, the action at the last hop. Consecutive
/// actions at one node share its stop. `pending` picks (hand-overs already recorded) come
/// first, at their meeting node, before anything of the plan.
///
/// # Errors
/// A place is not on the map, or unreachable from the one before.
pub fn stops(
    plan: &PlanView,
    map: &dyn Map,
    pending: &[PendingPick],
    now: f64,
) -> Result<Vec<Stop>, RouteError> {
    let mut out: Vec<Stop> = Vec::new();
    let node_of = |a: &baton_server::wire::PlanAction| -> Result<Option<NodeId>, RouteError> {
        match &a.location {
            None => Ok(None),
            Some(name) => map
                .node(name)
                .map(Some)
                .ok_or_else(|| RouteError::UnknownNode {
                    action: a.id,
                    node: name.clone(),
                }),
        }
    };
    let Some(start) = plan.actions.first() else {
        return Ok(out);
    };
    let Some(first) = node_of(start)? else {
        return Ok(out);
    };
    out.push(Stop {
        node: first,
        actions: Vec::new(),
    });
    for p in pending {
        go_to(&mut out, map, p.node)?;
        push_action(
            &mut out,
            StopAction {
                plan_id: p.plan_id,
                handling: Handling::Pick,
                item: p.item.clone(),
                kind: "transfer_receive".to_string(),
                hold: None,
            },
        );
    }
    for a in &plan.actions[1..] {
        let Some(node) = node_of(a)? else { continue };
        let hold = hold_of(&a.kind, a.not_before, a.partner_ready, now);
        if hold.is_some()
            && out
                .last()
                .is_some_and(|s| s.node == node && !s.actions.is_empty() && !s.held())
        {
            // What can be done here now is not held up by what must wait: a stop of its own.
            out.push(Stop {
                node,
                actions: Vec::new(),
            });
        }
        go_to(&mut out, map, node)?;
        let (Some(handling), Some(item)) = (handling_of(&a.kind), &a.item) else {
            continue;
        };
        push_action(
            &mut out,
            StopAction {
                plan_id: a.id,
                handling,
                item: item.clone(),
                kind: a.kind.clone(),
                hold,
            },
        );
    }
    Ok(merge_idle_repeats(out))
}

/// `stops` without a stop that repeats the node before it while one of the two has nothing
/// to do there (an action that turned out not to be the vehicle's, or a hold split whose held
/// part went): such a stop is a hop of length zero, which a vehicle drives as an edge to
/// itself and the bridge would have to track as a node of its own. Two stops at one node that
/// both have work stay apart (the hold split of [`stops`]).
fn merge_idle_repeats(stops: Vec<Stop>) -> Vec<Stop> {
    let mut out: Vec<Stop> = Vec::with_capacity(stops.len());
    for s in stops {
        match out.last_mut() {
            Some(prev)
                if prev.node == s.node && (prev.actions.is_empty() || s.actions.is_empty()) =>
            {
                prev.actions.extend(s.actions);
            }
            _ => out.push(s),
        }
    }
    out
}

/// Appends the hops from the last stop to `to` (none when already there).
fn go_to(out: &mut Vec<Stop>, map: &dyn Map, to: NodeId) -> Result<(), RouteError> {
    let from = out.last().map_or(to, |s| s.node);
    if from == to {
        return Ok(());
    }
    let path = map.path(from, to);
    if path.len() < 2 {
        return Err(RouteError::NoPath {
            from: map.name(from),
            to: map.name(to),
        });
    }
    out.extend(path[1..].iter().map(|&node| Stop {
        node,
        actions: Vec::new(),
    }));
    Ok(())
}

/// Adds `a` to the last stop.
fn push_action(out: &mut [Stop], a: StopAction) {
    if let Some(last) = out.last_mut() {
        last.actions.push(a);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::map::GraphMap;
    use baton_server::wire::PlanAction;

    fn corridor() -> GraphMap {
        // a — b — c — d, 10 m apart.
        let names = ["a", "b", "c", "d"];
        let nodes = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.to_string(), i as f64 * 10.0, 0.0))
            .collect();
        let edges = (0..3)
            .map(|i| baton::map::GraphEdge {
                from: i,
                to: i + 1,
                length: 10.0,
                directed: false,
            })
            .collect();
        GraphMap::new(nodes, edges)
    }

    fn action(id: u64, kind: &str, at: &str, item: Option<&str>) -> PlanAction {
        PlanAction {
            id,
            kind: kind.to_string(),
            item: item.map(str::to_string),
            partner: None,
            location: Some(at.to_string()),
            time: 0.0,
            not_before: 0.0,
            duration: 3.0,
            partner_ready: false,
        }
    }

    fn plan(actions: Vec<PlanAction>) -> PlanView {
        PlanView {
            robot: "r".into(),
            revision: 1,
            now: 0.0,
            map_revision: 0,
            active: true,
            alive: true,
            held: Vec::new(),
            paused: false,
            actions,
        }
    }

    #[test]
    fn every_hop_is_a_stop_and_actions_sit_on_their_node() {
        let map = corridor();
        let p = plan(vec![
            action(1, "start", "a", None),
            action(2, "retrieve", "c", Some("m1")),
            action(3, "deliver", "b", Some("m1")),
            action(4, "end", "b", None),
        ]);
        let s = stops(&p, &map, &[], 0.0).unwrap();
        let names: Vec<String> = s.iter().map(|s| map.name(s.node)).collect();
        assert_eq!(names, ["a", "b", "c", "b"]);
        assert_eq!(s[2].actions[0].handling, Handling::Pick);
        assert_eq!(s[3].actions[0].handling, Handling::Drop);
        assert_eq!(s[3].actions[0].item, "m1");
        assert!(s.iter().all(|s| !s.held()));
    }

    #[test]
    fn unopened_windows_and_unready_partners_hold() {
        let map = corridor();
        let mut pick = action(2, "retrieve", "b", Some("m1"));
        pick.not_before = 100.0;
        let send = action(3, "transfer_send", "c", Some("m1"));
        let p = plan(vec![action(1, "start", "a", None), pick, send]);
        let s = stops(&p, &map, &[], 10.0).unwrap();
        assert_eq!(s[1].actions[0].hold, Some(Hold::Until(100.0)));
        assert_eq!(s[2].actions[0].hold, Some(Hold::Partner));
        // At 100 the window is open.
        let s = stops(&p, &map, &[], 100.0).unwrap();
        assert_eq!(s[1].actions[0].hold, None);
    }

    #[test]
    fn a_receive_always_waits_and_a_pending_pick_comes_first() {
        let map = corridor();
        let mut recv = action(5, "transfer_receive", "c", Some("m2"));
        recv.partner_ready = true;
        let p = plan(vec![
            action(1, "start", "b", None),
            recv,
            action(6, "deliver", "d", Some("m2")),
        ]);
        let s = stops(&p, &map, &[], 0.0).unwrap();
        assert_eq!(s[1].actions[0].hold, Some(Hold::Partner));
        let pending = PendingPick {
            plan_id: 9,
            item: "m3".into(),
            node: 1,
        };
        let p2 = plan(vec![
            action(1, "start", "b", None),
            action(6, "deliver", "d", Some("m3")),
        ]);
        let s = stops(&p2, &map, &[pending], 0.0).unwrap();
        assert_eq!(map.name(s[0].node), "b");
        assert_eq!(s[0].actions[0].plan_id, 9);
        assert_eq!(s[0].actions[0].hold, None);
        assert_eq!(s.len(), 3);
    }

    #[test]
    fn what_can_be_done_at_a_node_is_not_held_by_what_waits_there() {
        let map = corridor();
        let p = plan(vec![
            action(1, "start", "a", None),
            action(2, "deliver", "b", Some("m1")),
            action(3, "transfer_receive", "b", Some("m2")),
        ]);
        let s = stops(&p, &map, &[], 0.0).unwrap();
        assert_eq!(s.len(), 3, "{s:?}");
        assert_eq!((s[1].node, s[2].node), (1, 1));
        assert!(!s[1].held() && s[2].held());
    }

    #[test]
    fn an_unknown_node_is_an_error() {
        let map = corridor();
        let p = plan(vec![
            action(1, "start", "a", None),
            action(2, "retrieve", "zz", Some("m1")),
        ]);
        assert!(matches!(
            stops(&p, &map, &[], 0.0),
            Err(RouteError::UnknownNode { action: 2, .. })
        ));
    }

    #[test]
    fn a_stop_that_repeats_its_node_with_nothing_to_do_is_merged() {
        let stop = |node, ids: &[u64]| Stop {
            node,
            actions: ids
                .iter()
                .map(|&id| StopAction {
                    plan_id: id,
                    handling: Handling::Pick,
                    item: format!("m{id}"),
                    kind: "retrieve".into(),
                    hold: None,
                })
                .collect(),
        };
        let nodes = |s: &[Stop]| -> Vec<(NodeId, Vec<u64>)> {
            s.iter()
                .map(|s| (s.node, s.actions.iter().map(|a| a.plan_id).collect()))
                .collect()
        };
        let merged = merge_idle_repeats(vec![
            stop(0, &[]),
            stop(0, &[]),
            stop(1, &[]),
            stop(1, &[3]),
            stop(1, &[4]),
            stop(1, &[]),
            stop(2, &[]),
        ]);
        assert_eq!(
            nodes(&merged),
            [(0, vec![]), (1, vec![3]), (1, vec![4]), (2, vec![])]
        );
    }
}
