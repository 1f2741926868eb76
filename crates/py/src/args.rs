//! Python arguments to the core's settings: whole numbers by the core's rules, and sets of humans.

use househelper_core::{Count, House, Humans};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt};

use crate::errors;

/// A whole number of the rule `rule`: an int (not a bool), or a float with no fraction
/// (``5e6``). A value out of range or not whole is refused with the core's message of
/// the rule, the command line's; `name`, the keyword, names a value of another type.
pub fn count(obj: &Bound<'_, PyAny>, name: &str, rule: Count) -> PyResult<u64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{name} must be a whole number, not a bool")));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let x = f.value();
        return rule.check_float(x, x).map_err(|e| errors::config(&e));
    }
    if let Ok(i) = obj.cast::<PyInt>() {
        return match i.extract::<i128>() {
            Ok(v) => rule.check_int(v),
            // Beyond an i128: far out of any range, shown as Python shows it.
            Err(_) => Err(rule.refuse(i.str().map_or_else(|_| "?".to_owned(), |t| t.to_string()))),
        }
        .map_err(|e| errors::config(&e));
    }
    // Other integers (numpy's) as `int` takes them.
    let v = obj
        .extract::<i128>()
        .map_err(|_| PyTypeError::new_err(format!("{name} must be a whole number, not {}", type_name(obj))))?;
    rule.check_int(v).map_err(|e| errors::config(&e))
}

/// [`count`] for a setting held in a `u32` (its rule's greatest value fits one).
pub fn count_u32(obj: &Bound<'_, PyAny>, name: &str, rule: Count) -> PyResult<u32> {
    count(obj, name, rule).map(|v| v as u32)
}

/// The bytes of ``max_memory=``: any whole number from 0.
pub fn max_memory_arg(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    count(obj, "max_memory", Count::new("max_memory", 0, u64::MAX))
}

/// The Python type name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string())
}

/// A set of humans from Python: a string of ranges and commas (``"0-15,20"``), or a
/// sequence of free-cell indices (ints) or of cells (``(x, y)`` pairs).
pub fn humans_arg(house: &House, obj: &Bound<'_, PyAny>) -> PyResult<Humans> {
    let refused = |e: househelper_core::Error| PyValueError::new_err(e.to_string());
    if let Ok(text) = obj.extract::<String>() {
        return Humans::parse(house, &text).map_err(refused);
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err("humans must be a string like \"0-15,20\" or a sequence of indices or cells")
        })?
        .collect::<PyResult<_>>()?;
    let mut indices = Vec::with_capacity(items.len());
    for item in &items {
        if let Ok(i) = item.extract::<i64>()
            && !item.is_instance_of::<pyo3::types::PyBool>()
        {
            let free = house.grid().free_cells().len();
            let i = u64::try_from(i).map_err(|_| {
                PyValueError::new_err(format!(
                    "human `{i}` is out of range: the house has {free} free cells (0-{})",
                    free - 1
                ))
            })?;
            indices.push(i);
            continue;
        }
        let cell = crate::convert::cell(house, item, "humans")?;
        let at = house.grid().free_cells().iter().position(|c| *c == cell).ok_or_else(|| {
            errors::SituationError::new_err(format!(
                "humans: cell ({}, {}) is not a free cell of the house",
                cell.x, cell.y
            ))
        })?;
        indices.push(at as u64);
    }
    Humans::from_indices(house.grid().free_cells().len(), indices).map_err(refused)
}
