//! The server clock. Server time is seconds since the store was created, times a speed-up (1 in
//! production; more when a simulated fleet should finish its work quickly). The epoch and the
//! speed-up are fixed when the store is created and kept in it, so time carries on across
//! restarts (the downtime included) and replayed ops keep their meaning.
//!
//! Tests use a [`Clock::manual`] clock and move it by hand.

use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

/// The server clock.
#[derive(Clone, Debug)]
pub struct Clock {
    kind: Kind,
}

#[derive(Clone, Debug)]
enum Kind {
    Wall { epoch_unix: f64, speedup: f64 },
    Manual(Arc<Mutex<f64>>),
}

/// Seconds since the Unix epoch, now.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl Clock {
    /// Wall-clock time since `epoch_unix`, times `speedup`.
    pub fn wall(epoch_unix: f64, speedup: f64) -> Clock {
        Clock {
            kind: Kind::Wall {
                epoch_unix,
                speedup,
            },
        }
    }
    /// A clock that stands at 0 until [`Clock::set`] moves it.
    pub fn manual() -> Clock {
        Clock {
            kind: Kind::Manual(Arc::new(Mutex::new(0.0))),
        }
    }
    /// Moves a manual clock (no effect on a wall clock).
    pub fn set(&self, t: f64) {
        if let Kind::Manual(m) = &self.kind {
            if let Ok(mut v) = m.lock() {
                *v = t;
            }
        }
    }
    /// Server time now.
    pub fn now(&self) -> f64 {
        match &self.kind {
            Kind::Wall {
                epoch_unix,
                speedup,
            } => ((unix_now() - epoch_unix) * speedup).max(0.0),
            Kind::Manual(m) => m.lock().map_or(0.0, |v| *v),
        }
    }
    /// Server seconds per wall-clock second (1 for a manual clock).
    pub fn speedup(&self) -> f64 {
        match &self.kind {
            Kind::Wall { speedup, .. } => *speedup,
            Kind::Manual(_) => 1.0,
        }
    }
    /// Unix time of server time 0.
    pub fn epoch_unix(&self) -> f64 {
        match &self.kind {
            Kind::Wall { epoch_unix, .. } => *epoch_unix,
            Kind::Manual(_) => 0.0,
        }
    }
}
