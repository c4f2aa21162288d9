//! The messages' timestamps: ISO 8601 in UTC with milliseconds, `2026-12-23T22:04:05.123Z`.
//!
//! VDA 5050 2.0.0 (section 6.4) writes them `YYYY-MM-DDTHH:mm:ss.ssZ`; the schemas ask for JSON
//! Schema's `date-time` (RFC 3339), which this form is. The calendar arithmetic is `humantime`'s.

use std::time::SystemTime;

/// The current time as a message timestamp, e.g. `2026-12-23T22:04:05.123Z`.
pub fn now() -> String {
    format(SystemTime::now())
}

/// `t` as a message timestamp: RFC 3339 in UTC with exactly three fractional digits.
///
/// Times before 1970 are outside what `humantime` formats; no message carries one.
pub fn format(t: SystemTime) -> String {
    humantime::format_rfc3339_millis(t).to_string()
}

/// Reads an RFC 3339 timestamp in UTC with any number of fractional digits (or none), as
/// vehicles send them; `None` when it is not one (a local time with an offset, say).
pub fn parse(s: &str) -> Option<SystemTime> {
    humantime::parse_rfc3339(s).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    #[test]
    fn formats_with_milliseconds_in_utc() {
        let t = UNIX_EPOCH + Duration::from_millis(1_798_063_445_123);
        assert_eq!(format(t), "2026-12-23T22:04:05.123Z");
        assert_eq!(format(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
    }

    #[test]
    fn parses_what_it_formats_and_what_vehicles_send() {
        let t = UNIX_EPOCH + Duration::from_millis(1_798_063_445_123);
        assert_eq!(parse(&format(t)), Some(t));
        assert_eq!(
            parse("2017-04-15T11:40:03.12Z"),
            Some(UNIX_EPOCH + Duration::from_millis(1_492_256_403_120))
        );
        assert!(parse("yesterday").is_none());
        let now = now();
        assert_eq!(now.len(), "2026-12-23T22:04:05.123Z".len());
        assert!(now.ends_with('Z'));
    }
}
