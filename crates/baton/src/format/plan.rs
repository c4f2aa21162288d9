//! `baton-plan/1`: a schedule (planned) or an executed history, as JSON.
//!
//! These are wire types only. [`crate::format::plan_file`] builds one from a
//! [`crate::schedule::Schedule`]; [`crate::check`] validates one against a scenario.

use serde::{Deserialize, Serialize};

/// The format tag this version writes and reads.
pub const PLAN_FORMAT: &str = "baton-plan/1";

/// A whole plan file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// Always [`PLAN_FORMAT`].
    pub format: String,
    /// One entry per robot.
    pub robots: Vec<RobotPlan>,
    /// Ids of rejected items (hard windows only).
    #[serde(default)]
    pub rejected: Vec<String>,
    /// Executed histories only: items aboard a robot when it died.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lost: Vec<String>,
    /// Executed histories only: items cancelled by their requester.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cancelled: Vec<String>,
    /// Totals as the writer computed them.
    pub summary: Summary,
}

/// One robot's actions.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotPlan {
    /// Robot id.
    pub id: String,
    /// Actions in order.
    pub actions: Vec<ActionEntry>,
    /// Executed histories only: when the robot died (its actions stop there, with no End).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub died_at: Option<f64>,
}

/// Kind of an action entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionKindWire {
    /// Start.
    Start,
    /// Retrieve.
    Retrieve,
    /// Deliver.
    Deliver,
    /// TransferSend.
    TransferSend,
    /// TransferReceive.
    TransferReceive,
    /// Executed histories only: the robot passed or turned at this node (a change of course).
    Visit,
    /// Executed histories only: a cancelled item left back at its pickup.
    Return,
    /// End.
    End,
}

/// One action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionEntry {
    /// Stable action id (optional for readers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<u64>,
    /// What it does.
    pub kind: ActionKindWire,
    /// Item id for retrieve, deliver, transfers and return.
    #[serde(default)]
    pub item: Option<String>,
    /// The other robot of a transfer.
    #[serde(default)]
    pub partner: Option<String>,
    /// Node name; `null` only for a wildcard End.
    #[serde(default)]
    pub location: Option<String>,
    /// Start time of the action.
    pub time: f64,
    /// Duration.
    #[serde(default)]
    pub duration: f64,
    /// A zero-duration Retrieve of an item already aboard at Start.
    #[serde(default)]
    pub carried: bool,
}

/// Totals of a plan. Cost = distance_cost·distance + k_late·lateness + transfer_cost·transfers
/// + robot_fixed_cost·robots_used.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Total cost.
    pub cost: f64,
    /// Total distance driven.
    pub distance: f64,
    /// Total lateness of soft-window deliveries.
    pub lateness: f64,
    /// Number of items delivered late.
    pub late_items: usize,
    /// Number of transfers (send/receive pairs).
    pub transfers: usize,
    /// Number of items delivered.
    pub delivered: usize,
    /// Number of items rejected.
    pub rejected: usize,
    /// Robots whose plan has any retrieve, deliver or transfer.
    pub robots_used: usize,
}
