//! API v1: the router, its OpenAPI document, and what every handler shares.
//!
//! Every route is registered through `utoipa_axum::routes!`, which reads the path, method,
//! parameters and schemas from the handler's `#[utoipa::path]` attribute: the router and the
//! OpenAPI document come from the same declaration, so they cannot drift apart.
//!
//! Handlers take the body last, as raw [`Body`], and read it only after the caller's role has
//! been checked: 401 (middleware) comes before 403 (handler) comes before 413/400 (body).

mod everyone;
pub mod input;
mod operators;
mod people;
mod robots;

use crate::auth::{authenticate, Credentials};
use crate::engine::Engine;
use crate::error::{code, ApiError};
use crate::ratelimit::{RateLimiter, RateLimits};
use axum::body::Body;
use axum::http::StatusCode;
use axum::response::IntoResponse;
use axum::Router;
use serde::de::DeserializeOwned;
use std::sync::Arc;
use tower_http::trace::TraceLayer;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Largest body the API reads, in bytes.
pub const BODY_LIMIT: usize = 64 * 1024;

/// What handlers share.
#[derive(Clone, Debug)]
pub struct AppState {
    /// The engine.
    pub engine: Engine,
    /// The OpenAPI document, served at `/api/v1/openapi.json`.
    pub openapi: std::sync::Arc<serde_json::Value>,
}

/// Reads a JSON body of at most [`BODY_LIMIT`] bytes and checks its own bounds
/// ([`input::parse_body`]: every refusal names the field by its JSON path). Returns the value
/// and the raw bytes.
pub(crate) async fn read_json<T: DeserializeOwned + input::Admissible>(
    body: Body,
) -> Result<(T, Vec<u8>), ApiError> {
    let bytes = axum::body::to_bytes(body, BODY_LIMIT).await.map_err(|_| {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            code::BODY_TOO_LARGE,
            "",
            format!("the body is larger than {BODY_LIMIT} bytes"),
        )
    })?;
    let v = input::parse_body(&bytes)?;
    Ok((v, bytes.to_vec()))
}

async fn no_route() -> ApiError {
    ApiError::not_found("", "no such route (see GET /api/v1/openapi.json)")
}

/// The routes and their OpenAPI document, before state is attached.
pub fn routes(creds: Credentials) -> (Router<AppState>, OpenApi) {
    let public = OpenApiRouter::new()
        .routes(routes!(everyone::get_map))
        .routes(routes!(everyone::get_clock))
        .routes(routes!(everyone::get_openapi))
        .routes(routes!(everyone::health));
    let private = OpenApiRouter::new()
        .routes(routes!(people::post_request, people::list_requests))
        .routes(routes!(people::get_request, people::cancel_request))
        .routes(routes!(people::get_story))
        .routes(routes!(robots::put_state))
        .routes(routes!(robots::get_plan))
        .routes(routes!(robots::register_robot, robots::list_robots))
        .routes(routes!(robots::get_robot))
        .routes(routes!(operators::decommission))
        .routes(routes!(operators::recommission))
        .routes(routes!(operators::mark_dead))
        .routes(routes!(operators::pause_robot))
        .routes(routes!(operators::resume_robot))
        .routes(routes!(operators::block_edge))
        .routes(routes!(operators::reopen_edge))
        .routes(routes!(operators::close_door))
        .routes(routes!(operators::open_door))
        .routes(routes!(operators::new_person))
        .routes(routes!(operators::get_history))
        .routes(routes!(operators::get_scenario))
        .routes(routes!(everyone::get_schedule))
        .routes(routes!(everyone::get_events))
        .routes(routes!(everyone::get_stats))
        .routes(routes!(everyone::get_me))
        .route_layer(axum::middleware::from_fn_with_state(creds, authenticate));
    let (router, mut api) = public.merge(private).split_for_parts();
    api.info = utoipa::openapi::InfoBuilder::new()
        .title("Baton fleet server")
        .version("1")
        .description(Some(
            "Pickup-and-delivery planning with transfers for robot fleets. Times are seconds on \
             the server clock (see GET /api/v1/clock). Errors are {code, field, message}.",
        ))
        .build();
    let comps = api
        .components
        .get_or_insert_with(utoipa::openapi::Components::new);
    comps.add_security_scheme(
        "bearer",
        SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
    );
    (router, api)
}

/// The whole application with the default rate limits ([`RateLimits::default`]): routes,
/// tracing, rate limits, fallbacks, state.
pub fn app(engine: Engine) -> Router {
    let limiter = RateLimiter::new(RateLimits::default(), engine.creds.clone());
    app_with(engine, limiter)
}

/// The whole application, limited by `limiter` (keep a handle to read
/// [`RateLimiter::refused`]). The rate limit applies to every route, before authentication:
/// 429 comes before 401, and neither reads the body.
pub fn app_with(engine: Engine, limiter: Arc<RateLimiter>) -> Router {
    let (router, api) = routes(engine.creds.clone());
    let openapi = serde_json::to_value(&api).unwrap_or_default();
    let state = AppState {
        engine,
        openapi: std::sync::Arc::new(openapi),
    };
    router
        .merge(crate::dashboard::routes())
        .fallback(no_route)
        .method_not_allowed_fallback(|| async {
            ApiError::new(
                StatusCode::METHOD_NOT_ALLOWED,
                code::METHOD_NOT_ALLOWED,
                "",
                "this route does not take this method",
            )
            .into_response()
        })
        .layer(axum::middleware::from_fn_with_state(
            limiter,
            crate::ratelimit::limit,
        ))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}
