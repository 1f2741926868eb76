//! Slices of a policy planned on demand, planned into its file (as `househelper plan`)
//! and added from the copies other processes planned (`househelper.distributed`).

use std::path::PathBuf;

use househelper_store::{PolicyFile, SlicesPlanned};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::args::type_name;
use crate::convert::xy;
use crate::errors;

/// The (human, ball) slices of a list of cells argument, `None` for every one.
fn cells(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<(i64, i64)>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let list = obj.try_iter().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}= must be a list of (x, y) cells, not {}",
            type_name(obj)
        ))
    })?;
    list.enumerate().map(|(i, item)| xy(&item?, &format!("{what}[{i}]"))).collect::<PyResult<Vec<_>>>().map(Some)
}

/// What a plan did, as a dict (the keys of `househelper plan --json`).
fn summary<'py>(
    py: Python<'py>,
    path: &std::path::Path,
    slices: usize,
    done: &SlicesPlanned,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("file", path)?;
    d.set_item("run", done.run)?;
    d.set_item("slices", slices)?;
    d.set_item("phases_added", done.added)?;
    d.set_item("phases_present", done.present)?;
    d.set_item("phases_planned", done.planned)?;
    d.set_item("phases", done.phases)?;
    d.set_item("rows", done.rows)?;
    Ok(d)
}

/// The (human, ball) slices of the policy at ``path`` of the humans at ``humans`` (every
/// human with ``None``) with the balls at ``balls`` (every ball of each human's slices
/// with ``None``), as pairs of (free-cell index of the human, ball-cell index of the
/// ball): what ``plan_slices`` plans for the same arguments. A cell outside the house,
/// a human on furniture, a ball off the ball cells or on its human's cell is a
/// ``SituationError`` naming it; a whole-table policy, a ``PolicyFileError``.
#[pyfunction]
#[pyo3(signature = (path, *, humans=None, balls=None))]
pub fn slices_of(
    py: Python<'_>,
    path: PathBuf,
    humans: Option<&Bound<'_, PyAny>>,
    balls: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<(u32, u32)>> {
    let (humans, balls) = (cells(humans, "humans")?, cells(balls, "balls")?);
    let file = py.detach(|| PolicyFile::open(&path)).map_err(|e| errors::store(&e, true))?;
    if file.on_demand().is_none() {
        return Err(errors::store(&househelper_store::Error::NotOnDemand(path), true));
    }
    file.house()
        .situations()
        .slices_of(humans.as_deref(), balls.as_deref(), ("humans", "balls"))
        .map_err(|e| errors::situation(&e))
}

/// Plans the (human, ball) slices of the policy planned on demand at ``path`` that it
/// does not hold yet and commits each into the file as soon as it is planned, as
/// ``househelper plan`` does (planners side by side on one file lose nothing and plan
/// no phase twice; a read-only file is refused before anything is planned): the slices of ``humans`` x ``balls`` (cells; ``None`` for every human
/// or every ball of each human), or the index pairs ``slices`` (``slices_of``'s), of
/// run ``run`` (the default run with ``None``), in a cache of at most ``max_memory``
/// bytes (default: half of this machine's memory, at most 2 GiB). Works without the GIL. Returns the
/// dict of ``househelper plan --json``: ``file``, ``run``, ``slices``,
/// ``phases_added``, ``phases_present``, ``phases_planned``, ``phases``, ``rows``.
/// ``distributed.plan_slices`` plans them in Ray tasks.
#[pyfunction]
#[pyo3(signature = (path, *, humans=None, balls=None, slices=None, run=None, max_memory=None))]
#[allow(clippy::needless_pass_by_value)] // pyo3 extracts the path
pub fn plan_slices<'py>(
    py: Python<'py>,
    path: PathBuf,
    humans: Option<&Bound<'py, PyAny>>,
    balls: Option<&Bound<'py, PyAny>>,
    slices: Option<Vec<(u32, u32)>>,
    run: Option<i64>,
    max_memory: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let limit =
        max_memory.map(crate::args::max_memory_arg).transpose()?.unwrap_or_else(househelper_core::default_max_memory);
    let chosen = match slices {
        Some(pairs) => {
            if humans.is_some_and(|h| !h.is_none()) || balls.is_some_and(|b| !b.is_none()) {
                return Err(pyo3::exceptions::PyValueError::new_err("give slices= or humans= and balls=, not both"));
            }
            check_pairs(py, &path, &pairs)?;
            pairs
        }
        None => slices_of(py, path.clone(), humans, balls)?,
    };
    let done = py
        .detach(|| househelper_store::plan_slices(&path, run, &chosen, limit))
        .map_err(|e| errors::store(&e, false))?;
    summary(py, &path, chosen.len(), &done)
}

/// Refuses index pairs that are not slices of the policy's house.
fn check_pairs(py: Python<'_>, path: &std::path::Path, pairs: &[(u32, u32)]) -> PyResult<()> {
    let file = py.detach(|| PolicyFile::open(path)).map_err(|e| errors::store(&e, true))?;
    let house = file.house();
    let humans = house.grid().free_cells().len() as u32;
    for (i, &(h, b)) in pairs.iter().enumerate() {
        if h >= humans || !house.situations().slice_balls(h).any(|ball| ball == b) {
            return Err(errors::situation(&househelper_core::Error::SliceChoice(format!(
                "slices[{i}]: ({h}, {b}) is not a (human, ball) slice of the house ({humans} humans, {} balls)",
                house.grid().held()
            ))));
        }
    }
    Ok(())
}

/// Adds to the policy planned on demand at ``path`` the slices of run ``run`` (the
/// default run with ``None``) that the files ``sources`` hold and it does not: copies
/// of it in which other processes planned slices, each human's phases committed in one
/// transaction. The file then holds the rows ``plan_slices`` of the same slices gives.
/// A source that is not a copy of the same policy is refused (``ValueError`` naming
/// it), and nothing is written. Returns the dict of ``plan_slices`` (its ``slices`` and
/// ``phases_planned`` 0, its ``phases_present`` the sources' phases the file held
/// already).
#[pyfunction]
#[pyo3(signature = (path, sources, *, run=None))]
#[allow(clippy::needless_pass_by_value)] // pyo3 extracts the path
pub fn add_slices<'py>(
    py: Python<'py>,
    path: PathBuf,
    sources: &Bound<'py, PyList>,
    run: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let sources: Vec<PathBuf> = sources.extract()?;
    let done = py.detach(|| househelper_store::add_slices(&path, run, &sources)).map_err(|e| match e {
        househelper_store::Error::Merge(m) => {
            pyo3::exceptions::PyValueError::new_err(format!("cannot add slices: {m}"))
        }
        e => errors::store(&e, false),
    })?;
    summary(py, &path, 0, &done)
}
