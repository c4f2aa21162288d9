//! The messages Baton publishes, built from [`crate::orders::SentNode`]s and the map.
//!
//! - Node ids are the map's node names; `nodePosition` has the map's coordinates (metres),
//!   the fleet's `mapId`, `allowedDeviationXY`, and `theta` the heading of the edge that
//!   arrives (the official state schema requires `theta` on the node positions a vehicle
//!   echoes in its `nodeStates`). The first node of a new order has no position, which makes
//!   it trivially reachable wherever the vehicle stands (VDA 5050 section 6.6.3.1: a vehicle
//!   that stopped between nodes starts its next order from its last node).
//! - Edges join consecutive nodes, `edgeId` `FROM-TO` (an arrival and its service node: `N-N`,
//!   length 0), `sequenceId` one above their start node's, released with their end node.
//! - Actions are `HARD` (the vehicle stands while picking or dropping), `actionId` `a<plan
//!   action id>.<order number>` (unique per order: an action cancelled with one order is
//!   sent anew with the next), with the robot's configured parameters and `loadId` the item id. The first
//!   node of an update (the stitching node) carries no actions: its actions were sent with it
//!   before, and a vehicle standing on it would otherwise wait for them again.

use crate::config::{FleetConfig, Vehicle};
use crate::messages::{
    Action, ActionParameter, BlockingType, Edge, Header, InstantActions, Node, NodePosition, Order,
};
use crate::orders::SentNode;
use crate::reports::action_id;
use crate::route::{Handling, StopAction};
use baton::map::Map;

/// How the nodes are sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A new order: its first node has no position.
    New,
    /// An update: its first node (the stitching node) has no actions.
    Update,
}

/// What one `order` message says.
pub struct OrderSpec<'a> {
    /// `orderId`.
    pub order_id: &'a str,
    /// The order's number among the vehicle's orders (it makes action ids unique per order).
    pub order_no: u64,
    /// `orderUpdateId`.
    pub update_id: u32,
    /// The nodes.
    pub nodes: &'a [SentNode],
    /// New order or update.
    pub kind: Kind,
}

/// Whom it goes to, and on what map.
pub struct Target<'a> {
    /// The map.
    pub map: &'a dyn Map,
    /// The fleet's settings.
    pub fleet: &'a FleetConfig,
    /// The vehicle.
    pub vehicle: &'a Vehicle,
}

/// The `order` message for `spec`.
pub fn order(header: Header, spec: &OrderSpec<'_>, to: &Target<'_>) -> Order {
    let (nodes, kind, map, fleet, v) = (spec.nodes, spec.kind, to.map, to.fleet, to.vehicle);
    let mut theta = 0.0;
    let mut out_nodes = Vec::with_capacity(nodes.len());
    let mut edges = Vec::with_capacity(nodes.len().saturating_sub(1));
    for (i, n) in nodes.iter().enumerate() {
        let (x, y) = map.coords(n.node);
        if i > 0 {
            let prev = &nodes[i - 1];
            let (px, py) = map.coords(prev.node);
            if prev.node != n.node {
                theta = (y - py).atan2(x - px);
            }
            edges.push(Edge {
                edge_id: format!("{}-{}", map.name(prev.node), map.name(n.node)),
                sequence_id: prev.seq + 1,
                edge_description: None,
                released: n.released,
                start_node_id: map.name(prev.node),
                end_node_id: map.name(n.node),
                max_speed: None,
                max_height: None,
                min_height: None,
                orientation: None,
                orientation_type: None,
                direction: None,
                rotation_allowed: None,
                max_rotation_speed: None,
                length: Some(if prev.node == n.node {
                    0.0
                } else {
                    map.dist(prev.node, n.node).0
                }),
                trajectory: None,
                actions: Vec::new(),
            });
        }
        let first = i == 0;
        out_nodes.push(Node {
            node_id: map.name(n.node),
            sequence_id: n.seq,
            node_description: None,
            released: n.released,
            node_position: (!(first && kind == Kind::New)).then(|| NodePosition {
                x,
                y,
                theta: Some(theta),
                allowed_deviation_xy: Some(fleet.allowed_deviation),
                allowed_deviation_theta: None,
                map_id: fleet.map_id.clone(),
                map_description: None,
            }),
            actions: if first && kind == Kind::Update {
                Vec::new()
            } else {
                n.actions
                    .iter()
                    .map(|a| action(a, spec.order_no, v))
                    .collect()
            },
        });
    }
    Order {
        header,
        order_id: spec.order_id.to_string(),
        order_update_id: spec.update_id,
        zone_set_id: None,
        nodes: out_nodes,
        edges,
    }
}

/// The node action for a plan action.
fn action(a: &StopAction, order_no: u64, v: &Vehicle) -> Action {
    let extra = match a.handling {
        Handling::Pick => &v.pick,
        Handling::Drop => &v.drop,
    };
    let mut params = extra.clone();
    params.push(ActionParameter::new("loadId", a.item.clone()));
    Action {
        action_type: a.handling.action_type().to_string(),
        action_id: action_id(a.plan_id, order_no),
        action_description: Some(format!("{} {}", a.kind, a.item)),
        blocking_type: BlockingType::Hard,
        action_parameters: params,
    }
}

/// An `instantActions` message with one action without parameters (`cancelOrder`,
/// `startPause`, `stopPause`, `factsheetRequest`, `stateRequest`).
pub fn instant(header: Header, action_type: &str, id: &str) -> InstantActions {
    InstantActions {
        header,
        instant_actions: vec![Action {
            action_type: action_type.to_string(),
            action_id: id.to_string(),
            action_description: None,
            blocking_type: BlockingType::Hard,
            action_parameters: Vec::new(),
        }],
    }
}
