//! Robots: report state (the heartbeat), read the plan (long-polling for a newer revision), and
//! the operator's registration and listing.

use super::input::{Path, Query};
use super::{read_json, AppState};
use crate::auth::Caller;
use crate::error::{code, ApiError, ErrorBody};
use crate::ops::{Op, ReportSpec, RobotSpec};
use crate::wire::{NewRobot, PlanView, RobotCredentials, RobotList, RobotView, StateReport};
use axum::body::Body;
use axum::extract::State;
use axum::http::StatusCode;
use axum::Json;
use serde::Deserialize;
use std::time::Duration;

/// Longest long-poll, wall-clock seconds.
pub const MAX_WAIT: f64 = 60.0;

fn report_spec(id: String, st: StateReport, now: f64) -> Result<ReportSpec, ApiError> {
    let (at, moving, from, ready_at) = match (st.node, st.position) {
        (Some(n), None) => (n, false, None, st.busy_until.unwrap_or(now)),
        (None, Some(p)) => {
            if st.busy_until.is_some() {
                // It would pass silently: a drive's `arrival` says when the robot is free.
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    "busy_until",
                    "`busy_until` is for a robot standing at `node`; a driving robot is free at `position.arrival`: leave `busy_until` out",
                ));
            }
            if !p.arrival.is_finite() {
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    "position.arrival",
                    "`arrival` must be a finite time",
                ));
            }
            (p.next, true, Some(p.node), p.arrival)
        }
        (Some(_), Some(_)) => {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "position",
                "give exactly one of `node` (standing) or `position` (driving), not both",
            ))
        }
        (None, None) => {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "node",
                "give `node` (standing at a node) or `position` (driving along an edge)",
            ))
        }
    };
    if !ready_at.is_finite() {
        return Err(ApiError::invalid(
            code::INVALID_VALUE,
            "busy_until",
            "`busy_until` must be a finite time",
        ));
    }
    Ok(ReportSpec {
        robot: id,
        at,
        moving,
        from,
        ready_at,
        done: st
            .done
            .iter()
            .map(|d| (d.action, d.time.unwrap_or(now)))
            .collect(),
        held: st.held,
    })
}

/// Report where the robot is, which actions it has begun and what it holds. Also the heartbeat:
/// a robot silent for longer than the dead timeout is declared dead. Answers with the plan as
/// revised by the report. An action that is no longer in the plan is refused (409
/// `action_not_in_plan`): the robot must treat it as not done.
#[utoipa::path(
    put, path = "/api/v1/robots/{id}/state", tag = "robots",
    params(("id" = String, Path, description = "Robot id")),
    request_body = StateReport,
    responses(
        (status = 200, description = "The plan after the report", body = PlanView),
        (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 403, description = "Reporting for another robot", body = ErrorBody),
        (status = 404, body = ErrorBody),
        (status = 409, description = "An action not in the plan, or a transfer whose partner is not ready", body = ErrorBody),
        (status = 413, body = ErrorBody), (status = 422, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn put_state(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    body: Body,
) -> Result<Json<PlanView>, ApiError> {
    caller.robot(&id, false)?;
    let (st, _): (StateReport, _) = read_json(body).await?;
    s.engine
        .run(move |ctx| {
            let r = ctx
                .core
                .robot_index(&id)
                .ok_or_else(|| ApiError::not_found("id", format!("no robot {id:?}")))?;
            let now = ctx.now();
            let spec = report_spec(id, st, now)?;
            ctx.core.admit_held(r, &spec.held)?;
            ctx.apply(Op::Report {
                reports: vec![spec],
            })?;
            Ok(Json(ctx.core.plan_view(r, ctx.now())))
        })
        .await
}

/// Long-poll parameters.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// Answer only once the revision is greater than this (or `wait` runs out).
    pub after: Option<u64>,
    /// Longest wait, wall-clock seconds (at most 60; default 30 when `after` is given).
    pub wait: Option<f64>,
}

async fn plan_now(s: &AppState, id: String) -> Result<(usize, PlanView), ApiError> {
    s.engine
        .run(move |ctx| {
            let r = ctx
                .core
                .robot_index(&id)
                .ok_or_else(|| ApiError::not_found("id", format!("no robot {id:?}")))?;
            Ok((r, ctx.core.plan_view(r, ctx.now())))
        })
        .await
}

/// The robot's current plan with its revision. With `after`, waits until a newer revision
/// exists (or `wait` seconds pass), so robots learn of replans without polling fast.
#[utoipa::path(
    get, path = "/api/v1/robots/{id}/plan", tag = "robots",
    params(("id" = String, Path, description = "Robot id"), PlanQuery),
    responses(
        (status = 200, body = PlanView),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 422, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn get_plan(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    Query(q): Query<PlanQuery>,
) -> Result<Json<PlanView>, ApiError> {
    caller.robot(&id, true)?;
    let wait = q.wait.unwrap_or(30.0);
    if !(wait.is_finite() && wait >= 0.0) {
        return Err(ApiError::invalid(
            code::INVALID_VALUE,
            "wait",
            "`wait` must be a number of seconds ≥ 0",
        ));
    }
    let (r, plan) = plan_now(&s, id.clone()).await?;
    let Some(after) = q.after else {
        return Ok(Json(plan));
    };
    if plan.revision > after {
        return Ok(Json(plan));
    }
    let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(wait.min(MAX_WAIT));
    let mut w = s.engine.revisions.clone();
    let mut closing = s.engine.closing();
    loop {
        let rev = w.borrow_and_update().get(r).copied().unwrap_or(0);
        if rev > after || *closing.borrow_and_update() {
            break;
        }
        // A shutdown answers at once with the plan as it stands.
        tokio::select! {
            changed = tokio::time::timeout_at(deadline, w.changed()) => match changed {
                Ok(Ok(())) => continue,
                _ => break,
            },
            _ = closing.changed() => break,
        }
    }
    Ok(Json(plan_now(&s, id).await?.1))
}

/// Register a robot (operator). Answers with its token, shown only once.
#[utoipa::path(
    post, path = "/api/v1/robots", tag = "operators",
    request_body = NewRobot,
    responses(
        (status = 201, body = RobotCredentials),
        (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 409, description = "The id exists", body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 422, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn register_robot(
    State(s): State<AppState>,
    caller: Caller,
    body: Body,
) -> Result<(StatusCode, Json<RobotCredentials>), ApiError> {
    caller.operator()?;
    let (nr, _): (NewRobot, _) = read_json(body).await?;
    s.engine
        .run(move |ctx| {
            let spec = RobotSpec {
                id: nr.id.clone(),
                start: nr.start,
                station: nr.station,
                capacity: nr.capacity,
                speed: nr.speed,
                budget: nr.budget.unwrap_or(0.0),
            };
            ctx.apply(Op::Register { robot: spec })?;
            let token = ctx.new_credential("rt_", Caller::Robot(nr.id.clone()))?;
            Ok((
                StatusCode::CREATED,
                Json(RobotCredentials { id: nr.id, token }),
            ))
        })
        .await
}

/// Every robot.
#[utoipa::path(
    get, path = "/api/v1/robots", tag = "everyone",
    responses((status = 200, body = RobotList), (status = 401, body = ErrorBody)),
    security(("bearer" = []))
)]
pub async fn list_robots(
    State(s): State<AppState>,
    _caller: Caller,
) -> Result<Json<RobotList>, ApiError> {
    s.engine
        .call(|ctx| {
            Json(RobotList {
                robots: (0..ctx.core.robot_count())
                    .map(|r| ctx.core.robot_view(r))
                    .collect(),
            })
        })
        .await
}

/// One robot.
#[utoipa::path(
    get, path = "/api/v1/robots/{id}", tag = "everyone",
    params(("id" = String, Path, description = "Robot id")),
    responses((status = 200, body = RobotView), (status = 401, body = ErrorBody), (status = 404, body = ErrorBody)),
    security(("bearer" = []))
)]
pub async fn get_robot(
    State(s): State<AppState>,
    _caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<RobotView>, ApiError> {
    s.engine
        .run(move |ctx| {
            let r = ctx
                .core
                .robot_index(&id)
                .ok_or_else(|| ApiError::not_found("id", format!("no robot {id:?}")))?;
            Ok(Json(ctx.core.robot_view(r)))
        })
        .await
}
