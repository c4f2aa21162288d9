//! Walking a parsed JSON value field by field, so that one bad field is reported and the walk goes
//! on to the next: the basis of the all-errors-at-once readers.
//!
//! `null` counts as absent everywhere: an optional field may be written either way.

use super::bounds;
use super::error::{code, FieldError, FormatError};
use serde::de::DeserializeOwned;
use serde_json::{Map as JsonMap, Value};

/// Collects the problems of one file.
#[derive(Debug, Default)]
pub(super) struct Sink {
    pub errors: Vec<FieldError>,
    /// Paths of numbers too large for JSON's `f64` (`1e400`), already reported as
    /// `out_of_range` by [`parse`]; later complaints about the stand-in value there are dropped.
    overflowed: Vec<String>,
}

impl Sink {
    /// Records a problem.
    pub fn push(
        &mut self,
        code: &str,
        path: &str,
        reason: impl Into<String>,
        hint: impl Into<String>,
    ) {
        if self.overflowed.iter().any(|p| p == path) {
            return;
        }
        self.errors.push(FieldError::new(code, path, reason, hint));
    }
    /// Number of problems so far (to tell whether a section added any).
    pub fn len(&self) -> usize {
        self.errors.len()
    }
    /// What a reader hands back: the value read, or every problem recorded (with one generic
    /// problem naming `what` should a `None` come back without any, which no reader does by
    /// construction; kept so no input panics).
    pub fn finish<T>(mut self, got: Option<T>, what: &str) -> Result<T, FormatError> {
        match got {
            Some(v) if self.errors.is_empty() => Ok(v),
            _ => {
                if self.errors.is_empty() {
                    self.push(
                        code::INVALID_VALUE,
                        "",
                        format!("the {what} could not be read"),
                        "check the file against docs/formats.md",
                    );
                }
                Err(FormatError {
                    errors: self.errors,
                })
            }
        }
    }
    /// The (code, path) of every problem so far, for tests to compare with a list.
    #[cfg(test)]
    pub fn codes_and_paths(&self) -> Vec<(&str, &str)> {
        self.errors
            .iter()
            .map(|e| (e.code.as_str(), e.path.as_str()))
            .collect()
    }
}

/// Path of field `k` of the object at `base`.
pub(super) fn key(base: &str, k: &str) -> String {
    if base.is_empty() {
        k.to_string()
    } else {
        format!("{base}.{k}")
    }
}

/// Path of element `i` of the array at `base`.
pub(super) fn idx(base: &str, i: usize) -> String {
    format!("{base}[{i}]")
}

/// A bound as a person reads it: `1e9`, `1000000`, `0.000001` → `1e-6`.
pub(super) fn show(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e7 || x.abs() < 1e-3) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// How a value's type reads in a sentence.
pub(super) fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Parses JSON text, reporting a syntax error with its line and column.
///
/// A number too large for `f64` (`1e400`) is not a syntax error but a value out of range: it is
/// replaced by a stand-in string and reported as `out_of_range` at its field's path, so the user
/// learns which field it is (up to [`MAX_OVERFLOWS`] of them; more are a syntax problem).
pub(super) fn parse(json: &str, sink: &mut Sink) -> Option<Value> {
    let mut text = std::borrow::Cow::Borrowed(json);
    let mut overflows = 0;
    loop {
        let e = match serde_json::from_str::<Value>(&text) {
            Ok(v) => {
                if overflows > 0 {
                    report_overflows(&v, String::new(), sink);
                }
                return Some(v);
            }
            Err(e) => e,
        };
        if overflows < MAX_OVERFLOWS && e.to_string().starts_with("number out of range") {
            if let Some(patched) = replace_number_at(&text, e.line(), e.column()) {
                text = std::borrow::Cow::Owned(patched);
                overflows += 1;
                continue;
            }
        }
        let reason = format!(
            "not valid JSON at line {}, column {}: {e}",
            e.line(),
            e.column()
        );
        sink.push(
            code::NOT_JSON,
            "",
            reason,
            "fix the JSON syntax at that position (a validator or `jq .` shows it)",
        );
        return None;
    }
}

/// Most numbers beyond `f64` one file may hold and still have each named by its field.
const MAX_OVERFLOWS: usize = 64;

/// Marks the stand-in string of a number beyond `f64`; the literal follows it.
const OVERFLOW_MARK: &str = "\u{0}baton:out_of_range:";

/// The text with the number literal at (1-based) `line`, `column` replaced by a stand-in string
/// carrying the literal, or `None` when no number is there.
fn replace_number_at(text: &str, line: usize, column: usize) -> Option<String> {
    let line_start = if line <= 1 {
        0
    } else {
        text.match_indices('\n').nth(line - 2)?.0 + 1
    };
    let at = (line_start + column).min(text.len());
    let bytes = text.as_bytes();
    let is_num = |b: u8| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e' | b'E');
    let mut start = at;
    while start > 0 && is_num(bytes[start - 1]) {
        start -= 1;
    }
    let mut end = at;
    while end < bytes.len() && is_num(bytes[end]) {
        end += 1;
    }
    let literal = text.get(start..end)?;
    if !literal.bytes().any(|b| b.is_ascii_digit()) {
        return None;
    }
    let stand_in = Value::String(format!("{OVERFLOW_MARK}{literal}")).to_string();
    Some(format!("{}{stand_in}{}", &text[..start], &text[end..]))
}

/// Reports every stand-in of [`replace_number_at`] in `v` at its path.
fn report_overflows(v: &Value, path: String, sink: &mut Sink) {
    match v {
        Value::String(s) => {
            if let Some(literal) = s.strip_prefix(OVERFLOW_MARK) {
                let reason = format!(
                    "the number {literal} is beyond the largest number a file may hold ({:e})",
                    f64::MAX
                );
                let hint = "use a number within the field's bounds (docs/formats.md, Bounds)";
                sink.push(code::OUT_OF_RANGE, &path, reason, hint);
                sink.overflowed.push(path);
            }
        }
        Value::Array(list) => {
            for (i, x) in list.iter().enumerate() {
                report_overflows(x, idx(&path, i), sink);
            }
        }
        Value::Object(fields) => {
            for (k, x) in fields {
                report_overflows(x, key(&path, k), sink);
            }
        }
        _ => {}
    }
}

/// Checks the `format` tag of a file's root object. Returns false when the file is another Baton
/// format (or version): reading on would only bury that one problem under a list of others.
pub(super) fn check_format(root: &Obj<'_>, want: &str, sink: &mut Sink) -> bool {
    let path = root.at("format");
    let other_baton = matches!(root.value("format"), Some(Value::String(s)) if s != want && s.starts_with("baton-"));
    match root.value("format") {
        None => sink.push(
            code::MISSING_FIELD,
            &path,
            "the file has no `format`",
            format!("add \"format\": \"{want}\""),
        ),
        Some(Value::String(s)) if s == want => {}
        Some(v) => {
            let got = match v {
                Value::String(s) => format!("\"{s}\""),
                other => type_name(other).to_string(),
            };
            let reason = format!("`format` is {got}, but this reader reads \"{want}\"");
            sink.push(
                code::WRONG_FORMAT,
                &path,
                reason,
                format!(
                    "set \"format\": \"{want}\", or read the file with the reader for its format"
                ),
            );
        }
    }
    !other_baton
}

/// A JSON object being read, with its path for error messages.
#[derive(Clone, Debug)]
pub(super) struct Obj<'a> {
    fields: &'a JsonMap<String, Value>,
    path: String,
}

impl<'a> Obj<'a> {
    /// The object at `path`, or a `wrong_type` error naming `what` it should be.
    pub fn new(v: &'a Value, path: String, what: &str, sink: &mut Sink) -> Option<Self> {
        match v {
            Value::Object(fields) => Some(Obj { fields, path }),
            other => {
                let reason = format!(
                    "expected {what} (a JSON object), found {}",
                    type_name(other)
                );
                sink.push(
                    code::WRONG_TYPE,
                    &path,
                    reason,
                    format!("write {what} as {{ … }}"),
                );
                None
            }
        }
    }

    /// Path of field `k`.
    pub fn at(&self, k: &str) -> String {
        key(&self.path, k)
    }

    /// The object at field `k`.
    pub fn object(&self, k: &str, required: bool, what: &str, sink: &mut Sink) -> Option<Obj<'a>> {
        let v = self.get(k, required, "an object { … }", sink)?;
        Obj::new(v, self.at(k), what, sink)
    }

    /// The value of `k` when present and not `null`.
    pub fn value(&self, k: &str) -> Option<&'a Value> {
        self.fields.get(k).filter(|v| !v.is_null())
    }

    /// The value of `k`; when absent and `required`, a `missing_field` error.
    fn get(&self, k: &str, required: bool, label: &str, sink: &mut Sink) -> Option<&'a Value> {
        let v = self.value(k);
        if v.is_none() && required {
            let reason = format!("required field `{k}` is missing");
            sink.push(
                code::MISSING_FIELD,
                &self.at(k),
                reason,
                format!("add `{k}`: {label}"),
            );
        }
        v
    }

    /// Field `k` has an `invalid_value`.
    fn invalid(
        &self,
        k: &str,
        reason: impl Into<String>,
        hint: impl Into<String>,
        sink: &mut Sink,
    ) {
        sink.push(code::INVALID_VALUE, &self.at(k), reason, hint);
    }

    /// Field `k` holds `v`, not `label`: `wrong_type`.
    fn wrong_type(&self, k: &str, label: &str, v: &Value, sink: &mut Sink) {
        let reason = format!("`{k}` must be {label}, found {}", type_name(v));
        sink.push(
            code::WRONG_TYPE,
            &self.at(k),
            reason,
            format!("write `{k}` as {label}"),
        );
    }

    /// Field `k` when `pick` accepts its value, else a `wrong_type` error saying it must be
    /// `label`.
    fn typed<T>(
        &self,
        k: &str,
        required: bool,
        label: &str,
        sink: &mut Sink,
        pick: impl FnOnce(&'a Value) -> Option<T>,
    ) -> Option<T> {
        let v = self.get(k, required, label, sink)?;
        let got = pick(v);
        if got.is_none() {
            self.wrong_type(k, label, v, sink);
        }
        got
    }

    /// A string field.
    pub fn str(&self, k: &str, required: bool, sink: &mut Sink) -> Option<&'a str> {
        self.typed(k, required, "a string", sink, Value::as_str)
    }

    /// A non-empty string used as an id.
    pub fn id(&self, k: &str, required: bool, sink: &mut Sink) -> Option<&'a str> {
        let s = self.str(k, required, sink)?;
        if s.is_empty() {
            self.invalid(
                k,
                format!("`{k}` is empty"),
                "give it a non-empty name",
                sink,
            );
            return None;
        }
        Some(s)
    }

    /// A finite number.
    pub fn num(&self, k: &str, required: bool, sink: &mut Sink) -> Option<f64> {
        const LABEL: &str = "a number";
        let v = self.get(k, required, LABEL, sink)?;
        match v.as_f64() {
            Some(x) if x.is_finite() => Some(x),
            Some(x) => {
                let reason = format!("`{k}` is {x}, not a finite number");
                self.invalid(k, reason, "use a finite number", sink);
                None
            }
            None => {
                self.wrong_type(k, LABEL, v, sink);
                None
            }
        }
    }

    /// Field `k` beyond `bound` (a phrase such as "the time horizon of ±1e9"): `out_of_range`,
    /// quoting the value as written (integers exactly, others as [`show`] writes them).
    fn out_of_range(&self, k: &str, bound: &str, hint: String, sink: &mut Sink) {
        let written = match self.value(k) {
            Some(Value::Number(n)) if n.is_f64() => show(n.as_f64().unwrap_or(f64::NAN)),
            Some(v) => v.to_string(),
            None => String::new(),
        };
        let reason = format!("`{k}` is {written}, beyond {bound}");
        sink.push(code::OUT_OF_RANGE, &self.at(k), reason, hint);
    }

    /// A finite number of magnitude at most `limit`; `what` names the bound in the reason
    /// ("the time horizon").
    pub fn within(
        &self,
        k: &str,
        required: bool,
        limit: f64,
        what: &str,
        sink: &mut Sink,
    ) -> Option<f64> {
        let x = self.num(k, required, sink)?;
        if x.abs() > limit {
            let bound = format!("{what} of ±{}", show(limit));
            let hint = format!(
                "use a number from -{0} to {0} (docs/formats.md, Bounds)",
                show(limit)
            );
            self.out_of_range(k, &bound, hint, sink);
            return None;
        }
        Some(x)
    }

    /// A time: a finite number within [`bounds::TIME_LIMIT`] of zero.
    pub fn time(&self, k: &str, required: bool, sink: &mut Sink) -> Option<f64> {
        self.within(k, required, bounds::TIME_LIMIT, "the time horizon", sink)
    }

    /// A number from `0` to `max`.
    pub fn non_negative(&self, k: &str, required: bool, max: f64, sink: &mut Sink) -> Option<f64> {
        let x = self.num(k, required, sink)?;
        if x < 0.0 {
            let reason = format!("`{k}` is {x}, but it cannot be negative");
            self.invalid(k, reason, "use zero or a positive number", sink);
            return None;
        }
        if x > max {
            let bound = format!("the largest `{k}` a file may hold, {}", show(max));
            let hint = format!(
                "use a number from 0 to {} (docs/formats.md, Bounds)",
                show(max)
            );
            self.out_of_range(k, &bound, hint, sink);
            return None;
        }
        Some(x)
    }

    /// A number from `min` (> 0) to `max`.
    pub fn positive(
        &self,
        k: &str,
        required: bool,
        min: f64,
        max: f64,
        sink: &mut Sink,
    ) -> Option<f64> {
        let x = self.num(k, required, sink)?;
        if x <= 0.0 {
            let reason = format!("`{k}` is {x}, but it must be greater than zero");
            self.invalid(k, reason, "use a positive number", sink);
            return None;
        }
        if x < min || x > max {
            let bound = format!("the range of `{k}`, {} to {}", show(min), show(max));
            let hint = format!(
                "use a number from {} to {} (docs/formats.md, Bounds)",
                show(min),
                show(max)
            );
            self.out_of_range(k, &bound, hint, sink);
            return None;
        }
        Some(x)
    }

    /// A whole number in `min..=max`, read exactly (`9007199254740993` is not `2^53`); `max` is
    /// at most [`bounds::MAX_EXACT_INT`]. Below `min` or fractional: `invalid_value`; above
    /// `max`: `out_of_range`.
    pub fn whole(
        &self,
        k: &str,
        required: bool,
        min: u64,
        max: u64,
        sink: &mut Sink,
    ) -> Option<u64> {
        let x = self.num(k, required, sink)?;
        if x.fract() != 0.0 || x < min as f64 {
            let reason = format!("`{k}` is {x}, but it must be a whole number from {min} to {max}");
            self.invalid(k, reason, format!("use a whole number ≥ {min}"), sink);
            return None;
        }
        // An integer literal is read exactly; a float form (`1e3`, `12.0`) only below 2^53.
        let exact = match self.value(k) {
            Some(Value::Number(n)) => n
                .as_u64()
                .or_else(|| (x <= bounds::MAX_EXACT_INT as f64).then_some(x as u64)),
            _ => None,
        };
        match exact {
            Some(n) if n <= max => Some(n),
            _ => {
                let bound = format!("the largest `{k}` a file may hold, {max}");
                let hint =
                    format!("use a whole number from {min} to {max} (docs/formats.md, Bounds)");
                self.out_of_range(k, &bound, hint, sink);
                None
            }
        }
    }

    /// The number of elements of array `k` (already read as `len`), refused above `max` so a
    /// file cannot ask for absurd memory; `what` names one element ("robots").
    pub fn count(&self, k: &str, len: usize, max: usize, what: &str, sink: &mut Sink) -> bool {
        if len <= max {
            return true;
        }
        let reason = format!("`{k}` has {len} {what}, more than the {max} a file may hold");
        let hint = format!("split the file, or use at most {max} {what} (docs/formats.md, Bounds)");
        sink.push(code::OUT_OF_RANGE, &self.at(k), reason, hint);
        false
    }

    /// A boolean.
    pub fn bool(&self, k: &str, required: bool, sink: &mut Sink) -> Option<bool> {
        self.typed(k, required, "true or false", sink, Value::as_bool)
    }

    /// An array.
    pub fn array(&self, k: &str, required: bool, sink: &mut Sink) -> Option<&'a [Value]> {
        self.typed(k, required, "an array [ … ]", sink, |v| {
            v.as_array().map(Vec::as_slice)
        })
    }

    /// An array of objects: each element, or `None` (with a `wrong_type` error) when an element is
    /// not an object. `None` as a whole when the field is absent or not an array.
    pub fn objects(
        &self,
        k: &str,
        required: bool,
        what: &str,
        sink: &mut Sink,
    ) -> Option<Vec<Option<Obj<'a>>>> {
        let list = self.array(k, required, sink)?;
        let base = self.at(k);
        Some(
            list.iter()
                .enumerate()
                .map(|(i, v)| Obj::new(v, idx(&base, i), what, sink))
                .collect(),
        )
    }

    /// One of a fixed set of words, decoded by the enum's serde names; `choices` lists them.
    pub fn word<T: DeserializeOwned>(
        &self,
        k: &str,
        required: bool,
        choices: &str,
        sink: &mut Sink,
    ) -> Option<T> {
        let s = self.str(k, required, sink)?;
        match serde_json::from_value::<T>(Value::String(s.to_string())) {
            Ok(t) => Some(t),
            Err(_) => {
                let reason = format!("`{k}` is \"{s}\", which is not one of {choices}");
                self.invalid(k, reason, format!("use one of {choices}"), sink);
                None
            }
        }
    }
}

#[cfg(test)]
mod tests;
