//! Undoing what a cancelled order did all the same.
//!
//! A `cancelOrder` can cross a pick or drop the vehicle is just starting. VDA 5050 lets a
//! vehicle finish an action it cannot interrupt, and the virtual AGV of `vda-5050-lib` runs a
//! pick it dispatched a moment before the cancel arrived (it marks the action `FAILED`, then
//! runs it to `FINISHED`). When the server then refuses that action's report (the re-plan gave
//! the work to another robot, or put other work first), the vehicle carries a load that
//! Baton's record says still waits at its pickup, or has put down one the record says it
//! holds; its next pick then fails ("load already picked") and the world and the record part
//! ways for good.
//!
//! The bridge does not let that stand. Once a cancel is over (the vehicle says so and nothing of
//! Baton's runs on it), it looks for **strays**: actions of the cancelled order the vehicle
//! reports `FINISHED` that the server did not record. It undoes them where they happened, which
//! is where the vehicle stands (a cancelled vehicle stops, and nothing new is sent before the
//! undo): a `drop` for a stray pick, a `pick` for a stray drop, in reverse order, as one order of
//! its own whose action ids (`u<plan id>.<order number>`) are not plan actions, so the undo is
//! never reported as work. Then the record is the truth again and the plan goes on.
//!
//! A hand-over's receiving pick is not a stray: the server records a hand-over when the
//! sender's drop finishes, and the receiver's pick is expected to follow.

use crate::messages::{ActionStatus, State};
use crate::orders::SentNode;
use crate::route::{Handling, StopAction};
use baton::map::NodeId;

/// An action of an order that was cancelled, as it was sent.
#[derive(Clone, Debug, PartialEq)]
pub struct Cancelled {
    /// Its VDA 5050 `actionId`.
    pub vda_id: String,
    /// The node it was on.
    pub node: NodeId,
    /// The plan action.
    pub action: StopAction,
}

/// The released actions of `nodes` (an order about to be cancelled), with their action ids
/// in order number `order_no`.
pub fn cancelled(nodes: &[SentNode], order_no: u64) -> Vec<Cancelled> {
    nodes
        .iter()
        .filter(|n| n.released)
        .flat_map(|n| {
            n.actions.iter().map(move |a| Cancelled {
                vda_id: crate::reports::action_id(a.plan_id, order_no),
                node: n.node,
                action: a.clone(),
            })
        })
        .collect()
}

/// The cancelled actions the vehicle reports finished and the server did not record
/// (`recorded` says which plan actions it did), in the order they were sent. Empty unless
/// the vehicle stands at their node (`at`): an action done elsewhere cannot be undone here,
/// and [`crate::reports::loads_mismatch`] reports what is left as an event.
pub fn strays<'a>(
    cancelled: &'a [Cancelled],
    st: &State,
    recorded: &dyn Fn(u64) -> bool,
    at: Option<NodeId>,
) -> Vec<&'a Cancelled> {
    let finished = |id: &str| {
        st.action_states
            .iter()
            .any(|a| a.action_id == id && a.action_status == ActionStatus::Finished)
    };
    cancelled
        .iter()
        .filter(|c| c.action.kind != "transfer_receive")
        .filter(|c| finished(&c.vda_id) && !recorded(c.action.plan_id))
        .filter(|c| Some(c.node) == at)
        .collect()
}

/// The `actionId` that undoes plan action `plan_id` in order number `order_no` (not a plan
/// action's: see [`crate::reports::plan_id`]).
pub fn undo_id(plan_id: u64, order_no: u64) -> String {
    format!("u{plan_id}.{order_no}")
}

/// Renames the actions of an order built from [`undo_nodes`] to their [`undo_id`]s.
pub fn rename_undo(order: &mut crate::messages::Order) {
    for a in order.nodes.iter_mut().flat_map(|n| n.actions.iter_mut()) {
        if let Some(rest) = a.action_id.strip_prefix('a') {
            a.action_id = format!("u{rest}");
        }
    }
}

/// The nodes of the order that undoes `strays` at `node`: the node (the vehicle stands on
/// it), then the node again with the opposite actions, last done first undone.
pub fn undo_nodes(strays: &[&Cancelled], node: NodeId) -> Vec<SentNode> {
    let actions = strays
        .iter()
        .rev()
        .map(|c| StopAction {
            handling: match c.action.handling {
                Handling::Pick => Handling::Drop,
                Handling::Drop => Handling::Pick,
            },
            kind: format!("undo {}", c.action.kind),
            hold: None,
            ..c.action.clone()
        })
        .collect();
    vec![
        SentNode {
            node,
            seq: 0,
            released: true,
            actions: Vec::new(),
            arrival: false,
        },
        SentNode {
            node,
            seq: 2,
            released: true,
            actions,
            arrival: false,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn act(id: u64, handling: Handling, kind: &str) -> StopAction {
        StopAction {
            plan_id: id,
            handling,
            item: format!("m{id}"),
            kind: kind.into(),
            hold: None,
        }
    }

    fn node(n: NodeId, released: bool, actions: Vec<StopAction>) -> SentNode {
        SentNode {
            node: n,
            seq: 2 * n,
            released,
            actions,
            arrival: false,
        }
    }

    fn state(done: &[(&str, ActionStatus)]) -> State {
        crate::test_support::state(1, "o", "n", 0, 0.0, done)
    }

    #[test]
    fn only_released_actions_are_cancelled_and_their_ids_carry_the_order_number() {
        let nodes = [
            node(1, true, vec![act(7, Handling::Pick, "retrieve")]),
            node(2, false, vec![act(8, Handling::Drop, "deliver")]),
        ];
        let c = cancelled(&nodes, 3);
        assert_eq!(c.len(), 1);
        assert_eq!((c[0].vda_id.as_str(), c[0].node), ("a7.3", 1));
    }

    #[test]
    fn a_finished_unrecorded_pick_where_the_vehicle_stands_is_a_stray() {
        let c = cancelled(
            &[node(
                1,
                true,
                vec![
                    act(7, Handling::Pick, "retrieve"),
                    act(9, Handling::Drop, "deliver"),
                ],
            )],
            3,
        );
        let st = state(&[
            ("a7.3", ActionStatus::Finished),
            ("a9.3", ActionStatus::Failed),
        ]);
        let s = strays(&c, &st, &|_| false, Some(1));
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].action.plan_id, 7);
        // Recorded by the server: not a stray. Elsewhere: nothing to undo here.
        assert!(strays(&c, &st, &|id| id == 7, Some(1)).is_empty());
        assert!(strays(&c, &st, &|_| false, Some(2)).is_empty());
        // Running or failed: not done.
        let st = state(&[("a7.3", ActionStatus::Running)]);
        assert!(strays(&c, &st, &|_| false, Some(1)).is_empty());
    }

    #[test]
    fn a_receivers_pick_is_never_a_stray() {
        let c = cancelled(
            &[node(
                1,
                true,
                vec![act(7, Handling::Pick, "transfer_receive")],
            )],
            1,
        );
        let st = state(&[("a7.1", ActionStatus::Finished)]);
        assert!(strays(&c, &st, &|_| false, Some(1)).is_empty());
    }

    #[test]
    fn the_undo_reverses_each_stray_last_first_on_the_node_the_vehicle_stands_on() {
        let c = cancelled(
            &[node(
                4,
                true,
                vec![
                    act(7, Handling::Pick, "retrieve"),
                    act(8, Handling::Drop, "deliver"),
                ],
            )],
            2,
        );
        let refs: Vec<&Cancelled> = c.iter().collect();
        let n = undo_nodes(&refs, 4);
        assert_eq!(n.len(), 2);
        assert!(n[0].actions.is_empty() && n[0].node == 4 && n[1].node == 4);
        let undo: Vec<(u64, Handling)> = n[1]
            .actions
            .iter()
            .map(|a| (a.plan_id, a.handling))
            .collect();
        assert_eq!(undo, vec![(8, Handling::Pick), (7, Handling::Drop)]);
        assert!(crate::reports::plan_id(&undo_id(7, 2)).is_none());
    }
}
