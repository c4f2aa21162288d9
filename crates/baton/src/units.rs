//! Newtypes for the three quantities a schedule mixes: time, distance and cost.
//!
//! Distances are in the map's unit (blocks, metres, …); times are distance divided by a robot's
//! speed. Keeping them apart means `time + distance` does not compile; converting needs an explicit
//! speed (`Dist::over`) or a price (`Dist::priced`).

use std::fmt;
use std::iter::Sum;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

macro_rules! quantity {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
        pub struct $name(pub f64);

        impl $name {
            /// Zero.
            pub const ZERO: $name = $name(0.0);
            /// Positive infinity (no bound).
            pub const INFINITY: $name = $name(f64::INFINITY);
            /// The larger of two values.
            #[inline]
            pub fn max(self, other: $name) -> $name {
                $name(self.0.max(other.0))
            }
            /// The smaller of two values.
            #[inline]
            pub fn min(self, other: $name) -> $name {
                $name(self.0.min(other.0))
            }
            /// The raw value.
            #[inline]
            pub fn get(self) -> f64 {
                self.0
            }
            /// True unless infinite or NaN.
            #[inline]
            pub fn is_finite(self) -> bool {
                self.0.is_finite()
            }
        }
        impl Add for $name {
            type Output = $name;
            #[inline]
            fn add(self, o: $name) -> $name {
                $name(self.0 + o.0)
            }
        }
        impl Sub for $name {
            type Output = $name;
            #[inline]
            fn sub(self, o: $name) -> $name {
                $name(self.0 - o.0)
            }
        }
        impl AddAssign for $name {
            #[inline]
            fn add_assign(&mut self, o: $name) {
                self.0 += o.0;
            }
        }
        impl SubAssign for $name {
            #[inline]
            fn sub_assign(&mut self, o: $name) {
                self.0 -= o.0;
            }
        }
        impl Neg for $name {
            type Output = $name;
            #[inline]
            fn neg(self) -> $name {
                $name(-self.0)
            }
        }
        impl Mul<f64> for $name {
            type Output = $name;
            #[inline]
            fn mul(self, k: f64) -> $name {
                $name(self.0 * k)
            }
        }
        impl Sum for $name {
            fn sum<I: Iterator<Item = $name>>(it: I) -> $name {
                $name(it.map(|x| x.0).sum())
            }
        }
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                fmt::Display::fmt(&self.0, f)
            }
        }
    };
}

quantity!(
    /// A point in time or a duration, in the map's distance unit divided by speed.
    Time
);
quantity!(
    /// A distance in the map's unit.
    Dist
);
quantity!(
    /// A cost in the objective's units.
    Cost
);

impl Dist {
    /// Time to cover this distance at `speed` (distance units per time unit).
    #[inline]
    pub fn over(self, speed: f64) -> Time {
        Time(self.0 / speed)
    }
    /// This distance priced at `per_unit`.
    #[inline]
    pub fn priced(self, per_unit: f64) -> Cost {
        Cost(self.0 * per_unit)
    }
}

impl Time {
    /// This much time priced at `per_unit` (e.g. lateness at K_late).
    #[inline]
    pub fn priced(self, per_unit: f64) -> Cost {
        Cost(self.0 * per_unit)
    }
}
