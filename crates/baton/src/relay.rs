//! Empty relays, and collapsing them into one hand-over.
//!
//! A relay is a robot that receives an item from one robot and hands it to another. It is
//! **empty** when the middle robot neither moves the item nor waits with it: its
//! TransferReceive of the item is followed at once by its TransferSend of it, at the same
//! place, the send starting as the receive ends. Such a robot pays two transfer costs for a
//! job the two others could do in one hand-over. The auction's transfer bids create them
//! (a robot that received an item at a meeting point is asked to hand it on there too, and
//! the search prices that as a split of its own portion); nothing in a bid's pricing sees
//! the third robot's half.
//!
//! [`collapse_empty_relays`] replaces each by a direct hand-over from the first robot to the
//! last at the same place (the middle robot's two actions go; the last robot's receive is
//! paired with the first robot's send), or, when the item comes back to the robot that handed
//! it over, by no hand-over at all. A collapse is kept when the schedule still times, keeps
//! every hard bound, and costs no more; else it is undone ([`Collapse`]). What is left is a
//! relay that does a job: most often a swap, where the first and last robot exchange two items
//! at one meeting and both planned to send first, which deadlocks without the middle robot. It cannot cost more by distance or
//! transfer cost (the same places are visited, one or two transfers fewer), only by the time
//! the first robot may now wait for the last one to arrive (at most one transfer duration,
//! since the last robot was there when the middle one's send began), hence the check.
//! [`Auction::run`](crate::auction::Auction::run) collapses them after its rounds, so every
//! schedule it leaves (offline, in the improver, online) has none that a collapse would
//! improve.

use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, Move, MoveKind};
use crate::schedule::{bounds, Action, ActionKind, Schedule};
use crate::stn::Stn;
use crate::tol;
use crate::units::Cost;

/// An empty relay (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EmptyRelay {
    /// The middle robot.
    pub mid: RobotIdx,
    /// The index of its TransferReceive (its TransferSend is next).
    pub at: usize,
    /// The item.
    pub item: ItemIdx,
}

/// Every empty relay of `sched`, plan by plan.
pub fn empty_relays(sched: &Schedule) -> Vec<EmptyRelay> {
    let mut out = Vec::new();
    for (r, plan) in sched.plans.iter().enumerate() {
        for i in 1..plan.actions.len().saturating_sub(1) {
            let (recv, send) = (&plan.actions[i], &plan.actions[i + 1]);
            let handed_on = recv.kind == ActionKind::TransferReceive
                && send.kind == ActionKind::TransferSend
                && recv.item.is_some()
                && recv.item == send.item
                && recv.loc == send.loc;
            let (Some(t0), Some(t1)) = (plan.times.get(i), plan.times.get(i + 1)) else {
                continue;
            };
            let no_wait = t1.0 <= t0.0 + recv.dur.0 + tol::slack(t0.0.abs());
            if handed_on && no_wait {
                out.push(EmptyRelay {
                    mid: r,
                    at: i,
                    item: recv.item.unwrap_or_default(),
                });
            }
        }
    }
    out
}

/// The plan changes that collapse `relay`: the middle robot's two actions go, and the last
/// robot's receive is paired with the first robot's send (their link), or, when the first and
/// last robot are one, its own send and receive go too. `None` when the partners' halves are
/// not where the links say (an inconsistent schedule: nothing to collapse).
fn collapse_move(sched: &Schedule, relay: EmptyRelay) -> Option<Move> {
    let mid = &sched.plans[relay.mid].actions;
    let (recv, send) = (mid[relay.at], mid[relay.at + 1]);
    let (from, to) = (recv.partner?, send.partner?);
    let mut mid_seq: Vec<Action> = mid.clone();
    mid_seq.drain(relay.at..=relay.at + 1);
    let mut changes = vec![(relay.mid, mid_seq)];
    let half = |r: RobotIdx, link: u64, kind: ActionKind| {
        sched.plans[r]
            .actions
            .iter()
            .position(|a| a.link == link && a.kind == kind)
    };
    if from == to {
        let mut seq = sched.plans[from].actions.clone();
        let s = half(from, recv.link, ActionKind::TransferSend)?;
        let r = half(from, send.link, ActionKind::TransferReceive)?;
        seq.retain(|a| {
            a.id != sched.plans[from].actions[s].id && a.id != sched.plans[from].actions[r].id
        });
        changes.push((from, seq));
    } else {
        half(from, recv.link, ActionKind::TransferSend)?;
        let r = half(to, send.link, ActionKind::TransferReceive)?;
        let mut seq = sched.plans[to].actions.clone();
        seq[r].link = recv.link;
        changes.push((to, seq));
        // The first robot's send changes only its partner, which `apply` sets; listed so that
        // a collapse that does not time (or its undo) restores it with the others.
        changes.push((from, sched.plans[from].actions.clone()));
    }
    Some(Move {
        kind: MoveKind::Transfer,
        item: relay.item,
        delta: Cost(0.0),
        changes,
    })
}

/// Whether every action of `robots`' plans keeps its hard bounds.
fn hard_bounds_hold(sc: &Scenario, sched: &Schedule, robots: &[RobotIdx]) -> bool {
    robots.iter().all(|&r| {
        let plan = &sched.plans[r];
        plan.actions.iter().zip(&plan.times).all(|(a, t)| {
            let (_, hi) = bounds(sc, r, a, plan.start_time);
            t.0 <= hi.0 + tol::slack(hi.0.abs())
        })
    })
}

/// What came of trying to collapse one relay ([`collapse`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Collapse {
    /// Collapsed: the schedule times, keeps its hard bounds and costs no more.
    Done,
    /// The direct hand-over does not time (a swap of two items between the first and last
    /// robot at one meeting, both sending first, deadlocks without the middle robot) or
    /// misses a hard bound: left as it was.
    Infeasible,
    /// It would cost more (the first robot waits for the last): left as it was.
    Dearer,
    /// The partners' halves are not where the links say: left as it was.
    Inconsistent,
}

/// Tries to collapse `relay` (see the module docs); unless [`Collapse::Done`], `sched` is
/// left as it was.
pub fn collapse(sc: &Scenario, sched: &mut Schedule, relay: EmptyRelay, stn: &mut Stn) -> Collapse {
    let Some(mv) = collapse_move(sched, relay) else {
        return Collapse::Inconsistent;
    };
    let before = sched.cost().0;
    let undo = Move {
        changes: mv
            .changes
            .iter()
            .map(|(r, _)| (*r, sched.plans[*r].actions.clone()))
            .collect(),
        ..mv.clone()
    };
    let Ok(changed) = apply(sc, sched, &mv, stn) else {
        return Collapse::Infeasible;
    };
    let verdict = if !hard_bounds_hold(sc, sched, &changed) {
        Collapse::Infeasible
    } else if sched.cost().0 > before + tol::slack(before.abs()) {
        Collapse::Dearer
    } else {
        return Collapse::Done;
    };
    // Back as it was: the old sequences time as they did before.
    let _ = apply(sc, sched, &undo, stn);
    verdict
}

/// Collapses the empty relays of `sched` whose collapse keeps it timed and within its hard
/// bounds and costs no more (see the module docs); returns how many it collapsed. `tried`
/// names relays (middle robot, receive id, the middle robot's plan version) found not worth
/// collapsing before: they are not tried again until that plan changes (an online planner
/// keeps it between requests, so a relay that stays is not re-timed twice per request for
/// ever); it is trimmed to those still here.
///
/// Within one call a relay whose collapse failed is not tried again until a collapse
/// succeeds: a failed try is undone, so the schedule is as it was, yet the undo bumps the
/// versions of the plans it touched, and keying on those versions alone let two relays that
/// share a robot re-arm each other for ever. Each success removes two actions, so the loop
/// ends after at most (successes + 1) × relays tries.
pub fn collapse_empty_relays(
    sc: &Scenario,
    sched: &mut Schedule,
    stn: &mut Stn,
    tried: &mut Vec<(RobotIdx, u64, u64)>,
) -> usize {
    let mut done = 0;
    let key = |sched: &Schedule, r: &EmptyRelay| {
        let plan = &sched.plans[r.mid];
        (r.mid, plan.actions[r.at].id, plan.version)
    };
    let here: Vec<_> = empty_relays(sched).iter().map(|r| key(sched, r)).collect();
    tried.retain(|t| here.contains(t));
    // Relays (middle robot, receive id) that failed since the last success.
    let mut failed: Vec<(RobotIdx, u64)> = Vec::new();
    loop {
        let next = empty_relays(sched).into_iter().find(|r| {
            let id = sched.plans[r.mid].actions[r.at].id;
            !failed.contains(&(r.mid, id)) && !tried.contains(&key(sched, r))
        });
        let Some(relay) = next else {
            break;
        };
        let id = sched.plans[relay.mid].actions[relay.at].id;
        if collapse(sc, sched, relay, stn) == Collapse::Done {
            done += 1;
            failed.clear();
        } else {
            failed.push((relay.mid, id));
        }
    }
    // Remembered with the versions the last undo left, so any later change tries them again.
    for r in empty_relays(sched) {
        let k = key(sched, &r);
        if failed.contains(&(r.mid, k.1)) && !tried.contains(&k) {
            tried.push(k);
        }
    }
    done
}
