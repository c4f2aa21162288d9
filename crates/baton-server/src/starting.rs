//! Listening while the store opens. A restart replays the store's whole log (docs/server.md,
//! "Durability"), which takes as long as the requests took the first time: 23 s for a log of
//! 88,000 ops. Until then the port would refuse connections, which a robot, a load balancer or
//! a health check cannot tell from a server that is down. `baton serve` therefore listens
//! first and serves a [`StartGate`]: every call gets `503 starting` with `Retry-After: 1` (the
//! health check too) until the real app is handed over with [`StartGate::open`]; from then on
//! every call goes to it. Nothing is read or changed before then, so a call that got 503 can be
//! sent again as it was (with the same `Idempotency-Key`).

use crate::error::{code, ApiError};
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Router;
use std::sync::{Arc, OnceLock};
use tower_service::Service;

/// The app to serve while the store opens, and after (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct StartGate {
    app: Arc<OnceLock<Router>>,
}

impl StartGate {
    /// A gate with no app yet: every call is answered `503 starting`.
    pub fn new() -> StartGate {
        StartGate::default()
    }

    /// The router to serve from the start.
    pub fn router(&self) -> Router {
        Router::new()
            .fallback(through)
            .with_state(Arc::clone(&self.app))
    }

    /// From now on every call goes to `app` (a second call is ignored).
    pub fn open(&self, app: Router) {
        let _ = self.app.set(app);
    }

    /// Whether [`StartGate::open`] has been called.
    pub fn is_open(&self) -> bool {
        self.app.get().is_some()
    }
}

async fn through(State(app): State<Arc<OnceLock<Router>>>, req: Request) -> Response {
    match app.get() {
        // A `Router` is always ready (its `poll_ready` returns at once), so it is called as is.
        Some(app) => match app.clone().call(req).await {
            Ok(r) => r,
            Err(never) => match never {},
        },
        None => starting(),
    }
}

/// `503 starting`, retry in a second.
fn starting() -> Response {
    let mut r = ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        code::STARTING,
        "",
        "the server is starting: it is replaying its store's log and answers nothing until it \
         is done; send the call again in a second (nothing was done with it)",
    )
    .into_response();
    r.headers_mut()
        .insert(axum::http::header::RETRY_AFTER, HeaderValue::from(1u32));
    r
}
