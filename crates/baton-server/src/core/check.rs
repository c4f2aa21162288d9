//! Validation: every op is checked against the current state before it changes anything, so a
//! refused op leaves no trace and an accepted one is what gets logged.

use super::{status_of, Core};
use crate::error::{code, ApiError};
use crate::ops::{ItemSpec, Op, RobotSpec, OBSERVATION_KINDS};
use baton::map::{MapKind, NodeId};
use baton::model::RobotIdx;
use baton::online::validate::{self, Judge, RequestError};
use baton::online::ItemState;
use baton::units::Time;

pub(super) fn finite(field: &str, v: f64) -> Result<f64, ApiError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ApiError::invalid(
            code::INVALID_VALUE,
            field,
            format!("`{field}` must be a finite number"),
        ))
    }
}

impl Core {
    /// Refuses an op that cannot be applied, changing nothing.
    pub(super) fn check(&self, t: f64, op: &Op) -> Result<(), ApiError> {
        match op {
            Op::Request { spec, .. } => self.check_request(t, spec),
            Op::Cancel { item } => {
                let m = self
                    .item_index(item)
                    .ok_or_else(|| ApiError::not_found("id", format!("no request {item:?}")))?;
                match self.planner.item_state(m) {
                    ItemState::Planned | ItemState::Held(_) => Ok(()),
                    other => Err(ApiError::conflict(
                        code::NOT_CANCELLABLE,
                        "id",
                        format!(
                            "request {item} is {} and cannot be cancelled",
                            status_of(other).word()
                        ),
                    )),
                }
            }
            Op::Report { reports } => {
                for rep in reports {
                    self.check_report(t, rep)?;
                }
                Ok(())
            }
            Op::Tick | Op::Resume => Ok(()),
            Op::Register { robot } => self.check_robot(robot),
            Op::Decommission { robot } => {
                let r = self.robot(robot)?;
                if self.bots[r].decommissioned {
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "id",
                        format!("robot {robot} is already decommissioned"),
                    ));
                }
                Ok(())
            }
            Op::Recommission { robot } => {
                let r = self.robot(robot)?;
                if !self.bots[r].decommissioned {
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "id",
                        format!("robot {robot} is in service, not decommissioned"),
                    ));
                }
                Ok(())
            }
            Op::Dead { robot } => {
                let r = self.robot(robot)?;
                if !self.planner.is_alive(r) {
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "id",
                        format!("robot {robot} is already dead"),
                    ));
                }
                Ok(())
            }
            Op::Unreachable { robots } | Op::Reachable { robots } => {
                for (i, id) in robots.iter().enumerate() {
                    if self.robot_index(id).is_none() {
                        return Err(ApiError::not_found(
                            format!("robots[{i}]"),
                            format!("no robot {id:?}"),
                        ));
                    }
                }
                Ok(())
            }
            Op::Observe { robot, kind, .. } => {
                self.robot(robot)?;
                if !OBSERVATION_KINDS.contains(&kind.as_str()) {
                    return Err(ApiError::invalid(
                        code::INVALID_VALUE,
                        "kind",
                        format!(
                            "{kind:?} is not a kind of observation; one of {}",
                            OBSERVATION_KINDS.join(", ")
                        ),
                    ));
                }
                Ok(())
            }
            Op::Pause { robot } => {
                let r = self.robot(robot)?;
                let why = if !self.planner.is_alive(r) {
                    Some("is dead: only a working robot can be paused")
                } else if self.bots[r].decommissioned {
                    Some("is decommissioned: only a working robot can be paused")
                } else if self.bots[r].paused {
                    Some("is already paused")
                } else {
                    None
                };
                if let Some(why) = why {
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "id",
                        format!("robot {robot} {why}"),
                    ));
                }
                Ok(())
            }
            Op::Unpause { robot } => {
                let r = self.robot(robot)?;
                if !self.bots[r].paused {
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "id",
                        format!("robot {robot} is not paused"),
                    ));
                }
                Ok(())
            }
            Op::Block { from, to } | Op::Reopen { from, to } => {
                let a = self.node("from", from)?;
                let b = self.node("to", to)?;
                if !self.has_edge(a, b) {
                    return Err(ApiError::invalid(
                        code::INVALID_VALUE,
                        "to",
                        format!("the map has no edge between {from:?} and {to:?}"),
                    ));
                }
                let blocked = self
                    .blocked
                    .iter()
                    .any(|&(x, y)| (x, y) == (a, b) || (y, x) == (a, b));
                let block = matches!(op, Op::Block { .. });
                if block && blocked {
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "to",
                        format!("the edge {from} – {to} is already blocked"),
                    ));
                }
                if !block && !blocked {
                    if let Some(d) = self.closed_door_of(a, b) {
                        return Err(ApiError::conflict(
                            code::CONFLICT,
                            "to",
                            format!(
                                "the edge {from} – {to} is closed with the door {d}: open the door"
                            ),
                        ));
                    }
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "to",
                        format!("the edge {from} – {to} is not blocked"),
                    ));
                }
                Ok(())
            }
            Op::CloseDoor { door } => self.check_door(door, true),
            Op::OpenDoor { door } => self.check_door(door, false),
        }
    }

    pub(super) fn has_edge(&self, a: NodeId, b: NodeId) -> bool {
        let m = &*self.base;
        let edges = match m.kind() {
            MapKind::Euclidean => return false,
            MapKind::Graph => m.graph_edges().map(<[_]>::to_vec).unwrap_or_default(),
            MapKind::Grid => m.lattice_edges(),
        };
        edges
            .iter()
            .any(|e| (e.from, e.to) == (a, b) || (e.from, e.to) == (b, a))
    }

    /// Refuses a report's `held` list when it cannot be true, naming the entry: more items than
    /// robot `r` can carry, an id that names no request, or one listed twice. Only new reports
    /// are judged so (by the handler, before the report is logged), so reports an earlier
    /// version logged replay as they were answered. The list stays informational otherwise
    /// (custody comes from `done`): a known item the server believes elsewhere is not refused.
    pub fn admit_held(&self, r: RobotIdx, held: &[String]) -> Result<(), ApiError> {
        let robot = &self.sc().robots[r];
        if held.len() > robot.capacity as usize {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "held",
                format!(
                    "`held` lists {} items, but {} carries at most {}",
                    held.len(),
                    robot.id,
                    robot.capacity
                ),
            ));
        }
        for (i, id) in held.iter().enumerate() {
            if self.item_index(id).is_none() {
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    format!("held[{i}]"),
                    format!("{id:?} names no request: a robot can only hold items it was given"),
                ));
            }
            if held[..i].contains(id) {
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    format!("held[{i}]"),
                    format!("{id:?} is listed twice"),
                ));
            }
        }
        Ok(())
    }

    /// Refuses request times outside the horizon of the server clock, naming the field. Only
    /// new requests are judged so (by the handler, before the request is logged): the bound
    /// moves with the clock and the setting, and a request some earlier version logged must
    /// replay as it was answered.
    ///
    /// `earliest` no earlier than server time 0 and no later than now + [`Core::horizon`];
    /// `latest` no later than now + horizon (both finite); and a dropoff that is not the pickup
    /// (names as the map spells them, so two spellings of one place are one place): a request
    /// to carry something to where it is is a mistake, which the planner would otherwise
    /// "deliver" on the spot.
    pub fn admit_request(&self, t: f64, s: &ItemSpec) -> Result<(), ApiError> {
        if s.pickup == s.dropoff {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "dropoff",
                format!(
                    "the dropoff is the pickup ({}): there is nothing to carry; give another dropoff",
                    s.pickup
                ),
            ));
        }
        finite("earliest", s.earliest)?;
        finite("latest", s.latest)?;
        let horizon = self.horizon();
        let last = t + horizon;
        if s.earliest < 0.0 {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "earliest",
                format!(
                    "`earliest` ({}) is before the server clock's time 0 ({}); give a time from 0 (see GET /api/v1/clock), or leave it out for now",
                    crate::humane::seconds(s.earliest),
                    self.time_text(0.0)
                ),
            ));
        }
        for (field, v) in [("earliest", s.earliest), ("latest", s.latest)] {
            if v > last {
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    field,
                    format!(
                        "`{field}` ({}) is {} from now, beyond the horizon of {} (at most {last:.0}, {})",
                        crate::humane::seconds(v),
                        self.span_text(v - t),
                        self.span_text(horizon),
                        self.time_text(last)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Validates a request against the map, the fleet and the clock now (used by `apply`, so
    /// also on replay): node names here, every other rule in the library's
    /// [`baton::online::validate::request`] (every window must end in the future, soft ones
    /// too), whose errors [`Core::request_refused`] turns into the API's codes.
    pub fn check_request(&self, t: f64, s: &ItemSpec) -> Result<(), ApiError> {
        self.node("pickup", &s.pickup)?;
        self.node("dropoff", &s.dropoff)?;
        let item = self.item_of(t, s);
        validate::request(self.sc(), Time(t), &item, Judge::Server)
            .map_err(|e| self.request_refused(t, s, &e))
    }

    /// The API error for a request the library's validator refused: its code, field and a
    /// message in the server's words (times as the server clock shows them).
    fn request_refused(&self, t: f64, s: &ItemSpec, e: &RequestError) -> ApiError {
        let field = e.field();
        match *e {
            RequestError::NotANode { field } => {
                let name = if field == "pickup" { &s.pickup } else { &s.dropoff };
                self.no_place(field, name)
            }
            RequestError::NotFinite { field } => ApiError::invalid(
                code::INVALID_VALUE,
                field,
                format!("`{field}` must be a finite number"),
            ),
            RequestError::InvertedWindow { .. } => ApiError::invalid(
                code::INVERTED_WINDOW,
                field,
                format!(
                    "`latest` ({}, {}) is {} before `earliest` ({}, {}): the window is inverted",
                    s.latest,
                    self.time_text(s.latest),
                    self.span_text(s.earliest - s.latest),
                    s.earliest,
                    self.time_text(s.earliest)
                ),
            ),
            RequestError::PastWindow { .. } => ApiError::invalid(
                code::PAST_WINDOW,
                field,
                format!(
                    "`latest` ({}, {}) passed {} ago: it is {} now (server time {t:.1}, see GET /api/v1/clock)",
                    s.latest,
                    self.time_text(s.latest),
                    self.span_text(t - s.latest),
                    self.time_text(t)
                ),
            ),
            RequestError::Size { size, largest } => ApiError::invalid(
                code::INVALID_VALUE,
                field,
                format!(
                    "`size` is {size}, but it must be from 1 to the largest robot capacity ({largest})"
                ),
            ),
            RequestError::DuplicateItem { .. } | RequestError::DuplicateRobot { .. } => {
                ApiError::conflict(code::DUPLICATE_ID, field, e.reason())
            }
            _ => ApiError::invalid(code::INVALID_VALUE, field, e.reason()),
        }
    }

    /// A robot joining. The id grammar ([`crate::ids`]) and the bounds on capacity, speed and
    /// budget are judged where a registration comes in (the API body, the fleet file), not
    /// here: a robot some earlier version registered with an id outside today's grammar must
    /// still replay, or its work would be lost to the upgrade. This keeps the rules that held
    /// from the first version on.
    fn check_robot(&self, s: &RobotSpec) -> Result<(), ApiError> {
        if s.id.is_empty() || s.id.len() > 64 || s.id.chars().any(|c| c.is_control() || c == '/') {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "id",
                "`id` must be 1 to 64 characters, without `/` or control characters",
            ));
        }
        if self.robot_index(&s.id).is_some() {
            return Err(ApiError::conflict(
                code::DUPLICATE_ID,
                "id",
                format!("a robot {:?} exists already", s.id),
            ));
        }
        self.node("start", &s.start)?;
        if let Some(st) = &s.station {
            self.node("station", st)?;
        }
        if s.capacity == 0 {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "capacity",
                "`capacity` must be at least 1",
            ));
        }
        if !(s.speed.is_finite() && s.speed > 0.0) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "speed",
                "`speed` must be a finite number > 0",
            ));
        }
        if !(s.budget.is_finite() && s.budget >= 0.0) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "budget",
                "`budget` must be a finite number ≥ 0",
            ));
        }
        Ok(())
    }
}
