//! What comes in: bodies, query strings and path ids, each refused with the JSON error
//! `{code, field, message}` naming the offending field by its JSON path.
//!
//! - Bodies ([`parse_body`]): at most [`super::BODY_LIMIT`] bytes, valid UTF-8, JSON of the
//!   route's type. Errors carry the path serde was at (`serde_path_to_error`): a wrong type at
//!   `done[2].time`, a number too large for `size`, `NaN` or `1e400` for `earliest`, a key given
//!   twice (`duplicate_field`; serde's derived structs refuse duplicates, the key is named).
//!   Then the type's own bounds that need no state ([`Admissible`]): ids, names, capacity, speed.
//! - Query strings ([`Query`]): axum's extractor answers plain text; this one answers JSON with
//!   the parameter named.
//! - Path ids ([`Path`]): the one id grammar ([`crate::ids`]); an id outside it cannot exist.
//!
//! Bounds that need the server's state or clock (nodes of the map, the request horizon) are
//! the Core's (`core::check`).

use crate::error::{code, ApiError};
use crate::ids::id_problem;
use crate::wire::{EdgeRef, NewPerson, NewRequest, NewRobot, StateReport};
use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::StatusCode;
use serde::de::DeserializeOwned;
use serde_path_to_error::Segment;

/// Largest robot capacity, in item sizes.
pub const MAX_CAPACITY: u32 = 10_000;
/// Slowest robot speed, map units per second (a millimetre a second on a map in metres).
pub const MIN_SPEED: f64 = 1e-3;
/// Fastest robot speed, map units per second.
pub const MAX_SPEED: f64 = 1e4;
/// Largest transfer budget (detour), map units.
pub const MAX_BUDGET: f64 = 1e7;
/// Longest person name, in characters (after trimming).
pub const MAX_NAME_LEN: usize = 100;

/// A body type's own bounds, checked right after parsing, before anything else looks at it.
pub(crate) trait Admissible {
    /// Refuses a value out of bounds, naming the field.
    fn admit(&self) -> Result<(), ApiError>;
}

/// Parses a body: UTF-8, JSON of type `T`, then `T`'s own bounds.
pub(crate) fn parse_body<T: DeserializeOwned + Admissible>(bytes: &[u8]) -> Result<T, ApiError> {
    if let Err(e) = std::str::from_utf8(bytes) {
        return Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            code::INVALID_UTF8,
            "",
            format!(
                "the body is not valid UTF-8 (bad bytes at offset {}); send JSON in UTF-8",
                e.valid_up_to()
            ),
        ));
    }
    // Every body is an object; serde would also read a struct from a list, by position.
    let first = bytes.iter().position(|b| !b.is_ascii_whitespace());
    if let Some(found) = first.and_then(|i| value_kind_at(bytes, i)) {
        if found != "an object" {
            return Err(ApiError::new(
                StatusCode::BAD_REQUEST,
                code::WRONG_TYPE,
                "",
                format!("the body must be a JSON object, found {found}"),
            ));
        }
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let v: T = serde_path_to_error::deserialize(&mut de).map_err(|e| body_error(&e, bytes))?;
    de.end().map_err(|e| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            code::MALFORMED_JSON,
            "",
            format!("the body has more after its JSON value: {e}"),
        )
    })?;
    v.admit()?;
    Ok(v)
}

/// The JSON path of a serde path: `done[2].action`, `position.next`; empty at the root.
fn path_text<'a>(segments: impl Iterator<Item = &'a Segment>) -> String {
    let mut out = String::new();
    for s in segments {
        match s {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } | Segment::Enum { variant: key } => join(&mut out, key),
            // A key serde could not read (the body ended inside it): the path ends before.
            Segment::Unknown => break,
        }
    }
    out
}

/// Appends a key: `a.b` for a plain key (letters, digits, `_`, `-`), `a["x y"]` (JSON-quoted)
/// for any other, the empty key included, so every key can be named.
fn join(path: &mut String, key: &str) {
    let plain = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !plain {
        path.push('[');
        path.push_str(&serde_json::to_string(key).unwrap_or_default());
        path.push(']');
        return;
    }
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(key);
}

/// The first `quoted` name in a serde message ("unknown field `colour`, expected …").
fn quoted(msg: &str) -> Option<&str> {
    msg.split('`').nth(1)
}

/// `parent.key`, unless the path already ends at `key`.
fn child(parent: &str, key: &str) -> String {
    let mut p = parent.to_string();
    join(&mut p, key);
    let last = &p[parent.len()..];
    let last = last.strip_prefix('.').unwrap_or(last);
    let ends_at_key = parent == last
        || parent.ends_with(&format!(".{last}"))
        || (last.starts_with('[') && parent.ends_with(last));
    if ends_at_key {
        parent.to_string()
    } else {
        p
    }
}

/// serde's names of what it expected, in words.
fn expected_words(msg: &str) -> String {
    let Some((_, exp)) = msg.rsplit_once(", expected ") else {
        return String::new();
    };
    let exp = exp.split(" at line ").next().unwrap_or(exp);
    let words = match exp {
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number ≥ 0",
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number",
        "f32" | "f64" => "a number",
        "a boolean" => "true or false",
        "a sequence" => "a list",
        other if other.starts_with("struct ") => "an object",
        other => other,
    };
    format!(" (expected {words})")
}

/// The byte offset of serde_json's 1-based (line, column).
fn offset_of(bytes: &[u8], line: usize, column: usize) -> usize {
    let mut start = 0;
    for _ in 1..line {
        match bytes[start..].iter().position(|&b| b == b'\n') {
            Some(i) => start += i + 1,
            None => break,
        }
    }
    (start + column.saturating_sub(1)).min(bytes.len())
}

/// What a valid JSON value at `at` is, when one is there: serde_json reports a value of the
/// wrong type for an enum ("window": 3) as a syntax error, "expected value".
fn value_kind_at(bytes: &[u8], at: usize) -> Option<&'static str> {
    let rest = &bytes[at..];
    let mut values =
        serde_json::Deserializer::from_slice(rest).into_iter::<serde::de::IgnoredAny>();
    values.next()?.ok()?;
    Some(match rest.first()? {
        b'"' => "a string",
        b't' | b'f' => "a boolean",
        b'n' => "null",
        b'[' => "a list",
        b'{' => "an object",
        _ => "a number",
    })
}

/// A body that is not JSON at `path` (or holds a number serde_json cannot represent).
fn syntax_error(inner: &serde_json::Error, path: &str, bytes: &[u8]) -> ApiError {
    let msg = inner.to_string();
    let name = field_name(path);
    if msg.starts_with("expected value") {
        let at = offset_of(bytes, inner.line(), inner.column());
        if let Some(found) = value_kind_at(bytes, at) {
            return ApiError::new(
                StatusCode::BAD_REQUEST,
                code::WRONG_TYPE,
                path,
                format!("{name} has the wrong type: found {found}"),
            );
        }
    }
    if msg.starts_with("number out of range") {
        return ApiError::invalid(
            code::INVALID_VALUE,
            path,
            format!("{name} is a number too large to use: {msg}"),
        );
    }
    let hint = if msg.starts_with("expected value") {
        " (numbers must be finite JSON numbers: NaN and Infinity are not JSON)"
    } else {
        ""
    };
    ApiError::new(
        StatusCode::BAD_REQUEST,
        code::MALFORMED_JSON,
        path,
        format!("{name} is not valid JSON: {msg}{hint}"),
    )
}

/// How a message names a field: "`size`", or "the body" at the root.
fn field_name(path: &str) -> String {
    if path.is_empty() {
        "the body".to_string()
    } else {
        format!("`{path}`")
    }
}

/// A body's parse error as the API reports it.
fn body_error(e: &serde_path_to_error::Error<serde_json::Error>, bytes: &[u8]) -> ApiError {
    let path = path_text(e.path().iter());
    let inner = e.inner();
    let msg = inner.to_string();
    let bad = |code: &'static str, field: String, message: String| {
        ApiError::new(StatusCode::BAD_REQUEST, code, field, message)
    };
    let unprocessable =
        |field: String, message: String| ApiError::invalid(code::INVALID_VALUE, field, message);
    if inner.classify() != serde_json::error::Category::Data {
        return syntax_error(inner, &path, bytes);
    }
    let key = quoted(&msg).unwrap_or_default();
    if msg.starts_with("unknown field") {
        let f = child(&path, key);
        bad(
            code::UNKNOWN_FIELD,
            f.clone(),
            format!("`{f}` is not a field of this route: {msg}"),
        )
    } else if msg.starts_with("missing field") {
        let f = child(&path, key);
        bad(code::MISSING_FIELD, f.clone(), format!("`{f}` is required"))
    } else if msg.starts_with("duplicate field") {
        let f = child(&path, key);
        bad(
            code::DUPLICATE_FIELD,
            f.clone(),
            format!("`{f}` is given twice; give each field once"),
        )
    } else if msg.starts_with("invalid type") || msg.starts_with("invalid length") {
        let words = expected_words(&msg);
        bad(
            code::WRONG_TYPE,
            path.clone(),
            format!("{} has the wrong type{words}: {msg}", field_name(&path)),
        )
    } else if msg.starts_with("invalid value") || msg.starts_with("unknown variant") {
        let words = expected_words(&msg);
        unprocessable(
            path.clone(),
            format!("{} is out of range{words}: {msg}", field_name(&path)),
        )
    } else {
        bad(
            code::MALFORMED_JSON,
            path.clone(),
            format!("{}: {msg}", field_name(&path)),
        )
    }
}

/// A query string, parsed like axum's `Query` but refused as a JSON error naming the parameter.
#[derive(Debug, Clone, Copy, Default)]
pub struct Query<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for Query<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let q = parts.uri.query().unwrap_or("");
        let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(q.as_bytes()));
        serde_path_to_error::deserialize(de)
            .map(Query)
            .map_err(|e| query_error(&e))
    }
}

fn query_error(e: &serde_path_to_error::Error<serde_urlencoded::de::Error>) -> ApiError {
    let path = path_text(e.path().iter());
    let msg = e.inner().to_string();
    let key = quoted(&msg).unwrap_or_default();
    if msg.starts_with("duplicate field") {
        let f = child(&path, key);
        return ApiError::new(
            StatusCode::BAD_REQUEST,
            code::DUPLICATE_FIELD,
            f.clone(),
            format!("the query parameter `{f}` is given twice"),
        );
    }
    if msg.starts_with("missing field") {
        let f = child(&path, key);
        return ApiError::new(
            StatusCode::BAD_REQUEST,
            code::MISSING_FIELD,
            f.clone(),
            format!("the query parameter `{f}` is required"),
        );
    }
    let what = if msg.contains("float") {
        " must be a number"
    } else if msg.contains("integer") || msg.contains("digit") || msg.contains("target type") {
        " must be a whole number ≥ 0"
    } else {
        ""
    };
    ApiError::invalid(
        code::INVALID_VALUE,
        path.clone(),
        format!("the query parameter `{path}`{what}: {msg}"),
    )
}

/// A path id (`/robots/{id}/…`, `/requests/{id}`), refused unless it follows the id grammar.
#[derive(Debug, Clone)]
pub struct Path<T>(pub T);

impl<S: Send + Sync> FromRequestParts<S> for Path<String> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, Self::Rejection> {
        let axum::extract::Path(id) =
            axum::extract::Path::<String>::from_request_parts(parts, state)
                .await
                .map_err(|e| {
                    ApiError::new(
                        StatusCode::BAD_REQUEST,
                        code::INVALID_VALUE,
                        "id",
                        format!("the id in the path cannot be read: {}", e.body_text()),
                    )
                })?;
        if let Some(why) = id_problem(&id) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "id",
                format!("the id {} in the path {why}", shown(&id)),
            ));
        }
        Ok(Path(id))
    }
}

/// A user's string quoted for a message: escaped (invisible characters made visible) and cut
/// to 40 characters.
fn shown(s: &str) -> String {
    let cut: String = s.chars().take(40).collect();
    if cut.len() < s.len() {
        format!("{cut:?}…")
    } else {
        format!("{cut:?}")
    }
}

/// Why a person's name (already trimmed) is refused: empty, too long, or holding characters a
/// screen or terminal would not show as text (control characters such as NUL or ESC,
/// zero-width and bidi controls, line separators).
pub fn name_problem(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("`name` is empty; give 1 to 100 characters".to_string());
    }
    let n = name.chars().count();
    if n > MAX_NAME_LEN {
        return Some(format!(
            "`name` has {n} characters; at most {MAX_NAME_LEN} are allowed"
        ));
    }
    let (i, c) = name.chars().enumerate().find(|&(_, c)| invisible(c))?;
    Some(format!(
        "`name` has the character U+{:04X} at character {}; names may not hold control, zero-width or bidi characters",
        u32::from(c),
        i + 1
    ))
}

/// Control characters (C0, DEL, C1), zero-width and bidi formatting characters, line and
/// paragraph separators.
fn invisible(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{00AD}'
                | '\u{061C}'
                | '\u{180E}'
                | '\u{200B}'..='\u{200F}'
                | '\u{2028}'..='\u{202E}'
                | '\u{2060}'..='\u{206F}'
                | '\u{FEFF}'
                | '\u{FFF9}'..='\u{FFFB}'
        )
}

impl Admissible for NewPerson {
    fn admit(&self) -> Result<(), ApiError> {
        match name_problem(self.name.trim()) {
            Some(why) => Err(ApiError::invalid(code::INVALID_VALUE, "name", why)),
            None => Ok(()),
        }
    }
}

impl Admissible for NewRobot {
    fn admit(&self) -> Result<(), ApiError> {
        if let Some(why) = id_problem(&self.id) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "id",
                format!("`id` {} {why}", shown(&self.id)),
            ));
        }
        if !(1..=MAX_CAPACITY).contains(&self.capacity) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "capacity",
                format!(
                    "`capacity` is {}; it must be from 1 to {MAX_CAPACITY} item sizes",
                    self.capacity
                ),
            ));
        }
        if !(MIN_SPEED..=MAX_SPEED).contains(&self.speed) {
            return Err(ApiError::invalid(
                code::INVALID_VALUE,
                "speed",
                format!(
                    "`speed` is {}; it must be from {MIN_SPEED} to {MAX_SPEED} map units per second",
                    self.speed
                ),
            ));
        }
        if let Some(b) = self.budget {
            if !(0.0..=MAX_BUDGET).contains(&b) {
                return Err(ApiError::invalid(
                    code::INVALID_VALUE,
                    "budget",
                    format!("`budget` is {b}; it must be from 0 to {MAX_BUDGET} map units"),
                ));
            }
        }
        Ok(())
    }
}

/// Nodes and times are judged against the map and the clock by the Core.
impl Admissible for NewRequest {
    fn admit(&self) -> Result<(), ApiError> {
        Ok(())
    }
}

/// Nodes, actions and times are judged against the plan, the map and the clock by the Core.
impl Admissible for StateReport {
    fn admit(&self) -> Result<(), ApiError> {
        Ok(())
    }
}

/// The nodes and the edge are judged against the map by the Core.
impl Admissible for EdgeRef {
    fn admit(&self) -> Result<(), ApiError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(body: &str) -> ApiError {
        parse_body::<NewRequest>(body.as_bytes()).unwrap_err()
    }

    fn at(e: &ApiError) -> (u16, &str, &str) {
        (e.status.as_u16(), e.code, e.field.as_str())
    }

    #[test]
    fn parse_errors_name_the_field() {
        let base = r#""pickup": "a", "dropoff": "b", "window": "soft""#;
        let cases = [
            (
                format!(r#"{{{base}, "size": "2"}}"#),
                (400, "wrong_type", "size"),
            ),
            (
                format!(r#"{{{base}, "size": -1}}"#),
                (422, "invalid_value", "size"),
            ),
            (
                format!(r#"{{{base}, "size": 4294967296}}"#),
                (422, "invalid_value", "size"),
            ),
            (
                format!(r#"{{{base}, "earliest": "soon"}}"#),
                (400, "wrong_type", "earliest"),
            ),
            (
                format!(r#"{{{base}, "earliest": 1e400}}"#),
                (422, "invalid_value", "earliest"),
            ),
            (
                format!(r#"{{{base}, "earliest": NaN}}"#),
                (400, "malformed_json", "earliest"),
            ),
            (
                format!(r#"{{{base}, "pickup": "c"}}"#),
                (400, "duplicate_field", "pickup"),
            ),
            (
                format!(r#"{{{base}, "colour": 1}}"#),
                (400, "unknown_field", "colour"),
            ),
            (
                r#"{"pickup": 5}"#.to_string(),
                (400, "wrong_type", "pickup"),
            ),
            (
                r#"{"pickup": "a", "dropoff": "b"}"#.to_string(),
                (400, "missing_field", "window"),
            ),
            (
                r#"{"pickup": "a", "dropoff": "b", "window": "firm"}"#.to_string(),
                (422, "invalid_value", "window"),
            ),
            ("[1, 2]".to_string(), (400, "wrong_type", "")),
            // A list is not read as a struct by position.
            (r#"["a", "b", "soft"]"#.to_string(), (400, "wrong_type", "")),
            (format!("{{{base}}} x"), (400, "malformed_json", "")),
        ];
        for (body, want) in cases {
            let e = err(&body);
            assert_eq!(at(&e), want, "{body}: {e}");
        }
        let e = parse_body::<NewRequest>(b"{\"pickup\": \"\xff\"}").unwrap_err();
        assert_eq!(at(&e), (400, "invalid_utf8", ""));
    }

    #[test]
    fn nested_paths_are_json_paths() {
        let e = parse_body::<StateReport>(br#"{"done": [{"action": 1}, {"action": "x"}]}"#)
            .unwrap_err();
        assert_eq!(at(&e), (400, "wrong_type", "done[1].action"));
        let e =
            parse_body::<StateReport>(br#"{"position": {"node": "a", "next": "b"}}"#).unwrap_err();
        assert_eq!(at(&e), (400, "missing_field", "position.arrival"));
        let e = parse_body::<StateReport>(
            br#"{"position": {"node": "a", "next": "b", "arrival": 1, "next": "c"}}"#,
        )
        .unwrap_err();
        assert_eq!(at(&e), (400, "duplicate_field", "position.next"));
        let e = parse_body::<StateReport>(br#"{"done": [{"action": 1, "when": 2}]}"#).unwrap_err();
        assert_eq!(at(&e), (400, "unknown_field", "done[0].when"));
    }

    #[test]
    fn names_are_trimmed_and_visible() {
        assert!(name_problem("Ann Smith").is_none());
        assert!(name_problem("Zoë 李").is_none());
        assert!(name_problem("").unwrap().contains("empty"));
        assert!(name_problem(&"x".repeat(101)).unwrap().contains("101"));
        for bad in [
            "a\u{0}b",
            "a\u{1b}[31mb",
            "a\u{200b}b",
            "a\u{202e}b",
            "a\nb",
            "a\u{2028}b",
        ] {
            assert!(name_problem(bad).is_some(), "{bad:?}");
        }
        let p: NewPerson = parse_body(br#"{"name": "  Ann  "}"#).unwrap();
        assert_eq!(p.name.trim(), "Ann");
        let e = parse_body::<NewPerson>(br#"{"name": "   "}"#).unwrap_err();
        assert_eq!(at(&e), (422, "invalid_value", "name"));
    }

    #[test]
    fn robots_are_bounded() {
        let robot = |extra: &str| {
            parse_body::<NewRobot>(
                format!(r#"{{"id": "bot-9", "start": "dock", "capacity": 2, "speed": 1{extra}}}"#)
                    .as_bytes(),
            )
        };
        assert!(robot("").is_ok());
        let field = |extra: &str| robot(extra).unwrap_err().field;
        assert_eq!(field(r#", "id": "x""#), "id"); // duplicate
        let bad_id =
            parse_body::<NewRobot>(br#"{"id": "..", "start": "dock", "capacity": 2, "speed": 1}"#)
                .unwrap_err();
        assert_eq!(at(&bad_id), (422, "invalid_value", "id"));
        assert_eq!(field(r#", "budget": -1"#), "budget");
        assert_eq!(field(r#", "budget": 1e300"#), "budget");
        let big = parse_body::<NewRobot>(
            br#"{"id": "b", "start": "dock", "capacity": 4000000000, "speed": 1e308}"#,
        )
        .unwrap_err();
        assert_eq!(at(&big), (422, "invalid_value", "capacity"));
        let fast = parse_body::<NewRobot>(
            br#"{"id": "b", "start": "dock", "capacity": 4, "speed": 1e308}"#,
        )
        .unwrap_err();
        assert_eq!(at(&fast), (422, "invalid_value", "speed"));
    }
}
