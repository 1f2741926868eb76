//! Python values to the core's cells and situations and back: `(x, y)` pairs (tuples,
//! lists, numpy arrays), `None` or `(-1, -1)` for a held ball, situations as dicts.

use househelper_core::{Cell, EvalSummary, House, Obstacles, Parts, Situation};
use numpy::{PyArrayDescrMethods as _, PyUntypedArray, PyUntypedArrayMethods as _};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyTuple};

use crate::errors;

/// An `(x, y)` pair of integers: a tuple or a list of two integers (Python or numpy),
/// or a numpy integer array of shape `(2,)` (a row slice such as `arr[i, 0:2]`).
/// Booleans, floats and strings are refused with a `TypeError` naming `what`.
pub fn xy(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(i64, i64)> {
    let bad = || {
        let shown = obj.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
        PyTypeError::new_err(format!(
            "{what} must be an (x, y) pair of integers (a tuple, a list or a numpy integer array of shape (2,)), \
             not {shown}"
        ))
    };
    let pair =
        |x: Bound<'_, PyAny>, y: Bound<'_, PyAny>| Ok((integer(&x).ok_or_else(bad)?, integer(&y).ok_or_else(bad)?));
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() == 2 {
            return pair(t.get_item(0)?, t.get_item(1)?);
        }
    } else if let Ok(l) = obj.cast::<PyList>() {
        if l.len() == 2 {
            return pair(l.get_item(0)?, l.get_item(1)?);
        }
    } else if let Ok(a) = obj.cast::<PyUntypedArray>()
        && a.shape() == [2]
        && matches!(a.dtype().kind(), b'i' | b'u')
    {
        return pair(obj.get_item(0)?, obj.get_item(1)?);
    }
    Err(bad())
}

/// An integer: a Python `int` (not a `bool`) or a numpy integer scalar; `None` for
/// anything else (floats, strings, booleans of either kind).
fn integer(obj: &Bound<'_, PyAny>) -> Option<i64> {
    if obj.is_instance_of::<PyBool>() {
        return None;
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract().ok();
    }
    // A numpy scalar: only integer kinds (numpy's bool has kind `b`).
    let kind: String = obj.getattr("dtype").ok()?.getattr("kind").ok()?.extract().ok()?;
    if kind == "i" || kind == "u" { obj.extract().ok() } else { None }
}

/// The cell of `what` at an `(x, y)` pair, which must be inside the house.
pub fn cell(house: &House, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Cell> {
    let (x, y) = xy(obj, what)?;
    house.cell_at(what, x, y).map_err(|e| errors::situation(&e))
}

/// A `ball=` argument that may be left out (`render`'s, where leaving out every position
/// means the layout's start): pyo3 gives [`BallArg::Missing`] when it is not passed.
pub enum BallArg<'py> {
    /// Not passed.
    Missing,
    /// Passed: a cell, or `None` / `(-1, -1)` when the robot holds the ball.
    Given(Bound<'py, PyAny>),
}

impl<'a, 'py> FromPyObject<'a, 'py> for BallArg<'py> {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(BallArg::Given(obj.to_owned()))
    }
}

/// The ball's cell, or `None` when held: `None` and `(-1, -1)` both mean held (the batch
/// lookup's spelling), and `holding`, when given, must say the same.
fn ball_cell(house: &House, ball: &Bound<'_, PyAny>, holding: Option<bool>) -> PyResult<Option<Cell>> {
    let cell = if ball.is_none() {
        None
    } else {
        match xy(ball, "ball")? {
            (-1, -1) => None,
            (x, y) => Some(house.cell_at("ball", x, y).map_err(|e| errors::situation(&e))?),
        }
    };
    match (cell, holding) {
        (Some(c), Some(true)) => Err(errors::SituationError::new_err(format!(
            "holding=True but the ball is at cell {c}: pass ball=None (or (-1, -1)) when the robot holds the ball"
        ))),
        (None, Some(false)) => Err(errors::SituationError::new_err(
            "holding=False but ball=None (or (-1, -1)) says the robot holds the ball: give the ball's cell",
        )),
        _ => Ok(cell),
    }
}

/// The obstacles of a lookup: `obstacle=(x, y)` for a house of one obstacle, or
/// `obstacles=[(x, y), ...]` (any order, as many as the house has); giving both, or a
/// wrong count, is a `SituationError`.
pub fn obstacles_of(
    house: &House,
    obstacle: Option<&Bound<'_, PyAny>>,
    obstacles: Option<&Bound<'_, PyAny>>,
) -> PyResult<Obstacles> {
    let cells = match (obstacle, obstacles) {
        (Some(_), Some(_)) => {
            return Err(errors::SituationError::new_err("give obstacle= (one obstacle) or obstacles=, not both"));
        }
        (None, None) => {
            return Err(PyTypeError::new_err("give obstacle=(x, y), or obstacles=[(x, y), ...] for several"));
        }
        (Some(o), None) => vec![cell(house, o, "obstacle")?],
        (None, Some(list)) => {
            if list.is_instance_of::<pyo3::types::PyString>() {
                return Err(PyTypeError::new_err("obstacles must be a list of (x, y) pairs, not a string"));
            }
            let items = list.try_iter().map_err(|_| {
                PyTypeError::new_err("obstacles must be a list of (x, y) pairs (or an integer array of shape (K, 2))")
            })?;
            items.map(|item| cell(house, &item?, "obstacle")).collect::<PyResult<Vec<Cell>>>()?
        }
    };
    let k = house.obstacle_count() as usize;
    if cells.len() != k {
        return Err(errors::SituationError::new_err(format!(
            "the house has {k} obstacle(s) and {} were given",
            cells.len()
        )));
    }
    for (i, c) in cells.iter().enumerate() {
        if cells[..i].contains(c) {
            return Err(errors::SituationError::new_err(format!("two obstacles are both at cell {c}")));
        }
    }
    Ok(Obstacles::new(&cells).expect("one to four obstacles"))
}

/// A situation that can occur before a step, checked: robot, obstacles and human on
/// distinct free cells, the ball on a ball cell apart from the robot and the human, or
/// held (`ball` is `None` or `(-1, -1)`; `holding`, optional, must agree).
pub fn live_parts(
    house: &House,
    robot: &Bound<'_, PyAny>,
    obstacles: Obstacles,
    human: &Bound<'_, PyAny>,
    ball: &Bound<'_, PyAny>,
    holding: Option<bool>,
) -> PyResult<Parts> {
    let situation = Situation {
        robot: cell(house, robot, "robot")?,
        obstacles,
        human: cell(house, human, "human")?,
        ball: ball_cell(house, ball, holding)?,
    };
    house.live_parts(&situation).map_err(|e| errors::situation(&e))
}

/// The situation of a lookup's arguments (`Policy.best_action`, `q_values`,
/// `House.encode`): `human` and `ball` must be given, the obstacles as `obstacle=` or
/// `obstacles=` ([`obstacles_of`]).
#[allow(clippy::too_many_arguments)]
pub fn lookup_parts(
    house: &House,
    robot: &Bound<'_, PyAny>,
    obstacle: Option<&Bound<'_, PyAny>>,
    human: Option<&Bound<'_, PyAny>>,
    ball: BallArg<'_>,
    holding: Option<bool>,
    obstacles: Option<&Bound<'_, PyAny>>,
) -> PyResult<Parts> {
    let human = human.ok_or_else(|| PyTypeError::new_err("missing the argument `human`: its (x, y) cell"))?;
    let BallArg::Given(ball) = ball else {
        return Err(PyTypeError::new_err(
            "missing the argument `ball`: its (x, y) cell, or None (or (-1, -1)) when the robot holds it",
        ));
    };
    let obstacles = obstacles_of(house, obstacle, obstacles)?;
    live_parts(house, robot, obstacles, human, &ball, holding)
}

/// A cell as a Python `(x, y)` tuple.
pub fn pair(c: Cell) -> (u32, u32) {
    (c.x, c.y)
}

/// A situation as a dict: `robot`, `obstacle` (the first in reading order), `human`,
/// `ball` (`None` when held) and `holding`; with several obstacles also `obstacles`,
/// every cell in reading order.
pub fn situation_dict<'py>(py: Python<'py>, s: &Situation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot", pair(s.robot))?;
    d.set_item("obstacle", pair(s.obstacles.first()))?;
    if s.obstacles.len() > 1 {
        d.set_item("obstacles", s.obstacles.cells().iter().map(|&c| pair(c)).collect::<Vec<_>>())?;
    }
    d.set_item("human", pair(s.human))?;
    d.set_item("ball", s.ball.map(pair))?;
    d.set_item("holding", s.ball.is_none())?;
    Ok(d)
}

/// An evaluation's summary as a dict keyed as its JSON, its fields in their order:
/// through its JSON text, because `serde_json::Value`'s objects sort their keys.
pub fn summary<'py>(py: Python<'py>, summary: &EvalSummary) -> PyResult<Bound<'py, PyDict>> {
    let text = serde_json::to_string(summary).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.cast_into::<PyDict>()?)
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
