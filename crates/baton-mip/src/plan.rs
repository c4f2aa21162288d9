//! From the MIP's routes to a Baton [`Schedule`]: actions in route order, then times, loads and
//! costs from Baton's own temporal network ([`baton::stn`]). Nothing the solver computed besides
//! the order of the stops reaches the schedule.

use crate::instance::{Instance, NodeKind};
use crate::solve::Solved;
use crate::MipError;
use baton::insert::fixed_prefix;
use baton::model::{ItemIdx, Scenario};
use baton::schedule::{Action, ActionKind, Rejection, Schedule};
use baton::stn::{refresh_all, Seq, SolveMode, Stn};

/// Writes the routes of `solved` into `sched`: every robot of the instance keeps its Start and
/// carried Retrieves and End; its other actions become the route's Retrieves and Delivers (an
/// action already in some plan for the same item and kind keeps its id). Items of the instance
/// the solve rejected leave every plan and are added to `sched.rejected` with `reason`; the
/// returned rejections are those. Times and costs are then recomputed.
///
/// # Errors
/// [`MipError::Infeasible`] when the routes miss a hard bound in Baton's temporal network
/// (a solver tolerance the network does not allow); the schedule is then left unchanged.
pub fn apply_routes(
    sc: &Scenario,
    sched: &mut Schedule,
    inst: &Instance,
    solved: &Solved,
    reason: &str,
) -> Result<Vec<Rejection>, MipError> {
    let Some(routes) = &solved.routes else {
        return Ok(Vec::new());
    };
    let mut next = sched.clone();
    let placed: Vec<ItemIdx> = inst.tasks.iter().map(|t| t.item).collect();
    // Existing actions of the items being placed, to keep their ids.
    let mut old: Vec<Action> = Vec::new();
    for p in &mut next.plans {
        p.actions.retain(|a| {
            let moved = !a.carried && a.item.is_some_and(|m| placed.contains(&m));
            if moved {
                old.push(*a);
            }
            !moved
        });
        p.dirty = true;
    }
    for (k, route) in routes.iter().enumerate() {
        let r = inst.robots[k].robot;
        let plan = &next.plans[r];
        let keep = fixed_prefix(&plan.actions) + 1;
        let mut acts: Vec<Action> = plan.actions[..keep].to_vec();
        let tail: Vec<Action> = plan.actions[keep..].to_vec();
        let end = *tail
            .last()
            .filter(|a| a.kind == ActionKind::End)
            .ok_or_else(|| MipError::Input(format!("robot {r}'s plan has no End")))?;
        for &i in &route[1..route.len() - 1] {
            let nd = &inst.nodes[i];
            let m = nd
                .item
                .ok_or_else(|| MipError::Solver("route through a bare node".into()))?;
            let kind = match nd.kind {
                NodeKind::Pickup(_) => ActionKind::Retrieve,
                NodeKind::Dropoff(_) | NodeKind::Aboard(..) => ActionKind::Deliver,
                _ => return Err(MipError::Solver("route through a Start or End".into())),
            };
            // A Deliver of an item aboard may already sit in the plan's tail.
            let reuse = old
                .iter()
                .chain(tail.iter())
                .find(|a| a.item == Some(m) && a.kind == kind)
                .map(|a| a.id);
            let dur = match kind {
                ActionKind::Retrieve => sc.retrieve_duration(m),
                _ => sc.deliver_duration(m),
            };
            let mut a = next.action(kind, Some(m), nd.loc, dur);
            if let Some(id) = reuse {
                a.id = id;
            }
            acts.push(a);
        }
        acts.push(end);
        next.plans[r].actions = acts;
    }
    let mut stn = Stn::default();
    // Strict: every hard bound holds in Baton's own network, not just within HiGHS tolerances.
    {
        let seqs: Vec<Seq<'_>> = inst
            .robots
            .iter()
            .map(|rv| &next.plans[rv.robot])
            .map(|p| Seq {
                robot: p.robot,
                start: p.start_time,
                actions: &p.actions,
            })
            .collect();
        stn.solve(
            sc,
            &seqs,
            SolveMode {
                strict: true,
                latest: false,
            },
        )
        .map_err(|e| {
            MipError::Infeasible(format!("the MIP's routes fail Baton's timing: {e:?}"))
        })?;
    }
    refresh_all(sc, &mut next, &mut stn).map_err(|e| {
        MipError::Infeasible(format!("the MIP's routes fail Baton's timing: {e:?}"))
    })?;
    let mut rejections = Vec::new();
    for &j in &solved.rejected {
        let rej = Rejection {
            item: inst.tasks[j].item,
            reason: reason.to_string(),
        };
        next.rejected.push(rej.clone());
        rejections.push(rej);
    }
    *sched = next;
    Ok(rejections)
}

/// The routes of a transfer-free schedule as node indices of `inst` (for a MIP start). `None`
/// when the schedule holds anything the instance cannot express: a transfer or return, an item
/// not in the instance, a robot's actions on another robot's aboard item.
pub fn routes_of(inst: &Instance, sched: &Schedule) -> Option<Vec<Vec<usize>>> {
    let kk = inst.k();
    let mut out = Vec::with_capacity(kk);
    for (k, rv) in inst.robots.iter().enumerate() {
        let plan = sched.plans.get(rv.robot)?;
        let mut route = vec![k];
        for a in &plan.actions[fixed_prefix(&plan.actions) + 1..] {
            let node = match (a.kind, a.item) {
                (ActionKind::End, _) => kk + k,
                (ActionKind::Retrieve, Some(m)) => {
                    2 * kk + 2 * inst.tasks.iter().position(|t| t.item == m)?
                }
                (ActionKind::Deliver, Some(m)) => match inst.tasks.iter().position(|t| t.item == m)
                {
                    Some(j) => 2 * kk + 2 * j + 1,
                    None => inst
                        .nodes
                        .iter()
                        .position(|n| n.kind == NodeKind::Aboard(k, m))?,
                },
                _ => return None,
            };
            route.push(node);
        }
        if route.last() != Some(&(kk + k)) {
            return None;
        }
        out.push(route);
    }
    Some(out)
}
