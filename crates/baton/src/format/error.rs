//! Errors of the file readers: every problem of a file at once, each with a code, the field, the
//! cause and what to do about it.

use std::fmt;
use thiserror::Error;

/// The codes a [`FieldError`] can carry; tools match on these strings, so they never change
/// meaning (new ones may be added).
pub mod code {
    /// The text is not JSON (the reason gives line and column).
    pub const NOT_JSON: &str = "not_json";
    /// `format` is not the one this reader reads.
    pub const WRONG_FORMAT: &str = "wrong_format";
    /// A required field is absent or `null`.
    pub const MISSING_FIELD: &str = "missing_field";
    /// A field has the wrong JSON type (a string where a number belongs, …).
    pub const WRONG_TYPE: &str = "wrong_type";
    /// A value of the right type but outside what the field allows.
    pub const INVALID_VALUE: &str = "invalid_value";
    /// A number (or a count of elements) beyond the documented bounds of its field (see
    /// [`crate::format::bounds`]): too large to compute with safely, or beyond any horizon.
    pub const OUT_OF_RANGE: &str = "out_of_range";
    /// A location that is not a node of the map.
    pub const UNKNOWN_NODE: &str = "unknown_node";
    /// A reference to an item id that no item has.
    pub const UNKNOWN_ITEM: &str = "unknown_item";
    /// A time window that closes before it opens.
    pub const INVERTED_WINDOW: &str = "inverted_window";
    /// An id used twice where ids must be unique.
    pub const DUPLICATE_ID: &str = "duplicate_id";
    /// An item larger than every robot's capacity: no robot can ever carry it.
    pub const CANNOT_CARRY: &str = "cannot_carry";
    /// An item aboard two robots (or listed twice) at the start.
    pub const CARRIED_TWICE: &str = "carried_twice";
    /// Items aboard at the start that do not fit the robot.
    pub const OVER_CAPACITY: &str = "over_capacity";
    /// A place no path leads to where every plan must go: a robot's end from its start, the
    /// dropoff of an item aboard, a soft-window item's pickup or dropoff.
    pub const UNREACHABLE: &str = "unreachable";
    /// A deadline no plan can meet even driving straight there: a robot's `end_latest`, the
    /// `latest` of a hard-window item aboard at the start.
    pub const IMPOSSIBLE_WINDOW: &str = "impossible_window";
    /// A robot's `zone` names no zone of the map's `zones`.
    pub const UNKNOWN_ZONE: &str = "unknown_zone";
    /// A zone-bound robot's start or station outside its zone.
    pub const OUTSIDE_ZONE: &str = "outside_zone";
}

/// One problem in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldError {
    /// What kind of problem (one of [`code`]).
    pub code: String,
    /// Where, as a field path such as `items[3].pickup` (empty: the whole file).
    pub path: String,
    /// What is wrong, quoting the offending value.
    pub reason: String,
    /// What to do about it.
    pub hint: String,
}

impl FieldError {
    /// A problem at `path`.
    pub fn new(
        code: &str,
        path: impl Into<String>,
        reason: impl Into<String>,
        hint: impl Into<String>,
    ) -> Self {
        FieldError {
            code: code.to_string(),
            path: path.into(),
            reason: reason.into(),
            hint: hint.into(),
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = if self.path.is_empty() {
            "(file)"
        } else {
            &self.path
        };
        write!(f, "{at}: {} [{}]; {}", self.reason, self.code, self.hint)
    }
}

/// Every problem found in a file, in file order within each section. Never empty.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{}", Lines(&self.errors))]
pub struct FormatError {
    /// The problems, at least one.
    pub errors: Vec<FieldError>,
}

impl FormatError {
    /// The first error with this code at this path, if any.
    pub fn find(&self, code: &str, path: &str) -> Option<&FieldError> {
        self.errors
            .iter()
            .find(|e| e.code == code && e.path == path)
    }
    /// True when some error has this code and path.
    pub fn has(&self, code: &str, path: &str) -> bool {
        self.find(code, path).is_some()
    }
}

impl From<FieldError> for FormatError {
    fn from(e: FieldError) -> Self {
        FormatError { errors: vec![e] }
    }
}

/// Display helper: one error per line.
struct Lines<'a>(&'a [FieldError]);

impl fmt::Display for Lines<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_is_one_line_per_error() {
        let e = FormatError {
            errors: vec![
                FieldError::new(
                    code::MISSING_FIELD,
                    "items[0].latest",
                    "no `latest`",
                    "add it",
                ),
                FieldError::new(code::NOT_JSON, "", "line 1, column 2: oops", "fix the JSON"),
            ],
        };
        let text = e.to_string();
        assert_eq!(text.lines().count(), 2);
        assert!(text.starts_with("items[0].latest: no `latest` [missing_field]; add it"));
        assert!(text.lines().nth(1).unwrap().starts_with("(file): "));
        assert!(e.has(code::NOT_JSON, ""));
        assert!(!e.has(code::NOT_JSON, "items"));
    }
}
