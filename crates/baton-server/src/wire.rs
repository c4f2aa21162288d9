//! The API's JSON types (API v1). These are wire types only: handlers convert them to the
//! planner's domain types in one place ([`crate::core`]), so the API can evolve without touching
//! the planner.
//!
//! Times are seconds on the server clock: seconds since the store was created, multiplied by
//! the server's speed-up (1 unless it runs a simulation faster than real time). `GET
//! /api/v1/clock` gives the clock's epoch so a client can convert to wall-clock time.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Window kind of a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Window {
    /// Delivered by `latest`, or rejected at once.
    Hard,
    /// Accepted even when late; lateness is priced.
    Soft,
}

/// `POST /api/v1/requests`: carry an item from `pickup` to `dropoff`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewRequest {
    /// Node where the item waits.
    pub pickup: String,
    /// Node where it goes.
    pub dropoff: String,
    /// Not picked up before this time (default: now).
    #[serde(default)]
    pub earliest: Option<f64>,
    /// Delivered by this time (default: `earliest` + 600).
    #[serde(default)]
    pub latest: Option<f64>,
    /// Hard or soft window.
    pub window: Window,
    /// Size in robot capacity units (default 1).
    #[serde(default)]
    pub size: Option<u32>,
}

/// The state of a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RequestStatus {
    /// Accepted, not picked up yet.
    Planned,
    /// Aboard a robot.
    PickedUp,
    /// Delivered.
    Delivered,
    /// Not accepted (see `reason`).
    Rejected,
    /// Cancelled while aboard; being taken back to its pickup.
    Returning,
    /// Cancelled.
    Cancelled,
    /// Aboard a robot that died.
    Lost,
}

impl RequestStatus {
    /// The word used on the wire and in `?status=`.
    pub fn word(self) -> &'static str {
        match self {
            RequestStatus::Planned => "planned",
            RequestStatus::PickedUp => "picked_up",
            RequestStatus::Delivered => "delivered",
            RequestStatus::Rejected => "rejected",
            RequestStatus::Returning => "returning",
            RequestStatus::Cancelled => "cancelled",
            RequestStatus::Lost => "lost",
        }
    }
    /// Every status, for parsing `?status=`.
    pub const ALL: [RequestStatus; 7] = [
        RequestStatus::Planned,
        RequestStatus::PickedUp,
        RequestStatus::Delivered,
        RequestStatus::Rejected,
        RequestStatus::Returning,
        RequestStatus::Cancelled,
        RequestStatus::Lost,
    ];
    /// Not settled yet: planned, aboard, or on its way back.
    pub fn is_live(self) -> bool {
        matches!(
            self,
            RequestStatus::Planned | RequestStatus::PickedUp | RequestStatus::Returning
        )
    }
}

/// The answer to `POST /api/v1/requests` (201 when accepted, 200 when rejected), and the body of
/// `GET /api/v1/requests/{id}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RequestView {
    /// Request id (also the item id in schedules and histories).
    pub id: String,
    /// Whether it was accepted.
    pub accepted: bool,
    /// Its state now.
    pub status: RequestStatus,
    /// Why it was rejected, lost or could not be kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Robots that will carry it, in order (more than one when a transfer is planned).
    pub robots: Vec<String>,
    /// Planned (or actual) pickup time.
    pub pickup_time: Option<f64>,
    /// Planned (or actual) delivery time.
    pub delivery_time: Option<f64>,
    /// Pickup node.
    pub pickup: String,
    /// Dropoff node.
    pub dropoff: String,
    /// Window opens.
    pub earliest: f64,
    /// Window closes.
    pub latest: f64,
    /// Hard or soft.
    pub window: Window,
    /// Size.
    pub size: u32,
    /// When the request was made.
    pub created: f64,
    /// Hand-overs between robots done so far (0 for an item never transferred).
    #[serde(default)]
    pub handovers: u32,
    /// Who made it: the person's id, or `operator` (recorded with the request, so a page
    /// signed in as them can mark it theirs after a reload or in another tab).
    #[serde(default)]
    pub by: String,
}

/// `GET /api/v1/requests/{id}/story`: a request as it stands now and everything that happened
/// to it, oldest first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RequestStory {
    /// The request now.
    pub request: RequestView,
    /// What happened to it, oldest first (at most the first 64 steps).
    pub steps: Vec<StoryStep>,
}

/// One step of a request's story: one event that named it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StoryStep {
    /// The event's sequence number.
    pub seq: u64,
    /// Server time.
    pub time: f64,
    /// The event's kind (see [`EventView::kind`]).
    pub kind: String,
    /// The robot concerned (the giver, for a hand-over).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The receiver of a hand-over.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_robot: Option<String>,
    /// Where the robot was when it happened (pickups, hand-overs, deliveries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place: Option<String>,
    /// The step in words, without its time: "picked up by bot-2 at mailroom".
    pub text: String,
}

/// A list of requests.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RequestList {
    /// The requests, oldest first.
    pub requests: Vec<RequestView>,
}

/// Where a moving robot is: it has left `node` and is committed to the edge to `next`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Position {
    /// The node it left.
    pub node: String,
    /// The node it is driving to.
    pub next: String,
    /// When it will arrive at `next`.
    pub arrival: f64,
}

/// An action a robot has begun since its last report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DoneAction {
    /// The action id from the robot's plan.
    pub action: u64,
    /// When it began (default: the time of the report).
    #[serde(default)]
    pub time: Option<f64>,
}

/// `PUT /api/v1/robots/{id}/state`: where the robot is, what it has done, what it holds. Also
/// the heartbeat. Give exactly one of `node` (standing at a node) or `position` (driving).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StateReport {
    /// The node it stands at.
    #[serde(default)]
    pub node: Option<String>,
    /// Where it drives.
    #[serde(default)]
    pub position: Option<Position>,
    /// Busy (doing an action) until this time; default: free now.
    #[serde(default)]
    pub busy_until: Option<f64>,
    /// Actions begun since the last report, in the order begun.
    #[serde(default)]
    pub done: Vec<DoneAction>,
    /// Item ids aboard (informational; the server's own record of custody comes from `done`).
    #[serde(default)]
    pub held: Vec<String>,
}

/// One action of a robot's plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanAction {
    /// Stable id: report it in `done` once begun.
    pub id: u64,
    /// `start`, `retrieve`, `deliver`, `transfer_send`, `transfer_receive`, `return`, `end`.
    pub kind: String,
    /// Item id, for item actions.
    pub item: Option<String>,
    /// The other robot of a transfer.
    pub partner: Option<String>,
    /// Node; `null` only for an End without a station.
    pub location: Option<String>,
    /// Planned start time.
    pub time: f64,
    /// Do not begin before this time (the item's window opens).
    pub not_before: f64,
    /// How long the action takes.
    pub duration: f64,
    /// Transfers only: the partner stands at the meeting point with this transfer next.
    pub partner_ready: bool,
}

/// `GET /api/v1/robots/{id}/plan`: the robot's current plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanView {
    /// Robot id.
    pub robot: String,
    /// Grows whenever the robot's actions (or a partner's readiness) change.
    pub revision: u64,
    /// Server time of this answer.
    pub now: f64,
    /// Revision of the map (blocked and reopened edges); fetch `GET /api/v1/map` when it grows.
    pub map_revision: u64,
    /// False once decommissioned or dead: no new work.
    pub active: bool,
    /// False while declared dead.
    pub alive: bool,
    /// True while an operator has paused the robot: it begins no new action and starts no
    /// new drive (it finishes the edge it is on and keeps reporting) until this turns false.
    /// The actions stay in the plan; the planner is not told, so a robot paused long enough
    /// is handled as delayed and its unheld items may be re-planned.
    #[serde(default)]
    pub paused: bool,
    /// Items the server believes are aboard.
    pub held: Vec<String>,
    /// The actions still to do, Start first and End last.
    pub actions: Vec<PlanAction>,
}

/// `POST /api/v1/robots`: a robot joins the fleet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewRobot {
    /// Unique id.
    pub id: String,
    /// Node it starts at.
    pub start: String,
    /// Its station (charging dock), where idle plans end; default none.
    #[serde(default)]
    pub station: Option<String>,
    /// Capacity in item sizes.
    pub capacity: u32,
    /// Speed, map distance units per second.
    pub speed: f64,
    /// How far off its path it goes for a transfer (default 0).
    #[serde(default)]
    pub budget: Option<f64>,
}

/// The answer to registering a robot; the token is shown only here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RobotCredentials {
    /// Robot id.
    pub id: String,
    /// Bearer token the robot reports with. Stored hashed; not shown again.
    pub token: String,
}

/// A robot as everyone sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RobotView {
    /// Robot id.
    pub id: String,
    /// `working`, `decommissioned` or `dead`.
    pub status: String,
    /// Last known node (or the node it drives to).
    pub node: String,
    /// When it last reported.
    pub last_heard: Option<f64>,
    /// Plan revision.
    pub revision: u64,
    /// Items aboard (server's record).
    pub held: Vec<String>,
    /// Capacity.
    pub capacity: u32,
    /// Speed.
    pub speed: f64,
    /// Driving along an edge, from `from` (left at `departed`) to `node` (reached at `arrival`).
    #[serde(default)]
    pub moving: bool,
    /// While driving: the node it left.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// While driving: when it left `from`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub departed: Option<f64>,
    /// While driving: when it reaches `node`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arrival: Option<f64>,
    /// Paused by an operator (`POST /api/v1/robots/{id}/pause`) until resumed.
    #[serde(default)]
    pub paused: bool,
    /// False while the server cannot hear the robot through no fault of its own (a bridge
    /// said so, e.g. during a broker outage): its silence and lateness are not judged.
    #[serde(default = "yes")]
    pub reachable: bool,
}

fn yes() -> bool {
    true
}

/// Every robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RobotList {
    /// Robots in registration order.
    pub robots: Vec<RobotView>,
}

/// An edge between two nodes (both directions of an undirected edge).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EdgeRef {
    /// One end.
    pub from: String,
    /// The other end.
    pub to: String,
}

/// `GET /api/v1/map`: the map as robots should drive it now.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MapView {
    /// Grows with every block or reopen.
    pub revision: u64,
    /// The current map as a `baton-scenario/1` `map` object (see docs/formats.md), blocked edges
    /// left out.
    #[schema(value_type = Object)]
    pub map: serde_json::Value,
    /// Edges closed by operators one by one.
    pub blocked: Vec<EdgeRef>,
    /// The map's doors (`map.layout.doors`), each with whether it is closed now; a closed
    /// door's edges are left out of `map` too. Close or open one with
    /// `POST /api/v1/map/doors/{name}/close` or `…/open`.
    #[serde(default)]
    pub doors: Vec<DoorView>,
}

/// A door of the building and its state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DoorView {
    /// The door's name.
    pub name: String,
    /// Closed by an operator.
    pub closed: bool,
    /// The edges the door closes.
    pub edges: Vec<EdgeRef>,
}

/// `GET /api/v1/me`: who the credentials belong to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Me {
    /// `operator`, `person` or `robot`.
    pub role: String,
    /// The person's or robot's id; empty for the operator.
    pub id: String,
}

/// `GET /api/v1/clock`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ClockView {
    /// Server time now (seconds on the server clock).
    pub now: f64,
    /// Unix time (seconds) of server time 0.
    pub epoch_unix: f64,
    /// Server seconds per wall-clock second.
    pub speedup: f64,
    /// A robot not heard from for this long (server seconds) is declared dead.
    pub dead_timeout: f64,
    /// A robot this late (server seconds) on its next action is declared delayed.
    pub delay_threshold: f64,
}

/// `POST /api/v1/people`: a person who may make requests.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewPerson {
    /// Display name.
    pub name: String,
}

/// A person's API key; shown only here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PersonCredentials {
    /// Person id.
    pub id: String,
    /// API key (bearer token). Stored hashed; not shown again.
    pub key: String,
}

/// An operator action's answer: the robots whose plans changed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Revised {
    /// Robot ids whose plans were revised.
    pub revised: Vec<String>,
}

/// Counters, for dashboards and the load benchmark.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct Stats {
    /// Server time.
    pub now: f64,
    /// Requests made (accepted or not).
    pub requests: usize,
    /// Accepted.
    pub accepted: usize,
    /// Rejected.
    pub rejected: usize,
    /// Delivered.
    pub delivered: usize,
    /// Cancelled.
    pub cancelled: usize,
    /// Lost with a dead robot.
    pub lost: usize,
    /// Not settled: planned, aboard, or being returned.
    pub live: usize,
    /// Robots working.
    pub robots_working: usize,
    /// Robots dead.
    pub robots_dead: usize,
    /// Entries in the input log.
    pub log_entries: u64,
}

/// One thing that happened, as sent on `GET /api/v1/events`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EventView {
    /// Sequence number (also the SSE `id`), growing by one.
    pub seq: u64,
    /// Server time.
    pub time: f64,
    /// `request_accepted`, `request_rejected`, `request_cancelled`, `plan_revised`,
    /// `item_picked_up`, `item_transferred`, `item_delivered`, `item_returned`, `item_lost`,
    /// `robot_registered`, `robot_decommissioned`, `robot_delayed`, `robot_dead`, `robot_back`,
    /// `robot_paused`, `robot_resumed`, `robots_unreachable` and `robots_reachable` (`detail`
    /// lists the robot ids, comma-separated), `edge_blocked`, `edge_reopened`,
    /// `door_closed`, `door_opened` (`detail` names the door), `request_dropped` (an accepted
    /// request re-planning could no longer place; `detail` says why), `request_late` (an
    /// accepted request now expected to miss its window; `detail` says by how much), and what a bridge observed about a robot (`detail` says what):
    /// `load_mismatch`, `connection_online`, `connection_offline`, `connection_broken`,
    /// `robot_error`, `robot_error_cleared`, `order_rejected`, `factsheet_mismatch` (also the
    /// SSE `event`).
    pub kind: String,
    /// The robot concerned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The other robot of a transfer (the receiver).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_robot: Option<String>,
    /// The request (item) concerned.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub item: Option<String>,
    /// The new plan revision, for `plan_revised`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub revision: Option<u64>,
    /// More, for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// Who may see it besides the operator: the request's owner (never sent; the event stream
    /// is scoped by it).
    #[serde(skip)]
    pub owner: Option<String>,
}

/// `GET /api/v1/schedule`: every robot's plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ScheduleView {
    /// Server time.
    pub now: f64,
    /// Sequence number of the last event committed when this was read: events up to it are
    /// reflected here (a client following the event stream can tell older events from newer).
    #[serde(default)]
    pub last_event: u64,
    /// One plan per robot.
    pub plans: Vec<PlanView>,
}
