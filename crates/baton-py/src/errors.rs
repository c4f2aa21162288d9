//! The exceptions the package raises, and how library errors become them.
//!
//! A file or builder that breaks a format raises [`ScenarioError`] (or [`PlanError`] for plans),
//! both a [`FormatError`] carrying every problem the library's reader found — the same codes and
//! paths as the command line's exit-2 message — as [`Problem`]s. A request the online planner
//! refuses raises [`RequestError`]. A Rust panic never reaches Python as an abort: the calls that
//! run library code catch it and raise [`InternalError`] with its message.

use baton::format::FormatError as LibFormatError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;

pyo3::create_exception!(
    baton,
    FormatError,
    PyValueError,
    "A file or value that breaks a Baton format. `problems` lists every problem found, each a\n\
     `baton.Problem` (code, path, message, hint)."
);
pyo3::create_exception!(
    baton,
    ScenarioError,
    FormatError,
    "A scenario (`baton-scenario/1` file, dict or builder) that breaks the format: the same\n\
     validation, codes and paths as `baton solve`'s exit-2 message, in `problems`."
);
pyo3::create_exception!(
    baton,
    PlanError,
    FormatError,
    "A plan or history (`baton-plan/1`) that is not well formed, with every problem in `problems`."
);
pyo3::create_exception!(
    baton,
    RequestError,
    PyValueError,
    "A request or call the online planner refused (nothing was changed); `problems` has one\n\
     `baton.Problem` naming the field."
);
pyo3::create_exception!(
    baton,
    InternalError,
    PyRuntimeError,
    "A bug in Baton (a Rust panic), caught before it could abort the interpreter."
);

/// One problem of a file or a call: a stable `code`, the field `path` (`items[0].pickup`; empty
/// for the whole file), what is wrong (`message`) and what to do (`hint`).
#[pyclass(module = "baton", frozen, eq, get_all)]
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Stable code, e.g. `unknown_node` (docs/formats.md lists them).
    pub code: String,
    /// Field path from the top of the file; empty for the whole file.
    pub path: String,
    /// What is wrong, quoting the offending value.
    pub message: String,
    /// What to do about it.
    pub hint: String,
}

#[pymethods]
impl Problem {
    fn __repr__(&self) -> String {
        format!(
            "Problem(code={:?}, path={:?}, message={:?}, hint={:?})",
            self.code, self.path, self.message, self.hint
        )
    }

    fn __str__(&self) -> String {
        line(self)
    }
}

/// One problem as the command line prints it: `[code] path: message` and the hint below.
fn line(p: &Problem) -> String {
    let at = if p.path.is_empty() { "(file)" } else { &p.path };
    format!("[{}] {at}: {}\n      hint: {}", p.code, p.message, p.hint)
}

/// The problems of a library format error.
pub fn problems(e: &LibFormatError) -> Vec<Problem> {
    e.errors
        .iter()
        .map(|fe| Problem {
            code: fe.code.to_string(),
            path: fe.path.clone(),
            message: fe.reason.clone(),
            hint: fe.hint.clone(),
        })
        .collect()
}

/// An exception of type `E` with a message listing every problem and a `problems` attribute.
pub fn with_problems<E: pyo3::PyTypeInfo>(py: Python<'_>, what: &str, list: Vec<Problem>) -> PyErr {
    let n = list.len();
    let mut msg = format!("{what} ({n} problem{}):", if n == 1 { "" } else { "s" });
    for p in &list {
        msg.push_str("\n  ");
        msg.push_str(&line(p));
    }
    let err = PyErr::from_type(E::type_object(py), msg);
    if let Ok(items) = PyList::new(py, list) {
        // Setting an attribute on a fresh exception instance does not fail; if it ever did,
        // the message still lists every problem.
        let _ = err.value(py).setattr("problems", items);
    }
    err
}

/// [`ScenarioError`] for a scenario the reader refused.
pub fn scenario_error(py: Python<'_>, e: &LibFormatError) -> PyErr {
    with_problems::<ScenarioError>(py, "not a valid baton-scenario/1 scenario", problems(e))
}

/// [`PlanError`] for a plan file the reader refused.
pub fn plan_error(py: Python<'_>, e: &LibFormatError) -> PyErr {
    with_problems::<PlanError>(py, "not a valid baton-plan/1 plan", problems(e))
}

/// [`RequestError`] for a refusal of the online planner.
pub fn request_error(py: Python<'_>, e: &baton::online::RequestError) -> PyErr {
    let p = Problem {
        code: "refused".to_string(),
        path: e.field().to_string(),
        message: e.reason(),
        hint: "nothing was changed; fix the request and send it again".to_string(),
    };
    with_problems::<RequestError>(py, "the online planner refused the call", vec![p])
}

/// The message of a caught panic.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

/// [`InternalError`] for a caught panic.
pub fn internal(message: &str) -> PyErr {
    InternalError::new_err(format!(
        "internal error in Baton (please report it): {message}"
    ))
}
