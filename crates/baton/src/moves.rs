//! Moves: a change to some robots' action sequences, evaluated without touching the schedule and
//! applied separately.
//!
//! Every heuristic ([`crate::insert`], [`crate::transfer`]) describes its best candidate as a
//! [`Move`]: the new action sequences of the robots it changes. New actions carry id 0 and new
//! transfer pairs the placeholder link [`NEW_LINK`]; [`apply`] gives them fresh ids, so a cached
//! move stays valid as long as the versions of the plans it read are unchanged.

use crate::map::Metric;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::schedule::{Action, ActionKind, Schedule};
use crate::stn::{component, refresh, Stn, StnError};
use crate::units::{Cost, Dist};

pub use crate::delta::Evaluator;

/// Link id of a transfer pair created by a move, replaced by a fresh id when applied.
pub const NEW_LINK: u64 = u64::MAX;

/// How many distinct placeholder links one move may create ([`new_link`]).
pub const NEW_LINKS: u64 = 16;

/// The placeholder link of a move's `k`-th new transfer pair (`new_link(0)` is [`NEW_LINK`]),
/// for moves that create several (a chain of hand-overs); each is replaced by its own fresh id
/// when applied.
pub const fn new_link(k: usize) -> u64 {
    NEW_LINK - k as u64
}

/// Whether `link` is a placeholder ([`new_link`]) rather than a link id of the schedule.
/// Sound because ids come from one counter starting at 1 and never get near `u64::MAX`.
pub const fn is_new_link(link: u64) -> bool {
    link > NEW_LINK - NEW_LINKS
}

/// What kind of bid a move is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveKind {
    /// Insert an unassigned item into one robot's plan.
    Insert,
    /// Split an item's route between two robots.
    Transfer,
    /// Insert an unassigned item with a hand-over: one robot retrieves, another delivers.
    Joint,
}

/// A candidate change to the schedule.
#[derive(Clone, Debug)]
pub struct Move {
    /// Kind of bid.
    pub kind: MoveKind,
    /// The item it is about.
    pub item: ItemIdx,
    /// Change in total cost over all robots if applied.
    pub delta: Cost,
    /// New action sequences of the robots it changes.
    pub changes: Vec<(RobotIdx, Vec<Action>)>,
}

/// Sum of item sizes aboard after each action never exceeds capacity and never goes negative.
pub fn capacity_ok(sc: &Scenario, robot: RobotIdx, seq: &[Action]) -> bool {
    let cap = sc.robots[robot].capacity as i64;
    let mut load = 0i64;
    for a in seq {
        if let Some(m) = a.item {
            load += a.kind.load_sign() as i64 * sc.items[m].size as i64;
            if load > cap || load < 0 {
                return false;
            }
        }
    }
    true
}

/// Distance of a sequence on the map (every robot's distance when no robot is zoned; a lower
/// bound on a zoned robot's, see [`seq_dist_of`]).
pub fn seq_dist(sc: &Scenario, seq: &[Action]) -> Dist {
    seq_dist_on(Metric::of(&*sc.map), seq)
}

/// Distance of robot `r`'s sequence, in its own distances (its zone's when it has one).
pub fn seq_dist_of(sc: &Scenario, r: RobotIdx, seq: &[Action]) -> Dist {
    seq_dist_on(sc.metric(r), seq)
}

/// Distance of a sequence on `map`.
pub fn seq_dist_on(map: Metric<'_>, seq: &[Action]) -> Dist {
    seq.windows(2).map(|w| map.leg(w[0].loc, w[1].loc)).sum()
}

/// Applies a move: installs the new sequences with fresh ids for new actions and links, fixes
/// the partner fields of transfer halves whose other side moved, and refreshes the times of every
/// plan linked to the change. Returns the robots whose plans changed (versions bumped). On a deadlock (which
/// evaluation rules out) the schedule is left unchanged.
pub fn apply(
    sc: &Scenario,
    sched: &mut Schedule,
    mv: &Move,
    stn: &mut Stn,
) -> Result<Vec<RobotIdx>, StnError> {
    // Everything linked to a changed robot before the change; new links only join changed robots.
    let mut set = Vec::new();
    for (r, _) in &mv.changes {
        component(sched, *r, &mut set);
    }
    let backup: Vec<(RobotIdx, Vec<Action>)> = mv
        .changes
        .iter()
        .map(|(r, _)| (*r, sched.plans[*r].actions.clone()))
        .collect();
    let links = placeholder_links(mv);
    let link = sched.next_id;
    sched.next_id += links;
    for (r, seq) in &mv.changes {
        let mut seq = seq.clone();
        for a in &mut seq {
            if a.id == 0 {
                a.id = sched.next_id;
                sched.next_id += 1;
            }
            if is_new_link(a.link) {
                a.link = link + (NEW_LINK - a.link);
            }
        }
        sched.plans[*r].actions = seq;
        sched.plans[*r].dirty = true;
    }
    // A transfer half whose mate moved to another robot must name that robot as its partner.
    let mut halves: Vec<(u64, RobotIdx)> = Vec::new();
    for &r in &set {
        for a in &sched.plans[r].actions {
            if a.kind.is_transfer() {
                halves.push((a.link, r));
            }
        }
    }
    halves.sort_unstable();
    for pair in halves.chunks(2) {
        if let [(l1, r1), (l2, r2)] = *pair {
            debug_assert_eq!(l1, l2, "unpaired transfer half");
            for (owner, other) in [(r1, r2), (r2, r1)] {
                let plan = &mut sched.plans[owner];
                if let Some(a) = plan
                    .actions
                    .iter_mut()
                    .find(|a| a.link == l1 && a.kind.is_transfer())
                {
                    if a.partner != Some(other) {
                        a.partner = Some(other);
                        plan.dirty = true;
                    }
                }
            }
        }
    }
    match refresh(sc, sched, &set, stn) {
        Ok(bumped) => Ok(bumped),
        Err(e) => {
            for (r, old) in backup {
                sched.plans[r].actions = old;
                sched.plans[r].dirty = true;
            }
            refresh(sc, sched, &set, stn)?;
            Err(e)
        }
    }
}

/// How many link ids applying `mv` takes: one per placeholder of a chain ([`new_link`]), and
/// one when it makes none (as always, so the ids of every other move stay what they were).
fn placeholder_links(mv: &Move) -> u64 {
    mv.changes
        .iter()
        .flat_map(|(_, seq)| seq.iter())
        .filter(|a| is_new_link(a.link))
        .map(|a| NEW_LINK - a.link + 1)
        .max()
        .unwrap_or(1)
}

/// Removes every action on the items of `gone` (with their transfers) from the schedule and
/// refreshes the plans that changed; false when the result does not time (a deadlock).
pub fn remove_items(sc: &Scenario, sched: &mut Schedule, gone: &[ItemIdx], stn: &mut Stn) -> bool {
    let mut changed = Vec::new();
    for (r, p) in sched.plans.iter_mut().enumerate() {
        let before = p.actions.len();
        p.actions
            .retain(|a| a.item.is_none_or(|m| !gone.contains(&m)));
        if p.actions.len() != before {
            p.dirty = true;
            changed.push(r);
        }
    }
    refresh(sc, sched, &changed, stn).is_ok()
}

/// Kind of the action that gives a robot custody of `m` in `seq` (Retrieve or TransferReceive)
/// and of the one that ends it, with their positions.
pub fn custody(seq: &[Action], m: ItemIdx) -> Option<(usize, usize)> {
    let p = seq.iter().position(|a| {
        a.item == Some(m) && matches!(a.kind, ActionKind::Retrieve | ActionKind::TransferReceive)
    })?;
    let q = seq.iter().position(|a| {
        a.item == Some(m) && matches!(a.kind, ActionKind::Deliver | ActionKind::TransferSend)
    })?;
    (p < q).then_some((p, q))
}
