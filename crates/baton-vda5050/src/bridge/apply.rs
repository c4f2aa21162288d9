//! The part of handling a state message that runs on the engine thread: read it against the
//! plan, apply the report, and note what a person should hear (a load mismatch, an error).
//! Everything a state changes in the server goes through `Ctx::apply`, so it is validated,
//! logged and replayed like a REST robot's report.

use crate::messages::State;
use crate::orders::OrderBook;
use crate::reports::{self, Context, Reported};
use crate::route::PendingPick;
use baton::map::Map;
use baton_server::engine::Ctx;
use baton_server::error::ApiError;
use baton_server::ops::Op;
use baton_server::wire::PlanView;
use std::sync::Arc;

/// What the job needs of the bridge's record of the vehicle.
pub struct Job {
    /// The robot index.
    pub robot: usize,
    /// The state message.
    pub state: State,
    /// What has been sent.
    pub book: OrderBook,
    /// What has been reported.
    pub reported: Reported,
    /// A FATAL error was active before this state.
    pub fatal_before: bool,
    /// How long ago (server seconds) the state was stamped, by its `timestamp`.
    pub age: f64,
}

/// What came of it.
pub struct Outcome {
    /// Actions the server recorded as begun, with their times.
    pub begun: Vec<(u64, f64)>,
    /// New pending picks: (receiver's robot index, the pick, when the receiver is free there).
    pub handovers: Vec<(usize, PendingPick, f64)>,
    /// Where and when the robot is free after its actions begun (if the report was applied).
    pub free: Option<(baton::map::NodeId, f64)>,
    /// Pending picks the vehicle finished.
    pub picked: Vec<u64>,
    /// A FATAL error is active.
    pub fatal: bool,
    /// Why the server refused the report's claims, if it did.
    pub refused: Option<String>,
    /// The loads mismatch now (reported as an event when it is new).
    pub mismatch: Option<String>,
    /// Plans whose revision grew, and the reporting robot's own.
    pub views: Vec<(usize, PlanView)>,
    /// The map now.
    pub map: Arc<dyn Map>,
    /// Server time.
    pub now: f64,
}

/// Runs the jobs in order (on the engine thread, in one batch): each as [`state`], with the
/// hand-overs an earlier job recorded passed on to later jobs of their receivers, as the
/// bridge passes them on between calls.
pub fn states(ctx: &mut Ctx<'_>, jobs: Vec<Job>) -> Vec<Result<Outcome, ApiError>> {
    let mut outs = Vec::with_capacity(jobs.len());
    let mut jobs = std::collections::VecDeque::from(jobs);
    while let Some(job) = jobs.pop_front() {
        let out = state(ctx, job);
        if let Ok(o) = &out {
            for (recv, pick, until) in &o.handovers {
                for later in jobs.iter_mut().filter(|j| j.robot == *recv) {
                    later.reported.free = Some((pick.node, *until));
                    later.reported.pending.push(pick.clone());
                }
            }
        }
        outs.push(out);
    }
    outs
}

fn observe(ctx: &mut Ctx<'_>, robot: &str, kind: &str, detail: String) {
    let op = Op::Observe {
        robot: robot.to_string(),
        kind: kind.to_string(),
        detail,
    };
    if let Err(e) = ctx.apply(op) {
        tracing::warn!("vda5050: could not log {kind} of {robot}: {}", e.message);
    }
}

/// Runs on the engine thread (see the module docs).
///
/// # Errors
/// Only the store's: a refused report is an outcome, not an error.
pub fn state(ctx: &mut Ctx<'_>, job: Job) -> Result<Outcome, ApiError> {
    let r = job.robot;
    let now = ctx.now();
    let id = ctx.core.robot_id(r).to_string();
    let sc = ctx.core.planner().scenario();
    let map = sc.map.clone();
    let speed = sc.robots.get(r).map_or(1.0, |rb| rb.speed);
    let plan = ctx.core.plan_view(r, now);
    let reading = reports::read(
        &job.state,
        &Context {
            robot: &id,
            plan: &plan,
            map: &*map,
            book: &job.book,
            reported: &job.reported,
            speed,
            now,
            stamped: (now - job.age.max(0.0)).clamp(job.reported.last_applied.min(now), now),
        },
    );
    let handovers = receivers(ctx, &plan, &id, &reading.sends, &*map, now, &job.reported);
    let mut out = Outcome {
        begun: Vec::new(),
        handovers,
        free: None,
        picked: reading.picked.clone(),
        fatal: reading.fatal.is_some(),
        refused: None,
        mismatch: None,
        views: Vec::new(),
        map: map.clone(),
        now,
    };
    let mut changed: Vec<usize> = vec![r];
    if let Some(why) = &reading.fatal {
        if !job.fatal_before {
            observe(ctx, &id, "robot_error", why.clone());
            let applied = ctx.apply(Op::Dead { robot: id.clone() })?;
            changed.extend(applied.revisions.iter().map(|&(x, _)| x));
        }
        out.handovers.clear();
        out.views = views(ctx, changed);
        return Ok(out);
    }
    if job.fatal_before {
        observe(
            ctx,
            &id,
            "robot_error_cleared",
            "no FATAL error any more".into(),
        );
    }
    let free = reading.free;
    let (revised, held) = report(ctx, &id, reading.report, &job, &mut out);
    changed.extend(revised);
    if held {
        out.free = free;
    }
    note_loads(ctx, &id, &job, &mut out);
    out.views = views(ctx, changed);
    Ok(out)
}

/// Applies the report read from the state: the robots revised, and whether its claims held.
/// When they did not, the refusal is noted in `out` and the robot is still heard at its place.
fn report(
    ctx: &mut Ctx<'_>,
    id: &str,
    rep: Option<baton_server::ops::ReportSpec>,
    job: &Job,
    out: &mut Outcome,
) -> (Vec<usize>, bool) {
    let Some(rep) = rep else {
        out.refused = Some(format!(
            "{id}: its state names no node of the map (lastNodeId {:?}) and it is near none",
            job.state.last_node_id
        ));
        return (Vec::new(), false);
    };
    match ctx.apply(Op::Report {
        reports: vec![rep.clone()],
    }) {
        Ok(a) => {
            out.begun = rep.done.clone();
            (a.revisions.iter().map(|&(x, _)| x).collect(), true)
        }
        Err(e) => {
            out.refused = Some(format!("{id}: report refused: {} ({})", e.message, e.field));
            out.handovers.clear();
            let place = baton_server::ops::ReportSpec {
                done: Vec::new(),
                ..rep
            };
            let revised = ctx.apply(Op::Report {
                reports: vec![place],
            });
            (
                revised
                    .map(|a| a.revisions.iter().map(|&(x, _)| x).collect())
                    .unwrap_or_default(),
                false,
            )
        }
    }
}

/// The vehicle's loads against the record after the report: a new mismatch is an event.
fn note_loads(ctx: &mut Ctx<'_>, id: &str, job: &Job, out: &mut Outcome) {
    let after = ctx.core.plan_view(job.robot, ctx.now());
    let mut pending = job.reported.pending.clone();
    pending.retain(|p| !out.picked.contains(&p.plan_id));
    out.mismatch = reports::loads_mismatch(&job.state, &after, &pending);
    if out.mismatch.is_some() && out.mismatch != job.reported.mismatch {
        observe(
            ctx,
            id,
            "load_mismatch",
            out.mismatch.clone().unwrap_or_default(),
        );
    }
}

/// For each hand-over drop finished, the receiver and its pick (looked up before the report
/// records the receive, which then leaves the receiver's plan).
fn receivers(
    ctx: &Ctx<'_>,
    plan: &PlanView,
    sender: &str,
    sends: &[(u64, String)],
    map: &dyn Map,
    now: f64,
    reported: &Reported,
) -> Vec<(usize, PendingPick, f64)> {
    let mut out = Vec::new();
    for (send_id, item) in sends {
        let Some(send) = plan.actions.iter().find(|a| a.id == *send_id) else {
            continue;
        };
        let (Some(partner), Some(loc)) = (&send.partner, &send.location) else {
            continue;
        };
        let (Some(pr), Some(node)) = (ctx.core.robot_index(partner), map.node(loc)) else {
            continue;
        };
        let rplan = ctx.core.plan_view(pr, now);
        if let Some(recv) = reports::receive_of(&rplan, sender, item) {
            // The hand-over is recorded at the time the send is (see `reports::read`).
            let t = reported.begun.get(send_id).copied().unwrap_or(now);
            out.push((
                pr,
                PendingPick {
                    plan_id: recv.id,
                    item: item.clone(),
                    node,
                },
                t + recv.duration,
            ));
        }
    }
    out
}

/// The current plans of `robots` (deduplicated).
pub fn views(ctx: &Ctx<'_>, mut robots: Vec<usize>) -> Vec<(usize, PlanView)> {
    robots.sort_unstable();
    robots.dedup();
    let now = ctx.now();
    robots
        .into_iter()
        .filter(|&r| r < ctx.core.robot_count())
        .map(|r| (r, ctx.core.plan_view(r, now)))
        .collect()
}
