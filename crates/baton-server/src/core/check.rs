//! Validation: every op is checked against the current state before it changes anything, so a
//! refused op leaves no trace and an accepted one is what gets logged.

use super::{kind_word, status_of, Core};
use crate::error::{code, ApiError};
use crate::ops::{ItemSpec, Op, ReportSpec, RobotSpec};
use baton::map::{MapKind, NodeId};
use baton::online::ItemState;
use baton::schedule::ActionKind;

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
            Op::Tick => Ok(()),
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
                    return Err(ApiError::conflict(
                        code::CONFLICT,
                        "to",
                        format!("the edge {from} – {to} is not blocked"),
                    ));
                }
                Ok(())
            }
        }
    }

    fn has_edge(&self, a: NodeId, b: NodeId) -> bool {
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

    /// Validates a new request (used by the handler before hashing, and by `apply`).
    pub fn check_request(&self, t: f64, s: &ItemSpec) -> Result<(), ApiError> {
        self.node("pickup", &s.pickup)?;
        self.node("dropoff", &s.dropoff)?;
        finite("earliest", s.earliest)?;
        finite("latest", s.latest)?;
        if s.latest < s.earliest {
            return Err(ApiError::invalid(
                code::INVERTED_WINDOW,
                "latest",
                format!(
                    "`latest` ({}) is before `earliest` ({}): the window is inverted",
                    s.latest, s.earliest
                ),
            ));
        }
        if s.latest < t {
            return Err(ApiError::invalid(
                code::PAST_WINDOW,
                "latest",
                format!(
                    "`latest` ({}) has already passed (server time is {t:.1}); see GET /api/v1/clock",
                    s.latest
                ),
            ));
        }
        let max_cap = self
            .sc()
            .robots
            .iter()
            .map(|r| r.capacity)
            .max()
            .unwrap_or(0);
        if s.size == 0 || s.size > max_cap.max(1) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "size",
                format!(
                    "`size` is {}, but it must be from 1 to the largest robot capacity ({max_cap})",
                    s.size
                ),
            ));
        }
        Ok(())
    }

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

    fn check_report(&self, t: f64, rep: &ReportSpec) -> Result<(), ApiError> {
        let r = self.robot(&rep.robot)?;
        self.node("node", &rep.at)?;
        if let Some(f) = &rep.from {
            self.node("position.node", f)?;
        }
        finite("ready_at", rep.ready_at)?;
        let plan = &self.planner.schedule().plans[r];
        for (i, &(id, time)) in rep.done.iter().enumerate() {
            let field = format!("done[{i}].action");
            finite(&format!("done[{i}].time"), time)?;
            if self.done_ids.contains(&id) || rep.done[..i].iter().any(|d| d.0 == id) {
                continue; // a retry, or the other half of a transfer: already recorded
            }
            let Some(a) = plan.actions.iter().find(|a| a.id == id) else {
                return Err(ApiError::conflict(
                    code::ACTION_NOT_IN_PLAN,
                    field,
                    format!(
                        "action {id} is not in robot {}'s plan (revision {}): treat it as not done and fetch the plan again",
                        rep.robot, self.bots[r].revision
                    ),
                ));
            };
            if matches!(a.kind, ActionKind::Start | ActionKind::End) || a.carried {
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    field,
                    format!("action {id} is a {} and is not reported", kind_word(a.kind)),
                ));
            }
            if a.kind.is_transfer() && !self.partner_ready(r, a) {
                return Err(ApiError::conflict(
                    code::PARTNER_NOT_READY,
                    field,
                    format!(
                        "transfer {id}: the partner is not at {} with this transfer next",
                        a.loc.map(|n| self.base.name(n)).unwrap_or_default()
                    ),
                ));
            }
        }
        let _ = t;
        Ok(())
    }
}
