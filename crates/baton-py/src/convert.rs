//! JSON values between Python and Rust: dicts, lists, strings, numbers, booleans and `None`.
//!
//! Inputs become [`serde_json::Value`]s that the library's readers then judge, so a dict goes
//! through exactly the validation a file does. Outputs are built as plain Python objects.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// A Python object as a JSON value; `at` names where it is, for error messages.
pub fn to_value(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::from(u));
        }
        // Too large for any whole-number field: let the reader say so, as for a file.
        let x: f64 = obj.extract()?;
        return number(x, at);
    }
    if obj.is_instance_of::<PyFloat>() {
        return number(obj.extract()?, at);
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("{at}: dict keys must be strings, not {k:?}"))
            })?;
            let inner = child(at, &key);
            map.insert(key, to_value(&v, &inner)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            out.push(to_value(&v?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(out));
    }
    // Numbers of other kinds (numpy scalars, Decimal) that know how to be a float.
    if let Ok(x) = obj.extract::<f64>() {
        return number(x, at);
    }
    Err(PyTypeError::new_err(format!(
        "{}: {} cannot be written as JSON",
        if at.is_empty() { "value" } else { at },
        obj.get_type().name()?
    )))
}

fn child(at: &str, key: &str) -> String {
    if at.is_empty() {
        key.to_string()
    } else {
        format!("{at}.{key}")
    }
}

fn number(x: f64, at: &str) -> PyResult<Value> {
    Number::from_f64(x).map(Value::Number).ok_or_else(|| {
        PyValueError::new_err(format!(
            "{}: {x} is not a finite number (JSON has no NaN or infinity)",
            if at.is_empty() { "value" } else { at }
        ))
    })
}

/// A JSON value as a Python object (objects become dicts, keeping their key order).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A serializable library value (a plan summary, a plan file) as a Python object.
pub fn serialized<'py, T: serde::Serialize>(py: Python<'py>, t: &T) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(t)
        .map_err(|e| PyValueError::new_err(format!("cannot convert to JSON: {e}")))?;
    to_py(py, &v)
}
