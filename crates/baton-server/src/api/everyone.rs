//! Everyone: the schedule, the map, the clock, counters, the event stream, the OpenAPI document
//! and a health check. The map, clock, document and health check need no credentials.

use super::AppState;
use crate::auth::Caller;
use crate::error::{ApiError, ErrorBody};
use crate::wire::{ClockView, EventView, MapView, Me, ScheduleView, Stats};
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::Json;
use std::convert::Infallible;
use tokio_stream::wrappers::{BroadcastStream, WatchStream};
use tokio_stream::{Stream, StreamExt};

/// The plans, scoped by role: the operator sees every plan; a robot its own plan and its
/// partners' hand-overs with it; a person the actions on their own requests.
#[utoipa::path(
    get, path = "/api/v1/schedule", tag = "everyone",
    responses((status = 200, body = ScheduleView), (status = 401, body = ErrorBody)),
    security(("bearer" = []))
)]
pub async fn get_schedule(
    State(s): State<AppState>,
    caller: Caller,
) -> Result<Json<ScheduleView>, ApiError> {
    s.engine
        .call(move |ctx| {
            let scope = ctx.core.scope_of(&caller);
            Json(ctx.core.schedule_view_for(&scope, ctx.now()))
        })
        .await
}

/// Whether `caller` may see event `e`: the operator every event; a person the events on their
/// own requests; a robot the events about itself (including hand-overs to it).
pub fn may_see_event(caller: &Caller, e: &EventView) -> bool {
    match caller {
        Caller::Operator => true,
        Caller::Person(p) => e.owner.as_deref() == Some(p.as_str()),
        Caller::Robot(r) => {
            e.robot.as_deref() == Some(r.as_str()) || e.to_robot.as_deref() == Some(r.as_str())
        }
    }
}

/// The map as robots should drive it now (blocked edges left out).
#[utoipa::path(
    get, path = "/api/v1/map", tag = "everyone",
    responses((status = 200, body = MapView))
)]
pub async fn get_map(State(s): State<AppState>) -> Result<Json<MapView>, ApiError> {
    s.engine.call(|ctx| Json(ctx.core.map_view())).await
}

/// The server clock: times on the wire are seconds on it.
#[utoipa::path(
    get, path = "/api/v1/clock", tag = "everyone",
    responses((status = 200, body = ClockView))
)]
pub async fn get_clock(State(s): State<AppState>) -> Json<ClockView> {
    let e = &s.engine;
    Json(ClockView {
        now: e.clock.now(),
        epoch_unix: e.clock.epoch_unix(),
        speedup: e.clock.speedup(),
        dead_timeout: e.planner.dead_timeout.0,
        delay_threshold: e.planner.delay_threshold.0,
    })
}

/// Counters: requests by outcome, live items, robots.
#[utoipa::path(
    get, path = "/api/v1/stats", tag = "everyone",
    responses((status = 200, body = Stats), (status = 401, body = ErrorBody)),
    security(("bearer" = []))
)]
pub async fn get_stats(
    State(s): State<AppState>,
    _caller: Caller,
) -> Result<Json<Stats>, ApiError> {
    s.engine.call(|ctx| Json(ctx.core.stats(ctx.now()))).await
}

/// Server-Sent Events: every committed event the caller may see, as it happens (`event:` is
/// its kind, `id:` its sequence number). The operator sees every event, a person those on
/// their own requests, a robot those about itself. Send `Last-Event-ID` to resume after a
/// reconnect (recent events are kept). The stream ends when the server shuts down.
#[utoipa::path(
    get, path = "/api/v1/events", tag = "everyone",
    params(("Last-Event-ID" = Option<u64>, Header, description = "Resume after this event")),
    responses(
        (status = 200, description = "text/event-stream; each data line is an EventView", body = EventView, content_type = "text/event-stream"),
        (status = 401, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn get_events(
    State(s): State<AppState>,
    caller: Caller,
    headers: HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let last: Option<u64> = headers
        .get("last-event-id")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse().ok());
    // Subscribe first, then read the backlog, so nothing falls between the two.
    let live = BroadcastStream::new(s.engine.events.subscribe());
    let (backlog, upto) = s
        .engine
        .call(move |ctx| {
            // Without Last-Event-ID: live events only, from the subscription on. With it: the
            // backlog up to now, then live events past it.
            match last {
                Some(after) => (ctx.core.events_after(after), ctx.core.event_seq()),
                None => (Vec::new(), 0),
            }
        })
        .await?;
    let to_sse = |e: EventView| {
        Event::default()
            .id(e.seq.to_string())
            .event(e.kind.clone())
            .json_data(&e)
            .unwrap_or_default()
    };
    let who = caller.clone();
    let old = tokio_stream::iter(
        backlog
            .into_iter()
            .filter(move |e| may_see_event(&who, e))
            .map(move |e| Ok(to_sse(e))),
    );
    let new = live.filter_map(move |r| match r {
        Ok(e) if e.seq > upto && may_see_event(&caller, &e) => Some(Ok(to_sse(e))),
        _ => None,
    });
    // Ends when a shutdown begins: `None` marks the end, merged into the events.
    let closing = WatchStream::new(s.engine.closing())
        .filter(|c| *c)
        .map(|_| None);
    let events = old
        .chain(new)
        .map(Some)
        .merge(closing)
        .take_while(Option::is_some)
        .filter_map(|e| e);
    Ok(Sse::new(events).keep_alive(KeepAlive::default()))
}

/// Who the credentials belong to (the dashboard asks at sign-in, to show the operator's
/// controls only to the operator; the server still checks every call).
#[utoipa::path(
    get, path = "/api/v1/me", tag = "everyone",
    responses((status = 200, body = Me), (status = 401, body = ErrorBody)),
    security(("bearer" = []))
)]
pub async fn get_me(caller: Caller) -> Json<Me> {
    Json(Me {
        role: caller.role().to_string(),
        id: caller.subject().to_string(),
    })
}

/// The OpenAPI 3 document of this API, generated from the code.
#[utoipa::path(
    get, path = "/api/v1/openapi.json", tag = "everyone",
    responses((status = 200, description = "OpenAPI 3.1 document", body = Object))
)]
pub async fn get_openapi(State(s): State<AppState>) -> Json<serde_json::Value> {
    Json((*s.openapi).clone())
}

/// Liveness: 200 while the engine answers.
#[utoipa::path(
    get, path = "/healthz", tag = "everyone",
    responses((status = 200, description = "ok", body = String), (status = 503, body = ErrorBody))
)]
pub async fn health(State(s): State<AppState>) -> Result<&'static str, ApiError> {
    s.engine.call(|_| "ok").await
}
