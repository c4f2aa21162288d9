//! Plans become orders: what one robot has been sent ([`OrderBook`]) and what to send next
//! when its plan, its progress or the clock changes ([`OrderBook::decide`]).
//!
//! **Base and horizon.** The base (released nodes) runs from where the robot is to its next
//! stop with work, and never past a stop where it must wait ([`crate::route::Hold`]): a
//! hand-over partner that is not there yet, a sender's drop that has not finished, an item
//! whose window has not opened. A stop that waits is sent twice, as two nodes with the same
//! `nodeId`: its *arrival* (released, no actions: the robot drives there and stands) and its
//! *service* (in the horizon, with the actions), joined by an edge of length 0. When the wait
//! clears, an order update (`orderUpdateId` + 1) stitches at the arrival node and releases the
//! service node; once a stop's actions have begun, an update releases the way to the next stop
//! with work. So a re-plan changes the base only when it changes the way to the next stop (the
//! rest is horizon, which an update may change), and the vehicle does not stand still at the
//! end of its base: the update goes out while it works there. A node's content never changes
//! once it is sent, as VDA 5050 requires of the stitching node.
//!
//! **Re-plans.** The new plan's stops are compared with what is left of the base: if the base
//! is still the plan's beginning (same nodes, same actions still to do), only the horizon (and
//! perhaps a longer base) changes, and that is an order update; otherwise the base must change,
//! which VDA 5050 allows only by cancelling: `cancelOrder` (an instant action), then, once the
//! vehicle reports it finished, a new `orderId` from where the vehicle stands.

use crate::route::{Hold, Stop, StopAction};
use baton::map::NodeId;

/// One node of an order as sent.
#[derive(Clone, Debug, PartialEq)]
pub struct SentNode {
    /// The map node.
    pub node: NodeId,
    /// Its VDA 5050 `sequenceId` (even; edges take the odd ones between).
    pub seq: u32,
    /// In the base.
    pub released: bool,
    /// The actions sent on it (none on an arrival node).
    pub actions: Vec<StopAction>,
    /// An arrival node: the robot stands here before the same stop's service node.
    pub arrival: bool,
}

/// Where the vehicle is in the current order, from its last state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// `lastNodeSequenceId`, when the state's `orderId` is the current order's.
    pub last_seq: Option<u32>,
    /// The vehicle is driving (it has left its last node).
    pub driving: bool,
    /// The vehicle has done all of the current order it was sent (no nodes left, nothing
    /// running): new work starts a new order rather than extending a finished one.
    pub finished: bool,
}

/// What to send a robot.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Nothing new.
    Nothing,
    /// A new order (`orderId`), these nodes.
    New(Vec<SentNode>),
    /// An order update of the current order: the stitching node first.
    Update(Vec<SentNode>),
    /// The base must change: cancel the current order first.
    Cancel,
}

/// What has been sent to one robot.
#[derive(Clone, Debug, Default)]
pub struct OrderBook {
    /// The current order's id (`None`: no order, or the last was cancelled).
    pub order_id: Option<String>,
    /// Its latest `orderUpdateId`.
    pub update_id: u32,
    /// Orders made so far (the next `orderId` is derived from it).
    pub orders_made: u64,
    /// Every node sent in the current order: its base as sent over all updates, then the
    /// latest message's horizon.
    pub nodes: Vec<SentNode>,
}

impl OrderBook {
    /// The index in [`OrderBook::nodes`] of the last node the vehicle has reached, if it has
    /// reached one of this order.
    fn reached(&self, p: Progress) -> Option<usize> {
        let seq = p.last_seq?;
        self.nodes.iter().position(|n| n.seq == seq)
    }

    /// The last released node's index.
    fn base_end(&self) -> Option<usize> {
        self.nodes.iter().rposition(|n| n.released)
    }

    /// What to send, given the plan's `stops` (from [`crate::route::stops`]), the actions
    /// already begun (`done`: their ids; they have left the plan but are still on the sent
    /// nodes) and the vehicle's progress.
    pub fn decide(&self, stops: &[Stop], done: &dyn Fn(u64) -> bool, p: Progress) -> Decision {
        if self.order_id.is_none() || p.finished {
            return if needs_order(stops) {
                Decision::New(expand(stops, 0))
            } else {
                Decision::Nothing
            };
        }
        let (Some(end), Some(here)) = (self.base_end(), self.reached(p).or(Some(0))) else {
            return Decision::Cancel;
        };
        // The base still to drive: from the node reached (or, while driving away from it, the
        // next one) to the base's end. The plan starts at the robot's node (or the node it
        // drives to).
        let first = if p.driving { here + 1 } else { here };
        let rest = &self.nodes[first.min(end)..=end];
        let Some((j, service_sent)) = match_base(rest, stops, done) else {
            return Decision::Cancel;
        };
        let stitch = &self.nodes[end];
        let tail = &stops[j..];
        // Past a stop with work only once that work has begun.
        let can_extend = stitch.actions.iter().all(|a| done(a.plan_id));
        let mut next = expand_from(tail, stitch, service_sent, can_extend);
        // Nothing to change: the same horizon as sent.
        let sent_tail: Vec<&SentNode> = self.nodes[end..].iter().collect();
        if next.len() == sent_tail.len() && next.iter().zip(&sent_tail).all(|(a, b)| same(a, b)) {
            return Decision::Nothing;
        }
        next[0] = stitch.clone();
        Decision::Update(next)
    }

    /// Records a sent order or update.
    pub fn sent(&mut self, d: &Decision) {
        match d {
            Decision::New(nodes) => {
                self.orders_made += 1;
                self.order_id = Some(String::new()); // named by the caller
                self.update_id = 0;
                self.nodes = nodes.clone();
            }
            Decision::Update(nodes) => {
                self.update_id += 1;
                let end = self.base_end().unwrap_or(0);
                self.nodes.truncate(end);
                self.nodes.extend(nodes.iter().cloned());
            }
            Decision::Cancel => self.order_id = None,
            Decision::Nothing => {}
        }
    }
}

/// Whether `stops` ask the robot to go anywhere or do anything.
fn needs_order(stops: &[Stop]) -> bool {
    stops.len() > 1 || stops.iter().any(|s| !s.actions.is_empty())
}

/// Same node, sequence, release, kind and actions.
fn same(a: &SentNode, b: &SentNode) -> bool {
    a.node == b.node
        && a.seq == b.seq
        && a.released == b.released
        && a.arrival == b.arrival
        && ids(&a.actions) == ids(&b.actions)
}

fn ids(a: &[StopAction]) -> Vec<u64> {
    a.iter().map(|a| a.plan_id).collect()
}

/// Matches the base still to drive (`rest`, ending at the base's last node) against the
/// plan's first stops. Returns the index of the stop the base's last node stands for, and
/// whether that stop's actions were sent with it (a whole node or a service node) rather than
/// still to come (an arrival node); `None` when the base is not the plan's beginning.
fn match_base(
    rest: &[SentNode],
    stops: &[Stop],
    done: &dyn Fn(u64) -> bool,
) -> Option<(usize, bool)> {
    let mut j = 0;
    let mut i = 0;
    while i < rest.len() {
        let n = &rest[i];
        if !n.arrival && n.actions.is_empty() && rest.get(i + 1).is_some_and(|m| m.node == n.node) {
            // A lead node (see the bridge's `lead_from_vehicle`): the order's first node, then
            // the same node again with its position or its work. The plan has it once.
            i += 1;
            continue;
        }
        let s = stops.get(j)?;
        if n.node != s.node {
            return None;
        }
        let last = i + 1 == rest.len();
        if n.arrival {
            // Its service node follows in the base, or the base ends here; or what waited
            // here has gone from the plan, and the stop is one the robot passes.
            if last {
                return Some((j, false));
            }
            let svc = &rest[i + 1];
            if svc.node == n.node && !svc.arrival {
                if !pending_match(&svc.actions, &s.actions, done) {
                    return None;
                }
                i += 1;
            } else if !s.actions.is_empty() {
                return None;
            }
        } else if !pending_match(&n.actions, &s.actions, done) {
            return None;
        }
        if i + 1 == rest.len() {
            return Some((j, true));
        }
        i += 1;
        j += 1;
    }
    None
}

/// The actions sent on a node that are not begun yet are the plan's actions at that stop.
fn pending_match(sent: &[StopAction], planned: &[StopAction], done: &dyn Fn(u64) -> bool) -> bool {
    let left: Vec<u64> = sent
        .iter()
        .map(|a| a.plan_id)
        .filter(|&id| !done(id))
        .collect();
    left == ids(planned)
}

/// The nodes for `stops` from sequence id `seq` on: released up to the first stop with work
/// (or the first waiting stop's arrival node), the rest in the horizon.
fn expand(stops: &[Stop], seq: u32) -> Vec<SentNode> {
    let mut out = Vec::new();
    let mut released = true;
    for s in stops {
        push_stop(&mut out, s, &mut released, seq, false);
    }
    out
}

/// The update after the stitching node `stitch`, which stands for `tail[0]` (its actions sent
/// already when `service_sent`): the stitching node first, then the rest as [`expand`] would,
/// the base growing only when `can_extend` (the stitching stop's work has begun) or the
/// stitching node is a waiting stop's arrival whose wait is over.
fn expand_from(
    tail: &[Stop],
    stitch: &SentNode,
    service_sent: bool,
    can_extend: bool,
) -> Vec<SentNode> {
    let mut out = vec![stitch.clone()];
    let mut released = can_extend;
    let first = &tail[0];
    if !service_sent && !first.actions.is_empty() {
        // The stop's service node: released once nothing there waits; the base ends there.
        let go = !first.held();
        out.push(node(first, next_seq(&out, stitch.seq), go, false));
        released = false;
    }
    for s in &tail[1..] {
        push_stop(&mut out, s, &mut released, stitch.seq, true);
    }
    out
}

fn next_seq(out: &[SentNode], base: u32) -> u32 {
    out.last().map_or(base, |n| n.seq + 2)
}

/// Appends the node(s) of stop `s`: one node, or an arrival and a service node when it waits.
/// The base (`released`) ends at the first stop with work, or at a waiting stop's arrival.
/// `after` says `out` already has nodes to continue from (else sequence ids start at `seq0`).
fn push_stop(out: &mut Vec<SentNode>, s: &Stop, released: &mut bool, seq0: u32, after: bool) {
    let seq = if out.is_empty() && !after {
        seq0
    } else {
        next_seq(out, seq0)
    };
    if s.held() {
        out.push(SentNode {
            node: s.node,
            seq,
            released: *released,
            actions: Vec::new(),
            arrival: true,
        });
        *released = false;
        out.push(node(s, seq + 2, false, false));
    } else {
        // A bare node followed by the same node with work is that work's arrival node.
        if let Some(prev) = out.last_mut() {
            if prev.node == s.node && prev.actions.is_empty() && !s.actions.is_empty() {
                prev.arrival = true;
            }
        }
        out.push(node(s, seq, *released, false));
        if !s.actions.is_empty() {
            *released = false;
        }
    }
}

fn node(s: &Stop, seq: u32, released: bool, arrival: bool) -> SentNode {
    SentNode {
        node: s.node,
        seq,
        released,
        actions: if arrival {
            Vec::new()
        } else {
            s.actions.clone()
        },
        arrival,
    }
}

/// Whether a hold on these nodes' actions is of the given kind (for logs).
pub fn waits_for_partner(nodes: &[SentNode]) -> bool {
    nodes
        .iter()
        .filter(|n| !n.released)
        .flat_map(|n| &n.actions)
        .any(|a| a.hold == Some(Hold::Partner))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::Handling;

    fn stop(node: NodeId, acts: &[(u64, Option<Hold>)]) -> Stop {
        Stop {
            node,
            actions: acts
                .iter()
                .map(|&(id, hold)| StopAction {
                    plan_id: id,
                    handling: Handling::Pick,
                    item: format!("m{id}"),
                    kind: "retrieve".into(),
                    hold,
                })
                .collect(),
        }
    }

    fn nothing_done(_: u64) -> bool {
        false
    }

    fn at(seq: u32) -> Progress {
        Progress {
            last_seq: Some(seq),
            driving: false,
            finished: false,
        }
    }

    fn released(nodes: &[SentNode]) -> Vec<(NodeId, bool)> {
        nodes.iter().map(|n| (n.node, n.released)).collect()
    }

    #[test]
    fn the_base_runs_to_the_next_stop_with_work_and_grows_once_it_has_begun() {
        let mut b = OrderBook::default();
        let stops = [
            stop(0, &[]),
            stop(1, &[]),
            stop(2, &[(7, None)]),
            stop(3, &[]),
            stop(4, &[(8, None)]),
        ];
        let d = b.decide(&stops, &nothing_done, at(0));
        let Decision::New(nodes) = &d else {
            panic!("a new order");
        };
        assert_eq!(
            released(nodes),
            [(0, true), (1, true), (2, true), (3, false), (4, false)]
        );
        assert_eq!(
            nodes.iter().map(|n| n.seq).collect::<Vec<_>>(),
            [0, 2, 4, 6, 8]
        );
        b.sent(&d);
        // Reached node 2, action 7 not begun: nothing yet.
        let there = [stop(2, &[(7, None)]), stop(3, &[]), stop(4, &[(8, None)])];
        assert_eq!(b.decide(&there, &nothing_done, at(4)), Decision::Nothing);
        // Action 7 begun (it left the plan): the base grows to node 4.
        let later = [stop(2, &[]), stop(3, &[]), stop(4, &[(8, None)])];
        let d = b.decide(&later, &|id| id == 7, at(4));
        let Decision::Update(nodes) = &d else {
            panic!("an update, got {d:?}");
        };
        assert_eq!(released(nodes), [(2, true), (3, true), (4, true)]);
        assert_eq!(nodes[0].seq, 4, "stitched at node 2");
    }

    /// A new order from where a vehicle stopped between nodes leads with its last node
    /// twice (the first without a position). Before the vehicle takes the order, the plan has
    /// that node once: the same order, nothing to cancel.
    #[test]
    fn a_lead_node_matches_the_plan_that_has_it_once() {
        let mut b = OrderBook::default();
        let led = [
            stop(0, &[]),
            stop(0, &[]),
            stop(1, &[]),
            stop(2, &[(7, None)]),
        ];
        let d = b.decide(&led, &nothing_done, at(0));
        b.sent(&d);
        let plan = [stop(0, &[]), stop(1, &[]), stop(2, &[(7, None)])];
        let not_taken = Progress {
            last_seq: None,
            driving: false,
            finished: false,
        };
        assert_eq!(b.decide(&plan, &nothing_done, not_taken), Decision::Nothing);
        assert_eq!(b.decide(&plan, &nothing_done, at(2)), Decision::Nothing);
    }

    #[test]
    fn a_change_after_the_next_stop_with_work_is_an_update() {
        let mut b = OrderBook::default();
        let stops = [stop(0, &[]), stop(1, &[(7, None)]), stop(2, &[(8, None)])];
        let d = b.decide(&stops, &nothing_done, at(0));
        b.sent(&d);
        let other = [
            stop(0, &[]),
            stop(1, &[(7, None)]),
            stop(3, &[(9, None)]),
            stop(2, &[(8, None)]),
        ];
        assert!(matches!(
            b.decide(&other, &nothing_done, at(0)),
            Decision::Update(_)
        ));
    }

    #[test]
    fn a_wait_ends_the_base_at_its_arrival_and_an_update_releases_it() {
        let mut b = OrderBook::default();
        let held = [
            stop(0, &[]),
            stop(1, &[(7, Some(Hold::Partner))]),
            stop(2, &[(8, None)]),
        ];
        let d = b.decide(&held, &nothing_done, at(0));
        let Decision::New(nodes) = &d else {
            panic!("a new order")
        };
        // 0, 1 (arrival), then 1 (service, with the action), 2 in the horizon.
        assert_eq!(
            released(nodes),
            [(0, true), (1, true), (1, false), (2, false)]
        );
        assert!(nodes[1].arrival && nodes[1].actions.is_empty());
        assert_eq!(ids(&nodes[2].actions), [7]);
        b.sent(&d);
        // Same plan, same progress: nothing to send.
        assert_eq!(b.decide(&held, &nothing_done, at(0)), Decision::Nothing);
        // The robot reaches the arrival node; the partner is now ready.
        let clear = [stop(1, &[(7, None)]), stop(2, &[(8, None)])];
        let d = b.decide(&clear, &nothing_done, at(2));
        let Decision::Update(nodes) = &d else {
            panic!("an update, got {d:?}")
        };
        assert_eq!(
            nodes[0], b.nodes[1],
            "stitched at the arrival node, unchanged"
        );
        // The service node is released; node 2 (more work) waits until that has begun.
        assert_eq!(released(nodes), [(1, true), (1, true), (2, false)]);
        assert_eq!(nodes.iter().map(|n| n.seq).collect::<Vec<_>>(), [2, 4, 6]);
        b.sent(&d);
        assert_eq!(b.update_id, 1);
        assert_eq!(b.decide(&clear, &nothing_done, at(2)), Decision::Nothing);
    }

    #[test]
    fn a_changed_horizon_is_an_update_and_a_changed_base_a_cancel() {
        let mut b = OrderBook::default();
        let plan = [
            stop(0, &[]),
            stop(1, &[(7, Some(Hold::Until(50.0)))]),
            stop(2, &[]),
        ];
        let d = b.decide(&plan, &nothing_done, at(0));
        b.sent(&d);
        // The horizon changes (another stop after the wait): an update.
        let longer = [
            stop(0, &[]),
            stop(1, &[(7, Some(Hold::Until(50.0)))]),
            stop(2, &[]),
            stop(3, &[(9, None)]),
        ];
        assert!(matches!(
            b.decide(&longer, &nothing_done, at(0)),
            Decision::Update(_)
        ));
        // The base changes (a pickup inserted before the wait): cancel.
        let other = [stop(0, &[]), stop(5, &[(11, None)]), stop(1, &[])];
        assert_eq!(b.decide(&other, &nothing_done, at(0)), Decision::Cancel);
    }

    #[test]
    fn begun_actions_still_match_the_base() {
        let mut b = OrderBook::default();
        let plan = [stop(0, &[]), stop(1, &[(7, None)]), stop(2, &[(8, None)])];
        let d = b.decide(&plan, &nothing_done, at(0));
        b.sent(&d);
        // Action 7 is begun and has left the plan: the base still matches, and grows.
        let later = [stop(1, &[]), stop(2, &[(8, None)])];
        let d = b.decide(&later, &|id| id == 7, at(2));
        assert!(matches!(d, Decision::Update(_)), "{d:?}");
        b.sent(&d);
        assert_eq!(b.decide(&later, &|id| id == 7, at(2)), Decision::Nothing);
        // Driving from node 1 to node 2: the plan starts at node 2.
        let driving = Progress {
            last_seq: Some(2),
            driving: true,
            finished: false,
        };
        assert_eq!(
            b.decide(&[stop(2, &[(8, None)])], &|id| id == 7, driving),
            Decision::Nothing
        );
    }

    #[test]
    fn a_bare_node_before_work_on_it_is_its_arrival() {
        let mut b = OrderBook::default();
        let lead = [stop(3, &[]), stop(3, &[(7, None)]), stop(4, &[])];
        let d = b.decide(&lead, &nothing_done, at(0));
        let Decision::New(nodes) = &d else {
            panic!("a new order")
        };
        assert!(nodes[0].arrival && !nodes[1].arrival);
        b.sent(&d);
        // The plan itself has no lead node: it still matches the base.
        let plan = [stop(3, &[(7, None)]), stop(4, &[])];
        assert_eq!(b.decide(&plan, &nothing_done, at(0)), Decision::Nothing);
    }

    #[test]
    fn nothing_to_do_sends_nothing() {
        let b = OrderBook::default();
        assert_eq!(
            b.decide(&[stop(3, &[])], &nothing_done, at(0)),
            Decision::Nothing
        );
    }
}
