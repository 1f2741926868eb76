//! `House`: a checked house layout and its read-only facts, and the `house=` argument
//! of the functions that take one (a `House` or the path of a layout file).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use househelper_core::{Cell, House, State};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{self, BallArg, Headings, Lookup, pair};
use crate::errors;

/// A checked house: the grid, its furniture and (optionally) its start situation.
///
/// Cells are ``(x, y)`` tuples: ``x`` from 0 at the left, ``y`` from 0 at the top row
/// (SPEC §1, as a ceiling camera sees the house).
#[pyclass(name = "House", module = "househelper", frozen, eq)]
pub struct PyHouse {
    pub house: Arc<House>,
    /// The house whose index its states are ([`House::policy_house`]: the house itself,
    /// but a goal house's without destinations, SPEC §10).
    pub index: Arc<House>,
}

impl PartialEq for PyHouse {
    fn eq(&self, other: &Self) -> bool {
        self.house.layout() == other.house.layout()
    }
}

impl PyHouse {
    pub fn new(house: House) -> Self {
        Self::of(Arc::new(house))
    }

    /// The house `house`, its states those of its policy's index.
    pub fn of(house: Arc<House>) -> Self {
        Self { index: policy_index(&house), house }
    }
}

/// [`House::policy_house`] of `house`: the house itself, shared, but a goal house's
/// heading index, built once.
pub fn policy_index(house: &Arc<House>) -> Arc<House> {
    if house.policy_view().is_identity() { Arc::clone(house) } else { Arc::new(house.policy_house()) }
}

#[pymethods]
impl PyHouse {
    /// The default house of SPEC §1 (the paper's Table 1), with the Table 1 start.
    #[staticmethod]
    fn default() -> Self {
        Self::new(House::default())
    }

    /// Reads and checks a layout TOML file (see the README's "Layout files").
    ///
    /// Raises ``FileNotFoundError`` (or another ``OSError``) when it cannot be read and
    /// ``LayoutError`` (a ``ValueError``) naming the problem when it is not a valid house.
    #[staticmethod]
    fn from_toml(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path: PathBuf = path.extract()?;
        read_layout(&path).map(Self::new)
    }

    /// A house made from an occupancy map: a ROS ``map_server`` YAML file and the PGM or
    /// PNG image it names, as ``househelper layout --from-map`` makes it. Cells of
    /// ``cell`` metres (at least the map's resolution) are free when every pixel they
    /// overlap is free; occupied space first grows by ``inflate`` metres, the robot's
    /// radius; with ``keep_largest`` every piece of free space but the largest is
    /// blocked instead of refused. The house's ``map`` ties its cells to the map's
    /// metres (``GridMap(house=...)``).
    ///
    /// Raises ``FileNotFoundError`` (or another ``OSError``) when the YAML cannot be read
    /// and ``LayoutError`` (a ``ValueError``) naming the problem otherwise: a key missing
    /// or out of range, an image that is not PGM or PNG, free space in pieces, a house
    /// too large (with a cell size that fits).
    #[staticmethod]
    #[pyo3(signature = (path, cell = 0.1, inflate = 0.0, keep_largest = false))]
    fn from_map(path: &Bound<'_, PyAny>, cell: f64, inflate: f64, keep_largest: bool) -> PyResult<Self> {
        let path: PathBuf = path.extract()?;
        let how = househelper_map::Resample { cell, inflate, keep_largest };
        let made = househelper_map::import(&path, &how).map_err(|e| match &e {
            househelper_map::MapError::Read { source, .. } => errors::io(source, e.to_string()),
            _ => errors::LayoutError::new_err(e.to_string()),
        })?;
        let house = House::from_layout(made.layout).map_err(|e| errors::layout(&e))?;
        Ok(Self::new(house))
    }

    /// Where the house lies in an occupancy map's frame (its layout's ``[map]`` table), or
    /// ``None``: ``{"origin": (x, y), "cell": metres, "yaw": radians, "source": str | None}``,
    /// the origin being the house's bottom-left corner in metres (the map frame's ``y``
    /// runs up, against the rows).
    #[getter]
    fn map<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(m) = &self.house.layout().map else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("origin", (m.origin[0], m.origin[1]))?;
        d.set_item("cell", m.cell)?;
        d.set_item("yaw", m.yaw)?;
        d.set_item("source", m.source.clone())?;
        Ok(Some(d))
    }

    /// Reads and checks layout TOML text; ``LayoutError`` when it is not a valid house.
    #[staticmethod]
    fn from_toml_text(text: &str) -> PyResult<Self> {
        let house = House::from_toml(text).map_err(|e| errors::layout(&e))?;
        Ok(Self::new(house))
    }

    /// The layout as TOML text that ``House.from_toml_text`` reads back to an equal house.
    fn to_toml(&self) -> String {
        self.house.to_toml()
    }

    /// Columns.
    #[getter]
    fn width(&self) -> u32 {
        self.house.grid().width()
    }

    /// Rows.
    #[getter]
    fn height(&self) -> u32 {
        self.house.grid().height()
    }

    /// The furniture: name to its cells, in layout order.
    #[getter]
    fn furniture<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for piece in &self.house.layout().furniture {
            let cells: Vec<(i64, i64)> = piece.cells.iter().map(|c| (c.0[0], c.0[1])).collect();
            d.set_item(&piece.name, cells)?;
        }
        Ok(d)
    }

    /// The free cells (not furniture), row by row from the top.
    #[getter]
    fn free_cells(&self) -> Vec<(u32, u32)> {
        self.house.grid().free_cells().iter().copied().map(pair).collect()
    }

    /// The cells the ball may lie on (free, or furniture with a free neighbour).
    #[getter]
    fn ball_cells(&self) -> Vec<(u32, u32)> {
        self.house.grid().ball_cells().iter().copied().map(pair).collect()
    }

    /// Number of states (the size of the Q table and of the observation space): the
    /// situations a policy sees, cells and headings; on a ``"goal"`` house, whose
    /// obstacles' destinations no policy sees (SPEC §10), fewer than its chain's. Past
    /// 2**32 - 1 the house has no dense index: ``encode``, ``decode``, a Q table and
    /// ``HouseEnv`` are refused for it, and it is planned by slices.
    #[getter]
    fn state_count(&self) -> usize {
        self.index.states().count()
    }

    /// States of one phase of a (human, ball) slice, where an episode stays: every
    /// obstacle set and robot cell.
    #[getter]
    fn slice_states(&self) -> usize {
        self.house.states().slice_states()
    }

    /// The number of obstacles, ``K`` (SPEC §9; 1 in the default house).
    #[getter]
    fn obstacles(&self) -> u32 {
        self.house.obstacle_count()
    }

    /// The probability ``p`` that an obstacle stays put in its turn (SPEC §9; 0 in the
    /// default house).
    #[getter]
    fn stay(&self) -> f64 {
        self.house.stay()
    }

    /// Cells a side of an obstacle's body (SPEC §11: an odd square around its cell; 1
    /// without the layout's ``size``).
    #[getter]
    fn body_size(&self) -> u32 {
        self.house.body().size()
    }

    /// Moves of its walk an obstacle makes in one step (SPEC §11; 1 without the layout's
    /// ``pace``).
    #[getter]
    fn pace(&self) -> u32 {
        self.house.body().pace()
    }

    /// How the obstacles walk (SPEC §10): ``"random"``, ``"heading"`` or ``"goal"``
    /// (situations then carry each obstacle's heading; the goal walk's destinations are
    /// in no situation and no state: no policy sees them).
    #[getter]
    fn walk(&self) -> &'static str {
        self.house.walk().name()
    }

    /// This house refined by ``r`` (SPEC §9): every cell becomes ``r x r`` cells and a
    /// start's objects go to ``(r*x, r*y)``. ``LayoutError`` for ``r`` below 2, a house too
    /// large, or a start whose refined ball lands on furniture no free cell touches.
    fn refine(&self, r: u32) -> PyResult<PyHouse> {
        let house = self.house.refine(r).map_err(|e| errors::layout(&e))?;
        Ok(PyHouse::new(house))
    }

    /// Number of valid starts (SPEC §2): 1,309,440 in the default house.
    #[getter]
    fn valid_start_count(&self) -> u64 {
        self.house.starts().valid_start_count()
    }

    /// The layout's start situation as a dict, or ``None`` when the layout has none.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.house.start().map(|s| convert::situation_dict(py, &s, self.house.walk().has_headings())).transpose()
    }

    /// Whether ``cell`` is inside the house and not furniture.
    fn is_free(&self, cell: &Bound<'_, PyAny>) -> PyResult<bool> {
        let (x, y) = convert::xy(cell, "cell")?;
        Ok(cell_of(x, y).is_some_and(|c| self.house.grid().is_free(c)))
    }

    /// The name of the furniture at ``cell``, or ``None`` (also outside the house).
    fn furniture_at(&self, cell: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
        let (x, y) = convert::xy(cell, "cell")?;
        Ok(cell_of(x, y).and_then(|c| self.house.grid().furniture_at(c)).map(str::to_owned))
    }

    /// The dense state index of a situation (``ball=None`` or ``(-1, -1)`` when held),
    /// checked as ``Policy.best_action`` checks it; ``SituationError`` names a bad object
    /// and cell.
    #[pyo3(signature = (robot, obstacle=None, human=None, ball=BallArg::Missing, holding=None, *, obstacles=None, headings=None))]
    #[allow(clippy::too_many_arguments)]
    fn encode(
        &self,
        robot: &Bound<'_, PyAny>,
        obstacle: Option<&Bound<'_, PyAny>>,
        human: Option<&Bound<'_, PyAny>>,
        ball: BallArg<'_>,
        holding: Option<&Bound<'_, PyAny>>,
        obstacles: Option<&Bound<'_, PyAny>>,
        headings: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<State> {
        let headings = Headings::Given(headings);
        let p = Lookup { robot, obstacle, human, ball, holding, obstacles, headings }.parts(&self.index)?;
        self.index.states().check_dense("a dense state").map_err(|e| errors::situation(&e))?;
        Ok(self.index.states().index(p))
    }

    /// The situation of a dense state index, as a dict whose keys are the keywords of
    /// ``Policy.best_action`` (``policy.best_action(**house.decode(state))``).
    fn decode<'py>(&self, py: Python<'py>, state: u64) -> PyResult<Bound<'py, PyDict>> {
        let s = self.index.situations().decode(state).map_err(|e| errors::situation(&e))?;
        convert::situation_dict(py, &s, self.house.walk().has_headings())
    }

    /// A text plan, one character a cell: each furniture piece's own letter, ``.`` for
    /// free cells, and ``R O H b`` for the robot, obstacle, human and ball of ``state``
    /// if given (``+`` for the rest of an obstacle's body, SPEC §11); then a legend line
    /// naming every letter.
    #[pyo3(signature = (state=None))]
    fn plan(&self, state: Option<u64>) -> PyResult<String> {
        let situation =
            state.map(|s| self.index.situations().decode(s)).transpose().map_err(|e| errors::situation(&e))?;
        Ok(self.house.plan(situation.as_ref()))
    }

    /// Pickling and ``copy.deepcopy`` (which ``gymnasium.make`` applies to its
    /// arguments): a house is rebuilt from its layout's TOML.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((py.get_type::<PyHouse>().getattr("from_toml_text")?, (self.house.to_toml(),)))
    }

    fn __repr__(&self) -> String {
        let h = &self.house;
        format!(
            "House({}x{}, {} furniture pieces, {} free cells, {} states)",
            h.grid().width(),
            h.grid().height(),
            h.layout().furniture.len(),
            h.grid().free_cells().len(),
            self.index.states().count()
        )
    }
}

/// A `house=` argument: a `House`, or the path of a layout file (a `str` or an
/// `os.PathLike`), read and checked as `House.from_toml` reads it. `what` names the
/// argument in the `TypeError` for anything else.
pub fn house_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Arc<House>> {
    if let Ok(h) = obj.cast::<PyHouse>() {
        return Ok(Arc::clone(&h.get().house));
    }
    let is_path = obj.is_instance_of::<PyString>() || obj.hasattr("__fspath__")?;
    if !is_path {
        let shown = obj.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
        return Err(PyTypeError::new_err(format!(
            "{what} must be a House or the path of a layout file (a str or an os.PathLike), not {shown}"
        )));
    }
    let path: PathBuf = obj.extract()?;
    read_layout(&path).map(Arc::new)
}

/// An optional `house=` argument ([`house_arg`]): the default house when `None`.
pub fn house_or_default(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Arc<House>> {
    match obj {
        Some(h) if !h.is_none() => house_arg(h, what),
        _ => Ok(Arc::new(House::default())),
    }
}

/// An optional `house=` argument ([`house_arg`]), `None` when not given.
pub fn house_opt(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Arc<House>>> {
    obj.filter(|h| !h.is_none()).map(|h| house_arg(h, what)).transpose()
}

/// The house of a layout file, of any walk: an `OSError` naming the path when it cannot
/// be read, a `LayoutError` naming it when it is not a valid house.
pub fn read_layout(path: &Path) -> PyResult<House> {
    let bytes = std::fs::read(path)
        .map_err(|e| errors::io(&e, format!("cannot read layout file `{}`: {e}", path.display())))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        errors::LayoutError::new_err(format!("layout file `{}` is not UTF-8 text: {e}", path.display()))
    })?;
    House::from_toml(&text)
        .map_err(|e| errors::LayoutError::new_err(format!("in layout file `{}`: {e}", path.display())))
}

fn cell_of(x: i64, y: i64) -> Option<Cell> {
    Some(Cell::new(u32::try_from(x).ok()?, u32::try_from(y).ok()?))
}
