//! Robot reports are claims: each is checked against the plan (order, custody, hand-overs),
//! the map (edges, reachability at the robot's speed) and the clock before it changes anything.
//! A refused report changes nothing, not even the robot's last-heard time.
//!
//! The rules (docs/server.md, "Robot reports"), with [`super::ReportRules`] giving the tolerances:
//! - **Order**: the actions reported begun (new ones; an action already recorded is a retry and
//!   is skipped) must be the robot's next planned actions, in plan order (`not_next_action`), and
//!   still in its plan (`action_not_in_plan`). Start, End and carried Retrieves are not reported.
//! - **Custody**: a Retrieve only of an item waiting at its pickup; a Deliver, Return or
//!   hand-over send only of an item the robot holds at that point of the report (`not_holding`);
//!   a hand-over half only while the partner stands at the meeting point with the other half
//!   next (`partner_not_ready`). Each action's place is its planned place (the item's pickup,
//!   dropoff or the meeting point), so the robot must have been there (below).
//! - **Physics**: from where it was last known (the node it stood at, or drove to, at its last
//!   report) the robot must have been able to reach each action's place by the action's time,
//!   and its reported position by now, at its speed with `speed_tolerance` and
//!   `clock_tolerance` to spare (`unreachable`); a drive is along an edge of the map
//!   (`no_such_edge`) and arrives no sooner than the edge's length allows.
//! - **Zone**: a zone-bound robot's reported node (and the node a drive leaves) lies in its zone
//!   (`outside_zone`).
//! - **Clock**: a begun action's time lies between the robot's previous report and now, in
//!   order; `busy_until` and an arrival lie no earlier than the previous report and no later
//!   than `horizon` after now, with `clock_tolerance` either side (`time_out_of_range`).
//!
//! During a replay of the stored log the claims were judged when they were made and are
//! trusted (`Core::replaying`); order and structure are checked again all the same.

use super::{item_id, kind_word, Core};
use crate::error::{code, ApiError};
use crate::ops::ReportSpec;
use baton::map::{leg, MapKind, NodeId};
use baton::model::{ItemIdx, RobotIdx};
use baton::online::ItemState;
use baton::schedule::{Action, ActionKind};

use super::check::finite;

/// Where a robot can be: at `node` from time `time` on (it may then drive on).
#[derive(Clone, Copy, Debug)]
pub(super) struct Whereabouts {
    pub node: NodeId,
    pub time: f64,
}

impl Core {
    pub(super) fn check_report(&self, t: f64, rep: &ReportSpec) -> Result<(), ApiError> {
        let r = self.robot(&rep.robot)?;
        let field_at = if rep.moving { "position.next" } else { "node" };
        let at = self.node(field_at, &rep.at)?;
        let from = match &rep.from {
            Some(f) => Some(self.node("position.node", f)?),
            None => None,
        };
        let ready_field = if rep.moving {
            "position.arrival"
        } else {
            "busy_until"
        };
        finite(ready_field, rep.ready_at)?;
        for (i, &(_, time)) in rep.done.iter().enumerate() {
            finite(&format!("done[{i}].time"), time)?;
        }
        let begun = self.begun_in_order(r, rep)?;
        self.custody(r, &begun)?;
        if !self.replaying {
            self.inside_zone(r, field_at, at)?;
            if let Some(f) = from {
                self.inside_zone(r, "position.node", f)?;
            }
            self.physics(t, r, rep, at, from, &begun)?;
        }
        Ok(())
    }

    /// Refuses a zone-bound robot's claim to stand at, leave or drive to a node outside its
    /// zone: its plans never go there, so such a report is as impossible as a teleport.
    fn inside_zone(&self, r: RobotIdx, field: &str, n: NodeId) -> Result<(), ApiError> {
        let Some(zone) = &self.sc().robots[r].zone else {
            return Ok(());
        };
        if zone.contains(n) {
            return Ok(());
        }
        Err(ApiError::conflict(
            code::OUTSIDE_ZONE,
            field,
            format!(
                "robot {} reported being at {}, outside its {}: a zone-bound robot never leaves its zone",
                self.robot_id(r),
                self.base.name(n),
                zone.label()
            ),
        ))
    }

    /// The report's new actions (retries and auto-recorded hand-over halves skipped), each
    /// with its index in `done` and its time, checked to be the robot's next planned actions.
    fn begun_in_order(
        &self,
        r: RobotIdx,
        rep: &ReportSpec,
    ) -> Result<Vec<(usize, Action, f64)>, ApiError> {
        let plan = &self.planner.schedule().plans[r];
        let mut upcoming = plan.actions.iter().skip(1).filter(|a| !a.carried);
        let mut begun = Vec::new();
        for (i, &(id, time)) in rep.done.iter().enumerate() {
            let field = format!("done[{i}].action");
            if rep.done[..i].iter().any(|d| d.0 == id) {
                continue; // listed twice in one report
            }
            match self.done_ids.get(&id) {
                // A retry (the same action at the same time), or the other half of a
                // hand-over its partner reported: already recorded.
                Some(None) => continue,
                Some(Some(at)) if (at - time).abs() <= self.rules.clock_tolerance => continue,
                Some(Some(at)) => {
                    return Err(ApiError::conflict(
                        code::ALREADY_DONE,
                        field,
                        format!(
                            "action {id} was reported begun at server time {at:.1}; it cannot be begun again at {time:.1}"
                        ),
                    ))
                }
                None => {}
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
            let next = upcoming.next();
            if next.map(|n| n.id) != Some(id) {
                let expected = next.map_or_else(
                    || "nothing".to_string(),
                    |n| format!("action {} ({})", n.id, self.describe(n)),
                );
                return Err(ApiError::conflict(
                    code::NOT_NEXT_ACTION,
                    field,
                    format!(
                        "action {id} ({}) is not robot {}'s next action: next is {expected}; begin actions in plan order (revision {})",
                        self.describe(a),
                        rep.robot,
                        self.bots[r].revision
                    ),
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
            begun.push((i, *a, time));
        }
        Ok(begun)
    }

    /// An action in words: `retrieve m3 at mailroom`.
    fn describe(&self, a: &Action) -> String {
        let mut s = kind_word(a.kind).to_string();
        if let Some(m) = a.item {
            s.push(' ');
            s.push_str(&item_id(m));
        }
        if let Some(n) = a.loc {
            s.push_str(" at ");
            s.push_str(&self.base.name(n));
        }
        s
    }

    /// Custody through the report: what the robot holds before each begun action allows it.
    fn custody(&self, r: RobotIdx, begun: &[(usize, Action, f64)]) -> Result<(), ApiError> {
        let mut held: Vec<ItemIdx> = self.planner.schedule().plans[r]
            .actions
            .iter()
            .filter(|a| a.carried)
            .filter_map(|a| a.item)
            .collect();
        for &(i, a, _) in begun {
            let Some(m) = a.item else { continue };
            let field = format!("done[{i}].action");
            let refuse = |why: String| {
                Err(ApiError::conflict(
                    code::NOT_HOLDING,
                    field.clone(),
                    format!("action {} ({}): {why}", a.id, self.describe(&a)),
                ))
            };
            match a.kind {
                ActionKind::Retrieve => {
                    if !matches!(self.planner.item_state(m), ItemState::Planned)
                        || held.contains(&m)
                    {
                        return refuse(format!("{} is not waiting to be picked up", item_id(m)));
                    }
                    held.push(m);
                }
                ActionKind::TransferReceive => held.push(m),
                ActionKind::Deliver | ActionKind::Return | ActionKind::TransferSend => {
                    let Some(k) = held.iter().position(|&h| h == m) else {
                        return refuse(format!(
                            "robot {} does not hold {}",
                            self.robot_id(r),
                            item_id(m)
                        ));
                    };
                    held.swap_remove(k);
                }
                ActionKind::Start | ActionKind::End => {}
            }
        }
        Ok(())
    }

    /// Where robot `r` was last known to be (see the module docs) and the earliest it can have
    /// been there: its anchor once it has reported (`BotRec::anchor`); never heard from, at its
    /// start from the time its plan starts.
    pub(super) fn last_known(&self, r: RobotIdx) -> Whereabouts {
        let plan = &self.planner.schedule().plans[r];
        match self.bots[r].anchor {
            Some((node, time)) => Whereabouts { node, time },
            None => Whereabouts {
                node: plan.actions[0].loc.unwrap_or(self.sc().robots[r].start),
                time: plan.start_time.0,
            },
        }
    }

    /// Where robot `r`, last known at `w`, is known to be once it has been at `node` at `time`
    /// (a claim the checks accepted): there, no sooner than it could have driven from `w`.
    pub(super) fn advance(
        &self,
        r: RobotIdx,
        w: Whereabouts,
        node: NodeId,
        time: f64,
    ) -> Whereabouts {
        Whereabouts {
            node,
            time: time.max(w.time + self.drive_time(r, w.node, node)),
        }
    }

    /// The anchor a report leaves robot `r` with, `w` being where its begun actions left it
    /// and `t` now: standing at `at`, there from now or from when it could first get there
    /// if later; driving a new edge out of `from`, that node and its departure, now or when it
    /// could first be there if later; still on the edge of its previous report, that edge's
    /// anchor.
    ///
    /// Why no tolerance is taken off: the checks accept a claim up to `clock_tolerance` early
    /// (clocks and networks are not exact), and an anchor set to the claim's time would let
    /// the next claim be early by as much again — a robot reporting each departure at the
    /// first moment the check allows gains the tolerance once per edge and covers a route
    /// several times faster than it can drive (found 2026-12-25: 46 m in 12.4 s at 0.7 m/s on
    /// the office floor). The anchor is the physical bound instead, so the tolerance is
    /// granted once against it, however many reports follow.
    pub(super) fn anchor_after(
        &self,
        r: RobotIdx,
        w: Whereabouts,
        t: f64,
        (at, moving): (NodeId, bool),
        from: Option<NodeId>,
    ) -> (NodeId, f64) {
        let bot = &self.bots[r];
        match (moving, from) {
            (true, Some(f)) => match bot.anchor {
                Some(a) if a.0 == f && bot.drives(f, at) => a,
                _ => (f, self.advance(r, w, f, t).time),
            },
            _ => (at, self.advance(r, w, at, t).time),
        }
    }

    /// The shortest time robot `r` needs from `a` to `b`, allowing for the speed tolerance.
    fn drive_time(&self, r: RobotIdx, a: NodeId, b: NodeId) -> f64 {
        let speed = self.sc().robots[r].speed * (1.0 + self.rules.speed_tolerance);
        leg(&*self.base, Some(a), Some(b)).0 / speed
    }

    /// Refuses a claim to be at `node` at `time` that robot `r`, `w` before, cannot make.
    fn reachable(
        &self,
        r: RobotIdx,
        w: Whereabouts,
        node: NodeId,
        time: f64,
        field: &str,
        what: &str,
    ) -> Result<(), ApiError> {
        let need = self.drive_time(r, w.node, node);
        if w.time + need <= time + self.rules.clock_tolerance {
            return Ok(());
        }
        Err(ApiError::conflict(
            code::UNREACHABLE,
            field,
            format!(
                "robot {} cannot {what} {} by server time {time:.1}: it was at {} at {:.1}, and the drive takes at least {:.1} s at its speed",
                self.robot_id(r),
                self.base.name(node),
                self.base.name(w.node),
                w.time,
                need
            ),
        ))
    }

    /// Whether a robot may drive straight from `a` to `b` on the map (any pair on a
    /// Euclidean map).
    fn drivable(&self, a: NodeId, b: NodeId) -> bool {
        a != b && (self.base.kind() == MapKind::Euclidean || self.has_edge(a, b))
    }

    fn time_window(
        &self,
        field: &str,
        time: f64,
        lo: f64,
        hi: f64,
        what: &str,
    ) -> Result<(), ApiError> {
        let tol = self.rules.clock_tolerance;
        if time >= lo - tol && time <= hi + tol {
            return Ok(());
        }
        Err(ApiError::invalid(
            code::TIME_OUT_OF_RANGE,
            field,
            format!(
                "`{field}` is {time:.1}, but {what} must lie between {lo:.1} and {hi:.1} on the server clock (± {tol} s; see GET /api/v1/clock)"
            ),
        ))
    }

    /// Refuses a pickup begun before its item is ready (its window's `earliest`, less the clock
    /// tolerance): the planner never plans one so, the simulated robots and the VDA 5050
    /// bridge hold a robot at a pickup until then, and the executed history would break the
    /// item's window.
    fn not_before_ready(&self, a: &Action, time: f64, field: &str) -> Result<(), ApiError> {
        let (ActionKind::Retrieve, Some(m)) = (a.kind, a.item) else {
            return Ok(());
        };
        let ready = self.sc().items[m].earliest.0;
        let tol = self.rules.clock_tolerance;
        if time >= ready - tol {
            return Ok(());
        }
        Err(ApiError::invalid(
            code::TIME_OUT_OF_RANGE,
            field,
            format!(
                "`{field}` is {time:.1}, but {} is ready for pickup only from {ready:.1} on the server clock (± {tol} s; its window's earliest): wait at the pickup until then",
                item_id(m)
            ),
        ))
    }

    /// The clock and the map: times in their window, each place reachable in time, drives
    /// along edges no faster than the robot can go.
    fn physics(
        &self,
        t: f64,
        r: RobotIdx,
        rep: &ReportSpec,
        at: NodeId,
        from: Option<NodeId>,
        begun: &[(usize, Action, f64)],
    ) -> Result<(), ApiError> {
        let mut w = self.last_known(r);
        // Nothing it reports may lie before its previous report (never heard: its plan's start).
        let mut since = self.bots[r].last_heard.unwrap_or(t.min(w.time));
        for &(i, a, time) in begun {
            let field = format!("done[{i}].time");
            self.time_window(
                &field,
                time,
                since,
                t,
                "an action's time (after the robot's previous report or action, not after now)",
            )?;
            self.not_before_ready(&a, time, &field)?;
            if let Some(n) = a.loc {
                let what = format!("begin action {} ({}) at", a.id, self.describe(&a));
                self.reachable(r, w, n, time, &field, &what)?;
                w = self.advance(r, w, n, time);
            }
            since = since.max(time);
        }
        let horizon = t + self.rules.horizon;
        match from {
            Some(f) => {
                let field_next = "position.next";
                if !self.drivable(f, at) {
                    return Err(ApiError::invalid(
                        code::NO_SUCH_EDGE,
                        field_next,
                        format!(
                            "the map has no edge from {} to {}: report the next node along an edge",
                            self.base.name(f),
                            self.base.name(at)
                        ),
                    ));
                }
                self.reachable(r, w, f, t, "position.node", "be driving from")?;
                // It reaches `at` no sooner than leaving `f` and driving the edge at its
                // speed. A drive reported before (a heartbeat on a long edge) left when its
                // anchor says; a new one leaves now (robots report each departure), or when it
                // could first be at `f` if that is later (`anchor_after`).
                let left = self.anchor_after(r, w, t, (at, true), Some(f)).1;
                let soonest = left + self.drive_time(r, f, at);
                self.time_window(
                    "position.arrival",
                    rep.ready_at,
                    soonest.max(since),
                    horizon,
                    "the arrival (no sooner than the edge's length at the robot's speed allows)",
                )?;
            }
            None => {
                self.reachable(r, w, at, t, "node", "stand at")?;
                self.time_window(
                    "busy_until",
                    rep.ready_at,
                    since.min(t),
                    horizon,
                    "`busy_until` (not before the robot's previous report, within the horizon)",
                )?;
            }
        }
        Ok(())
    }
}
