//! Serving with limits: the accept loop behind [`crate::run`] and `baton serve`.
//!
//! `axum::serve` has no timeouts and no bound on connections, so a client could hold a socket
//! forever by sending half a header, by never finishing a body, or by opening connections and
//! sending nothing. This loop serves HTTP/1.1 with hyper directly and bounds each of those
//! ([`NetLimits`], defaults in its docs and in docs/server.md):
//!
//! - **connections**: at most [`NetLimits::max_connections`] are served at once. One over the
//!   cap waits up to [`NetLimits::queue_wait`] for a slot (at most [`NetLimits::max_queued`]
//!   wait at a time), then gets a `503` and is closed; beyond the queue it is closed at once.
//! - **headers**: a request's head must arrive within [`NetLimits::header_timeout`] (counted
//!   from the connection's start for its first request, from the first byte for later ones),
//!   else the connection is closed.
//! - **bodies**: a request body must arrive within [`NetLimits::body_timeout`] of its head;
//!   a handler still reading it then gets an error, the client a `408` (`body_timeout`) and the
//!   connection is closed.
//! - **idle keep-alive**: a connection with no request in flight is closed after
//!   [`NetLimits::idle_timeout`].
//!
//! A request is *in flight* from its head until its response has been written in full (or
//! dropped). While one is, neither the header nor the idle timeout runs, so event streams and
//! long-polls are never cut by them. The watchdog of each connection sleeps until its next
//! deadline and wakes early only when the connection changes phase.
//!
//! On shutdown the listener is closed, every connection is asked to finish its request in
//! flight and close (hyper's graceful shutdown), and whatever is still open after
//! [`NetLimits::shutdown_grace`] is dropped, so [`serve`] returns within the grace however long
//! a client's stream would run.
//!
//! Layout: this file has the limits, the accept loop and a connection's life; `conn` has what a
//! connection is doing (its phase and deadline) and the socket and body wrappers that tell it.

use crate::error::{code, ApiError};
use axum::body::Body;
use axum::extract::ConnectInfo;
use axum::http::{header, HeaderValue, Request, Response, StatusCode};
use axum::response::IntoResponse;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::TokioIo;
use std::convert::Infallible;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, OwnedSemaphorePermit, Semaphore};
use tokio::task::JoinSet;
use tokio::time::Instant;

mod conn;
use conn::{Marked, Phase, TimedBody, Watched};

/// Limits on connections and the time clients may take. Every field is documented with its
/// default, which is what [`NetLimits::default`] gives and `baton serve` uses.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NetLimits {
    /// Longest a request's head (request line and headers) may take to arrive: from the
    /// connection's start for its first request, from its first byte for later requests on the
    /// same connection. Default 10 s. Past it the connection is closed.
    pub header_timeout: Duration,
    /// Longest a request's body may take to arrive, from the end of its head. Default 30 s
    /// (the API takes at most 64 KiB). Past it: `408 body_timeout` and the connection closed.
    pub body_timeout: Duration,
    /// Longest a keep-alive connection may stay open with no request in flight. Default 60 s.
    pub idle_timeout: Duration,
    /// Connections served at once. Default 1024.
    pub max_connections: usize,
    /// Longest a connection over the cap waits for a slot before it is refused with a `503`.
    /// Default 1 s.
    pub queue_wait: Duration,
    /// Connections over the cap that may wait at once; beyond them a new connection is closed
    /// at once. Default 64.
    pub max_queued: usize,
    /// On shutdown, how long open connections may finish what they are doing before they are
    /// dropped. Default 3 s (so `baton serve` exits within 5 s of a signal).
    pub shutdown_grace: Duration,
}

impl Default for NetLimits {
    fn default() -> NetLimits {
        NetLimits {
            header_timeout: Duration::from_secs(10),
            body_timeout: Duration::from_secs(30),
            idle_timeout: Duration::from_secs(60),
            max_connections: 1024,
            queue_wait: Duration::from_secs(1),
            max_queued: 64,
            shutdown_grace: Duration::from_secs(3),
        }
    }
}

impl NetLimits {
    /// Every limit that cannot work (a zero timeout closes every connection at once, a zero cap
    /// serves nobody), as (field, reason).
    pub fn problems(&self) -> Vec<(&'static str, &'static str)> {
        let mut out = Vec::new();
        for (d, name) in [
            (self.header_timeout, "header_timeout"),
            (self.body_timeout, "body_timeout"),
            (self.idle_timeout, "idle_timeout"),
        ] {
            if d.is_zero() {
                out.push((name, "must be more than 0 seconds"));
            }
        }
        if self.max_connections == 0 {
            out.push(("max_connections", "must be at least 1"));
        }
        out
    }
}

/// Serves `app` on `listener` with `limits` until `shutdown` resolves, then shuts down
/// gracefully within [`NetLimits::shutdown_grace`] (see the module docs). Each request carries
/// the peer's address as [`ConnectInfo<SocketAddr>`]. Replies go out with `TCP_NODELAY`.
///
/// # Errors
/// None today: failed accepts (a reset peer, no file descriptors left) are logged and retried,
/// so one bad moment does not stop the server. The `Result` is kept for callers.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: NetLimits,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let limits = Arc::new(limits);
    let slots = Arc::new(Semaphore::new(limits.max_connections.max(1)));
    let queue = Arc::new(Semaphore::new(limits.max_queued));
    let (closing_tx, closing_rx) = watch::channel(false);
    let mut conns: JoinSet<()> = JoinSet::new();
    let shutdown = std::pin::pin!(shutdown);
    let mut shutdown = shutdown;
    loop {
        let (tcp, peer) = tokio::select! {
            () = &mut shutdown => break,
            Some(_) = conns.join_next(), if !conns.is_empty() => continue,
            r = listener.accept() => match r {
                Ok(x) => x,
                Err(e) => {
                    accept_failed(&e).await;
                    continue;
                }
            },
        };
        // Replies go out at once (no Nagle delay on small writes): robots and clients wait.
        if let Err(e) = tcp.set_nodelay(true) {
            tracing::debug!("TCP_NODELAY not set on a connection: {e}");
        }
        let conn = Conn {
            tcp,
            peer,
            app: app.clone(),
            limits: Arc::clone(&limits),
            closing: closing_rx.clone(),
        };
        if let Ok(slot) = Arc::clone(&slots).try_acquire_owned() {
            conns.spawn(conn.serve(slot));
        } else if let Ok(place) = Arc::clone(&queue).try_acquire_owned() {
            conns.spawn(conn.wait_for_slot(Arc::clone(&slots), place));
        } else {
            tracing::debug!(
                "connection from {peer} refused: {} open",
                limits.max_connections
            );
            refuse_now(&conn.tcp);
        }
    }
    drop(listener);
    let _ = closing_tx.send(true);
    let drained = tokio::time::timeout(limits.shutdown_grace, async {
        while conns.join_next().await.is_some() {}
    })
    .await;
    if drained.is_err() {
        tracing::info!(
            "{} connections still open {:?} after the shutdown began: closing them",
            conns.len(),
            limits.shutdown_grace
        );
        conns.shutdown().await;
    }
    Ok(())
}

/// An accept failed: a peer that reset before we took it is nothing; anything else (out of
/// file descriptors, mostly) is logged and waited out briefly instead of spinning.
async fn accept_failed(e: &std::io::Error) {
    use std::io::ErrorKind::{ConnectionAborted, ConnectionRefused, ConnectionReset};
    if matches!(
        e.kind(),
        ConnectionAborted | ConnectionRefused | ConnectionReset
    ) {
        return;
    }
    tracing::warn!("accept failed: {e}; retrying in 100 ms");
    tokio::time::sleep(Duration::from_millis(100)).await;
}

/// The answer to a connection refused for the cap. Written without waiting (it fits any socket
/// buffer); a client that has not read it by the close sees the connection reset instead.
fn refusal() -> String {
    let body = serde_json::to_string(
        &ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            code::TOO_MANY_CONNECTIONS,
            "",
            "the server has as many connections open as it serves; retry shortly",
        )
        .body(),
    )
    .unwrap_or_default();
    format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\n\
         retry-after: 1\r\nconnection: close\r\ncontent-length: {}\r\n\r\n{body}",
        body.len()
    )
}

fn refuse_now(tcp: &TcpStream) {
    let _ = tcp.try_write(refusal().as_bytes());
}

/// One accepted connection, before it has a slot.
struct Conn {
    tcp: TcpStream,
    peer: SocketAddr,
    app: Router,
    limits: Arc<NetLimits>,
    closing: watch::Receiver<bool>,
}

impl Conn {
    /// Waits up to `queue_wait` for a slot (holding its `place` in the queue meanwhile), then
    /// serves or refuses.
    async fn wait_for_slot(mut self, slots: Arc<Semaphore>, place: OwnedSemaphorePermit) {
        let wait = self.limits.queue_wait;
        let slot = tokio::select! {
            r = tokio::time::timeout(wait, slots.acquire_owned()) => r.ok().and_then(Result::ok),
            _ = self.closing.wait_for(|c| *c) => None,
        };
        drop(place);
        match slot {
            Some(slot) => self.serve(slot).await,
            None => {
                tracing::debug!("connection from {} refused after {wait:?}", self.peer);
                self.refuse().await;
            }
        }
    }

    /// Writes the 503, closes our side and reads what the client sent for a moment, so that
    /// the client gets to read the answer instead of a reset.
    async fn refuse(mut self) {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let _ = tokio::time::timeout(Duration::from_millis(200), async {
            self.tcp.write_all(refusal().as_bytes()).await?;
            self.tcp.shutdown().await?;
            let mut sink = [0u8; 4096];
            while self.tcp.read(&mut sink).await? > 0 {}
            Ok::<(), std::io::Error>(())
        })
        .await;
    }

    /// Serves the connection while it holds `_slot`, under the watchdog.
    async fn serve(self, _slot: OwnedSemaphorePermit) {
        let Conn {
            tcp,
            peer,
            app,
            limits,
            mut closing,
        } = self;
        let phase = Arc::new(Phase::new());
        let io = TokioIo::new(Watched {
            tcp,
            phase: Arc::clone(&phase),
        });
        let svc = {
            let (phase, limits) = (Arc::clone(&phase), Arc::clone(&limits));
            hyper::service::service_fn(move |req| {
                handle(
                    app.clone(),
                    req,
                    peer,
                    Arc::clone(&phase),
                    limits.body_timeout,
                )
            })
        };
        let mut builder = hyper::server::conn::http1::Builder::new();
        // Our watchdog times heads (hyper's timer would also cut idle keep-alive connections at
        // the header timeout).
        builder.header_read_timeout(None).keep_alive(true);
        let conn = builder.serve_connection(io, svc);
        let mut conn = std::pin::pin!(conn);
        let mut draining = false;
        loop {
            let deadline = phase.deadline(&limits);
            let changed = phase.changed.notified();
            tokio::select! {
                r = conn.as_mut() => {
                    if let Err(e) = r {
                        tracing::debug!("connection from {peer}: {e}");
                    }
                    return;
                }
                () = changed => {}
                () = sleep_until(deadline) => {
                    if phase.deadline(&limits).is_some_and(|d| d <= Instant::now()) {
                        tracing::debug!("connection from {peer} closed: {}", phase.why());
                        return;
                    }
                }
                _ = closing.wait_for(|c| *c), if !draining => {
                    draining = true;
                    conn.as_mut().graceful_shutdown();
                }
            }
        }
    }
}

async fn sleep_until(deadline: Option<Instant>) {
    match deadline {
        Some(d) => tokio::time::sleep_until(d).await,
        None => std::future::pending().await,
    }
}

/// One request: its body under the body timeout, the peer's address attached, its response
/// body holding the connection's in-flight mark until it has been written.
async fn handle(
    mut app: Router,
    req: Request<Incoming>,
    peer: SocketAddr,
    phase: Arc<Phase>,
    body_timeout: Duration,
) -> Result<Response<Body>, Infallible> {
    use tower_service::Service;
    let in_flight = phase.begin();
    let timed_out = Arc::new(AtomicBool::new(false));
    let (mut parts, body) = req.into_parts();
    parts.extensions.insert(ConnectInfo(peer));
    let body = Body::new(TimedBody {
        inner: body,
        deadline: Instant::now() + body_timeout,
        sleep: None,
        timed_out: Arc::clone(&timed_out),
    });
    let resp = match app.call(Request::from_parts(parts, body)).await {
        Ok(r) => r,
        Err(e) => match e {},
    };
    let resp = if timed_out.load(Ordering::Relaxed) {
        body_timeout_response(body_timeout)
    } else {
        resp
    };
    Ok(resp.map(|body| {
        Body::new(Marked {
            body,
            _in_flight: in_flight,
        })
    }))
}

/// The `408` for a body that did not arrive in time. The rest of the body is not read, so the
/// connection closes after it.
fn body_timeout_response(t: Duration) -> Response<Body> {
    let mut r = ApiError::new(
        StatusCode::REQUEST_TIMEOUT,
        code::BODY_TIMEOUT,
        "",
        format!(
            "the request body did not arrive within {} s of its headers",
            t.as_secs_f64()
        ),
    )
    .into_response();
    r.headers_mut()
        .insert(header::CONNECTION, HeaderValue::from_static("close"));
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_limits_are_refused_by_name() {
        let l = NetLimits {
            idle_timeout: Duration::ZERO,
            max_connections: 0,
            ..NetLimits::default()
        };
        let names: Vec<&str> = l.problems().iter().map(|p| p.0).collect();
        assert_eq!(names, ["idle_timeout", "max_connections"]);
        assert!(NetLimits::default().problems().is_empty());
    }
}
