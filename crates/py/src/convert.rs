//! Python values to the core's cells and situations and back: `(x, y)` pairs (tuples,
//! lists, numpy arrays), `None` or `(-1, -1)` for a held ball, situations as dicts.

use househelper_core::{Cell, House, Obstacles, Parts, Situation};
use numpy::{PyArray1, PyArrayMethods as _, PyUntypedArray, PyUntypedArrayMethods as _};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyInt, PyList, PyString, PyTuple, PyType};

use crate::errors;

/// An `(x, y)` pair of integers: a tuple or a list of two integers (Python or numpy),
/// or a numpy integer array of shape `(2,)` (a row slice such as `arr[i, 0:2]`, read
/// directly from the array). Booleans, floats and strings are refused with a
/// `TypeError` naming `what`.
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
    } else if obj.is_instance_of::<PyUntypedArray>() {
        return array_pair(obj).ok_or_else(bad);
    }
    Err(bad())
}

/// The two integers of a numpy integer array of shape `(2,)`, read from its memory
/// (any integer dtype, any strides); `None` for any other array.
fn array_pair(obj: &Bound<'_, PyAny>) -> Option<(i64, i64)> {
    macro_rules! read_as {
        ($($t:ty),*) => {$(
            if let Ok(a) = obj.cast::<PyArray1<$t>>() {
                return match (a.get_owned([0]), a.get_owned([1])) {
                    (Some(x), Some(y)) if a.len() == 2 => Some((i64::try_from(x).ok()?, i64::try_from(y).ok()?)),
                    _ => None,
                };
            }
        )*};
    }
    read_as!(i64, i32, u8, u16, u32, u64, i8, i16);
    None
}

/// `numpy.integer`, the base class of numpy's integer scalars, fetched once.
static NUMPY_INTEGER: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// An integer: a Python `int` (not a `bool`) or a numpy integer scalar; `None` for
/// anything else (floats, strings, booleans of either kind).
fn integer(obj: &Bound<'_, PyAny>) -> Option<i64> {
    if obj.is_instance_of::<PyBool>() {
        return None;
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract().ok();
    }
    // A numpy scalar: only integer kinds (numpy's bool is not a `numpy.integer`).
    if is_numpy_integer(obj) { obj.extract().ok() } else { None }
}

/// Whether `obj` is a numpy integer scalar (`numpy.integer`; numpy's bool is not one).
pub fn is_numpy_integer(obj: &Bound<'_, PyAny>) -> bool {
    let py = obj.py();
    NUMPY_INTEGER
        .get_or_try_init(py, || -> PyResult<Py<PyType>> {
            Ok(py.import("numpy")?.getattr("integer")?.cast_into::<PyType>()?.unbind())
        })
        .is_ok_and(|t| obj.is_instance(t.bind(py)).unwrap_or(false))
}

/// The cell of `what` at an `(x, y)` pair, which must be inside the house.
pub fn cell(house: &House, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Cell> {
    let (x, y) = xy(obj, what)?;
    house.grid().cell_at(what, x, y).map_err(|e| errors::situation(&e))
}

/// The free cell of `what` at `(x, y)`: inside the house and not furniture; what is
/// wrong otherwise, naming `what` and the cell.
pub fn free_at(house: &House, what: &str, x: i64, y: i64) -> Result<Cell, String> {
    let c = house.grid().cell_at(what, x, y).map_err(|e| e.to_string())?;
    match house.grid().furniture_at(c) {
        Some(f) => Err(format!("{what} cell {c} is on furniture `{f}`")),
        None => Ok(c),
    }
}

/// The cell of the ball at `(x, y)`: inside the house, free or furniture with a free
/// neighbour; what is wrong otherwise.
pub fn ball_at(house: &House, x: i64, y: i64) -> Result<Cell, String> {
    let c = house.grid().cell_at("ball", x, y).map_err(|e| e.to_string())?;
    if house.grid().ball_index(c).is_some() {
        return Ok(c);
    }
    let furniture = house.grid().furniture_at(c).unwrap_or_default().to_owned();
    Err(househelper_core::Error::BallUnreachable { cell: c, furniture }.to_string())
}

/// The free cell of `what` at an `(x, y)` pair ([`free_at`]).
pub fn free_cell(house: &House, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Cell> {
    let (x, y) = xy(obj, what)?;
    free_at(house, what, x, y).map_err(errors::SituationError::new_err)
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

/// A `holding=` argument: `None` (not said), or `True` or `False` (Python's or numpy's
/// booleans); a `TypeError` naming it for anything else.
pub fn holding_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<bool>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    obj.extract::<bool>().map(Some).map_err(|_| {
        let shown = obj.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
        PyTypeError::new_err(format!("holding must be True or False (or None: what ball says), not {shown}"))
    })
}

/// The ball's cell, or `None` when held: `None` and `(-1, -1)` both mean held (the batch
/// lookup's spelling).
pub fn ball_cell(house: &House, ball: &Bound<'_, PyAny>) -> PyResult<Option<Cell>> {
    if ball.is_none() {
        return Ok(None);
    }
    match xy(ball, "ball")? {
        (-1, -1) => Ok(None),
        (x, y) => ball_at(house, x, y).map(Some).map_err(errors::SituationError::new_err),
    }
}

/// Refuses a `holding` that contradicts the ball's cell (`None`: held).
fn check_holding(ball: Option<Cell>, holding: Option<bool>) -> PyResult<()> {
    match (ball, holding) {
        (Some(c), Some(true)) => Err(errors::SituationError::new_err(format!(
            "holding=True but the ball is at cell {c}: pass ball=None (or (-1, -1)) when the robot holds the ball"
        ))),
        (None, Some(false)) => Err(errors::SituationError::new_err(
            "holding=False but ball=None (or (-1, -1)) says the robot holds the ball: give the ball's cell",
        )),
        _ => Ok(()),
    }
}

/// The obstacles of a lookup: `obstacle=(x, y)` for a house of one obstacle, or
/// `obstacles=[(x, y), ...]` (any order, as many as the house has), each a free cell.
/// Both may be given when `obstacle` is one of `obstacles` (a situation dict of a house
/// of several obstacles holds both); a wrong count, two obstacles on one cell, or an
/// `obstacle` that is not among `obstacles` is a `SituationError`. A missing argument
/// is a `TypeError`.
pub fn obstacles_of(
    house: &House,
    obstacle: Option<&Bound<'_, PyAny>>,
    obstacles: Option<&Bound<'_, PyAny>>,
) -> PyResult<Obstacles> {
    headed_obstacles(house, obstacle, obstacles, Headings::None)
}

/// The headings a lookup was given: `Given(headings=)` (required on a house with
/// headings), or `None` where the caller takes none (every heading none).
#[derive(Clone, Copy)]
pub enum Headings<'a, 'py> {
    /// The `headings=` argument, if any.
    Given(Option<&'a Bound<'py, PyAny>>),
    /// Every heading none.
    None,
}

/// [`obstacles_of`] with each obstacle's heading (SPEC §10) from `headings`: one per
/// obstacle in the order given (``obstacle=`` alone: one), each ``None`` or a direction
/// (``"up"``, ``Action.UP`` or its id). Required on a house whose situations hold
/// headings (the heading walk); on a random-walk house, whose policies never depend on
/// a heading, they are checked and ignored.
pub fn headed_obstacles(
    house: &House,
    obstacle: Option<&Bound<'_, PyAny>>,
    obstacles: Option<&Bound<'_, PyAny>>,
    headings: Headings<'_, '_>,
) -> PyResult<Obstacles> {
    let k = house.obstacle_count() as usize;
    let one = obstacle.map(|o| free_cell(house, o, "obstacle")).transpose()?;
    let cells = match obstacles {
        None => match one {
            Some(c) => vec![c],
            None => {
                return Err(PyTypeError::new_err("give obstacle=(x, y), or obstacles=[(x, y), ...] for several"));
            }
        },
        Some(list) => {
            if list.is_instance_of::<PyString>() {
                return Err(PyTypeError::new_err("obstacles must be a list of (x, y) pairs, not a string"));
            }
            let items = list.try_iter().map_err(|_| {
                PyTypeError::new_err("obstacles must be a list of (x, y) pairs (or an integer array of shape (K, 2))")
            })?;
            let mut cells = Vec::new();
            for (i, item) in items.enumerate() {
                cells.push(free_cell(house, &item?, &format!("obstacles[{i}]"))?);
            }
            if let Some(c) = one
                && !cells.contains(&c)
            {
                return Err(errors::SituationError::new_err(format!(
                    "obstacle={c} is not one of obstacles={}: give obstacles= alone, or an obstacle= among them",
                    cells_text(&cells)
                )));
            }
            cells
        }
    };
    if cells.len() != k {
        let hint = if obstacles.is_none() && k > 1 { ": give them all as obstacles=[(x, y), ...]" } else { "" };
        return Err(errors::SituationError::new_err(format!(
            "the house has {k} obstacle(s) and {} were given{hint}",
            cells.len()
        )));
    }
    for (i, c) in cells.iter().enumerate() {
        if cells[..i].contains(c) {
            return Err(errors::SituationError::new_err(format!("two obstacles are both at cell {c}")));
        }
    }
    let headings = match headings {
        Headings::None => vec![None; cells.len()],
        Headings::Given(given) => given_headings(house, given, cells.len())?,
    };
    let headings = if house.walk().has_headings() { headings } else { vec![None; cells.len()] };
    Ok(Obstacles::with_headings(&cells, &headings).expect("one to four obstacles, a heading each"))
}

/// The headings of `k` obstacles given as `headings=` (required on a house with
/// headings).
fn given_headings(
    house: &House,
    given: Option<&Bound<'_, PyAny>>,
    k: usize,
) -> PyResult<Vec<househelper_core::Heading>> {
    Ok(match given.filter(|h| !h.is_none()) {
        None if house.walk().has_headings() => {
            return Err(errors::SituationError::new_err(format!(
                "the house's obstacles walk with headings (walk `{}`): give headings=[...], one per obstacle in the \
                 order given, each None or \"up\", \"down\", \"left\", \"right\"",
                house.walk().name()
            )));
        }
        None => vec![None; k],
        Some(list) => heading_list(list, k)?,
    })
}

/// A list of `k` headings: each ``None``, a direction's name or an action id (an
/// ``Action``).
fn heading_list(list: &Bound<'_, PyAny>, k: usize) -> PyResult<Vec<househelper_core::Heading>> {
    let bad = |what: String| PyTypeError::new_err(format!("headings must be a list of None or directions: {what}"));
    if list.is_instance_of::<PyString>() {
        return Err(bad("not a string".to_owned()));
    }
    let items = list.try_iter().map_err(|_| bad("not a list".to_owned()))?;
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        let item = item?;
        let heading = if item.is_none() {
            None
        } else if let Ok(name) = item.extract::<String>() {
            Some(househelper_core::Action::from_name(&name).ok_or_else(|| {
                errors::SituationError::new_err(format!(
                    "headings[{i}] `{name}` is not a direction: up, down, left or right (or None)"
                ))
            })?)
        } else if let Ok(id) = item.extract::<i64>() {
            Some(u8::try_from(id).ok().and_then(househelper_core::Action::from_id).ok_or_else(|| {
                errors::SituationError::new_err(format!(
                    "headings[{i}] `{id}` is not an action id: 0 up, 1 down, 2 left, 3 right (or None)"
                ))
            })?)
        } else {
            return Err(bad(format!("headings[{i}] is neither")));
        };
        out.push(heading);
    }
    if out.len() != k {
        return Err(errors::SituationError::new_err(format!(
            "{} heading(s) given for {k} obstacle(s): one per obstacle, in the order given",
            out.len()
        )));
    }
    Ok(out)
}

/// Cells as `[(x,y), (x,y)]`.
fn cells_text(cells: &[Cell]) -> String {
    let shown: Vec<String> = cells.iter().map(|c| format!("({},{})", c.x, c.y)).collect();
    format!("`[{}]`", shown.join(", "))
}

/// The others of a situation that a lookup (or a policy map) must be given: the human,
/// the ball (a cell, or `None` / `(-1, -1)` when held) and some obstacle, else a
/// `TypeError` naming what is missing.
pub fn required_others<'a, 'py>(
    human: Option<&'a Bound<'py, PyAny>>,
    ball: BallArg<'py>,
    obstacle: Option<&Bound<'py, PyAny>>,
    obstacles: Option<&Bound<'py, PyAny>>,
) -> PyResult<(&'a Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let human = human.ok_or_else(|| PyTypeError::new_err("missing the argument `human`: its (x, y) cell"))?;
    let BallArg::Given(ball) = ball else {
        return Err(PyTypeError::new_err(
            "missing the argument `ball`: its (x, y) cell, or None (or (-1, -1)) when the robot holds it",
        ));
    };
    if obstacle.is_none() && obstacles.is_none() {
        return Err(PyTypeError::new_err("give obstacle=(x, y), or obstacles=[(x, y), ...] for several"));
    }
    Ok((human, ball))
}

/// The arguments of a lookup of one situation (`Policy.best_action`, `q_values`,
/// `Planner.best_action`, `House.encode`, `render`), as given.
pub struct Lookup<'a, 'py> {
    pub robot: &'a Bound<'py, PyAny>,
    pub obstacle: Option<&'a Bound<'py, PyAny>>,
    pub human: Option<&'a Bound<'py, PyAny>>,
    pub ball: BallArg<'py>,
    pub holding: Option<&'a Bound<'py, PyAny>>,
    pub obstacles: Option<&'a Bound<'py, PyAny>>,
    pub headings: Headings<'a, 'py>,
}

impl Lookup<'_, '_> {
    /// The situation of the arguments, checked in the order of the signature: first
    /// that `human`, `ball` and the obstacles are given (`TypeError`), then each of
    /// `robot`, the obstacles (`obstacle=` or `obstacles=`, [`obstacles_of`]), `human`,
    /// `ball` and `holding` alone, naming the argument, then the situation as a whole:
    /// robot, obstacles and human on distinct free cells, the ball on a ball cell apart
    /// from the robot and the human, or held (`ball` `None` or `(-1, -1)`; `holding`
    /// must agree).
    pub fn parts(self, house: &House) -> PyResult<Parts> {
        let (human, ball) = required_others(self.human, self.ball, self.obstacle, self.obstacles)?;
        let robot = free_cell(house, self.robot, "robot")?;
        let obstacles = headed_obstacles(house, self.obstacle, self.obstacles, self.headings)?;
        let human = free_cell(house, human, "human")?;
        let ball = ball_cell(house, &ball)?;
        check_holding(ball, holding_arg(self.holding)?)?;
        let situation = Situation { robot, obstacles, human, ball };
        house.situations().live_parts(&situation).map_err(|e| errors::situation(&e))
    }
}

/// A cell as a Python `(x, y)` tuple.
pub fn pair(c: Cell) -> (u32, u32) {
    (c.x, c.y)
}

/// A situation as a dict: `robot`, `obstacle` (the first in reading order), `human`,
/// `ball` (`None` when held) and `holding`; with several obstacles also `obstacles`,
/// every cell in reading order.
/// With `headings` (a house whose situations hold them, SPEC §10), also `headings`:
/// each obstacle's, in reading order, ``None`` or a direction's name.
pub fn situation_dict<'py>(py: Python<'py>, s: &Situation, headings: bool) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot", pair(s.robot))?;
    d.set_item("obstacle", pair(s.obstacles.first()))?;
    if s.obstacles.len() > 1 {
        d.set_item("obstacles", s.obstacles.cells().iter().map(|&c| pair(c)).collect::<Vec<_>>())?;
    }
    if headings {
        let names: Vec<Option<&str>> =
            s.obstacles.headings().iter().map(|h| h.map(househelper_core::Action::name)).collect();
        d.set_item("headings", names)?;
    }
    d.set_item("human", pair(s.human))?;
    d.set_item("ball", s.ball.map(pair))?;
    d.set_item("holding", s.ball.is_none())?;
    Ok(d)
}
