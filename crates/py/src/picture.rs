//! Pictures from Python: `househelper.render(...)` and `HouseEnv`'s `rgb_array` and
//! `ansi` frames, drawn by the same renderer as the command line (`househelper-render`).

use std::path::PathBuf;

use househelper_core::{House, Situation};
use househelper_render::{Image, Paths, Scene, render_rgb, situation_text, write_scene};
use numpy::{PyArray1, PyArray3, PyArrayMethods as _};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::convert::{self, BallArg};

/// A situation as an RGB array of shape ``(height, width, 3)``, ``cell_px`` pixels a
/// cell: the same picture as ``househelper render``.
pub fn rgb<'py>(py: Python<'py>, house: &House, s: &Situation, cell_px: u32) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let Image { width, height, rgb } =
        py.detach(|| render_rgb(house, s, &Paths::default(), cell_px)).map_err(|e| error(&e))?;
    PyArray1::from_vec(py, rgb).reshape([height as usize, width as usize, 3])
}

/// A situation as a text grid (column and row numbers, furniture initials, `R O H b`),
/// with ANSI colours when `ansi`: the same text as ``househelper replay`` prints.
pub fn text(house: &House, s: &Situation, ansi: bool) -> String {
    situation_text(house, s, ansi)
}

/// A renderer error as a Python exception: `OSError` for a file that cannot be
/// written, `ValueError` otherwise; the message carries the cause.
pub(crate) fn error(e: &househelper_render::Error) -> PyErr {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        message = format!("{message}: {s}");
        source = s.source();
    }
    match e {
        househelper_render::Error::Io { .. } => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// The house as a picture (the paper's Figure 1): furniture coloured and labelled, the
/// robot, the obstacle, the human and the ball. ``house`` is a ``House`` or a layout
/// file's path (the default house when ``None``). Positions are ``(x, y)`` cells as in
/// ``Policy.best_action`` (``ball=None`` or ``(-1, -1)`` when held, and ``ball`` must
/// be given with the others); without any position, the layout's start. Returns an RGB
/// ``uint8`` array of shape ``(height, width, 3)``; with ``out``, writes a ``.png`` or
/// ``.svg`` file instead and returns ``None``.
///
/// Raises ``SituationError`` naming the object and the cell for positions outside the
/// house, on furniture or shared; ``ValueError`` for a ``cell_px`` outside 8 to 200 (as
/// the command line), an ``out`` name not ending in ``.png`` or ``.svg``, or no
/// positions on a layout without a start; ``TypeError`` when only some of the four
/// positions are given; ``OSError`` when ``out`` cannot be written.
#[pyfunction]
#[pyo3(signature = (house=None, *, robot=None, obstacle=None, human=None, ball=BallArg::Missing, holding=None, cell_px=40, out=None, obstacles=None))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    house: Option<&Bound<'py, PyAny>>,
    robot: Option<&Bound<'py, PyAny>>,
    obstacle: Option<&Bound<'py, PyAny>>,
    human: Option<&Bound<'py, PyAny>>,
    ball: BallArg<'py>,
    holding: Option<&Bound<'py, PyAny>>,
    cell_px: u32,
    out: Option<PathBuf>,
    obstacles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyArray3<u8>>>> {
    let house = crate::house::house_or_default(house, "house")?;
    let house = &*house;
    let given_obstacles = obstacle.is_some() || obstacles.is_some();
    let situation = match (robot, given_obstacles, human, ball) {
        (None, false, None, BallArg::Missing) if holding.is_none_or(PyAnyMethods::is_none) => {
            house.start().ok_or_else(|| {
                PyValueError::new_err("the layout has no [start]: give robot, obstacle, human and ball positions")
            })?
        }
        (Some(r), true, Some(h), BallArg::Given(b)) => {
            let (robot, human, ball, headings) = (r, Some(h), BallArg::Given(b), convert::Headings::None);
            house
                .situations()
                .situation(convert::Lookup { robot, obstacle, human, ball, holding, obstacles, headings }.parts(house)?)
        }
        (Some(_), true, Some(_), BallArg::Missing) => {
            return Err(PyTypeError::new_err("give ball= too: its cell, or None when the robot holds it"));
        }
        _ => {
            return Err(PyTypeError::new_err(
                "give all of robot, obstacle and human, and ball, or none for the layout's start",
            ));
        }
    };
    let Some(path) = out else { return rgb(py, house, &situation, cell_px).map(Some) };
    let scene = Scene { situation, paths: Paths::default(), caption: None };
    py.detach(|| write_scene(&path, house, &scene, cell_px)).map_err(|e| error(&e))?;
    Ok(None)
}
