//! Records in and out through their serde forms (the JSON the files and the CLI use), so a
//! Python dict has exactly the fields of the crate's record and the same validation.

use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// `value` as Python objects (dicts, lists, floats) through its JSON form.
pub fn to_py<T: Serialize>(py: Python<'_>, value: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// A Python object (dict, list, or a str holding JSON) read as `T`; `err` makes the crate's
/// exception from serde's message (which names the field).
pub fn from_py<T: DeserializeOwned>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    err: impl FnOnce(String) -> PyErr,
) -> PyResult<T> {
    let text: String = match obj.extract::<String>() {
        Ok(s) => s,
        Err(_) => py
            .import("json")?
            .call_method1("dumps", (obj,))?
            .extract()?,
    };
    serde_json::from_str(&text).map_err(|e| err(e.to_string()))
}
