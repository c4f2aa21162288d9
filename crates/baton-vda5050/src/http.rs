//! `GET /api/v1/vda5050`: the bridge's counters and each vehicle's link state, for any
//! signed-in caller (the same bearer tokens as the server's API).

use crate::bridge::{Stats, StatusView};
use axum::extract::State;
use axum::routing::get;
use axum::{Json, Router};
use baton_server::auth::Caller;
use baton_server::Engine;
use std::sync::Arc;

async fn status(State(stats): State<Arc<Stats>>, _caller: Caller) -> Json<StatusView> {
    Json(stats.view())
}

/// The route, authenticated like the server's own; merge it into `baton_server::app`'s router.
pub fn routes(engine: &Engine, stats: Arc<Stats>) -> Router {
    Router::new()
        .route("/api/v1/vda5050", get(status))
        .with_state(stats)
        .layer(axum::middleware::from_fn_with_state(
            engine.creds.clone(),
            baton_server::auth::authenticate,
        ))
}
