//! `baton.Scenario`: a `baton-scenario/1` document, read from JSON or built piece by piece.
//!
//! The document is kept as JSON and validated by the library's own reader
//! ([`baton::format::read_scenario`]), so a scenario built in Python meets exactly the rules a
//! file does and fails with the same codes and paths. Files and dicts are validated when they
//! are read; a builder (`Scenario(map=...)`, `add_robot`, `add_item`) when it is first used or
//! when `validate()` is called, since a half-built scenario (items before the robots that
//! carry them) is not yet valid. The validated model is cached until the next change.

use crate::convert::{to_py, to_value};
use crate::detach;
use crate::errors::{scenario_error, with_problems, Problem, ScenarioError};
use baton::format::{read_scenario, write_scenario, SCENARIO_FORMAT};
use baton::model::Scenario as Model;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use serde_json::{json, Map, Value};
use std::sync::{Arc, Mutex};

/// A scenario: map, cost parameters, robots and items (`baton-scenario/1`).
#[pyclass(module = "baton")]
pub struct Scenario {
    /// The document as read or built (unknown fields kept, as files may carry them).
    doc: Value,
    /// The validated model of `doc`, or `None` until validated again after a change.
    model: Mutex<Option<Arc<Model>>>,
}

impl Scenario {
    /// A scenario for an already validated model (generators, planners).
    pub fn from_model(model: Model) -> Scenario {
        let doc = serde_json::from_str(&write_scenario(&model)).unwrap_or(Value::Null);
        Scenario {
            doc,
            model: Mutex::new(Some(Arc::new(model))),
        }
    }

    /// The validated model, reading the document if it changed.
    pub fn model(&self, py: Python<'_>) -> PyResult<Arc<Model>> {
        let mut cached = self
            .model
            .lock()
            .map_err(|_| crate::errors::internal("scenario lock poisoned"))?;
        if let Some(m) = cached.as_ref() {
            return Ok(Arc::clone(m));
        }
        let text = self.doc.to_string();
        let read = detach::quiet(py, || read_scenario(&text))?;
        let model = Arc::new(read.map_err(|e| scenario_error(py, &e))?);
        *cached = Some(Arc::clone(&model));
        Ok(model)
    }

    fn changed(&mut self) {
        *self.model.get_mut().unwrap_or_else(|p| p.into_inner()) = None;
    }

    fn list(&mut self, key: &str) -> PyResult<&mut Vec<Value>> {
        let obj = self
            .doc
            .as_object_mut()
            .ok_or_else(|| PyTypeError::new_err("the scenario document is not a JSON object"))?;
        let slot = obj.entry(key).or_insert_with(|| Value::Array(Vec::new()));
        if !slot.is_array() {
            *slot = Value::Array(Vec::new());
        }
        Ok(slot.as_array_mut().expect("made an array above"))
    }

    fn read_doc(py: Python<'_>, doc: Value) -> PyResult<Scenario> {
        let sc = Scenario {
            doc,
            model: Mutex::new(None),
        };
        sc.model(py)?;
        Ok(sc)
    }
}

/// Fields of a robot or item in file order, absent ones left out (the reader's defaults apply).
fn entry(fields: &[(&str, Option<&Bound<'_, PyAny>>)], at: &str) -> PyResult<Value> {
    let mut m = Map::new();
    for (k, v) in fields {
        if let Some(v) = v {
            if !v.is_none() {
                m.insert((*k).to_string(), to_value(v, &format!("{at}.{k}"))?);
            }
        }
    }
    Ok(Value::Object(m))
}

#[pymethods]
impl Scenario {
    /// A new scenario on `map` (a dict as in a file's `map`, e.g.
    /// `{"kind": "grid", "width": 10, "height": 10}`), with optional `params` (a dict; absent
    /// fields take the defaults) and `name`. Add robots and items with `add_robot` and
    /// `add_item`; the whole scenario is validated when first used or by `validate()`.
    #[new]
    #[pyo3(signature = (map, params = None, name = None))]
    fn new(
        map: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
    ) -> PyResult<Scenario> {
        let mut doc = Map::new();
        doc.insert("format".into(), json!(SCENARIO_FORMAT));
        if let Some(n) = name {
            doc.insert("name".into(), json!(n));
        }
        doc.insert("map".into(), to_value(map, "map")?);
        if let Some(p) = params.filter(|p| !p.is_none()) {
            doc.insert("params".into(), to_value(p, "params")?);
        }
        doc.insert("robots".into(), json!([]));
        doc.insert("items".into(), json!([]));
        Ok(Scenario {
            doc: Value::Object(doc),
            model: Mutex::new(None),
        })
    }

    /// Reads a scenario from JSON text or from a dict, validating it at once.
    ///
    /// Raises `ScenarioError` listing every problem (code, path, message, hint).
    #[staticmethod]
    fn from_json(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        let doc = if let Ok(s) = source.cast::<PyString>() {
            let text: String = s.extract()?;
            let text = text.as_str();
            match serde_json::from_str::<Value>(text) {
                Ok(v) => v,
                // Let the reader word the syntax error, as it does for files.
                Err(_) => {
                    let text = text.to_string();
                    let e = detach::quiet(py, || read_scenario(&text))?
                        .err()
                        .ok_or_else(|| crate::errors::internal("bad JSON was read"))?;
                    return Err(scenario_error(py, &e));
                }
            }
        } else {
            to_value(source, "")?
        };
        Scenario::read_doc(py, doc)
    }

    /// Reads and validates a `baton-scenario/1` file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Scenario> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "cannot read the scenario file `{}`: {e}",
                path.display()
            ))
        })?;
        let text = PyString::new(py, &text);
        Scenario::from_json(py, text.as_any())
    }

    /// The scenario as `baton-scenario/1` JSON text, as `baton generate` writes it (every
    /// parameter written out). Validates first.
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        let m = self.model(py)?;
        Ok(write_scenario(&m))
    }

    /// The scenario as a dict (the parsed `to_json()`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = self.to_json(py)?;
        let v: Value = serde_json::from_str(&text)
            .map_err(|e| crate::errors::internal(&format!("written JSON unreadable: {e}")))?;
        to_py(py, &v)
    }

    /// Adds a robot (fields as in a file's `robots[]`; `None` leaves a field out).
    #[pyo3(signature = (id, start, capacity, speed = None, *, end = None, budget = None,
                        available_from = None, end_latest = None, carrying = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_robot(
        &mut self,
        py: Python<'_>,
        id: &Bound<'_, PyAny>,
        start: &Bound<'_, PyAny>,
        capacity: &Bound<'_, PyAny>,
        speed: Option<&Bound<'_, PyAny>>,
        end: Option<&Bound<'_, PyAny>>,
        budget: Option<&Bound<'_, PyAny>>,
        available_from: Option<&Bound<'_, PyAny>>,
        end_latest: Option<&Bound<'_, PyAny>>,
        carrying: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let one = 1.0f64.into_pyobject(py)?.into_any();
        let n = self.list("robots")?.len();
        let v = entry(
            &[
                ("id", Some(id)),
                ("start", Some(start)),
                ("end", end),
                ("capacity", Some(capacity)),
                ("speed", Some(speed.unwrap_or(&one))),
                ("budget", budget),
                ("available_from", available_from),
                ("end_latest", end_latest),
                ("carrying", carrying),
            ],
            &format!("robots[{n}]"),
        )?;
        self.list("robots")?.push(v);
        self.changed();
        Ok(())
    }

    /// Adds an item, a pickup-and-delivery request (fields as in a file's `items[]`).
    #[pyo3(signature = (id, pickup, dropoff, earliest, latest, *, release = None, size = None,
                        pickup_latest = None, dropoff_earliest = None, pickup_duration = None,
                        dropoff_duration = None, windows = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_item(
        &mut self,
        id: &Bound<'_, PyAny>,
        pickup: &Bound<'_, PyAny>,
        dropoff: &Bound<'_, PyAny>,
        earliest: &Bound<'_, PyAny>,
        latest: &Bound<'_, PyAny>,
        release: Option<&Bound<'_, PyAny>>,
        size: Option<&Bound<'_, PyAny>>,
        pickup_latest: Option<&Bound<'_, PyAny>>,
        dropoff_earliest: Option<&Bound<'_, PyAny>>,
        pickup_duration: Option<&Bound<'_, PyAny>>,
        dropoff_duration: Option<&Bound<'_, PyAny>>,
        windows: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.list("items")?.len();
        let v = entry(
            &[
                ("id", Some(id)),
                ("pickup", Some(pickup)),
                ("dropoff", Some(dropoff)),
                ("earliest", Some(earliest)),
                ("latest", Some(latest)),
                ("release", release),
                ("size", size),
                ("pickup_latest", pickup_latest),
                ("dropoff_earliest", dropoff_earliest),
                ("pickup_duration", pickup_duration),
                ("dropoff_duration", dropoff_duration),
                ("windows", windows),
            ],
            &format!("items[{n}]"),
        )?;
        self.list("items")?.push(v);
        self.changed();
        Ok(())
    }

    /// Validates the scenario; raises `ScenarioError` with every problem when it is not valid.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        self.model(py).map(|_| ())
    }

    /// Every problem of the scenario (empty when it is valid), without raising.
    fn problems(&self, py: Python<'_>) -> PyResult<Vec<Problem>> {
        match self.model(py) {
            Ok(_) => Ok(Vec::new()),
            Err(e) if e.is_instance_of::<ScenarioError>(py) => {
                let list: Vec<Bound<'_, Problem>> = e.value(py).getattr("problems")?.extract()?;
                Ok(list.iter().map(|p| p.get().clone()).collect())
            }
            Err(e) => Err(e),
        }
    }

    /// Robot ids, in order.
    #[getter]
    fn robot_ids(&self) -> Vec<String> {
        ids(&self.doc, "robots")
    }

    /// Item ids, in order.
    #[getter]
    fn item_ids(&self) -> Vec<String> {
        ids(&self.doc, "items")
    }

    /// The scenario's `name`, if it has one.
    #[getter]
    fn name(&self) -> Option<String> {
        self.doc
            .get("name")
            .and_then(Value::as_str)
            .map(String::from)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, robots={}, items={})",
            self.name().unwrap_or_default(),
            self.robot_ids().len(),
            self.item_ids().len()
        )
    }

    /// A copy (the builder can then grow each on its own).
    fn copy(&self) -> Scenario {
        let model = self.model.lock().ok().and_then(|m| m.clone());
        Scenario {
            doc: self.doc.clone(),
            model: Mutex::new(model),
        }
    }
}

fn ids(doc: &Value, key: &str) -> Vec<String> {
    doc.get(key)
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .map(|e| {
                    e.get("id")
                        .and_then(Value::as_str)
                        .unwrap_or("")
                        .to_string()
                })
                .collect()
        })
        .unwrap_or_default()
}

/// A scenario argument: a `Scenario`, a dict, or JSON text.
pub fn scenario_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Arc<Model>> {
    if let Ok(s) = obj.cast::<Scenario>() {
        return s.borrow().model(py);
    }
    if obj.is_instance_of::<PyDict>() || obj.is_instance_of::<PyString>() {
        return Scenario::from_json(py, obj)?.model(py);
    }
    Err(with_problems::<ScenarioError>(
        py,
        "not a scenario",
        vec![Problem {
            code: "wrong_type".into(),
            path: String::new(),
            message: format!(
                "expected a baton.Scenario, a dict or JSON text, got {}",
                obj.get_type().name()?
            ),
            hint: "read it with baton.Scenario.from_file or baton.Scenario.from_json".into(),
        }],
    ))
}
