//! What the Core needs to speak to people about time and to bound request times: the wall
//! clock's epoch and speed-up (so reasons say "10:23:07 UTC", not "1389.262") and the request
//! horizon. Both are settings, not state: they are not logged, and the engine sets them from
//! the store's clock before it replays the log, so replayed answers read the same as live ones.

use super::Core;
use crate::humane::{ClockText, DEFAULT_HORIZON};
use baton::auction::TooLate;

/// The Core's clock settings.
#[derive(Clone, Copy, Debug)]
pub(super) struct ClockSettings {
    /// Server time to wall time.
    pub(super) text: ClockText,
    /// Request times may lie at most this far past now (server seconds).
    pub(super) horizon: f64,
}

impl Default for ClockSettings {
    fn default() -> Self {
        ClockSettings {
            text: ClockText::default(),
            horizon: DEFAULT_HORIZON,
        }
    }
}

impl Core {
    /// The wall clock behind server time (`GET /api/v1/clock`'s `epoch_unix` and `speedup`),
    /// for the times in reasons and messages. Call it before replaying the log.
    pub fn set_clock(&mut self, epoch_unix: f64, speedup: f64) {
        self.clock.text = ClockText::new(epoch_unix, speedup);
    }

    /// How far past now (server seconds) a request's `earliest` and `latest` may lie
    /// (default [`DEFAULT_HORIZON`], 30 days). Values that are not finite and positive are
    /// ignored.
    pub fn set_horizon(&mut self, secs: f64) {
        if secs.is_finite() && secs > 0.0 {
            self.clock.horizon = secs;
        }
    }

    /// The request horizon (server seconds).
    pub fn horizon(&self) -> f64 {
        self.clock.horizon
    }

    /// Server time `t` as a clock time, dated when not today (see [`ClockText::at`]).
    pub(super) fn time_text(&self, t: f64) -> String {
        self.clock.text.at(t, self.last_t)
    }

    /// `secs` server seconds as a wall-clock duration.
    pub(super) fn span_text(&self, secs: f64) -> String {
        self.clock.text.span(secs)
    }

    /// A planner's reason for people: the "cannot be delivered by …" rejection said in clock
    /// times and the gap as a duration; any other reason as the planner gave it.
    pub fn reason_text(&self, why: &str) -> String {
        let Some(late) = TooLate::from_reason(why) else {
            return why.to_string();
        };
        let head = why
            .find("cannot be delivered by ")
            .map_or("", |i| &why[..i]);
        format!(
            "{head}cannot be delivered by {}: the earliest a robot can deliver it is {}, {} after the deadline",
            self.time_text(late.deadline.0),
            self.time_text(late.earliest.0),
            self.span_text(late.earliest.0 - late.deadline.0),
        )
    }
}
