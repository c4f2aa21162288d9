//! Walking a parsed JSON value field by field, so that one bad field is reported and the walk goes
//! on to the next: the basis of the all-errors-at-once readers.
//!
//! `null` counts as absent everywhere: an optional field may be written either way.

use super::error::{code, FieldError};
use serde::de::DeserializeOwned;
use serde_json::{Map as JsonMap, Value};

/// Collects the problems of one file.
#[derive(Debug, Default)]
pub(super) struct Sink {
    pub errors: Vec<FieldError>,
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
        self.errors.push(FieldError::new(code, path, reason, hint));
    }
    /// Number of problems so far (to tell whether a section added any).
    pub fn len(&self) -> usize {
        self.errors.len()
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
pub(super) fn parse(json: &str, sink: &mut Sink) -> Option<Value> {
    match serde_json::from_str::<Value>(json) {
        Ok(v) => Some(v),
        Err(e) => {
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
            None
        }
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

    /// Path of the object itself.
    pub fn path(&self) -> &str {
        &self.path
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

    fn wrong_type(&self, k: &str, label: &str, v: &Value, sink: &mut Sink) {
        let reason = format!("`{k}` must be {label}, found {}", type_name(v));
        sink.push(
            code::WRONG_TYPE,
            &self.at(k),
            reason,
            format!("write `{k}` as {label}"),
        );
    }

    /// A string field.
    pub fn str(&self, k: &str, required: bool, sink: &mut Sink) -> Option<&'a str> {
        const LABEL: &str = "a string";
        match self.get(k, required, LABEL, sink)? {
            Value::String(s) => Some(s),
            v => {
                self.wrong_type(k, LABEL, v, sink);
                None
            }
        }
    }

    /// A non-empty string used as an id.
    pub fn id(&self, k: &str, required: bool, sink: &mut Sink) -> Option<&'a str> {
        let s = self.str(k, required, sink)?;
        if s.is_empty() {
            sink.push(
                code::INVALID_VALUE,
                &self.at(k),
                format!("`{k}` is empty"),
                "give it a non-empty name",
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
                sink.push(
                    code::INVALID_VALUE,
                    &self.at(k),
                    reason,
                    "use a finite number",
                );
                None
            }
            None => {
                self.wrong_type(k, LABEL, v, sink);
                None
            }
        }
    }

    /// A number that must be `≥ 0`.
    pub fn non_negative(&self, k: &str, required: bool, sink: &mut Sink) -> Option<f64> {
        let x = self.num(k, required, sink)?;
        if x < 0.0 {
            let reason = format!("`{k}` is {x}, but it cannot be negative");
            sink.push(
                code::INVALID_VALUE,
                &self.at(k),
                reason,
                "use zero or a positive number",
            );
            return None;
        }
        Some(x)
    }

    /// A number that must be `> 0`.
    pub fn positive(&self, k: &str, required: bool, sink: &mut Sink) -> Option<f64> {
        let x = self.num(k, required, sink)?;
        if x <= 0.0 {
            let reason = format!("`{k}` is {x}, but it must be greater than zero");
            sink.push(
                code::INVALID_VALUE,
                &self.at(k),
                reason,
                "use a positive number",
            );
            return None;
        }
        Some(x)
    }

    /// A whole number in `min..=max`.
    pub fn whole(
        &self,
        k: &str,
        required: bool,
        min: u64,
        max: u64,
        sink: &mut Sink,
    ) -> Option<u64> {
        let x = self.num(k, required, sink)?;
        if x.fract() != 0.0 || x < min as f64 || x > max as f64 {
            let reason = format!("`{k}` is {x}, but it must be a whole number from {min} to {max}");
            sink.push(
                code::INVALID_VALUE,
                &self.at(k),
                reason,
                format!("use a whole number ≥ {min}"),
            );
            return None;
        }
        Some(x as u64)
    }

    /// A boolean.
    pub fn bool(&self, k: &str, required: bool, sink: &mut Sink) -> Option<bool> {
        const LABEL: &str = "true or false";
        match self.get(k, required, LABEL, sink)? {
            Value::Bool(b) => Some(*b),
            v => {
                self.wrong_type(k, LABEL, v, sink);
                None
            }
        }
    }

    /// An array.
    pub fn array(&self, k: &str, required: bool, sink: &mut Sink) -> Option<&'a [Value]> {
        const LABEL: &str = "an array [ … ]";
        match self.get(k, required, LABEL, sink)? {
            Value::Array(a) => Some(a),
            v => {
                self.wrong_type(k, LABEL, v, sink);
                None
            }
        }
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
                sink.push(
                    code::INVALID_VALUE,
                    &self.at(k),
                    reason,
                    format!("use one of {choices}"),
                );
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn fields_report_missing_wrong_type_and_range() {
        let v = json!({ "a": "x", "n": -1, "c": 2.5, "z": null, "e": "" });
        let mut sink = Sink::default();
        let o = Obj::new(&v, "items[0]".into(), "an item", &mut sink).unwrap();
        assert_eq!(o.str("a", true, &mut sink), Some("x"));
        assert_eq!(o.num("a", true, &mut sink), None);
        assert_eq!(o.non_negative("n", true, &mut sink), None);
        assert_eq!(o.whole("c", true, 1, 10, &mut sink), None);
        assert_eq!(o.num("z", false, &mut sink), None);
        assert_eq!(o.num("z", true, &mut sink), None);
        assert_eq!(o.id("e", true, &mut sink), None);
        let got: Vec<_> = sink
            .errors
            .iter()
            .map(|e| (e.code.as_str(), e.path.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                (code::WRONG_TYPE, "items[0].a"),
                (code::INVALID_VALUE, "items[0].n"),
                (code::INVALID_VALUE, "items[0].c"),
                (code::MISSING_FIELD, "items[0].z"),
                (code::INVALID_VALUE, "items[0].e"),
            ]
        );
    }

    #[test]
    fn syntax_errors_give_line_and_column() {
        let mut sink = Sink::default();
        assert!(parse("{\n  \"a\": 1,\n  oops\n}", &mut sink).is_none());
        assert_eq!(sink.errors[0].code, code::NOT_JSON);
        assert!(
            sink.errors[0].reason.contains("line 3"),
            "{}",
            sink.errors[0].reason
        );
    }
}
