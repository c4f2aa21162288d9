//! Times and durations as people read them: "10:23:07 UTC", "1 min 33 s".
//!
//! The API's numbers are seconds on the server clock (see [`crate::clock`]); messages meant
//! for people (refusal reasons, rejection reasons) say wall-clock times instead. Server time
//! `t` is wall time `epoch_unix + t / speedup`, and a span of `d` server seconds lasts
//! `d / speedup` wall seconds, so a simulation run faster than real time still reads true on
//! the wall clock. Times are in UTC (the server keeps no time-zone database) and are labelled
//! so; the date is added when it is not the day of "now".

/// Default horizon of request times: a request's `earliest` and `latest` may lie at most this
/// far (server seconds) past the server's time now. 30 days.
pub const DEFAULT_HORIZON: f64 = 30.0 * 86_400.0;

/// Wall-clock times further than this from 1970 (about 3,000 years) are not dated; their
/// server time is shown instead. No accepted input comes near it.
const LARGEST_WALL: f64 = 1.0e11;

/// How server times map to the wall clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockText {
    /// Unix time (seconds) of server time 0.
    pub epoch_unix: f64,
    /// Server seconds per wall-clock second (> 0).
    pub speedup: f64,
}

impl Default for ClockText {
    /// Epoch 1970, speed-up 1: what a manual (test) clock has.
    fn default() -> Self {
        ClockText {
            epoch_unix: 0.0,
            speedup: 1.0,
        }
    }
}

impl ClockText {
    /// The mapping of a clock; a speed-up that is not a finite positive number counts as 1.
    pub fn new(epoch_unix: f64, speedup: f64) -> ClockText {
        ClockText {
            epoch_unix: if epoch_unix.is_finite() {
                epoch_unix
            } else {
                0.0
            },
            speedup: if speedup.is_finite() && speedup > 0.0 {
                speedup
            } else {
                1.0
            },
        }
    }

    /// Unix time of server time `t`.
    pub fn wall(&self, t: f64) -> f64 {
        self.epoch_unix + t / self.speedup
    }

    /// Server time `t` as a clock time, with its date when it is not on the day of `now`:
    /// "10:23:07 UTC", "10:23:07 UTC on 2025-03-04".
    pub fn at(&self, t: f64, now: f64) -> String {
        let (w, n) = (self.wall(t), self.wall(now));
        if !(w.is_finite() && w.abs() < LARGEST_WALL) {
            return format!("server time {}", seconds(t));
        }
        let day = |x: f64| (x / 86_400.0).floor();
        let time = clock_of(w);
        if n.is_finite() && day(w) == day(n) {
            time
        } else {
            format!("{time} on {}", date_of(w))
        }
    }

    /// A span of `secs` server seconds as wall-clock time: "1 min 33 s".
    pub fn span(&self, secs: f64) -> String {
        duration(secs / self.speedup)
    }
}

/// Server time `t` as a UTC clock time, "10:23:07 UTC", for a clock with this epoch and
/// speed-up.
pub fn clock_time(t: f64, epoch_unix: f64, speedup: f64) -> String {
    let w = ClockText::new(epoch_unix, speedup).wall(t);
    if w.is_finite() && w.abs() < LARGEST_WALL {
        clock_of(w)
    } else {
        format!("server time {}", seconds(t))
    }
}

/// Server seconds as a number, in exponent form when huge ("1e300", not 301 digits).
pub(crate) fn seconds(t: f64) -> String {
    if t.abs() < 1e9 {
        format!("{t}")
    } else {
        format!("{t:e}")
    }
}

/// "HH:MM:SS UTC" of a Unix time (seconds rounded to the nearest).
fn clock_of(unix: f64) -> String {
    let secs = unix.round() as i64;
    let s = secs.rem_euclid(86_400);
    format!("{:02}:{:02}:{:02} UTC", s / 3600, s % 3600 / 60, s % 60)
}

/// "YYYY-MM-DD" of a Unix time.
fn date_of(unix: f64) -> String {
    let (y, m, d) = civil_from_days((unix.round() as i64).div_euclid(86_400));
    format!("{y:04}-{m:02}-{d:02}")
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (Howard Hinnant's
/// `civil_from_days`: eras of 400 years, years starting in March so the leap day comes last).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // day of era, 0..146096
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of era
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of the March-based year
    let mp = (5 * doy + 2) / 153; // month, March = 0
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// A duration in seconds as people say it: "0.4 s", "12 s", "1 min 33 s", "2 h 5 min",
/// "3 d 4 h". The sign is dropped (say "before" or "after" around it); not finite: "forever".
pub fn duration(secs: f64) -> String {
    if !secs.is_finite() {
        return "forever".to_string();
    }
    let x = secs.abs();
    if x < 10.0 {
        let tenths = (x * 10.0).round() / 10.0;
        return if tenths.fract() == 0.0 {
            format!("{tenths:.0} s")
        } else {
            format!("{tenths:.1} s")
        };
    }
    let s = x.round() as u64;
    let (d, h, m, sec) = (s / 86_400, s % 86_400 / 3600, s % 3600 / 60, s % 60);
    let pair = |a: u64, ua: &str, b: u64, ub: &str| {
        if b == 0 {
            format!("{a} {ua}")
        } else {
            format!("{a} {ua} {b} {ub}")
        }
    };
    if d > 0 {
        pair(d, "d", h, "h")
    } else if h > 0 {
        pair(h, "h", m, "min")
    } else if m > 0 {
        pair(m, "min", sec, "s")
    } else {
        format!("{sec} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_like_speech() {
        assert_eq!(duration(0.0), "0 s");
        assert_eq!(duration(0.44), "0.4 s");
        assert_eq!(duration(-3.0), "3 s");
        assert_eq!(duration(12.4), "12 s");
        assert_eq!(duration(93.0), "1 min 33 s");
        assert_eq!(duration(120.0), "2 min");
        assert_eq!(duration(3600.0 * 2.0 + 300.0), "2 h 5 min");
        assert_eq!(duration(86_400.0 * 3.0 + 3600.0 * 4.0 + 59.0), "3 d 4 h");
        assert_eq!(duration(f64::INFINITY), "forever");
        assert_eq!(duration(f64::NAN), "forever");
    }

    #[test]
    fn dates_match_known_days() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
        assert_eq!(civil_from_days(20_089), (2025, 1, 1));
    }

    #[test]
    fn clock_times_follow_the_epoch_and_the_speedup() {
        // 2025-01-01 10:00:00 UTC.
        let epoch = 1_735_725_600.0;
        assert_eq!(clock_time(0.0, epoch, 1.0), "10:00:00 UTC");
        assert_eq!(clock_time(623.4, epoch, 1.0), "10:10:23 UTC");
        // At speed-up 10, 600 server seconds are one wall minute.
        assert_eq!(clock_time(600.0, epoch, 10.0), "10:01:00 UTC");
        let c = ClockText::new(epoch, 10.0);
        assert_eq!(c.span(930.0), "1 min 33 s");
        assert_eq!(c.at(600.0, 0.0), "10:01:00 UTC");
        // Another day than now's gets its date.
        let c = ClockText::new(epoch, 1.0);
        assert_eq!(c.at(86_400.0, 0.0), "10:00:00 UTC on 2025-01-02");
        assert_eq!(c.at(1e300, 0.0), "server time 1e300");
        // A speed-up that cannot be used counts as 1.
        assert_eq!(ClockText::new(epoch, 0.0).speedup, 1.0);
    }
}
