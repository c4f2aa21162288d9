//! What the API shows: requests, plans, robots, the map, counters and the history, all read
//! from the current state.

use super::{item_id, kind_word, status_of, Core};
use crate::wire::{
    DoorView, EdgeRef, MapView, PlanAction, PlanView, RequestStatus, RequestView, RobotView,
    ScheduleView, Stats, Window,
};
use baton::format::PlanFile;
use baton::map::NodeId;
use baton::model::{ItemIdx, RobotIdx, Scenario};
use baton::online::ItemState;
use baton::schedule::bounds;
use std::sync::Arc;

/// Who is looking, for views scoped by role.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Scope {
    /// The operator: everything.
    All,
    /// A robot.
    Robot(RobotIdx),
    /// A person, by id.
    Person(String),
}

impl Core {
    /// A request as its owner sees it now.
    pub fn request_view(&self, m: ItemIdx) -> RequestView {
        let rec = &self.reqs[m];
        let state = self.planner.item_state(m);
        let status = status_of(state);
        let (robots, pickup, delivery) = self.planner.route_of(m);
        let mut robots: Vec<String> = robots
            .iter()
            .map(|&r| self.robot_id(r).to_string())
            .collect();
        let reason = match state {
            ItemState::Rejected(why) => Some(self.reason_text(why)),
            ItemState::Lost(r) => Some(format!("aboard robot {} when it died", self.robot_id(*r))),
            _ => None,
        };
        if let ItemState::Held(r) | ItemState::Returning(r) = state {
            let id = self.robot_id(*r).to_string();
            if !robots.contains(&id) {
                robots.insert(0, id);
            }
        }
        let delivery_time = match state {
            ItemState::Delivered(t) => Some(rec.delivered_at.unwrap_or(t.0)),
            _ => delivery.map(|t| t.0),
        };
        RequestView {
            id: item_id(m),
            accepted: !matches!(state, ItemState::Rejected(_)) || rec.answer.accepted,
            status,
            reason,
            robots,
            pickup_time: rec.picked_at.or(pickup.map(|t| t.0)),
            delivery_time,
            pickup: rec.spec.pickup.clone(),
            dropoff: rec.spec.dropoff.clone(),
            earliest: rec.spec.earliest,
            latest: rec.spec.latest,
            window: if rec.spec.hard {
                Window::Hard
            } else {
                Window::Soft
            },
            size: rec.spec.size,
            created: rec.created,
            handovers: rec.handovers,
            by: rec.person.clone(),
        }
    }

    /// Every request, optionally only one person's and only some statuses.
    pub fn requests(
        &self,
        person: Option<&str>,
        status: Option<&[RequestStatus]>,
    ) -> Vec<RequestView> {
        (0..self.reqs.len())
            .filter(|&m| person.is_none_or(|p| self.reqs[m].person == p))
            .filter(|&m| status.is_none_or(|s| s.contains(&status_of(self.planner.item_state(m)))))
            .map(|m| self.request_view(m))
            .collect()
    }

    /// Robot `r`'s plan as it should drive it.
    pub fn plan_view(&self, r: RobotIdx, now: f64) -> PlanView {
        let sc = self.sc();
        let plan = &self.planner.schedule().plans[r];
        let mut actions = Vec::with_capacity(plan.actions.len());
        let mut held = Vec::new();
        for (i, a) in plan.actions.iter().enumerate() {
            if a.carried {
                held.extend(a.item.map(item_id));
                continue;
            }
            let (lo, _) = bounds(sc, r, a, plan.start_time);
            let time = plan.times.get(i).map_or(now, |t| t.0);
            actions.push(PlanAction {
                id: a.id,
                kind: kind_word(a.kind).to_string(),
                item: a.item.map(item_id),
                partner: a.partner.map(|p| sc.robots[p].id.clone()),
                location: a.loc.map(|n| sc.map.name(n)),
                time: if time.is_finite() { time } else { now },
                not_before: if lo.0.is_finite() { lo.0 } else { 0.0 },
                duration: a.dur.0,
                partner_ready: a.kind.is_transfer() && self.partner_ready(r, a),
            });
        }
        PlanView {
            robot: sc.robots[r].id.clone(),
            revision: self.bots[r].revision,
            now,
            map_revision: self.map_rev,
            active: plan.active,
            alive: self.planner.is_alive(r),
            paused: self.bots[r].paused,
            held,
            actions,
        }
    }

    /// Every plan.
    pub fn schedule_view(&self, now: f64) -> ScheduleView {
        self.schedule_view_for(&Scope::All, now)
    }

    /// The plans, as much of them as `scope` may see: the operator every plan; a robot its own
    /// plan and, of each partner's plan, the hand-overs with it; a person the actions on their
    /// own requests (plans with none are left out).
    pub fn schedule_view_for(&self, scope: &Scope, now: f64) -> ScheduleView {
        let mut plans = Vec::new();
        for r in 0..self.bots.len() {
            let mut view = self.plan_view(r, now);
            match scope {
                Scope::All => {}
                Scope::Robot(me) if *me == r => {}
                Scope::Robot(me) => {
                    let me = self.robot_id(*me);
                    view.actions.retain(|a| a.partner.as_deref() == Some(me));
                    view.held.clear();
                    if view.actions.is_empty() {
                        continue;
                    }
                }
                Scope::Person(p) => {
                    let mine = |item: &Option<String>| {
                        item.as_deref()
                            .and_then(super::parse_item_id)
                            .is_some_and(|m| m < self.reqs.len() && self.reqs[m].person == *p)
                    };
                    view.actions.retain(|a| mine(&a.item));
                    view.held.retain(|h| mine(&Some(h.clone())));
                    if view.actions.is_empty() && view.held.is_empty() {
                        continue;
                    }
                }
            }
            plans.push(view);
        }
        ScheduleView {
            now,
            last_event: self.event_seq,
            plans,
        }
    }

    /// A robot's status.
    pub fn robot_view(&self, r: RobotIdx) -> RobotView {
        let sc = self.sc();
        let robot = &sc.robots[r];
        let bot = &self.bots[r];
        let status = if !self.planner.is_alive(r) {
            "dead"
        } else if bot.decommissioned {
            "decommissioned"
        } else {
            "working"
        };
        let node = bot.at.map_or(robot.start, |(n, _)| n);
        let drive = bot.drive.filter(|_| matches!(bot.at, Some((_, true))));
        RobotView {
            id: robot.id.clone(),
            status: status.to_string(),
            node: sc.map.name(node),
            last_heard: bot.last_heard,
            revision: bot.revision,
            held: self.plan_view(r, self.last_t).held,
            capacity: robot.capacity,
            speed: robot.speed,
            moving: drive.is_some(),
            from: drive.map(|(f, _, _)| sc.map.name(f)),
            departed: drive.map(|(_, d, _)| d),
            arrival: drive.map(|(_, _, a)| a),
            paused: bot.paused,
            reachable: !self.planner.is_unreachable(r),
        }
    }

    /// The map robots drive now.
    pub fn map_view(&self) -> MapView {
        let sc = self.sc();
        let current = Scenario {
            map: Arc::clone(&sc.map),
            transfer_points: sc.transfer_points.clone(),
            stations: sc.stations.clone(),
            params: sc.params.clone(),
            robots: Vec::new(),
            items: Vec::new(),
        };
        let json = baton::format::write_scenario(&current);
        let map = serde_json::from_str::<serde_json::Value>(&json)
            .ok()
            .and_then(|v| v.get("map").cloned())
            .unwrap_or(serde_json::Value::Null);
        MapView {
            revision: self.map_rev,
            map,
            blocked: self
                .blocked
                .iter()
                .map(|&(a, b)| EdgeRef {
                    from: self.base.name(a),
                    to: self.base.name(b),
                })
                .collect(),
            doors: self.door_views(),
        }
    }

    fn door_views(&self) -> Vec<DoorView> {
        let Some(l) = self.base.layout() else {
            return Vec::new();
        };
        l.doors
            .iter()
            .map(|d| DoorView {
                name: d.name.clone(),
                closed: self.closed_doors().contains(&d.name),
                edges: d
                    .edges
                    .iter()
                    .map(|&(a, b)| EdgeRef {
                        from: self.base.name(a),
                        to: self.base.name(b),
                    })
                    .collect(),
            })
            .collect()
    }

    /// Counters.
    pub fn stats(&self, now: f64) -> Stats {
        let mut s = Stats {
            now,
            requests: self.reqs.len(),
            log_entries: self.ops,
            ..Stats::default()
        };
        for m in 0..self.reqs.len() {
            let st = status_of(self.planner.item_state(m));
            if st != RequestStatus::Rejected {
                s.accepted += 1;
            }
            match st {
                RequestStatus::Rejected => s.rejected += 1,
                RequestStatus::Delivered => s.delivered += 1,
                RequestStatus::Cancelled => s.cancelled += 1,
                RequestStatus::Lost => s.lost += 1,
                _ => {}
            }
            s.live += usize::from(st.is_live());
        }
        for r in 0..self.bots.len() {
            if !self.planner.is_alive(r) {
                s.robots_dead += 1;
            } else if !self.bots[r].decommissioned {
                s.robots_working += 1;
            }
        }
        s
    }

    /// The executed history as `baton-plan/1` (see [`History::export`]).
    pub fn history(&self, now: f64) -> PlanFile {
        let standing: Vec<Option<(NodeId, f64)>> =
            self.bots.iter().map(|b| b.standing_since).collect();
        let sc = self.scenario();
        self.history.export(
            &sc,
            &*self.base,
            &standing,
            |m| self.planner.item_state(m).clone(),
            now,
        )
    }

    /// The scenario the history is checked against: the map as built (no blocked edges), the
    /// robots and every item requested, as `baton-scenario/1`.
    pub fn scenario(&self) -> Scenario {
        let mut sc = self.planner.scenario().clone();
        sc.map = Arc::clone(&self.base);
        sc
    }
}
