//! The input log: every call that changed the planner, as stored in the `ops` table. Replaying
//! the log through a fresh [`crate::core::Core`] rebuilds the exact state (the planner is
//! deterministic), which is how the server restores itself after a restart.
//!
//! Entries name things by their string ids (nodes, robots, items) rather than by index, so a log
//! reads on its own. The serde form is the storage format: fields may be added with defaults,
//! never renamed.

use serde::{Deserialize, Serialize};

/// One logged input, applied at the time stored beside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Op {
    /// A person's request.
    Request {
        /// Person id (or `operator`).
        person: String,
        /// Idempotency key, if the client sent one.
        #[serde(default)]
        key: Option<String>,
        /// Hash of the request body, to refuse a key reused with another body.
        #[serde(default)]
        body_hash: String,
        /// The request, validated.
        spec: ItemSpec,
    },
    /// A cancellation.
    Cancel {
        /// Item id.
        item: String,
    },
    /// Robot reports, applied together.
    Report {
        /// One per robot.
        reports: Vec<ReportSpec>,
    },
    /// The periodic tick (logged only when it changed something, e.g. a robot declared dead).
    Tick,
    /// The server started (or restarted) and can hear robots again: silence and lateness are
    /// judged only on time from here on, so downtime declares nobody dead or delayed.
    Resume,
    /// A robot joins.
    Register {
        /// The robot.
        robot: RobotSpec,
    },
    /// A robot is taken out of service.
    Decommission {
        /// Robot id.
        robot: String,
    },
    /// A decommissioned robot is put back in service (undoes [`Op::Decommission`]).
    Recommission {
        /// Robot id.
        robot: String,
    },
    /// An operator declares a robot dead.
    Dead {
        /// Robot id.
        robot: String,
    },
    /// An edge is closed.
    Block {
        /// One end.
        from: String,
        /// The other end.
        to: String,
    },
    /// A closed edge is open again.
    Reopen {
        /// One end.
        from: String,
        /// The other end.
        to: String,
    },
    /// An operator closes a door of the building by name: all its edges at once.
    CloseDoor {
        /// The door's name, as the map spells it.
        door: String,
    },
    /// A closed door is open again.
    OpenDoor {
        /// The door's name, as the map spells it.
        door: String,
    },
    /// The server cannot hear these robots through no fault of theirs (a broker outage): their
    /// silence and lateness are not judged until [`Op::Reachable`] (or a restart's
    /// [`Op::Resume`]).
    Unreachable {
        /// Robot ids.
        robots: Vec<String>,
    },
    /// These robots can be heard again: judged from now on (with the clock tolerance to
    /// reconnect), as after [`Op::Resume`].
    Reachable {
        /// Robot ids.
        robots: Vec<String>,
    },
    /// A fact a bridge observed about a robot, for the event log only: no plan changes.
    Observe {
        /// Robot id.
        robot: String,
        /// One of [`OBSERVATION_KINDS`]; also the event's kind.
        kind: String,
        /// What was observed, for people.
        #[serde(default)]
        detail: String,
    },
    /// An operator pauses a robot: its plan says `paused`, and it begins no new action and
    /// starts no new drive until [`Op::Unpause`]. The planner is not told: a paused robot
    /// falls behind its plan and is handled as delayed like any late robot.
    Pause {
        /// Robot id.
        robot: String,
    },
    /// An operator lets a paused robot carry on.
    Unpause {
        /// Robot id.
        robot: String,
    },
}

/// The kinds of [`Op::Observe`], each also the kind of the event it makes.
pub const OBSERVATION_KINDS: &[&str] = &[
    "load_mismatch",
    "connection_online",
    "connection_offline",
    "connection_broken",
    "robot_error",
    "robot_error_cleared",
    "order_rejected",
    "factsheet_mismatch",
];

/// A request as logged: every default filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ItemSpec {
    /// Pickup node.
    pub pickup: String,
    /// Dropoff node.
    pub dropoff: String,
    /// Window opens.
    pub earliest: f64,
    /// Window closes.
    pub latest: f64,
    /// `true` for a hard window.
    pub hard: bool,
    /// Size.
    pub size: u32,
}

/// One robot's report as logged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportSpec {
    /// Robot id.
    pub robot: String,
    /// The node it stands at, or the node it drives to.
    pub at: String,
    /// True when driving (then `ready_at` is its arrival at `at`).
    #[serde(default)]
    pub moving: bool,
    /// When driving: the node it left (for drawing it on the edge; absent in older logs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// When it is at `at` and free.
    pub ready_at: f64,
    /// Actions begun, with their (clamped) times.
    #[serde(default)]
    pub done: Vec<(u64, f64)>,
    /// Items it says it holds.
    #[serde(default)]
    pub held: Vec<String>,
}

/// A robot as logged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec {
    /// Robot id.
    pub id: String,
    /// Start node.
    pub start: String,
    /// Station node.
    #[serde(default)]
    pub station: Option<String>,
    /// Capacity.
    pub capacity: u32,
    /// Speed.
    pub speed: f64,
    /// Transfer budget.
    #[serde(default)]
    pub budget: f64,
}
