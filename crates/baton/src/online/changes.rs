//! What else changes the planner's world: cancellations, delayed, dead, new and retired
//! robots, a changed map and idle-time improvement, with the helpers that take an item out of
//! the plans and re-auction it (`strip`, `unplan`, `replan`).

use super::{Event, ItemState, Planner, RequestError};
use crate::map::{Map, NodeId};
use crate::model::{ItemIdx, RobotIdx};
use crate::moves::{apply, Move};
use crate::schedule::{Action, ActionKind};
use crate::stn::{component, refresh, refresh_all, StnError};
use std::sync::Arc;

impl Planner {
    /// Removes every action of item `m` except the carried Retrieve of robot `keep`.
    fn strip(&mut self, m: ItemIdx, keep: Option<RobotIdx>) -> Vec<RobotIdx> {
        let mut set = Vec::new();
        for r in 0..self.sched.plans.len() {
            if self.sched.plans[r]
                .actions
                .iter()
                .any(|a| a.item == Some(m))
            {
                component(&self.sched, r, &mut set);
            }
        }
        for &r in &set {
            let plan = &mut self.sched.plans[r];
            let n = plan.actions.len();
            plan.actions
                .retain(|a| a.item != Some(m) || (keep == Some(plan.robot) && a.carried));
            if plan.actions.len() != n {
                plan.dirty = true;
            }
        }
        let _ = refresh(&self.sc, &mut self.sched, &set, self.auction.stn());
        set
    }

    /// Takes item `m` out of the schedule for re-planning from where it is now.
    fn unplan(&mut self, m: ItemIdx, pending: &mut Vec<ItemIdx>) {
        match self.items[m] {
            ItemState::Planned => {
                self.strip(m, None);
                pending.push(m);
            }
            ItemState::Held(h) if self.alive[h] => {
                self.strip(m, Some(h));
                pending.push(m);
            }
            _ => {
                self.strip(m, None);
            }
        }
    }

    pub(super) fn replan(&mut self, mut pending: Vec<ItemIdx>) {
        let rejected = self.auction.run(&self.sc, &mut self.sched, &mut pending);
        for rej in rejected {
            self.items.set(
                rej.item,
                ItemState::Rejected(format!("no longer feasible: {}", rej.reason)),
            );
        }
        self.note_new_ids();
    }

    /// Cancels an item: every action of it leaves the schedule; if it is aboard a robot, that
    /// robot takes it back to its pickup. Returns the robots whose plans changed.
    pub fn cancel(&mut self, m: ItemIdx) -> Result<Vec<RobotIdx>, RequestError> {
        if m >= self.items.len() {
            return Err(RequestError::NoSuchItem);
        }
        let before = self.versions();
        match self.items[m].clone() {
            ItemState::Planned => {
                self.strip(m, None);
            }
            ItemState::Held(h) => {
                self.strip(m, Some(h));
                let mv = self.return_move(h, m);
                let _ = apply(&self.sc, &mut self.sched, &mv, self.auction.stn());
                self.items.set(m, ItemState::Returning(h));
                self.note_new_ids();
                return Ok(self.changed_since(&before));
            }
            other => {
                return Err(RequestError::NotCancellable {
                    state: state_word(&other),
                })
            }
        }
        self.items.set(m, ItemState::Cancelled);
        self.note_new_ids();
        Ok(self.changed_since(&before))
    }

    /// The cheapest place in robot `h`'s plan to take item `m` back to its pickup.
    fn return_move(&mut self, h: RobotIdx, m: ItemIdx) -> Move {
        let ret = Action {
            id: 0,
            kind: ActionKind::Return,
            item: Some(m),
            partner: None,
            link: 0,
            loc: Some(self.sc.items[m].pickup),
            dur: self.sc.deliver_duration(m),
            carried: false,
        };
        crate::insert::release_move(&self.sc, &self.sched, h, m, ret, &mut self.ev)
    }

    /// The items robot `r`'s plan acts on, each once.
    fn items_of(&self, r: RobotIdx) -> Vec<ItemIdx> {
        let mut items: Vec<ItemIdx> = self.sched.plans[r]
            .actions
            .iter()
            .filter_map(|a| a.item)
            .collect();
        items.sort_unstable();
        items.dedup();
        items
    }

    /// Items robot `r` is scheduled to carry but does not hold are taken out, with every
    /// transfer they involve, and re-auctioned. Returns the robots whose plans changed.
    pub fn robot_delayed(&mut self, r: RobotIdx) -> Vec<RobotIdx> {
        let before = self.versions();
        let items = self.items_of(r);
        let mut pending = Vec::new();
        for m in items {
            let aboard =
                matches!(self.items[m], ItemState::Held(h) | ItemState::Returning(h) if h == r);
            if !aboard
                && !matches!(
                    self.items[m],
                    ItemState::Cancelled | ItemState::Returning(_)
                )
            {
                self.unplan(m, &mut pending);
            }
        }
        self.replan(pending);
        self.changed_since(&before)
    }

    /// Adds a robot to the fleet at run time (it must carry nothing). Returns its index.
    pub fn add_robot(&mut self, mut robot: crate::model::Robot) -> Result<RobotIdx, RequestError> {
        let n = self.sc.map.len() as NodeId;
        if robot.start >= n {
            return Err(RequestError::NotANode { field: "start" });
        }
        if robot.end.is_some_and(|e| e >= n) {
            return Err(RequestError::NotANode { field: "end" });
        }
        if robot.capacity == 0 {
            return Err(RequestError::ZeroCapacity);
        }
        if !(robot.speed.is_finite() && robot.speed > 0.0) {
            return Err(RequestError::BadSpeed);
        }
        if !robot.carrying.is_empty() {
            return Err(RequestError::NotEmpty);
        }
        if let Some(z) = &robot.zone {
            for (field, n) in [("start", Some(robot.start)), ("end", robot.end)] {
                if n.is_some_and(|n| !z.contains(n)) {
                    return Err(RequestError::OutsideZone { field });
                }
            }
            // Distances on this planner's map, whatever map the zone was made on.
            robot.zone = Some(Arc::new(z.on(self.sc.map.clone())));
        }
        if self.sc.robot_index(&robot.id).is_some() {
            return Err(RequestError::DuplicateRobot {
                id: robot.id.clone(),
            });
        }
        robot.available_from = robot.available_from.max(self.now);
        let r = self.sc.robots.len();
        self.sc.robots.push(robot);
        self.sched.push_robot(&self.sc, r);
        self.alive.push(true);
        self.last_heard.push(self.now);
        self.unreachable.push(false);
        self.lateness.add_robot(self.now);
        let _ = refresh(&self.sc, &mut self.sched, &[r], self.auction.stn());
        self.note_new_ids();
        Ok(r)
    }

    /// Takes robot `r` out of service: it finishes delivering what it holds but takes no new
    /// work, and the items it was still to fetch are re-auctioned. Returns the robots whose plans
    /// changed.
    pub fn decommission(&mut self, r: RobotIdx) -> Vec<RobotIdx> {
        let before = self.versions();
        self.sched.plans[r].active = false;
        let changed = self.robot_delayed(r);
        let mut all = self.changed_since(&before);
        for c in changed {
            if !all.contains(&c) {
                all.push(c);
            }
        }
        all
    }

    /// Puts a decommissioned robot `r` back in service: it takes new work from the next
    /// auction on (nothing is moved to it now). A dead robot stays out until it reports.
    pub fn recommission(&mut self, r: RobotIdx) {
        if r < self.sched.plans.len() && self.alive[r] {
            self.sched.plans[r].active = true;
        }
    }

    /// Robot `r` is dead: the items it holds are lost, every other item it was to carry is
    /// re-auctioned (undoing the transfers that depended on it), and it takes no more work.
    pub fn robot_dead(&mut self, r: RobotIdx) -> Vec<Event> {
        let mut events = vec![Event::Dead { robot: r }];
        let before = self.versions();
        self.alive[r] = false;
        self.sched.plans[r].active = false;
        let items = self.items_of(r);
        let mut pending = Vec::new();
        for m in items {
            if matches!(self.items[m], ItemState::Held(h) | ItemState::Returning(h) if h == r) {
                self.strip(m, None);
                self.items.set(m, ItemState::Lost(r));
                events.push(Event::Lost { item: m, robot: r });
            } else {
                self.unplan(m, &mut pending);
            }
        }
        self.replan(pending);
        let revised = self.changed_since(&before);
        if !revised.is_empty() {
            events.push(Event::Revised { robots: revised });
        }
        events
    }

    /// The map changed (a door closed, a hallway reopened): plans are re-timed on the new
    /// distances and items whose hard windows no longer hold are re-auctioned. The new map must
    /// have the same nodes. Returns the robots whose plans changed.
    pub fn map_changed(&mut self, map: Arc<dyn Map>) -> Result<Vec<RobotIdx>, RequestError> {
        if map.len() != self.sc.map.len() {
            return Err(RequestError::OtherNodes);
        }
        let before = self.versions();
        self.sc.map = map;
        rebind_zones(&mut self.sc);
        self.auction.clear_cache();
        for p in &mut self.sched.plans {
            p.dirty = true;
        }
        let _ = refresh_all(&self.sc, &mut self.sched, self.auction.stn());
        let mut broken: Vec<ItemIdx> = Vec::new();
        for p in &self.sched.plans {
            for (i, a) in p.actions.iter().enumerate() {
                let (_, hi) = crate::schedule::bounds(&self.sc, p.robot, a, p.start_time);
                let late = crate::tol::past(p.times[i].0, hi.0) || !p.times[i].is_finite();
                if late {
                    broken.extend(a.item);
                }
            }
        }
        broken.sort_unstable();
        broken.dedup();
        let mut pending = Vec::new();
        for m in broken {
            self.unplan(m, &mut pending);
        }
        self.replan(pending);
        Ok(self.changed_since(&before))
    }

    /// Improves the schedule in idle time (between requests, never while one waits for its
    /// answer): ruin and recreate ([`crate::improve`]) over the items no robot has begun to
    /// move, within `budget`. The schedule changes only if it gets cheaper. `seed` seeds the
    /// improver's generator on first use; later calls continue its sequence, so a run is
    /// reproducible. Returns the robots whose plans changed.
    ///
    /// A time budget holds as the offline improver's does ([`crate::improve::Budget`]): the
    /// budget's deadline is checked inside the iterations, and one cut short is thrown away.
    pub fn improve(&mut self, budget: crate::improve::Budget, seed: u64) -> Vec<RobotIdx> {
        self.improve_until(budget, seed, &budget.deadline())
    }

    /// [`Planner::improve`] that also stops soon after `deadline` passes (an iteration it cuts
    /// short is thrown away, the schedule left as the last better one found).
    pub fn improve_until(
        &mut self,
        budget: crate::improve::Budget,
        seed: u64,
        deadline: &crate::deadline::Deadline,
    ) -> Vec<RobotIdx> {
        let transfers = self.cfg.auction.transfers;
        let imp = self.improver.get_or_insert_with(|| {
            Box::new(crate::improve::Improver::new(
                crate::improve::ImproveOptions { transfers, seed },
            ))
        });
        let items = &self.items;
        let movable = |m: ItemIdx| matches!(items[m], ItemState::Planned);
        let changed = imp.improve_until(&self.sc, &mut self.sched, budget, &movable, &[], deadline);
        if !changed.is_empty() {
            self.note_new_ids();
        }
        changed
    }

    /// The idle-time improver's counters, once [`Planner::improve`] has run.
    pub fn improve_stats(&self) -> Option<crate::improve::ImproveStats> {
        self.improver.as_ref().map(|imp| imp.stats)
    }

    /// Checks the schedule's internal consistency (every link paired, no deadlock).
    pub fn verify(&mut self) -> Result<(), StnError> {
        refresh_all(&self.sc, &mut self.sched, self.auction.stn())
    }
}

fn state_word(s: &ItemState) -> &'static str {
    match s {
        ItemState::Planned => "planned",
        ItemState::Held(_) => "aboard a robot",
        ItemState::Delivered(_) => "delivered",
        ItemState::Rejected(_) => "rejected",
        ItemState::Returning(_) => "being returned",
        ItemState::Cancelled => "cancelled",
        ItemState::Lost(_) => "lost",
    }
}

/// Rebuilds every robot's zone on the scenario's (new) map, once per distinct zone, so zoned
/// robots drive the new map's edges inside their zones.
fn rebind_zones(sc: &mut crate::model::Scenario) {
    let mut done: Vec<(Arc<crate::map::ZoneMap>, Arc<crate::map::ZoneMap>)> = Vec::new();
    for r in 0..sc.robots.len() {
        let Some(old) = sc.robots[r].zone.clone() else {
            continue;
        };
        let new = match done.iter().find(|(o, _)| Arc::ptr_eq(o, &old)) {
            Some((_, n)) => n.clone(),
            None => {
                let n = Arc::new(old.on(sc.map.clone()));
                done.push((old, n.clone()));
                n
            }
        };
        sc.robots[r].zone = Some(new);
    }
}
