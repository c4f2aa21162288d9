//! Operators: take robots out of service, declare them dead, pause and resume them, close and
//! reopen edges, add people, and export what happened.

use super::input::Path;
use super::{read_json, AppState};
use crate::auth::Caller;
use crate::error::{ApiError, ErrorBody};
use crate::ops::Op;
use crate::wire::{EdgeRef, MapView, NewPerson, PersonCredentials, Revised, RobotView};
use axum::body::Body;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;

fn revised_of(ctx: &crate::engine::Ctx<'_>, revs: &[(usize, u64)]) -> Revised {
    Revised {
        revised: revs
            .iter()
            .map(|&(r, _)| ctx.core.robot_id(r).to_string())
            .collect(),
    }
}

/// Take a robot out of service: it delivers what it holds, takes no new work, and the items it
/// was still to fetch are re-planned.
#[utoipa::path(
    post, path = "/api/v1/robots/{id}/decommission", tag = "operators",
    params(("id" = String, Path, description = "Robot id")),
    responses(
        (status = 200, body = Revised), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn decommission(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<Revised>, ApiError> {
    caller.operator()?;
    s.engine
        .run(move |ctx| {
            let a = ctx.apply(Op::Decommission { robot: id })?;
            Ok(Json(revised_of(ctx, &a.revisions)))
        })
        .await
}

/// Put a decommissioned robot back in service (the undo of decommission): it takes new work
/// from the next request on.
#[utoipa::path(
    post, path = "/api/v1/robots/{id}/recommission", tag = "operators",
    params(("id" = String, Path, description = "Robot id")),
    responses(
        (status = 200, body = Revised), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, description = "Not decommissioned", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn recommission(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<Revised>, ApiError> {
    caller.operator()?;
    s.engine
        .run(move |ctx| {
            let a = ctx.apply(Op::Recommission { robot: id })?;
            Ok(Json(revised_of(ctx, &a.revisions)))
        })
        .await
}

/// Declare a robot dead by hand: the items it holds are lost, its other work is re-planned.
#[utoipa::path(
    post, path = "/api/v1/robots/{id}/dead", tag = "operators",
    params(("id" = String, Path, description = "Robot id")),
    responses(
        (status = 200, body = Revised), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 409, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn mark_dead(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<Revised>, ApiError> {
    caller.operator()?;
    s.engine
        .run(move |ctx| {
            let a = ctx.apply(Op::Dead { robot: id })?;
            Ok(Json(revised_of(ctx, &a.revisions)))
        })
        .await
}

async fn pause_or_resume(
    s: AppState,
    caller: Caller,
    id: String,
    pause: bool,
) -> Result<Json<RobotView>, ApiError> {
    caller.operator()?;
    s.engine
        .run(move |ctx| {
            let op = if pause {
                Op::Pause { robot: id }
            } else {
                Op::Unpause { robot: id }
            };
            let a = ctx.apply(op)?;
            let r = a.robot.unwrap_or_default();
            Ok(Json(ctx.core.robot_view(r)))
        })
        .await
}

/// Pause a robot: its plan says `paused: true`, and it begins no new action and starts no new
/// drive (it finishes the edge it is on, and keeps reporting) until resumed. Its plan stays as
/// it is: the planner is not told, so a robot paused longer than the delay threshold is
/// handled as delayed like any late robot (its items not yet aboard are re-planned). A dead or
/// decommissioned robot cannot be paused (409), nor one already paused.
#[utoipa::path(
    post, path = "/api/v1/robots/{id}/pause", tag = "operators",
    params(("id" = String, Path, description = "Robot id")),
    responses(
        (status = 200, description = "The robot, paused", body = RobotView),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, description = "The robot is dead, decommissioned or already paused", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn pause_robot(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<RobotView>, ApiError> {
    pause_or_resume(s, caller, id, true).await
}

/// Let a paused robot carry on with its plan.
#[utoipa::path(
    post, path = "/api/v1/robots/{id}/resume", tag = "operators",
    params(("id" = String, Path, description = "Robot id")),
    responses(
        (status = 200, description = "The robot, no longer paused", body = RobotView),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, description = "The robot is not paused", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn resume_robot(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<RobotView>, ApiError> {
    pause_or_resume(s, caller, id, false).await
}

async fn edge(
    s: AppState,
    caller: Caller,
    body: Body,
    block: bool,
) -> Result<Json<MapView>, ApiError> {
    caller.operator()?;
    let (e, _): (EdgeRef, _) = read_json(body).await?;
    s.engine
        .run(move |ctx| {
            // Place names as typed ("Lab" is lab); the op keeps the map's spelling.
            let from = ctx.core.place("from", &e.from)?;
            let to = ctx.core.place("to", &e.to)?;
            let op = if block {
                Op::Block { from, to }
            } else {
                Op::Reopen { from, to }
            };
            ctx.apply(op)?;
            Ok(Json(ctx.core.map_view()))
        })
        .await
}

/// Close an edge (a closed door, a blocked hallway): plans are re-routed.
#[utoipa::path(
    post, path = "/api/v1/map/edges/block", tag = "operators",
    request_body = EdgeRef,
    responses(
        (status = 200, body = MapView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 409, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 422, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn block_edge(
    State(s): State<AppState>,
    caller: Caller,
    body: Body,
) -> Result<Json<MapView>, ApiError> {
    edge(s, caller, body, true).await
}

/// Reopen a closed edge.
#[utoipa::path(
    post, path = "/api/v1/map/edges/reopen", tag = "operators",
    request_body = EdgeRef,
    responses(
        (status = 200, body = MapView), (status = 400, body = ErrorBody), (status = 401, body = ErrorBody),
        (status = 403, body = ErrorBody), (status = 409, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 422, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn reopen_edge(
    State(s): State<AppState>,
    caller: Caller,
    body: Body,
) -> Result<Json<MapView>, ApiError> {
    edge(s, caller, body, false).await
}

async fn door(
    s: AppState,
    caller: Caller,
    name: String,
    close: bool,
) -> Result<Json<MapView>, ApiError> {
    caller.operator()?;
    s.engine
        .run(move |ctx| {
            // Door names as typed ("Mail_Door" is mail_door); the op keeps the map's spelling.
            let door = ctx.core.door("name", &name)?;
            let op = if close {
                Op::CloseDoor { door }
            } else {
                Op::OpenDoor { door }
            };
            ctx.apply(op)?;
            Ok(Json(ctx.core.map_view()))
        })
        .await
}

/// Close a door of the building by name (`map.doors`, an Open-RMF lane's `door_name`): all its
/// edges leave the map at once and plans are re-routed.
#[utoipa::path(
    post, path = "/api/v1/map/doors/{name}/close", tag = "operators",
    params(("name" = String, Path, description = "The door's name (case does not matter)")),
    responses(
        (status = 200, body = MapView), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, description = "No door of that name", body = ErrorBody),
        (status = 409, description = "The door is closed already", body = ErrorBody),
        (status = 422, description = "The name matches two doors but for case", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn close_door(
    State(s): State<AppState>,
    caller: Caller,
    Path(name): Path<String>,
) -> Result<Json<MapView>, ApiError> {
    door(s, caller, name, true).await
}

/// Open a closed door.
#[utoipa::path(
    post, path = "/api/v1/map/doors/{name}/open", tag = "operators",
    params(("name" = String, Path, description = "The door's name (case does not matter)")),
    responses(
        (status = 200, body = MapView), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, description = "No door of that name", body = ErrorBody),
        (status = 409, description = "The door is not closed", body = ErrorBody),
        (status = 422, description = "The name matches two doors but for case", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn open_door(
    State(s): State<AppState>,
    caller: Caller,
    Path(name): Path<String>,
) -> Result<Json<MapView>, ApiError> {
    door(s, caller, name, false).await
}

/// Add a person who may make requests. Answers with their API key, shown only once.
#[utoipa::path(
    post, path = "/api/v1/people", tag = "operators",
    request_body = NewPerson,
    responses(
        (status = 201, body = PersonCredentials), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 422, description = "A name empty, over 100 characters, or with control, zero-width or bidi characters", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn new_person(
    State(s): State<AppState>,
    caller: Caller,
    body: Body,
) -> Result<(StatusCode, Json<PersonCredentials>), ApiError> {
    caller.operator()?;
    let (p, _): (NewPerson, _) = read_json(body).await?;
    s.engine
        .run(move |ctx| {
            let id = format!("p{}", crate::auth::new_secret("").get(..8).unwrap_or("0"));
            // Admitted trimmed (api::input::name_problem); stored trimmed.
            ctx.new_person(&id, p.name.trim())?;
            let key = ctx.new_credential("pk_", Caller::Person(id.clone()))?;
            Ok((StatusCode::CREATED, Json(PersonCredentials { id, key })))
        })
        .await
}

/// The executed history as `baton-plan/1` (docs/formats.md): every action robots reported
/// beginning, with its time; dead robots, lost, rejected and cancelled items. Validate it with
/// `baton check --history` against `GET /api/v1/scenario`.
#[utoipa::path(
    get, path = "/api/v1/history", tag = "operators",
    responses(
        (status = 200, description = "A baton-plan/1 history", body = Object),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn get_history(State(s): State<AppState>, caller: Caller) -> Result<Response, ApiError> {
    caller.operator()?;
    let json = s
        .engine
        .call(|ctx| baton::format::write_plan(&ctx.core.history(ctx.now())))
        .await?;
    Ok((
        [(axum::http::header::CONTENT_TYPE, "application/json")],
        json,
    )
        .into_response())
}

/// The scenario the history is checked against, as `baton-scenario/1`: the map as built, the
/// robots and every item requested so far.
#[utoipa::path(
    get, path = "/api/v1/scenario", tag = "operators",
    responses(
        (status = 200, description = "A baton-scenario/1 scenario", body = Object),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn get_scenario(State(s): State<AppState>, caller: Caller) -> Result<Response, ApiError> {
    caller.operator()?;
    let json = s
        .engine
        .call(|ctx| baton::format::write_scenario(&ctx.core.scenario()))
        .await?;
    Ok((
        [(axum::http::header::CONTENT_TYPE, "application/json")],
        json,
    )
        .into_response())
}
