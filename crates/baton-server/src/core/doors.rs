//! Doors closed and opened by name. A building map names its doors (`map.doors`, or an Open-RMF
//! lane's `door_name`), each a set of edges. Closing a door is one op: all its edges leave the
//! map robots drive, in one step, so a re-plan never sees half a door, and the log replays it
//! as one entry. Doors and single blocked edges are kept apart: the map robots drive leaves
//! out the union of both, so reopening an edge never opens a closed door, nor opening a door an
//! edge an operator blocked on its own.

use super::places::{resolve, Match};
use super::Core;
use crate::error::{code, ApiError};
use baton::map::{without_edges, NodeId};
use std::sync::Arc;

impl Core {
    /// The names of the map's doors, in the map's order.
    pub fn door_names(&self) -> Vec<String> {
        self.base
            .layout()
            .map(|l| l.doors.iter().map(|d| d.name.clone()).collect())
            .unwrap_or_default()
    }

    /// The doors closed now, in the order they were closed.
    pub fn closed_doors(&self) -> &[String] {
        &self.closed_doors
    }

    /// The map's spelling of the door `typed` names (exact, else the one case-insensitive
    /// match), for field `field`; refused with the nearest names otherwise.
    pub fn door(&self, field: &str, typed: &str) -> Result<String, ApiError> {
        let names = self.door_names();
        match resolve(typed, names.iter().map(String::as_str)) {
            Match::Found(n) => Ok(n),
            Match::Ambiguous(v) => Err(ApiError::invalid(
                code::INVALID_VALUE,
                field,
                format!(
                    "`{field}`: “{}” could be the door {}; type the name exactly",
                    typed.trim(),
                    v.join(" or ")
                ),
            )),
            Match::Unknown(near) => Err(no_door(field, typed, &near, names.is_empty())),
        }
    }

    /// Refuses closing a closed door, opening an open one, or naming no door exactly.
    pub(super) fn check_door(&self, name: &str, close: bool) -> Result<(), ApiError> {
        let names = self.door_names();
        if !names.iter().any(|n| n == name) {
            return Err(no_door("door", name, &[], names.is_empty()));
        }
        let closed = self.closed_doors.iter().any(|d| d == name);
        if close && closed {
            return Err(ApiError::conflict(
                code::CONFLICT,
                "door",
                format!("the door {name} is already closed"),
            ));
        }
        if !close && !closed {
            return Err(ApiError::conflict(
                code::CONFLICT,
                "door",
                format!("the door {name} is not closed"),
            ));
        }
        Ok(())
    }

    /// Closes or opens the door `name` (checked by [`Core::check_door`]).
    pub(super) fn set_door(&mut self, name: &str, close: bool) {
        if close {
            self.closed_doors.push(name.to_string());
        } else {
            self.closed_doors.retain(|d| d != name);
        }
    }

    /// The edges closed now: those blocked one by one, then those of the closed doors.
    pub(super) fn closed_edges(&self) -> Vec<(NodeId, NodeId)> {
        let mut out = self.blocked.clone();
        if let Some(l) = self.base.layout() {
            for d in &self.closed_doors {
                out.extend_from_slice(l.door(d).unwrap_or_default());
            }
        }
        out
    }

    /// Gives the planner the map without the closed edges (and doors), and bumps the map's
    /// revision.
    pub(super) fn map_changed(&mut self) {
        if let Some(g) = without_edges(&*self.base, &self.closed_edges()) {
            let _ = self.planner.map_changed(Arc::new(g));
        }
        self.map_rev += 1;
    }

    /// The door whose edges hold `(a, b)`, if it is closed.
    pub(super) fn closed_door_of(&self, a: NodeId, b: NodeId) -> Option<&str> {
        let l = self.base.layout()?;
        self.closed_doors.iter().map(String::as_str).find(|d| {
            l.door(d)
                .unwrap_or_default()
                .iter()
                .any(|&e| e == (a, b) || e == (b, a))
        })
    }
}

/// The error for a door name that names no door, with the nearest names `near`.
fn no_door(field: &str, typed: &str, near: &[String], none: bool) -> ApiError {
    let t = typed.trim();
    let message = if none {
        format!("`{field}`: the map has no doors (“{t}” asked for)")
    } else if near.is_empty() {
        format!("`{field}`: there is no door called “{t}” (GET /api/v1/map lists `doors`)")
    } else {
        let q: Vec<String> = near.iter().map(|n| format!("“{n}”")).collect();
        format!(
            "`{field}`: there is no door called “{t}”; did you mean {}?",
            q.join(" or ")
        )
    };
    ApiError::not_found(field, message)
}
