//! When long work must stop: a [`Deadline`] that the improver, the auction and the transfer
//! search check inside their loops.
//!
//! A time budget checked only between iterations holds only as well as the longest iteration
//! is short; with hand-overs on a large instance one ruin-and-recreate iteration can take
//! minutes (the auction's joint bids over every pair of robots). So the budgeted calls hand a
//! deadline down and every loop whose one pass is short (one insertion, one transfer or joint
//! bid, one round's setup) asks [`Deadline::passed`] before each pass. Work cut short that way
//! is thrown away whole: the caller keeps the best schedule it had, never a half-made one.
//!
//! A deadline that never passes ([`Deadline::never`], the default) changes nothing: the same
//! calls in the same order, so a run counted in iterations gives the same result with or
//! without this machinery. [`Deadline::after_checks`] passes after a number of checks instead
//! of a time, so a test can say "stop in the middle" without measuring seconds.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A point after which long work stops (see the module documentation). Cheap to check (one
/// clock read) and to clone (it may be shared by threads).
#[derive(Clone, Debug, Default)]
pub struct Deadline {
    kind: Kind,
}

#[derive(Clone, Debug, Default)]
enum Kind {
    /// Never passes.
    #[default]
    Never,
    /// Passes at this instant.
    At(Instant),
    /// Passes once this many checks have been answered "not yet" (shared by the clones).
    Checks(Arc<AtomicU64>),
}

impl Deadline {
    /// A deadline that never passes.
    pub fn never() -> Self {
        Deadline { kind: Kind::Never }
    }

    /// A deadline at `at`.
    pub fn at(at: Instant) -> Self {
        Deadline { kind: Kind::At(at) }
    }

    /// A deadline `d` from now.
    pub fn within(d: Duration) -> Self {
        // A budget too large for the clock never passes.
        match Instant::now().checked_add(d) {
            Some(at) => Deadline::at(at),
            None => Deadline::never(),
        }
    }

    /// A deadline that answers "not yet" to the first `n` checks (by any clone) and "passed"
    /// to every later one: work stopped by a count of checks, for tests.
    pub fn after_checks(n: u64) -> Self {
        Deadline {
            kind: Kind::Checks(Arc::new(AtomicU64::new(n))),
        }
    }

    /// Whether the deadline has passed. Once it has, it stays passed.
    pub fn passed(&self) -> bool {
        match &self.kind {
            Kind::Never => false,
            Kind::At(at) => Instant::now() >= *at,
            Kind::Checks(left) => left
                .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
                .is_err(),
        }
    }

    /// How many more checks a [`Deadline::after_checks`] deadline answers "not yet" (`None`
    /// for the others): what a test reads to count the checks some work made.
    pub fn checks_left(&self) -> Option<u64> {
        match &self.kind {
            Kind::Checks(left) => Some(left.load(Ordering::Relaxed)),
            _ => None,
        }
    }

    /// Whether this deadline can ever pass (false for [`Deadline::never`]).
    pub fn is_set(&self) -> bool {
        !matches!(self.kind, Kind::Never)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn never_never_passes() {
        let d = Deadline::never();
        assert!((0..1000).all(|_| !d.passed()));
        assert!(!d.is_set());
    }

    #[test]
    fn after_checks_counts_every_clone() {
        let d = Deadline::after_checks(3);
        let e = d.clone();
        assert!(!d.passed());
        assert!(!e.passed());
        assert!(!d.passed());
        assert_eq!(d.checks_left(), Some(0));
        assert!(e.passed());
        assert!(d.passed(), "stays passed");
        assert_eq!(e.checks_left(), Some(0));
        assert_eq!(Deadline::never().checks_left(), None);
    }

    #[test]
    fn a_past_instant_has_passed_and_a_far_one_has_not() {
        assert!(Deadline::at(Instant::now()).passed());
        assert!(!Deadline::within(Duration::from_secs(3600)).passed());
        assert!(!Deadline::within(Duration::MAX).is_set());
    }
}
