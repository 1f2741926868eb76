//! `Simulator`: the Rust house task stepped from Python (SPEC §3), the engine of
//! `househelper.HouseEnv`, and `Transitions`, the exact model of one (state, action).

use std::sync::Arc;

use househelper_core::{Action, House, Parts, Rewards, RunRng, StartDistribution, State, Step, Transitions};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng as _;

use crate::convert;
use crate::errors;
use crate::house::PyHouse;

/// Episodes of the house task: a start drawn from the start distribution, then steps
/// of SPEC §3 with the obstacle's moves drawn from a ``Pcg64Mcg`` generator, truncated
/// after ``max_steps`` steps. ``HouseEnv`` wraps it; use that unless you need speed.
#[pyclass(module = "househelper._native")]
pub struct Simulator {
    house: Arc<House>,
    rng: RunRng,
    start: StartDistribution,
    rewards: Rewards,
    max_steps: u32,
    parts: Parts,
    steps: u32,
    /// Whether an episode is under way (reset and not ended).
    running: bool,
}

#[pymethods]
impl Simulator {
    /// A simulator of ``house`` with episodes starting ``"uniform"`` (over all valid
    /// starts) or at the ``"layout"``'s start, truncated after ``max_steps`` steps, with
    /// rewards of SPEC §4 unless given (``success``, ``collision``, ``empty_handed``,
    /// ``step``).
    #[new]
    #[pyo3(signature = (house, *, max_steps=100, start="uniform", success=1.0, collision=-1.0, empty_handed=-1.0, step=0.0, seed=0))]
    #[pyo3(
        text_signature = "(house, *, max_steps=100, start='uniform', success=1.0, collision=-1.0, empty_handed=-1.0, step=0.0, seed=0)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        house: &PyHouse,
        max_steps: u32,
        start: &str,
        success: f32,
        collision: f32,
        empty_handed: f32,
        step: f32,
        seed: u64,
    ) -> PyResult<Self> {
        let start = StartDistribution::from_name(start)
            .ok_or_else(|| PyValueError::new_err(format!("start `{start}` must be `uniform` or `layout`")))?;
        if start == StartDistribution::Layout && house.house.start().is_none() {
            return Err(PyValueError::new_err("start `layout` needs a layout with a [start] table"));
        }
        if max_steps == 0 {
            return Err(PyValueError::new_err("max_steps must be at least 1"));
        }
        let rewards = Rewards { success, collision, empty_handed, step };
        for (name, v) in
            [("success", success), ("collision", collision), ("empty_handed", empty_handed), ("step", step)]
        {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("{name} reward `{v}` must be a finite number")));
            }
        }
        let house = Arc::clone(&house.house);
        let parts = house.start_parts().unwrap_or(Parts { robot: 0, obstacle: 1, human: 2, ball: 3 });
        Ok(Self { house, rng: RunRng::seed_from_u64(seed), start, rewards, max_steps, parts, steps: 0, running: false })
    }

    /// Seeds the generator (``Pcg64Mcg`` from a 64-bit seed): the same seed gives the
    /// same episodes for the same actions.
    fn seed(&mut self, seed: u64) {
        self.rng = RunRng::seed_from_u64(seed);
    }

    /// Starts an episode and returns its dense state.
    fn reset(&mut self) -> State {
        self.parts = self.start.sample(&self.house, &mut self.rng);
        self.steps = 0;
        self.running = true;
        self.house.index(self.parts)
    }

    /// One step with action id ``action`` (0 up, 1 down, 2 left, 3 right). Returns
    /// ``(state, reward, terminated, truncated, outcome)``: ``outcome`` is ``"success"``,
    /// ``"collision"`` or ``"empty_handed"`` on a terminal step, else ``None``. A terminal
    /// step leaves the state as it was before the step (the task has no state after its
    /// end); ``truncated`` is true on step ``max_steps`` of an episode that did not end.
    fn step(&mut self, action: i64) -> PyResult<(State, f32, bool, bool, Option<&'static str>)> {
        let a = u8::try_from(action).ok().and_then(Action::from_id).ok_or_else(|| {
            PyValueError::new_err(format!("action `{action}` must be 0 (up), 1 (down), 2 (left) or 3 (right)"))
        })?;
        if !self.running {
            return Err(PyRuntimeError::new_err("the episode is over (or not started): call reset() first"));
        }
        self.steps += 1;
        match self.house.step(self.parts, a, &mut self.rng) {
            Step::End(outcome) => {
                self.running = false;
                Ok((self.house.index(self.parts), self.rewards.of(outcome), true, false, Some(outcome.name())))
            }
            Step::Continue(next) => {
                self.parts = next;
                let truncated = self.steps >= self.max_steps;
                self.running = !truncated;
                Ok((self.house.index(next), self.rewards.step, false, truncated, None))
            }
        }
    }

    /// The dense state of the current situation.
    #[getter]
    fn state(&self) -> State {
        self.house.index(self.parts)
    }

    /// Steps taken in the current episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.steps
    }

    /// The current situation as a dict (``robot``, ``obstacle``, ``human``, ``ball``,
    /// ``holding``).
    fn situation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::situation_dict(py, &self.house.situation(self.parts))
    }

    /// The current situation as a text plan (``House.plan``).
    fn plan(&self) -> String {
        self.house.plan(Some(&self.house.situation(self.parts)))
    }

    /// The current situation as an RGB ``uint8`` array of shape ``(height, width, 3)``,
    /// ``cell_px`` pixels a cell (the picture of ``househelper render``).
    #[pyo3(signature = (cell_px=40))]
    fn render_rgb<'py>(&self, py: Python<'py>, cell_px: u32) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        crate::picture::rgb(py, &self.house, &self.house.situation(self.parts), cell_px)
    }

    /// The current situation as a text grid with column and row numbers, in ANSI
    /// colours when ``ansi`` (the text of ``househelper replay``).
    #[pyo3(signature = (ansi=true))]
    fn render_text(&self, ansi: bool) -> String {
        crate::picture::text(&self.house, &self.house.situation(self.parts), ansi)
    }

    /// The exact outcomes of action id ``action`` from dense state ``state`` (SPEC §3).
    fn transitions(&self, state: u64, action: i64) -> PyResult<PyTransitions> {
        transitions(&self.house, state, action)
    }
}

/// The exact outcomes of `action` from `state`, checked.
pub fn transitions(house: &House, state: u64, action: i64) -> PyResult<PyTransitions> {
    let a = u8::try_from(action).ok().and_then(Action::from_id).ok_or_else(|| {
        PyValueError::new_err(format!("action `{action}` must be 0 (up), 1 (down), 2 (left) or 3 (right)"))
    })?;
    house.decode(state).map_err(|e| errors::situation(&e))?;
    Ok(PyTransitions { t: house.transitions(state as State, a) })
}

/// The exact outcomes of one action from one state: the probabilities of each terminal
/// outcome and of each next state. They sum to 1.
#[pyclass(name = "Transitions", module = "househelper", frozen)]
pub struct PyTransitions {
    t: Transitions,
}

#[pymethods]
impl PyTransitions {
    /// Probability of success (reaching the human with the ball).
    #[getter]
    fn success(&self) -> f64 {
        self.t.success
    }

    /// Probability of a collision (by the robot's move or the obstacle's).
    #[getter]
    fn collision(&self) -> f64 {
        self.t.collision
    }

    /// Probability of reaching the human without the ball.
    #[getter]
    fn empty_handed(&self) -> f64 {
        self.t.empty_handed
    }

    /// The non-terminal next states with their probabilities, ``[(state, p), ...]``,
    /// all distinct.
    #[getter]
    fn next(&self) -> Vec<(State, f64)> {
        self.t.next().to_vec()
    }

    fn __repr__(&self) -> String {
        format!(
            "Transitions(success={}, collision={}, empty_handed={}, next={:?})",
            self.t.success,
            self.t.collision,
            self.t.empty_handed,
            self.t.next()
        )
    }
}
