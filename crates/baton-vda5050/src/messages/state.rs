//! `state`, `visualization` and `connection`: what a vehicle sends (sections 6.10–6.14).

use super::{Header, NodePosition};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// A vehicle's whole state (topic `state`), sent on every relevant event and at least every 30 s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct State {
    /// The header fields.
    #[serde(flatten)]
    pub header: Header,
    /// The current order, or the last finished one; `""` if none yet.
    pub order_id: String,
    /// The last accepted update of `order_id`; 0 if none.
    pub order_update_id: u32,
    /// The zone set in use, if zones are used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_set_id: Option<String>,
    /// The node last reached (or the one the vehicle is on); `""` if none.
    pub last_node_id: String,
    /// The `sequence_id` of `last_node_id`; 0 if none.
    pub last_node_sequence_id: u32,
    /// Driving and/or rotating (other movements, such as lifting, not included).
    pub driving: bool,
    /// Paused (by a button or by `startPause`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paused: Option<bool>,
    /// Near the end of the base: master control should send more of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub new_base_request: Option<bool>,
    /// Metres driven past `last_node_id` (line-guided vehicles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_since_last_node: Option<f64>,
    /// Who controls the vehicle.
    pub operating_mode: OperatingMode,
    /// The nodes still to traverse (empty when idle).
    pub node_states: Vec<NodeState>,
    /// The edges still to traverse (empty when idle).
    pub edge_states: Vec<EdgeState>,
    /// Where the vehicle is; absent only for vehicles that cannot localize.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_position: Option<AgvPosition>,
    /// The vehicle's velocity in its own frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Velocity>,
    /// The loads carried: `None` if the vehicle cannot tell, `Some([])` if it carries none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loads: Option<Vec<Load>>,
    /// The current order's and instant actions' states, kept until a new order.
    pub action_states: Vec<ActionState>,
    /// The battery.
    pub battery_state: BatteryState,
    /// The active errors (empty if none).
    pub errors: Vec<Error>,
    /// Information for visualization and debugging only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub information: Option<Vec<Info>>,
    /// E-stop and protective fields.
    pub safety_state: SafetyState,
}

/// Who is in control of the vehicle (section 6.10.6, "Operating Mode Description").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum OperatingMode {
    /// `AUTOMATIC`: fully under master control.
    Automatic,
    /// `SEMIAUTOMATIC`: under master control, speed from the vehicle's HMI.
    Semiautomatic,
    /// `MANUAL`: driven by hand; master control sends nothing.
    Manual,
    /// `SERVICE`: being reconfigured; master control sends nothing.
    Service,
    /// `TEACHIN`: being taught (mapping); master control sends nothing.
    Teachin,
}

/// A node still to traverse, as the vehicle reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct NodeState {
    /// The node's id.
    pub node_id: String,
    /// Its sequence id in the order.
    pub sequence_id: u32,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_description: Option<String>,
    /// Its position, if the vehicle echoes it (the schema then requires `theta`; read without).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_position: Option<NodePosition>,
    /// Base (`true`) or horizon.
    pub released: bool,
}

/// An edge still to traverse, as the vehicle reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct EdgeState {
    /// The edge's id.
    pub edge_id: String,
    /// Its sequence id in the order.
    pub sequence_id: u32,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_description: Option<String>,
    /// Base (`true`) or horizon.
    pub released: bool,
    /// The NURBS the vehicle follows on it, kept as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Value>,
}

/// Where a vehicle is on a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct AgvPosition {
    /// X on the map, metres.
    pub x: f64,
    /// Y on the map, metres.
    pub y: f64,
    /// Orientation, radians in [-π, π].
    pub theta: f64,
    /// The map.
    pub map_id: String,
    /// Free text about the map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_description: Option<String>,
    /// Whether the position is initialized (known at all).
    pub position_initialized: bool,
    /// Localization quality in [0, 1], for logging and visualization only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub localization_score: Option<f64>,
    /// Position deviation range, metres, for logging and visualization only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deviation_range: Option<f64>,
}

/// A vehicle's velocity in its own frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub struct Velocity {
    /// Along its x axis, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vx: Option<f64>,
    /// Along its y axis, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vy: Option<f64>,
    /// Turning speed, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
}

/// A load the vehicle carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub struct Load {
    /// Its id (barcode, RFID); `""` if identifiable but not identified yet.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_id: Option<String>,
    /// Its type (`EPAL`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_type: Option<String>,
    /// Which load handling unit carries it (`front`, `back`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_position: Option<String>,
    /// Where its bounding box is on the vehicle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounding_box_reference: Option<BoundingBoxReference>,
    /// Its bounding box's size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_dimensions: Option<LoadDimensions>,
    /// Its weight, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
}

/// The centre of a load's bounding box's bottom, in the vehicle's frame (metres, radians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct BoundingBoxReference {
    /// X, metres.
    pub x: f64,
    /// Y, metres.
    pub y: f64,
    /// Z, metres.
    pub z: f64,
    /// Orientation of the box, radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
}

/// A load's bounding box, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct LoadDimensions {
    /// Length.
    pub length: f64,
    /// Width.
    pub width: f64,
    /// Height, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
}

/// The state of one action the vehicle was given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ActionState {
    /// The action's `action_id`.
    pub action_id: String,
    /// Its `action_type`, for information.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_type: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_description: Option<String>,
    /// Where it is in its life cycle.
    pub action_status: ActionStatus,
    /// Its result (an RFID read, …) or why it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result_description: Option<String>,
}

/// The life cycle of an action (section 6.11).
///
/// `PAUSED` is in the 2.0.0 text and sent by vehicles (vda-5050-lib while paused) but missing
/// from the official state schema's enum, so a state with a paused action fails that schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum ActionStatus {
    /// `WAITING`: received, its node not reached or its edge not entered yet.
    Waiting,
    /// `INITIALIZING`: triggered, preparing.
    Initializing,
    /// `RUNNING`.
    Running,
    /// `PAUSED`: paused by `startPause` or a button.
    Paused,
    /// `FINISHED`, with its result in `result_description`.
    Finished,
    /// `FAILED`: could not be finished.
    Failed,
}

/// The battery.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct BatteryState {
    /// State of charge, percent.
    pub battery_charge: f64,
    /// Voltage, V.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_voltage: Option<f64>,
    /// State of health, percent (an integer in the schema).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery_health: Option<i64>,
    /// Charging.
    pub charging: bool,
    /// Estimated reach at this charge, metres (an integer in the schema).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach: Option<u64>,
}

/// An active error (section 6.10.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Error {
    /// Its type/name (`orderError`, `noRouteError`, …).
    pub error_type: String,
    /// What it refers to (`orderId`, `actionId`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_references: Option<Vec<ErrorReference>>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_description: Option<String>,
    /// How bad.
    pub error_level: ErrorLevel,
}

/// How bad an [`Error`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum ErrorLevel {
    /// `WARNING`: the vehicle can go on without human help.
    Warning,
    /// `FATAL`: the vehicle cannot run; a person must intervene.
    Fatal,
}

/// One reference of an [`Error`]: `referenceKey` (`orderId`, `actionId`, …) and its value.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ErrorReference {
    /// What is referred to (`headerId`, `orderId`, `actionId`, …).
    pub reference_key: String,
    /// Its value.
    pub reference_value: String,
}

/// An information message (section 6.10.4), for visualization and debugging only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Info {
    /// Its type/name.
    pub info_type: String,
    /// What it refers to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub info_references: Option<Vec<InfoReference>>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub info_description: Option<String>,
    /// Its level.
    pub info_level: InfoLevel,
}

/// The level of an [`Info`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum InfoLevel {
    /// `INFO`: for visualization.
    Info,
    /// `DEBUG`: for debugging.
    Debug,
}

/// One reference of an [`Info`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct InfoReference {
    /// What is referred to.
    pub reference_key: String,
    /// Its value.
    pub reference_value: String,
}

/// E-stop and protective field state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct SafetyState {
    /// The active e-stop's kind, `NONE` if none.
    pub e_stop: EStop,
    /// A protective field is violated.
    pub field_violation: bool,
}

/// The kind of an active e-stop (by how it is acknowledged).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum EStop {
    /// `AUTOACK`: acknowledges itself (bumper, protective field).
    Autoack,
    /// `MANUAL`: acknowledged at the vehicle.
    Manual,
    /// `REMOTE`: a facility e-stop, acknowledged remotely.
    Remote,
    /// `NONE`: no e-stop active.
    None,
}

/// Position and velocity at a higher rate, for visualization (topic `visualization`).
///
/// The schema makes every field optional, the header's too; this type requires the header
/// (vehicles send it; the topic names the vehicle anyway).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Visualization {
    /// The header fields.
    #[serde(flatten)]
    pub header: Header,
    /// Where the vehicle is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_position: Option<AgvPosition>,
    /// Its velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Velocity>,
}

/// The vehicle's connection to the broker (topic `connection`, QoS 1, retained; also the last
/// will the broker publishes for it).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Connection {
    /// The header fields (stale in a last will: set when the vehicle connected).
    #[serde(flatten)]
    pub header: Header,
    /// The connection's state.
    pub connection_state: ConnectionState,
}

/// The state of a vehicle's connection to the broker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum ConnectionState {
    /// `ONLINE`: connected.
    Online,
    /// `OFFLINE`: disconnected in an orderly way.
    Offline,
    /// `CONNECTIONBROKEN`: the connection ended unexpectedly (the last will).
    ConnectionBroken,
}
