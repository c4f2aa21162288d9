//! Per-credential rate limits: a token bucket per credential, and one per client address for
//! calls without a credential the server knows.
//!
//! A call with a known bearer token spends from that credential's bucket (keyed by the token's
//! hash, so a person with two keys has two buckets), at the rate of its role: [`RateLimits`]
//! has one for robots, people and the operator. Every other call (no `Authorization`, or a
//! token the server does not know, on any route) spends from the bucket of the peer's IP
//! address at the `anonymous` rate, so a flood of wrong keys is slowed down as a whole instead
//! of getting a fresh bucket per guess. An empty bucket answers `429 rate_limited` with
//! `Retry-After` (whole seconds until the next call would pass); nothing else is done, and the
//! body is not read. The check runs before authentication, so it costs a flood one hash per call.
//!
//! A bucket holds at most `burst` calls and refills at `per_second`. A full bucket is the same as
//! none, which is how the table of buckets stays small: full ones are dropped when it grows.

use crate::auth::{hash_secret, Caller, Credentials};
use crate::error::{code, ApiError};
use axum::extract::{ConnectInfo, Request, State};
use axum::http::{HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::time::Instant;

/// A sustained rate with the burst allowed above it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rate {
    /// Calls per second, sustained.
    pub per_second: f64,
    /// Calls that may come at once after a quiet spell (the bucket's size).
    pub burst: f64,
}

impl Rate {
    /// `per_second` sustained, `burst` at once.
    pub const fn new(per_second: f64, burst: f64) -> Rate {
        Rate { per_second, burst }
    }

    /// Reads a limit as given on the command line: `PER_SECOND/BURST` (`10/50`), `PER_SECOND`
    /// alone (a burst of twice the rate, at least 1), or `off` (no limit: `None`).
    ///
    /// # Errors
    /// What is wrong with the text, for the person who typed it.
    pub fn parse_limit(text: &str) -> Result<Option<Rate>, String> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("off") {
            return Ok(None);
        }
        let number = |s: &str, what: &str| -> Result<f64, String> {
            let v: f64 = s
                .trim()
                .parse()
                .map_err(|_| format!("{what} {s:?} is not a number"))?;
            if v.is_finite() && v > 0.0 && v <= 1e9 {
                Ok(v)
            } else {
                Err(format!(
                    "{what} must be more than 0 and at most 1e9, not {s}"
                ))
            }
        };
        let (rate, burst) = match text.split_once('/') {
            Some((r, b)) => (number(r, "the rate")?, number(b, "the burst")?),
            None => {
                let r = number(text, "the rate")?;
                (r, (2.0 * r).max(1.0))
            }
        };
        if burst < 1.0 {
            return Err(format!("the burst must be at least 1 call, not {burst}"));
        }
        Ok(Some(Rate::new(rate, burst)))
    }
}

impl std::fmt::Display for Rate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.per_second, self.burst)
    }
}

/// The rate of each kind of caller; `None` is no limit.
///
/// The defaults are far above what the fleet and the dashboard need and what the load benchmark
/// sends (docs/server.md, "Connections, limits and shutdown"): 16 clients posting up to 120
/// requests per second together with the operator token, 80 robots reporting at 1000× real time
/// (a few to a few tens of calls per second each), a dashboard refreshing a few times a second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLimits {
    /// Each robot token. Default 100 per second, bursts of 200.
    pub robot: Option<Rate>,
    /// Each person's key. Default 10 per second, bursts of 50.
    pub person: Option<Rate>,
    /// The operator token. Default 500 per second, bursts of 1000.
    pub operator: Option<Rate>,
    /// Each client address, for calls without a known credential (public routes, missing or
    /// wrong keys). Default 50 per second, bursts of 200.
    pub anonymous: Option<Rate>,
}

impl Default for RateLimits {
    fn default() -> RateLimits {
        RateLimits {
            robot: Some(Rate::new(100.0, 200.0)),
            person: Some(Rate::new(10.0, 50.0)),
            operator: Some(Rate::new(500.0, 1000.0)),
            anonymous: Some(Rate::new(50.0, 200.0)),
        }
    }
}

impl RateLimits {
    /// No limit for anyone.
    pub const fn off() -> RateLimits {
        RateLimits {
            robot: None,
            person: None,
            operator: None,
            anonymous: None,
        }
    }
}

/// Whose bucket a call spends from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Key {
    /// A known credential, by its hash.
    Credential(String),
    /// A client address (no known credential).
    Address(IpAddr),
    /// No address known (a router called without a socket, as tests do), or the table is full.
    Elsewhere,
}

#[derive(Clone, Copy, Debug)]
struct Bucket {
    tokens: f64,
    at: Instant,
    rate: Rate,
}

impl Bucket {
    fn refilled(&self, now: Instant) -> f64 {
        let dt = now.saturating_duration_since(self.at).as_secs_f64();
        (self.tokens + dt * self.rate.per_second).min(self.rate.burst)
    }
}

/// Buckets kept before full ones are swept out; and most kept at all (past it, calls of new
/// client addresses share one bucket).
const SWEEP_FROM: usize = 4096;
const MOST_BUCKETS: usize = 100_000;

/// The buckets of one server.
#[derive(Debug)]
pub struct RateLimiter {
    limits: RateLimits,
    creds: Credentials,
    table: Mutex<Table>,
    refused: AtomicU64,
}

#[derive(Debug)]
struct Table {
    buckets: HashMap<Key, Bucket>,
    sweep_at: usize,
}

impl RateLimiter {
    /// Limits callers of `creds` (and everyone else by address) at `limits`.
    pub fn new(limits: RateLimits, creds: Credentials) -> Arc<RateLimiter> {
        Arc::new(RateLimiter {
            limits,
            creds,
            table: Mutex::new(Table {
                buckets: HashMap::new(),
                sweep_at: SWEEP_FROM,
            }),
            refused: AtomicU64::new(0),
        })
    }

    /// Calls answered `429` so far.
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    /// The limits in force.
    pub fn limits(&self) -> &RateLimits {
        &self.limits
    }

    /// Spends one call from `key`'s bucket at `rate`, or says how long until one is there.
    fn take(&self, key: Key, rate: Rate, now: Instant) -> Result<(), f64> {
        let mut t = self
            .table
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if t.buckets.len() >= t.sweep_at {
            // A full bucket is the same as none: dropping them changes no answer.
            t.buckets.retain(|_, b| b.refilled(now) < b.rate.burst);
            t.sweep_at = (2 * t.buckets.len()).max(SWEEP_FROM);
        }
        let key = if t.buckets.len() >= MOST_BUCKETS
            && matches!(key, Key::Address(_))
            && !t.buckets.contains_key(&key)
        {
            Key::Elsewhere
        } else {
            key
        };
        let b = t.buckets.entry(key).or_insert(Bucket {
            tokens: rate.burst,
            at: now,
            rate,
        });
        b.tokens = b.refilled(now);
        b.at = now;
        b.rate = rate;
        if b.tokens >= 1.0 {
            b.tokens -= 1.0;
            Ok(())
        } else {
            Err((1.0 - b.tokens) / rate.per_second)
        }
    }

    /// The bucket and rate of a call, and what to call the caller in a refusal.
    fn classify(&self, req: &Request) -> (Key, Option<Rate>, &'static str) {
        if let Some(token) = bearer(req) {
            if let Some(caller) = self.creds.lookup(token) {
                let key = Key::Credential(hash_secret(token));
                return match caller {
                    Caller::Robot(_) => (key, self.limits.robot, "this robot token"),
                    Caller::Person(_) => (key, self.limits.person, "this key"),
                    Caller::Operator => (key, self.limits.operator, "the operator token"),
                };
            }
        }
        let key = req
            .extensions()
            .get::<ConnectInfo<SocketAddr>>()
            .map_or(Key::Elsewhere, |c| Key::Address(c.0.ip()));
        (
            key,
            self.limits.anonymous,
            "calls from this address without a valid key",
        )
    }
}

/// The bearer token of a request, if any (as `auth` reads it).
fn bearer(req: &Request) -> Option<&str> {
    let v = req
        .headers()
        .get(axum::http::header::AUTHORIZATION)?
        .to_str()
        .ok()?;
    let (scheme, token) = v.split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then_some(token.trim())
}

/// Middleware: spends one call from the caller's bucket, or answers `429` with `Retry-After`.
pub async fn limit(State(l): State<Arc<RateLimiter>>, req: Request, next: Next) -> Response {
    let (key, rate, who) = l.classify(&req);
    let Some(rate) = rate else {
        return next.run(req).await;
    };
    match l.take(key, rate, Instant::now()) {
        Ok(()) => next.run(req).await,
        Err(wait) => {
            l.refused.fetch_add(1, Ordering::Relaxed);
            too_many(who, rate, wait)
        }
    }
}

fn too_many(who: &str, rate: Rate, wait: f64) -> Response {
    // Whole seconds, rounded up: a client that waits this long is let through.
    let secs = wait.ceil().max(1.0) as u64;
    let mut r = ApiError::new(
        StatusCode::TOO_MANY_REQUESTS,
        code::RATE_LIMITED,
        "Authorization",
        format!(
            "too many calls with {who}: at most {} per second (bursts of {}); retry in {secs} s",
            rate.per_second, rate.burst
        ),
    )
    .into_response();
    r.headers_mut()
        .insert(axum::http::header::RETRY_AFTER, HeaderValue::from(secs));
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn limiter() -> Arc<RateLimiter> {
        RateLimiter::new(RateLimits::default(), Credentials::default())
    }

    #[test]
    fn a_bucket_lets_its_burst_through_then_its_rate() {
        let l = limiter();
        let key = || Key::Credential("k".into());
        let r = Rate::new(2.0, 5.0);
        let t0 = Instant::now();
        for _ in 0..5 {
            assert!(l.take(key(), r, t0).is_ok());
        }
        let wait = l.take(key(), r, t0).unwrap_err();
        assert!(
            (wait - 0.5).abs() < 1e-9,
            "one call refills in 1/2 s: {wait}"
        );
        assert!(l.take(key(), r, t0 + Duration::from_millis(499)).is_err());
        assert!(l.take(key(), r, t0 + Duration::from_millis(1000)).is_ok());
        // Another key has its own bucket.
        assert!(l.take(Key::Credential("other".into()), r, t0).is_ok());
    }

    #[test]
    fn full_buckets_are_swept_without_changing_answers() {
        let l = limiter();
        let r = Rate::new(1.0, 2.0);
        let t0 = Instant::now();
        for i in 0..(SWEEP_FROM as u32 + 10) {
            let ip = IpAddr::from(i.to_be_bytes());
            assert!(l.take(Key::Address(ip), r, t0).is_ok());
        }
        let busy = Key::Address(IpAddr::from([9, 9, 9, 9]));
        assert!(l.take(busy.clone(), r, t0).is_ok());
        assert!(l.take(busy.clone(), r, t0).is_ok());
        // A second later every other bucket is full again, and swept once the table grows;
        // the busy one has refilled one call only and is kept.
        let t1 = t0 + Duration::from_secs(1);
        for i in 0..(SWEEP_FROM as u32) {
            let ip = IpAddr::from((i + 1_000_000).to_be_bytes());
            assert!(l.take(Key::Address(ip), r, t1).is_ok());
        }
        assert!(l.table.lock().unwrap().buckets.len() <= SWEEP_FROM + 10);
        assert!(l.take(busy.clone(), r, t1).is_ok());
        assert!(
            l.take(busy, r, t1).is_err(),
            "sweeping lost the busy bucket"
        );
    }

    /// The load benchmark's heaviest credential: 16 Poisson clients offering 120 requests per
    /// second together, plus the live-set sampler at 10 per second, all with the operator token
    /// (`baton-fleet`'s `load.rs`), for its 40 s. Not one call may be refused at the default operator rate.
    #[test]
    fn the_load_benchmarks_operator_traffic_is_never_limited() {
        use rand::{Rng, SeedableRng};
        let l = limiter();
        let rate = RateLimits::default().operator.unwrap();
        let t0 = Instant::now();
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let mut t = 0.0;
        let mut n = 0;
        while t < 40.0 {
            let u: f64 = rng.gen_range(f64::EPSILON..1.0);
            t += -u.ln() / 130.0;
            let at = t0 + Duration::from_secs_f64(t);
            assert!(
                l.take(Key::Credential("op".into()), rate, at).is_ok(),
                "call {n} at {t}"
            );
            n += 1;
        }
        assert!(n > 4000);
    }

    #[test]
    fn limits_read_as_typed() {
        assert_eq!(Rate::parse_limit("10/50"), Ok(Some(Rate::new(10.0, 50.0))));
        assert_eq!(Rate::parse_limit("0.5"), Ok(Some(Rate::new(0.5, 1.0))));
        assert_eq!(Rate::parse_limit(" OFF "), Ok(None));
        for bad in [
            "", "0", "-1/5", "x/5", "5/y", "1e400", "NaN", "5/0.5", "1/2/3",
        ] {
            assert!(Rate::parse_limit(bad).is_err(), "{bad:?} accepted");
        }
    }
}
