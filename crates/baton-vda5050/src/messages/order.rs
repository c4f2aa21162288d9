//! `order` and `instantActions`: what master control sends (sections 6.6–6.9).

use super::Header;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// An order (topic `order`): the graph of nodes and edges the vehicle is to traverse, its base
/// (`released`) and its horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Order {
    /// The header fields.
    #[serde(flatten)]
    pub header: Header,
    /// Identifies the order across its updates.
    pub order_id: String,
    /// 0 for a new order, +1 with each update of the same `order_id`.
    pub order_update_id: u32,
    /// The zone set to navigate with; left out when zones are not used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_set_id: Option<String>,
    /// The base and horizon nodes, in traversal order.
    pub nodes: Vec<Node>,
    /// The base and horizon edges between them (empty for a one-node order).
    pub edges: Vec<Edge>,
}

/// A node of an order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Node {
    /// The node's id (the same id may recur with another `sequence_id`).
    pub node_id: String,
    /// Position in the order's sequence, shared by nodes and edges (even for nodes).
    pub sequence_id: u32,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_description: Option<String>,
    /// `true`: part of the base (the vehicle may go there); `false`: horizon.
    pub released: bool,
    /// Where the node is; optional for vehicles that do not need it (line-guided ones).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_position: Option<NodePosition>,
    /// The actions to run on the node, in order (empty if none; always sent).
    pub actions: Vec<Action>,
}

/// A node's position on a map (metres and radians in the project's world frame).
///
/// Also the `nodePosition` of a [`super::NodeState`], which vehicles echo from the order: the
/// state schema requires `theta` there, so an order whose nodes lack `theta` makes a vehicle
/// that echoes positions send states that fail the official state schema.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct NodePosition {
    /// X on the map, metres.
    pub x: f64,
    /// Y on the map, metres.
    pub y: f64,
    /// Orientation the vehicle must take on the node, in [-π, π]; `None`: free.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    /// How far (metres) the vehicle may pass from the node for it to count as traversed.
    /// `allowedDeviationXy` in the schema (`allowedDeviationXY` in the text, also read).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        alias = "allowedDeviationXY"
    )]
    pub allowed_deviation_xy: Option<f64>,
    /// How far (radians) the orientation may deviate from `theta`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allowed_deviation_theta: Option<f64>,
    /// The map the position is on.
    pub map_id: String,
    /// Free text about the map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_description: Option<String>,
}

/// An edge of an order, from `start_node_id` to `end_node_id`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Edge {
    /// The edge's id.
    pub edge_id: String,
    /// Position in the order's sequence (odd for edges).
    pub sequence_id: u32,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_description: Option<String>,
    /// `true`: part of the base; `false`: horizon.
    pub released: bool,
    /// The `node_id` of the node the edge starts at.
    pub start_node_id: String,
    /// The `node_id` of the node the edge ends at.
    pub end_node_id: String,
    /// Speed limit on the edge, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Height limit of vehicle and load on the edge, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_height: Option<f64>,
    /// Minimum height of the load handling device on the edge, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_height: Option<f64>,
    /// Orientation of the vehicle on the edge, radians in [-π, π].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<f64>,
    /// How `orientation` is meant (in the 2.0.0 text, not in its schema, which allows it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_type: Option<OrientationType>,
    /// Direction at junctions for line-guided vehicles (`left`, `433MHz`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<String>,
    /// Whether the vehicle may rotate on the edge; `None`: no limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_allowed: Option<bool>,
    /// Rotation speed limit, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rotation_speed: Option<f64>,
    /// Length of the path from start to end node, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// The NURBS to follow (`degree`, `knotVector`, `controlPoints`), kept as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Value>,
    /// The actions active while on the edge (empty if none; always sent).
    pub actions: Vec<Action>,
}

/// How an edge's `orientation` is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum OrientationType {
    /// `GLOBAL`: in the map's frame.
    Global,
    /// `TANGENTIAL`: relative to the edge's tangent (the default when absent).
    Tangential,
}

/// An action on a node, on an edge or in [`InstantActions`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Action {
    /// What to do: `pick`, `drop`, `cancelOrder`, `startPause`, `stopPause`, …
    pub action_type: String,
    /// Unique id, the key of the action's [`super::ActionState`].
    pub action_id: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_description: Option<String>,
    /// What may run in parallel with the action.
    pub blocking_type: BlockingType,
    /// Its parameters (`loadId`, `stationType`, …); optional in the schema, so left out when
    /// empty and read as empty when missing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub action_parameters: Vec<ActionParameter>,
}

/// One parameter of an [`Action`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ActionParameter {
    /// The parameter's name.
    pub key: String,
    /// Its value: a string, number, boolean or array (the schema allows no object or null).
    pub value: Value,
}

impl ActionParameter {
    /// A parameter `key` = `value`.
    pub fn new(key: impl Into<String>, value: impl Into<Value>) -> ActionParameter {
        ActionParameter {
            key: key.into(),
            value: value.into(),
        }
    }
}

/// What may run at the same time as an action (section 6.12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum BlockingType {
    /// `NONE`: other actions and driving may go on.
    None,
    /// `SOFT`: other actions may go on, driving may not.
    Soft,
    /// `HARD`: nothing else, no driving.
    Hard,
}

/// Actions to execute at once (topic `instantActions`).
///
/// On the wire the list is `instantActions`. The 2.0.0 text and its schema call it `actions`,
/// but that schema's `actions` items require `actionName` instead of `actionType` (a defect: no
/// action of the text validates there), and the vehicle this project is proved against,
/// vda-5050-lib 1.4.0, requires `instantActions` (it moved to `actions` in 1.4.2). The schema
/// leaves `instantActions` unconstrained, so what Baton sends validates and is understood.
/// Reading accepts `actions` too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct InstantActions {
    /// The header fields.
    #[serde(flatten)]
    pub header: Header,
    /// The actions, in order.
    #[serde(alias = "actions")]
    pub instant_actions: Vec<Action>,
}
