//! The executed history: what robots reported doing, exported as `baton-plan/1` so that
//! [`baton::check::check_history`] can validate it.
//!
//! Each begun action is recorded once, at the time the robot reported beginning it (clamped to
//! the report's arrival at the server and to the robot's previous action's end, so a robot's
//! entries never go back in time). A transfer is recorded for both robots at the same time when
//! the first half is reported. Visits are not recorded: distance in the exported summary is the
//! distance between consecutive actions, a lower bound on what robots drove.
//!
//! The export adds what the log implies: `died_at` for robots declared dead, `lost`, `rejected`
//! and `cancelled` items from their states, and an End for every live robot — at its station at
//! the time it reported standing there (but no sooner than it could drive there from its last
//! recorded action, which may have been recorded late), or, for a robot still on its way, the
//! earliest time it can get there (a projection).

use baton::format::plan::{ActionEntry, ActionKindWire, PlanFile, RobotPlan, Summary, PLAN_FORMAT};
use baton::map::{leg, Map, NodeId};
use baton::model::{RobotIdx, Scenario};
use baton::online::ItemState;
use baton::schedule::{Action, ActionKind};

/// One robot's executed actions.
#[derive(Clone, Debug, Default)]
struct RobotHist {
    entries: Vec<ActionEntry>,
    died_at: Option<f64>,
}

/// The executed history of every robot.
#[derive(Clone, Debug, Default)]
pub struct History {
    robots: Vec<RobotHist>,
}

fn entry(kind: ActionKindWire, location: Option<String>, time: f64, duration: f64) -> ActionEntry {
    ActionEntry {
        id: None,
        kind,
        item: None,
        partner: None,
        location,
        time,
        duration,
        carried: false,
    }
}

fn kind_wire(k: ActionKind) -> ActionKindWire {
    match k {
        ActionKind::Start => ActionKindWire::Start,
        ActionKind::Retrieve => ActionKindWire::Retrieve,
        ActionKind::Deliver => ActionKindWire::Deliver,
        ActionKind::TransferSend => ActionKindWire::TransferSend,
        ActionKind::TransferReceive => ActionKindWire::TransferReceive,
        ActionKind::End => ActionKindWire::End,
        ActionKind::Return => ActionKindWire::Return,
    }
}

impl History {
    /// Opens robot `r`'s history with its Start.
    pub fn add_robot(&mut self, sc: &Scenario, r: RobotIdx) {
        let robot = &sc.robots[r];
        let start = entry(
            ActionKindWire::Start,
            Some(sc.map.name(robot.start)),
            robot.available_from.0,
            0.0,
        );
        self.robots.push(RobotHist {
            entries: vec![start],
            died_at: None,
        });
    }

    /// The earliest robot `r` can begin an action at `loc`: its last recorded action's end,
    /// plus the drive from there on `base` (the map as built) at the robot's speed. Reported
    /// times come from the robots' clocks and reports reach the server late; a begin earlier
    /// than this (by a clock's jitter) is recorded at this time instead, so the history never
    /// has a robot somewhere sooner than it could drive there.
    pub fn ready_at(&self, sc: &Scenario, base: &dyn Map, r: RobotIdx, loc: Option<NodeId>) -> f64 {
        let Some(last) = self.robots[r].entries.last() else {
            return 0.0;
        };
        let from = last.location.as_deref().and_then(|n| base.node(n));
        last.time + last.duration + leg(base, from, loc).over(sc.robots[r].speed).0
    }

    /// Records action `a` of robot `r` as begun at `time`.
    pub fn record(&mut self, sc: &Scenario, r: RobotIdx, a: &Action, time: f64) {
        let mut e = entry(
            kind_wire(a.kind),
            a.loc.map(|n| sc.map.name(n)),
            time,
            a.dur.0,
        );
        e.id = Some(a.id);
        e.item = a.item.map(|m| sc.items[m].id.clone());
        e.partner = a.partner.map(|p| sc.robots[p].id.clone());
        self.robots[r].entries.push(e);
    }

    /// Robot `r` was declared dead at `t`.
    pub fn died(&mut self, r: RobotIdx, t: f64) {
        self.robots[r].died_at = Some(t);
    }

    /// Robot `r` reported again after being declared dead. `baton-plan/1` has no way to say a
    /// robot came back, so its history continues as if it had not died; items it held then stay
    /// lost (see docs/server.md).
    pub fn back(&mut self, r: RobotIdx) {
        self.robots[r].died_at = None;
    }

    /// The history as `baton-plan/1`, for scenario `sc` (whose map must be the map as built, with
    /// no edges blocked). `standing[r]` is where and since when robot `r` has stood still (from
    /// its reports); `now` bounds projected End times from below.
    pub fn export(
        &self,
        sc: &Scenario,
        base: &dyn Map,
        standing: &[Option<(NodeId, f64)>],
        item_state: impl Fn(usize) -> ItemState,
        now: f64,
    ) -> PlanFile {
        let mut robots = Vec::with_capacity(self.robots.len());
        for (r, h) in self.robots.iter().enumerate() {
            let mut actions = h.entries.clone();
            if h.died_at.is_none() {
                let robot = &sc.robots[r];
                let free = actions.last().map_or(0.0, |e| e.time + e.duration);
                let t = match robot.end {
                    None => free,
                    Some(st) => {
                        // No sooner than it could drive there from its last action, as a
                        // begun action: that action is recorded when its report arrived,
                        // which can be later than it happened.
                        let reach = self.ready_at(sc, base, r, Some(st));
                        match standing.get(r).copied().flatten() {
                            Some((n, since)) if n == st => since.max(reach),
                            _ => reach.max(now),
                        }
                    }
                };
                actions.push(entry(
                    ActionKindWire::End,
                    robot.end.map(|e| base.name(e)),
                    t,
                    0.0,
                ));
            }
            robots.push(RobotPlan {
                id: sc.robots[r].id.clone(),
                actions,
                died_at: h.died_at,
            });
        }
        let mut rejected = Vec::new();
        let mut lost = Vec::new();
        let mut cancelled = Vec::new();
        for (m, it) in sc.items.iter().enumerate() {
            match item_state(m) {
                ItemState::Rejected(_) => rejected.push(it.id.clone()),
                ItemState::Lost(_) => lost.push(it.id.clone()),
                ItemState::Cancelled => cancelled.push(it.id.clone()),
                _ => {}
            }
        }
        let mut plan = PlanFile {
            format: PLAN_FORMAT.to_string(),
            robots,
            rejected,
            lost,
            cancelled,
            summary: Summary::default(),
        };
        plan.summary = baton::format::summary::summarize(sc, &plan);
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::online::ItemState;

    /// A robot whose last action was recorded late (its report arrived after it had driven on)
    /// and that reports standing at its station sooner than it could have driven there from
    /// that action: its End is put where the drive allows, and the history checks.
    #[test]
    fn an_end_reported_sooner_than_the_drive_allows_is_put_where_it_allows() {
        let sc = baton::format::read_scenario(
            r#"{
              "format": "baton-scenario/1",
              "map": { "kind": "grid", "width": 4, "height": 1, "block": 1 },
              "robots": [ { "id": "a", "start": "0,0", "end": "3,0", "capacity": 1, "speed": 1 } ],
              "items": [ { "id": "m", "pickup": "1,0", "dropoff": "2,0", "earliest": 0, "latest": 100 } ]
            }"#,
        )
        .expect("scenario");
        let base = &*sc.map;
        let mut h = History::default();
        h.add_robot(&sc, 0);
        let node = |name: &str| base.node(name).expect("node");
        let act = |kind, loc: &str, id| Action {
            id,
            kind,
            item: Some(0),
            partner: None,
            link: 0,
            loc: Some(node(loc)),
            dur: baton::units::Time(0.0),
            carried: false,
        };
        h.record(&sc, 0, &act(ActionKind::Retrieve, "1,0", 1), 1.0);
        // Recorded at 10, although the robot reached 3,0 (one block on) at 10.5.
        h.record(&sc, 0, &act(ActionKind::Deliver, "2,0", 2), 10.0);
        // The history as exported when the robot reports standing at 3,0 since `t`.
        let standing_since = |t: f64| {
            let standing = [Some((node("3,0"), t))];
            h.export(
                &sc,
                base,
                &standing,
                |_| ItemState::Delivered(baton::units::Time(10.0)),
                t,
            )
        };
        let plan = standing_since(10.5);
        let end = plan.robots[0].actions.last().expect("an End");
        assert_eq!(end.kind, ActionKindWire::End);
        assert_eq!(end.time, 11.0);
        let report = baton::check::check_history(&sc, &plan);
        assert!(report.is_valid(), "{report}");
        // Reported standing there later than the drive allows: that time stands.
        let plan = standing_since(12.5);
        assert_eq!(plan.robots[0].actions.last().map(|e| e.time), Some(12.5));
    }
}
