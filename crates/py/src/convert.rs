//! Python values to the core's cells and situations and back: `(x, y)` pairs, `None`
//! for a held ball, situations as dicts.

use househelper_core::{Cell, House, Parts, Situation};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::errors;

/// An `(x, y)` pair of integers from a tuple or a list (numpy integers too).
pub fn xy(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(i64, i64)> {
    let bad = || {
        let shown = obj.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
        PyTypeError::new_err(format!("{what} must be an (x, y) pair of integers, not {shown}"))
    };
    let pair = |x: Bound<'_, PyAny>, y: Bound<'_, PyAny>| {
        Ok((x.extract().map_err(|_| bad())?, y.extract().map_err(|_| bad())?))
    };
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() == 2 {
            return pair(t.get_item(0)?, t.get_item(1)?);
        }
    } else if let Ok(l) = obj.cast::<PyList>()
        && l.len() == 2
    {
        return pair(l.get_item(0)?, l.get_item(1)?);
    }
    Err(bad())
}

/// The cell of `what` at an `(x, y)` pair, which must be inside the house.
pub fn cell(house: &House, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Cell> {
    let (x, y) = xy(obj, what)?;
    house.cell_at(what, x, y).map_err(|e| errors::situation(&e))
}

/// A situation that can occur before a step, checked: robot, obstacle and human on
/// distinct free cells, the ball on a ball cell apart from the robot and the human, or
/// held (`ball` is `None`; `holding=True` says the same and refuses a ball cell).
pub fn live_parts(
    house: &House,
    robot: &Bound<'_, PyAny>,
    obstacle: &Bound<'_, PyAny>,
    human: &Bound<'_, PyAny>,
    ball: Option<&Bound<'_, PyAny>>,
    holding: bool,
) -> PyResult<Parts> {
    let ball = match ball {
        None => None,
        Some(b) => {
            let cell = cell(house, b, "ball")?;
            if holding {
                return Err(PyValueError::new_err(format!(
                    "holding=True but the ball is at cell {cell}: pass ball=None when the robot holds the ball"
                )));
            }
            Some(cell)
        }
    };
    let situation = Situation {
        robot: cell(house, robot, "robot")?,
        obstacle: cell(house, obstacle, "obstacle")?,
        human: cell(house, human, "human")?,
        ball,
    };
    house.live_parts(&situation).map_err(|e| errors::situation(&e))
}

/// A cell as a Python `(x, y)` tuple.
pub fn pair(c: Cell) -> (u32, u32) {
    (c.x, c.y)
}

/// A situation as a dict: `robot`, `obstacle`, `human`, `ball` (`None` when held) and
/// `holding`.
pub fn situation_dict<'py>(py: Python<'py>, s: &Situation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot", pair(s.robot))?;
    d.set_item("obstacle", pair(s.obstacle))?;
    d.set_item("human", pair(s.human))?;
    d.set_item("ball", s.ball.map(pair))?;
    d.set_item("holding", s.ball.is_none())?;
    Ok(d)
}

/// A JSON value (a training configuration) as Python objects.
pub fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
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
