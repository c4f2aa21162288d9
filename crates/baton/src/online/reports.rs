//! What robots tell the planner: [`Planner::advance`] takes their reports (begun actions leave
//! the plans, Starts move to where and when each robot is free), then finds the robots that are
//! late on their plans (delayed) or silent (dead); [`Planner::resume`] after a server outage;
//! [`Planner::set_unreachable`] for robots the planner cannot hear for a while.
//! Start reading at `advance`.

use super::{Event, ItemState, Planner, RobotState};
use crate::insert::fixed_prefix;
use crate::model::{ItemIdx, RobotIdx};
use crate::schedule::{Action, ActionId, ActionKind};
use crate::stn::refresh_all;
use crate::units::Time;

/// The planned times of one reporting robot's actions before its report.
struct PlannedTimes {
    robot: RobotIdx,
    times: Vec<(ActionId, Time)>,
}

/// A robot's next action as delay detection sees it ([`Planner::next_leg`]).
struct NextLeg {
    id: ActionId,
    /// Its planned time now.
    planned: Time,
    /// The earliest the robot can begin it on its own.
    own: Time,
    /// From the robot being free to beginning it: the last fixed action's duration and the drive.
    drive: Time,
    /// A hand-over the robot stands ready for: it waits for its partner, it is not late.
    waits_for_partner: bool,
}

impl Planner {
    /// Takes robots' reports at time `now` (see the module docs); returns what happened,
    /// including the revisions that delays and deaths caused.
    ///
    /// In order: the reports (begun actions leave the plans, Starts move), carried items and
    /// times rebuilt, held items without a release in their holder's plan re-planned, delayed
    /// robots handled, silent ones declared dead.
    pub fn advance(&mut self, now: Time, states: &[RobotState]) -> Vec<Event> {
        let mut events = Vec::new();
        if now > self.now {
            self.now = now;
        }
        let now = self.now;
        let before = self.versions();
        let nr = self.sc.robots.len();
        // Planned times of each reporting robot's actions before its report, for delay detection.
        let planned_before: Vec<PlannedTimes> = states
            .iter()
            .filter(|st| st.robot < nr)
            .map(|st| {
                let p = &self.sched.plans[st.robot];
                let ts = p.actions.iter().map(|a| a.id).zip(p.times.iter().copied());
                PlannedTimes {
                    robot: st.robot,
                    times: ts.collect(),
                }
            })
            .collect();
        let touched = self.take_reports(now, states, &mut events);
        self.rebuild_carried();
        let _ = refresh_all(&self.sc, &mut self.sched, self.auction.stn());
        self.replan_orphans();
        for r in self.delayed_robots(now, &touched, &planned_before) {
            events.push(Event::Delayed { robot: r });
            self.lateness.excuse(r, now);
            self.robot_delayed(r);
        }
        // Deaths: robots silent for too long (not those the planner cannot hear).
        for r in 0..nr {
            if self.alive[r]
                && self.sched.plans[r].active
                && !self.unreachable[r]
                && now - self.last_heard[r] > self.cfg.dead_timeout
            {
                events.extend(self.robot_dead(r));
            }
        }
        self.note_new_ids();
        let revised = self.changed_since(&before);
        self.auction.plans_reported(&self.sc, &self.sched, &revised);
        if !revised.is_empty() {
            events.push(Event::Revised { robots: revised });
        }
        events
    }

    /// Applies each report: the robot is heard (and back, if it was dead), its begun actions
    /// are completed and its Start moves to where and when it is free. Returns the robots that
    /// reported, in report order.
    fn take_reports(
        &mut self,
        now: Time,
        states: &[RobotState],
        events: &mut Vec<Event>,
    ) -> Vec<RobotIdx> {
        let nr = self.sc.robots.len();
        let mut touched = Vec::new();
        for st in states {
            let r = st.robot;
            if r >= nr {
                continue;
            }
            self.last_heard[r] = now;
            if !self.alive[r] {
                self.alive[r] = true;
                self.sched.plans[r].active = true;
                events.push(Event::Back { robot: r });
            }
            for &id in &st.done {
                self.complete(r, id, events);
            }
            let plan = &mut self.sched.plans[r];
            // Only the Start moves: refresh compares times and costs, so a robot on schedule
            // keeps its tail version (and the bids that depend only on it).
            let start_time = st.ready_at.max(now);
            if plan.actions[0].loc != Some(st.at) || plan.start_time != start_time {
                plan.actions[0].loc = Some(st.at);
                plan.start_time = start_time;
                plan.start_dirty = true;
            }
            touched.push(r);
        }
        touched
    }

    /// A held item whose release is not in its holder's plan gets one.
    fn replan_orphans(&mut self) {
        let orphans: Vec<ItemIdx> = (0..self.items.len())
            .filter(|&m| match self.items[m] {
                ItemState::Held(h) => !self.sched.plans[h]
                    .actions
                    .iter()
                    .any(|a| a.item == Some(m) && !a.carried && a.kind.load_sign() < 0),
                _ => false,
            })
            .collect();
        if !orphans.is_empty() {
            self.replan(orphans);
        }
    }

    /// Delays: the working robots further behind what their plans promised than
    /// [`PlannerConfig::delay_threshold`](super::PlannerConfig::delay_threshold) (see [`lateness`](super::lateness)). A robot that reported (in
    /// `touched`) is judged on its report, the others on an estimate at `now`.
    fn delayed_robots(
        &mut self,
        now: Time,
        touched: &[RobotIdx],
        planned_before: &[PlannedTimes],
    ) -> Vec<RobotIdx> {
        let mut delayed = Vec::new();
        for r in 0..self.sc.robots.len() {
            if !self.alive[r] || !self.sched.plans[r].active || self.unreachable[r] {
                continue;
            }
            let reported = touched.contains(&r);
            let Some(next) = self.next_leg(r, if reported { Time::ZERO } else { now }) else {
                continue;
            };
            if next.waits_for_partner {
                continue;
            }
            let planned = planned_before
                .iter()
                .find(|p| p.robot == r)
                .and_then(|p| p.times.iter().find(|(id, _)| *id == next.id))
                .map_or(next.planned, |&(_, t)| t);
            let fair = self.lateness.fair(r, next.id, planned, next.drive);
            let late = if reported {
                self.lateness.report(r, next.own, fair)
            } else {
                self.lateness.estimate(r, next.own, fair)
            };
            if late > self.cfg.delay_threshold {
                delayed.push(r);
            }
        }
        delayed
    }

    /// Robot `r`'s next action to begin (the first after its Start and carried Retrieves, not
    /// its End), with the earliest it can begin it on its own when it can begin nothing before
    /// `floor` (see [`lateness`](super::lateness)).
    fn next_leg(&self, r: RobotIdx, floor: Time) -> Option<NextLeg> {
        let plan = &self.sched.plans[r];
        let first = fixed_prefix(&plan.actions) + 1;
        if first + 1 >= plan.actions.len() {
            return None; // nothing left but End
        }
        let (a, prev) = (&plan.actions[first], &plan.actions[first - 1]);
        let drive = prev.dur.0 + self.sc.metric(r).leg(prev.loc, a.loc).0 / self.sc.robots[r].speed;
        let free = plan.times[first - 1].max(floor);
        let here_and_free = prev.loc == a.loc && free.0 + prev.dur.0 <= self.now.0;
        Some(NextLeg {
            id: a.id,
            planned: plan.times[first],
            own: Time(free.0 + drive),
            drive: Time(drive),
            waits_for_partner: a.kind.is_transfer() && here_and_free,
        })
    }

    /// The planner resumes at `now` after an outage (the server was down, or could not hear
    /// the robots): every robot's silence and lateness are judged only on time from `now` on,
    /// with `slack` more for robots to notice and reconnect (a client retrying with back-off),
    /// so the outage itself declares nobody dead or delayed. Plans are unchanged. Every robot
    /// marked unreachable ([`Planner::set_unreachable`]) is reachable again.
    pub fn resume(&mut self, now: Time, slack: Time) {
        if now > self.now {
            self.now = now;
        }
        let from = self.now + slack.max(Time::ZERO);
        for r in 0..self.sc.robots.len() {
            self.last_heard[r] = self.last_heard[r].max(from);
            self.lateness.excuse(r, from);
            self.unreachable[r] = false;
        }
    }

    /// Marks robot `r` unreachable (`on`) or reachable again: the planner cannot hear it
    /// through no fault of its own (a broker outage between the server and some robots).
    /// While it is marked, [`Planner::advance`] judges neither its silence nor its lateness,
    /// so it is never declared dead or delayed for them (reports it still sends are taken;
    /// an operator may still declare it dead). Marking it reachable again excuses it as
    /// [`Planner::resume`] does every robot: its silence and lateness are judged only on time
    /// from the planner's time plus `slack` on. Marking a robot that is not marked
    /// unreachable reachable changes nothing (so it cannot keep a silent robot alive). Plans
    /// are unchanged; the time is the planner's ([`Planner::now`]): advance it first.
    pub fn set_unreachable(&mut self, r: RobotIdx, on: bool, slack: Time) {
        if r >= self.unreachable.len() {
            return;
        }
        let was = std::mem::replace(&mut self.unreachable[r], on);
        if was && !on {
            let from = self.now + slack.max(Time::ZERO);
            self.last_heard[r] = self.last_heard[r].max(from);
            self.lateness.excuse(r, from);
        }
    }

    /// Notes when the action ids made since the last call were made (for delay detection:
    /// a robot is not late on work it was given only now).
    pub(super) fn note_new_ids(&mut self) {
        self.lateness.note_ids(self.sched.next_id, self.now);
    }

    /// Marks action `id` of robot `r` as begun: it leaves the plan and the item changes state.
    fn complete(&mut self, r: RobotIdx, id: ActionId, events: &mut Vec<Event>) {
        let Some(i) = self.sched.plans[r].position(id) else {
            return; // already handled (e.g. the other half of a transfer)
        };
        let a = self.sched.plans[r].actions[i];
        if matches!(a.kind, ActionKind::Start | ActionKind::End) || a.carried {
            return;
        }
        self.sched.plans[r].actions.remove(i);
        self.sched.plans[r].dirty = true;
        let Some(m) = a.item else { return };
        match a.kind {
            ActionKind::Retrieve => {
                self.items.set(m, ItemState::Held(r));
                events.push(Event::PickedUp { item: m, robot: r });
            }
            ActionKind::TransferSend | ActionKind::TransferReceive => {
                let p = a.partner.unwrap_or(r);
                // Both halves happen together: the partner's half is done too.
                if let Some(j) = self.sched.plans[p].link_position(a.link) {
                    self.sched.plans[p].actions.remove(j);
                    self.sched.plans[p].dirty = true;
                }
                let (from, to) = if a.kind == ActionKind::TransferSend {
                    (r, p)
                } else {
                    (p, r)
                };
                self.items.set(m, ItemState::Held(to));
                events.push(Event::Transferred { item: m, from, to });
            }
            ActionKind::Deliver => {
                let late = (self.now - self.sc.items[m].latest).max(Time::ZERO);
                self.items.set(m, ItemState::Delivered(self.now));
                events.push(Event::Delivered {
                    item: m,
                    robot: r,
                    lateness: late,
                });
            }
            ActionKind::Return => {
                self.items.set(m, ItemState::Cancelled);
                events.push(Event::Returned { item: m, robot: r });
            }
            _ => {}
        }
    }

    /// Puts a carried Retrieve right after each robot's Start for every item it holds (and only
    /// those), keeping ids stable.
    fn rebuild_carried(&mut self) {
        let mut aboard: Vec<Vec<ItemIdx>> = vec![Vec::new(); self.sched.plans.len()];
        for (m, st) in self.items.iter().enumerate() {
            if let ItemState::Held(h) | ItemState::Returning(h) = *st {
                aboard[h].push(m);
            }
        }
        for (r, held) in aboard.into_iter().enumerate() {
            let plan = &mut self.sched.plans[r];
            let start_loc = plan.actions[0].loc;
            let mut carried = plan.actions.iter().filter(|a| a.carried);
            let same_items = held
                .iter()
                .all(|&m| carried.next().is_some_and(|a| a.item == Some(m)))
                && carried.next().is_none();
            if same_items {
                // The same items aboard, carried along with the Start: only the Start changed.
                for a in plan
                    .actions
                    .iter_mut()
                    .filter(|a| a.carried && a.loc != start_loc)
                {
                    a.loc = start_loc;
                    plan.start_dirty = true;
                }
                continue;
            }
            let old: Vec<Action> = plan.actions.iter().filter(|a| a.carried).copied().collect();
            plan.actions.retain(|a| !a.carried);
            let mut fresh = Vec::with_capacity(held.len());
            for &m in &held {
                let id = match old.iter().find(|a| a.item == Some(m)) {
                    Some(a) => a.id,
                    None => {
                        self.sched.next_id += 1;
                        self.sched.next_id - 1
                    }
                };
                fresh.push(Action {
                    id,
                    kind: ActionKind::Retrieve,
                    item: Some(m),
                    partner: None,
                    link: 0,
                    loc: start_loc,
                    dur: Time::ZERO,
                    carried: true,
                });
            }
            let plan = &mut self.sched.plans[r];
            plan.actions.splice(1..1, fresh);
            plan.dirty = true;
        }
    }
}
