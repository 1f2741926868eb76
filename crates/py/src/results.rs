//! The core's results as Python dicts, each made from its serde form (`EvalSummary`, `Rates`, `TrainConfig`).

use househelper_core::{Evaluation, Rates, TrainConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// An evaluation as a dict of rates: its summary ([`Evaluation::summary`]), keyed and
/// ordered as `househelper train --json` shows it.
pub fn evaluation_dict<'py>(py: Python<'py>, e: &Evaluation) -> PyResult<Bound<'py, PyDict>> {
    ordered_dict(py, serde_json::to_string(&e.summary()))
}

/// Exact outcome probabilities as a dict of `success`, `collision`, `empty_handed` and
/// `timeout`, keyed and ordered as their JSON.
pub fn rates_dict<'py>(py: Python<'py>, rates: &Rates) -> PyResult<Bound<'py, PyDict>> {
    ordered_dict(py, serde_json::to_string(rates))
}

/// A struct's JSON text as a dict, its fields in their order: read by Python's `json`,
/// because `serde_json::Value`'s objects sort their keys.
fn ordered_dict(py: Python<'_>, text: serde_json::Result<String>) -> PyResult<Bound<'_, PyDict>> {
    let text = text.map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.cast_into::<PyDict>()?)
}

/// A training configuration as a dict (its JSON form, as stored in policy files; its
/// keys sorted, as `serde_json::Value` holds them).
pub fn config_dict<'py>(py: Python<'py>, config: &TrainConfig) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(config).map_err(|e| PyValueError::new_err(e.to_string()))?;
    json(py, &value)
}

/// A JSON value as Python objects.
fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt as _;
    Ok(match v {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => b.into_bound_py_any(py)?,
        serde_json::Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_bound_py_any(py)?,
            (None, Some(i)) => i.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        serde_json::Value::String(s) => s.into_bound_py_any(py)?,
        serde_json::Value::Array(items) => {
            PyList::new(py, items.iter().map(|i| json(py, i)).collect::<PyResult<Vec<_>>>()?)?.into_any()
        }
        serde_json::Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, v) in map {
                d.set_item(k, json(py, v)?)?;
            }
            d.into_any()
        }
    })
}
