//! Every numeric tolerance the planner uses, in one place.
//!
//! Times, distances and costs are `f64` sums of many terms, so two computations of the same
//! quantity along different paths (the STN's forward pass, a region walk, a lower bound) can
//! differ in the last bits. The planner compares them with the slacks below, never with bare
//! literals, so a reader can see every place that trusts a near-equality and why.
//!
//! The slacks are far above `f64` rounding (`1.1e-16` relative per operation; a plan sums at
//! most a few thousand terms) and far below any difference a user can see (a millisecond, a
//! millimetre). The schedule checker ([`crate::check`]) keeps its own tolerance on purpose: it
//! must not share code with the planner it checks.

/// Relative slack on time, distance and cost comparisons: `REL · max(1, |x|)`.
pub const REL: f64 = 1e-9;

/// Relative slack for values that must agree almost to the last bit (the same sum taken in
/// another order), used where [`REL`] would be too loose to tell two real values apart.
pub const TIGHT: f64 = 1e-12;

/// How much a move must gain before it counts as a gain. Smaller "gains" are the rounding of
/// two cost sums of the same plan, and taking them would let the auction cycle.
pub const MIN_GAIN: f64 = 1e-7;

/// The slack on comparisons with `x`: [`REL`] relative, and absolute below 1.
#[inline]
pub fn slack(x: f64) -> f64 {
    REL * x.abs().max(1.0)
}

/// Whether `t` is past `hi` by more than the slack: a time window or a budget really broken.
#[inline]
pub fn past(t: f64, hi: f64) -> bool {
    t > hi + slack(hi)
}

/// A lower bound shaded down by [`REL`], so rounding can never make it exceed the value it
/// bounds (a bound that is too high would prune a candidate that is better).
#[inline]
pub fn shade_down(lb: f64) -> f64 {
    lb * (1.0 - REL)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slack_is_relative_above_one_and_absolute_below() {
        assert_eq!(slack(0.5), REL);
        assert_eq!(slack(-0.5), REL);
        assert_eq!(slack(1e6), 1e6 * REL);
    }

    #[test]
    fn past_ignores_rounding_and_sees_real_lateness() {
        let hi = 1000.0;
        // The same sum in another order is not late.
        let t = (0.1 + 0.2) * 1000.0 / 0.3;
        assert!(!past(t, hi));
        // A millisecond is.
        assert!(past(hi + 1e-3, hi));
    }

    #[test]
    fn shaded_bound_stays_below_the_value() {
        for lb in [1.0, 123.456, 1e9] {
            assert!(shade_down(lb) < lb);
            assert!(shade_down(lb) > lb * (1.0 - 2.0 * REL));
        }
    }
}
