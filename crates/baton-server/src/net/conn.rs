//! What one connection is doing, for its watchdog in [`super::serve`]: the [`Phase`] (requests
//! in flight, when it fell quiet, when the next head began), the socket that reports bytes
//! read ([`Watched`]), the request body under its deadline ([`TimedBody`]) and the response body
//! that holds the in-flight mark until it is written ([`Marked`]).

use super::NetLimits;
use axum::body::{Body, Bytes};
use http_body::{Frame, SizeHint};
use hyper::body::Incoming;
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::task::{Context, Poll};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;
use tokio::sync::Notify;
use tokio::time::{Instant, Sleep};

/// What a connection is doing, for its watchdog.
pub(super) struct Phase {
    state: Mutex<PhaseState>,
    /// Told whenever the deadline may have moved earlier or gone.
    pub(super) changed: Notify,
}

struct PhaseState {
    /// Requests whose response is not written yet (more than one only when pipelined).
    in_flight: usize,
    /// Requests begun on this connection.
    served: u64,
    /// When the last response was written (or the connection opened).
    quiet_since: Instant,
    /// The first byte of a request head read while nothing was in flight.
    head_since: Option<Instant>,
}

impl PhaseState {
    fn deadline(&self, l: &NetLimits) -> Option<Instant> {
        if self.in_flight > 0 {
            return None;
        }
        Some(match (self.served, self.head_since) {
            // A new connection must send its first request promptly.
            (0, _) => self.quiet_since + l.header_timeout,
            (_, Some(t)) => t + l.header_timeout,
            (_, None) => self.quiet_since + l.idle_timeout,
        })
    }
}

impl Phase {
    pub(super) fn new() -> Phase {
        Phase {
            state: Mutex::new(PhaseState {
                in_flight: 0,
                served: 0,
                quiet_since: Instant::now(),
                head_since: None,
            }),
            changed: Notify::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, PhaseState> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// When the connection must be closed if nothing changes; `None` while a request is in
    /// flight (its body has its own timeout; its response may stream for as long as it likes).
    pub(super) fn deadline(&self, l: &NetLimits) -> Option<Instant> {
        self.lock().deadline(l)
    }

    pub(super) fn why(&self) -> &'static str {
        let s = self.lock();
        match (s.served, s.head_since) {
            (0, _) | (_, Some(_)) => "no complete request head within the header timeout",
            (_, None) => "idle past the idle timeout",
        }
    }

    /// Bytes arrived: with nothing in flight they begin the next request's head.
    fn on_read(&self) {
        let mut s = self.lock();
        if s.in_flight == 0 && s.head_since.is_none() && s.served > 0 {
            s.head_since = Some(Instant::now());
            drop(s);
            self.changed.notify_one();
        }
    }

    /// A request's head has been read.
    pub(super) fn begin(self: &Arc<Phase>) -> InFlight {
        let mut s = self.lock();
        s.in_flight += 1;
        s.served += 1;
        s.head_since = None;
        drop(s);
        self.changed.notify_one();
        InFlight(Arc::clone(self))
    }
}

/// A request in flight; dropped when its response has been written (or abandoned).
pub(super) struct InFlight(Arc<Phase>);

impl Drop for InFlight {
    fn drop(&mut self) {
        let mut s = self.0.lock();
        s.in_flight = s.in_flight.saturating_sub(1);
        if s.in_flight == 0 {
            s.quiet_since = Instant::now();
        }
        drop(s);
        self.0.changed.notify_one();
    }
}

/// The socket, telling its connection's [`Phase`] when bytes arrive.
pub(super) struct Watched {
    pub(super) tcp: TcpStream,
    pub(super) phase: Arc<Phase>,
}

impl AsyncRead for Watched {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let this = self.get_mut();
        let before = buf.filled().len();
        let r = Pin::new(&mut this.tcp).poll_read(cx, buf);
        if matches!(r, Poll::Ready(Ok(()))) && buf.filled().len() > before {
            this.phase.on_read();
        }
        r
    }
}

impl AsyncWrite for Watched {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.get_mut().tcp).poll_write(cx, buf)
    }
    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.get_mut().tcp).poll_write_vectored(cx, bufs)
    }
    fn is_write_vectored(&self) -> bool {
        self.tcp.is_write_vectored()
    }
    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.get_mut().tcp).poll_flush(cx)
    }
    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.get_mut().tcp).poll_shutdown(cx)
    }
}

/// A request body that fails once its deadline passes while it is still arriving, and says so
/// in `timed_out` (the handler's error becomes a `408`).
pub(super) struct TimedBody {
    pub(super) inner: Incoming,
    pub(super) deadline: Instant,
    /// Made the first time the body has to wait.
    pub(super) sleep: Option<Pin<Box<Sleep>>>,
    pub(super) timed_out: Arc<AtomicBool>,
}

/// The error a timed-out body yields to the handler reading it.
#[derive(Debug, thiserror::Error)]
#[error("the request body did not arrive in time")]
struct BodyTimedOut;

impl TimedBody {
    fn expire(&mut self) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        self.timed_out.store(true, Ordering::Relaxed);
        Poll::Ready(Some(Err(axum::Error::new(BodyTimedOut))))
    }
}

impl http_body::Body for TimedBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        let this = self.get_mut();
        match Pin::new(&mut this.inner).poll_frame(cx) {
            Poll::Pending => {
                let deadline = this.deadline;
                let sleep = this
                    .sleep
                    .get_or_insert_with(|| Box::pin(tokio::time::sleep_until(deadline)));
                if sleep.as_mut().poll(cx).is_ready() {
                    return this.expire();
                }
                Poll::Pending
            }
            // A trickle that never makes us wait still ends at the deadline.
            Poll::Ready(Some(Ok(_))) if Instant::now() >= this.deadline => this.expire(),
            Poll::Ready(r) => Poll::Ready(r.map(|f| f.map_err(axum::Error::new))),
        }
    }
    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }
    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

/// A response body carrying its request's [`InFlight`] mark until hyper drops it (written or
/// abandoned).
pub(super) struct Marked {
    pub(super) body: Body,
    pub(super) _in_flight: InFlight,
}

impl http_body::Body for Marked {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        Pin::new(&mut self.get_mut().body).poll_frame(cx)
    }
    fn is_end_stream(&self) -> bool {
        self.body.is_end_stream()
    }
    fn size_hint(&self) -> SizeHint {
        self.body.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_follow_the_phase() {
        let l = NetLimits::default();
        let p = Arc::new(Phase::new());
        let t0 = p.lock().quiet_since;
        // New: the first head is due within the header timeout, bytes or not.
        assert_eq!(p.deadline(&l), Some(t0 + l.header_timeout));
        p.on_read();
        assert_eq!(
            p.deadline(&l),
            Some(t0 + l.header_timeout),
            "not moved by bytes"
        );
        let f = p.begin();
        assert_eq!(p.deadline(&l), None, "in flight: no deadline");
        p.on_read();
        assert_eq!(p.deadline(&l), None, "body bytes start no head");
        drop(f);
        let t1 = p.lock().quiet_since;
        assert!(t1 >= t0);
        assert_eq!(p.deadline(&l), Some(t1 + l.idle_timeout), "idle keep-alive");
        p.on_read();
        let t2 = p.lock().head_since.expect("a head begun");
        assert_eq!(p.deadline(&l), Some(t2 + l.header_timeout));
        p.on_read();
        assert_eq!(
            p.deadline(&l),
            Some(t2 + l.header_timeout),
            "more bytes do not extend it"
        );
        // However long a response takes, no deadline runs while it is in flight.
        let mut s = PhaseState {
            in_flight: 1,
            served: 9,
            quiet_since: t0,
            head_since: None,
        };
        assert_eq!(s.deadline(&l), None);
        s.in_flight = 0;
        assert_eq!(s.deadline(&l), Some(t0 + l.idle_timeout));
    }
}
