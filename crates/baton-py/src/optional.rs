//! Optional Python dependencies (pandas, Ray): imported when first used, with the command that
//! installs them when they are missing.

use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;

/// Imports `module`, or raises `ImportError` saying which extra of the package brings it.
pub fn import<'py>(py: Python<'py>, module: &str, extra: &str) -> PyResult<Bound<'py, PyModule>> {
    PyModule::import(py, module).map_err(|e| {
        PyImportError::new_err(format!(
            "this needs {module}, an optional dependency of baton: install it with \
             `pip install {module}` or `pip install './crates/baton-py[{extra}]'` ({e})"
        ))
    })
}
