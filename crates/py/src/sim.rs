//! `Simulator`: the Rust house task stepped from Python (SPEC §3), the engine of
//! `househelper.HouseEnv`, and `Transitions`, the exact model of one (state, action).

use std::sync::Arc;

use househelper_core::{
    Action, Cell, Error, House, Named, Outcome, Parts, PolicyView, Rewards, RunRng, Settings, StartDistribution, State,
    Step, Transitions,
};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng as _;

use crate::convert;
use crate::errors;
use crate::house::PyHouse;

/// Episodes of the house task: a start drawn from the start distribution, then steps
/// of SPEC §3 with the obstacle's moves drawn from a ``Pcg64Mcg`` generator, truncated
/// after ``max_steps`` steps (never when ``None``). ``HouseEnv`` wraps it; use that
/// unless you need speed.
#[pyclass(module = "househelper._native")]
pub struct Simulator {
    house: Arc<House>,
    /// The observation of a state: the dense state of what a policy sees of it (the
    /// identity but on a goal house, whose destinations it drops: SPEC §10).
    view: PolicyView,
    /// What `reset` and `step` return: the dense state, or the situation's row.
    observation: Observation,
    rng: RunRng,
    start: StartDistribution,
    rewards: Rewards,
    max_steps: Option<u64>,
    /// The current situation; after a terminal step, the situation it ended in.
    parts: Parts,
    /// After a terminal step, the next episode's start, drawn then (the draw `reset`
    /// would make next): what the policy acts in next. `None` otherwise.
    next: Option<Parts>,
    steps: u64,
    /// How the last step ended (`None` after a reset or a step that did not end).
    outcome: Option<Outcome>,
    /// Whether an episode is under way (reset and not ended).
    running: bool,
}

/// What a simulator's `reset` and `step` return of the situation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Observation {
    /// Its dense state index (a house with one: SPEC §2).
    State,
    /// Its row of numbers, as ``info()["situation"]`` (any house).
    Situation,
}

impl Observation {
    /// Its name, as the ``observation`` argument gives it.
    fn name(self) -> &'static str {
        match self {
            Observation::State => "state",
            Observation::Situation => "situation",
        }
    }
}

/// The code of an outcome in ``info["outcome"]``, the index of its name in
/// ``househelper.env.OUTCOMES = (None, "success", "collision", "empty_handed")``.
fn outcome_code(outcome: Option<Outcome>) -> u8 {
    match outcome {
        None => 0,
        Some(Outcome::Success) => 1,
        Some(Outcome::Collision) => 2,
        Some(Outcome::EmptyHanded) => 3,
    }
}

#[pymethods]
impl Simulator {
    /// A simulator of ``house`` (a ``House`` or a layout file's path) with episodes
    /// starting ``"uniform"`` (over all valid starts) or at the ``"layout"``'s start,
    /// truncated after ``max_steps`` steps (SPEC §3.7; ``None``: never), with rewards of
    /// SPEC §4 unless given (``success``, ``collision``, ``empty_handed``, ``step``).
    /// ``observation`` is what ``reset`` and ``step`` return of a situation: ``"state"``,
    /// its dense state index (refused for a house past 2**32 - 1 states, which has
    /// none), or ``"situation"``, its row of numbers as ``info()["situation"]`` gives
    /// it (any house); ``None``: ``"state"`` where the house has a dense index, else
    /// ``"situation"``.
    #[new]
    #[pyo3(signature = (house, *, max_steps=Some(i64::from(Settings::DEFAULT.max_steps)), start="uniform", success=Rewards::SPEC.success, collision=Rewards::SPEC.collision, empty_handed=Rewards::SPEC.empty_handed, step=Rewards::SPEC.step, seed=0, observation=None))]
    #[pyo3(
        text_signature = "(house, *, max_steps=100, start='uniform', success=1.0, collision=-1.0, empty_handed=-1.0, step=0.0, seed=0, observation=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        house: &Bound<'_, PyAny>,
        max_steps: Option<i64>,
        start: &str,
        success: f32,
        collision: f32,
        empty_handed: f32,
        step: f32,
        seed: u64,
        observation: Option<&str>,
    ) -> PyResult<Self> {
        let house = crate::house::house_arg(house, "house")?;
        let observation = match observation {
            None if house.states().is_dense() => Observation::State,
            None | Some("situation") => Observation::Situation,
            Some("state") => {
                house
                    .states()
                    .check_dense(
                        "observation=\"state\" (dense state indices; observation=\"situation\" observes any house)",
                    )
                    .map_err(|e| errors::config(&e))?;
                Observation::State
            }
            Some(other) => {
                return Err(PyValueError::new_err(format!(
                    "observation `{other}` must be \"state\" (the dense state index), \"situation\" (the situation's row of numbers) or None (the state where the house has a dense index)"
                )));
            }
        };
        let start = StartDistribution::parse(start).map_err(|e| errors::config(&e))?;
        if start == StartDistribution::Layout && house.start().is_none() {
            return Err(PyValueError::new_err("start `layout` needs a layout with a [start] table"));
        }
        let max_steps = match max_steps {
            None => None,
            Some(n) if n >= 1 => Some(n as u64),
            Some(n) => {
                return Err(PyValueError::new_err(format!(
                    "max_steps `{n}` must be at least 1, or None for no step limit"
                )));
            }
        };
        let rewards = Rewards { success, collision, empty_handed, step };
        for (name, v) in
            [("success", success), ("collision", collision), ("empty_handed", empty_handed), ("step", step)]
        {
            if !v.is_finite() {
                return Err(PyValueError::new_err(format!("{name} reward `{v}` must be a finite number")));
            }
        }
        let parts = house.start_parts().unwrap_or_else(|| house.starts().uniform_start_from(0));
        Ok(Self {
            view: house.policy_view(),
            observation,
            house,
            rng: RunRng::seed_from_u64(seed),
            start,
            rewards,
            max_steps,
            parts,
            next: None,
            steps: 0,
            outcome: None,
            running: false,
        })
    }

    /// Seeds the generator (``Pcg64Mcg`` from a 64-bit seed): the same seed gives the
    /// same episodes for the same actions.
    fn seed(&mut self, seed: u64) {
        self.rng = RunRng::seed_from_u64(seed);
        // A start drawn before the seed is not the seed's.
        self.next = None;
    }

    /// Starts an episode and returns its observation (see ``observation``). After a
    /// terminal step the start is the one drawn then (``info()["situation"]`` showed it),
    /// unless ``seed`` came between: the generator's draws are the same either way.
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.parts = match self.next.take() {
            Some(p) => p,
            None => self.start.sample(&self.house, &mut self.rng),
        };
        self.steps = 0;
        self.outcome = None;
        self.running = true;
        self.observe(py, self.parts)
    }

    /// One step with action id ``action`` (0 up, 1 down, 2 left, 3 right). Returns
    /// ``(observation, reward, terminated, truncated, outcome)`` (the observation as
    /// ``reset``'s): ``outcome`` is ``"success"``,
    /// ``"collision"`` or ``"empty_handed"`` on a terminal step, else ``None``. A terminal
    /// step's state is the situation it ended in (``House::step_to``): the robot on the
    /// human's cell (success, holding the ball; empty-handed, the ball where it lies),
    /// the robot on the obstacle's cell (it walked into it) or the obstacle on the
    /// robot's (it moved onto the robot). No step starts from such a state. A terminal
    /// step also draws the next episode's start (see ``info``). ``truncated`` is true on
    /// step ``max_steps`` of an episode that did not end.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: i64,
    ) -> PyResult<(Bound<'py, PyAny>, f32, bool, bool, Option<&'static str>)> {
        let a = u8::try_from(action).ok().and_then(Action::from_id).ok_or_else(|| {
            PyValueError::new_err(format!("action `{action}` must be 0 (up), 1 (down), 2 (left) or 3 (right)"))
        })?;
        if !self.running {
            return Err(PyRuntimeError::new_err("the episode is over (or not started): call reset() first"));
        }
        self.steps += 1;
        let (step, end) = self.house.step_to(self.parts, a, &mut self.rng);
        self.parts = end;
        match step {
            Step::End(outcome) => {
                self.outcome = Some(outcome);
                self.running = false;
                // The next episode's start, drawn now as reset() would draw it next.
                self.next = Some(self.start.sample(&self.house, &mut self.rng));
                Ok((self.observe(py, end)?, self.rewards.of(outcome), true, false, Some(outcome.name())))
            }
            Step::Continue(_) => {
                self.outcome = None;
                let truncated = self.max_steps.is_some_and(|n| self.steps >= n);
                self.running = !truncated;
                Ok((self.observe(py, end)?, self.rewards.step, false, truncated, None))
            }
        }
    }

    /// ``HouseEnv``'s ``info``, three keys of numbers so that a vector env batches them
    /// into plain arrays cheaply (its cost is per key): ``situation``, the situation the
    /// policy acts in next as an ``int64`` array of ``6 + 2K`` numbers ``robot x, y``,
    /// each obstacle's ``x, y`` in reading order, ``human x, y, ball x, y`` with ball
    /// ``-1, -1`` when held (a row of ``Policy.best_actions``; 8 numbers for one
    /// obstacle): the current situation, except after a terminal step, when it is the
    /// next episode's start (drawn then; ``reset()`` begins from it unless ``seed`` comes
    /// first); ``steps`` (int); ``outcome``, the code of how the last step ended: 0 not
    /// terminal (or a reset), 1 success, 2 collision, 3 empty-handed (the index in
    /// ``househelper.env.OUTCOMES``).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let row = self.row(self.next.unwrap_or(self.parts));
        let d = PyDict::new(py);
        d.set_item(intern!(py, "situation"), PyArray1::from_vec(py, row))?;
        d.set_item(intern!(py, "steps"), self.steps)?;
        d.set_item(intern!(py, "outcome"), outcome_code(self.outcome))?;
        Ok(d)
    }

    /// What ``reset`` and ``step`` return of a situation: ``"state"`` (its dense state
    /// index) or ``"situation"`` (its row of numbers, as ``info()["situation"]``).
    #[getter]
    fn observation(&self) -> &'static str {
        self.observation.name()
    }

    /// The house it simulates.
    #[getter]
    fn house(&self) -> PyHouse {
        PyHouse::of(Arc::clone(&self.house))
    }

    /// The dense state of the current situation (``House.encode`` of it: on a goal
    /// house, without the destinations); ``ValueError`` for a house without a dense
    /// index.
    #[getter]
    fn state(&self) -> PyResult<State> {
        self.house.states().check_dense("a dense state").map_err(|e| errors::config(&e))?;
        Ok(self.view.state(self.parts))
    }

    /// Steps taken in the current episode.
    #[getter]
    fn steps(&self) -> u64 {
        self.steps
    }

    /// The current situation as a dict (``robot``, ``obstacle``, ``human``, ``ball``,
    /// ``holding``, and ``obstacles`` with several), the keywords of
    /// ``Policy.best_action``; after a terminal step, the situation it ended in.
    fn situation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::situation_dict(py, &self.house.situations().situation(self.parts), self.house.walk().has_headings())
    }

    /// The current situation as a text plan (``House.plan``).
    fn plan(&self) -> String {
        self.house.plan(Some(&self.house.situations().situation(self.parts)))
    }

    /// The current situation as an RGB ``uint8`` array of shape ``(height, width, 3)``,
    /// ``cell_px`` pixels a cell (the picture of ``househelper render``).
    #[pyo3(signature = (cell_px=40))]
    fn render_rgb<'py>(&self, py: Python<'py>, cell_px: u32) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        crate::picture::rgb(py, &self.house, &self.house.situations().situation(self.parts), cell_px)
    }

    /// The current situation as a text grid with column and row numbers, in ANSI
    /// colours when ``ansi`` (the text of ``househelper replay``).
    #[pyo3(signature = (ansi=true))]
    fn render_text(&self, ansi: bool) -> String {
        crate::picture::text(&self.house, &self.house.situations().situation(self.parts), ansi)
    }

    /// The exact outcomes of action id ``action`` from dense state ``state`` (SPEC §3).
    /// ``SituationError`` (a ``ValueError``) for a state no step starts from, such as a
    /// terminal step's; ``ValueError`` on a goal house, whose obstacles' moves depend
    /// on destinations no state holds (SPEC §10).
    fn transitions(&self, state: u64, action: i64) -> PyResult<PyTransitions> {
        transitions(&self.house, state, action)
    }
}

impl Simulator {
    /// The observation of `p`: its dense state, or its row.
    fn observe<'py>(&self, py: Python<'py>, p: Parts) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self.observation {
            Observation::State => self.view.state(p).into_pyobject(py)?.into_any(),
            Observation::Situation => PyArray1::from_vec(py, self.row(p)).into_any(),
        })
    }

    /// The row of numbers of `p`'s situation: ``robot x, y``, each obstacle's ``x, y``
    /// in reading order (with its heading's code after it, SPEC §10, where the walk
    /// has headings: -1 none, else the action id of its last move), ``human x, y, ball
    /// x, y`` (ball ``-1, -1`` when held).
    fn row(&self, p: Parts) -> Vec<i64> {
        let s = self.house.situations().situation(p);
        let xy = |c: Cell| [i64::from(c.x), i64::from(c.y)];
        let headings = self.house.walk().has_headings();
        let mut row: Vec<i64> = Vec::with_capacity(6 + 3 * s.obstacles.len());
        row.extend(xy(s.robot));
        for (&o, h) in s.obstacles.cells().iter().zip(s.obstacles.headings()) {
            row.extend(xy(o));
            if headings {
                row.push(h.map_or(-1, |a| i64::from(a.id())));
            }
        }
        row.extend(xy(s.human));
        row.extend(s.ball.map_or([-1, -1], xy));
        row
    }
}

/// The exact outcomes of `action` from `state`, checked: `state` must be in range and
/// a situation a step starts from ([`Situations::check_live`]). The others are where a
/// terminal step ends (robot on the obstacle's or the human's cell) or no episode
/// reaches; the model of a step from them would be meaningless.
pub fn transitions(house: &House, state: u64, action: i64) -> PyResult<PyTransitions> {
    if !house.policy_view().is_identity() {
        return Err(PyValueError::new_err(format!(
            "no exact transitions of a state of this house: its obstacles walk `{}` (SPEC §10) to destinations that \
             no state holds, and their moves depend on them",
            house.walk().name()
        )));
    }
    let a = u8::try_from(action).ok().and_then(Action::from_id).ok_or_else(|| {
        PyValueError::new_err(format!("action `{action}` must be 0 (up), 1 (down), 2 (left) or 3 (right)"))
    })?;
    let s = house.situations().decode(state).map_err(|e| errors::situation(&e))?;
    if let Err(e) = house.situations().check_live(&s) {
        let why = match e {
            Error::Overlap { first: "robot", second: "obstacle", .. } => "a collision's end",
            Error::Overlap { first: "robot", second: "human", .. } => "the end of meeting the human",
            _ => "a situation no episode reaches",
        };
        return Err(errors::SituationError::new_err(format!(
            "state `{state}` is not a state a step starts from ({why}): {e}"
        )));
    }
    let t = house.transitions(state as State, a);
    Ok(PyTransitions { success: t.success, collision: t.collision, empty_handed: t.empty_handed, t })
}

/// The exact outcomes of one action from one state: the probabilities of each terminal
/// outcome and of each next state. They sum to 1.
#[pyclass(name = "Transitions", module = "househelper", frozen)]
pub struct PyTransitions {
    /// Probability of success (reaching the human with the ball).
    #[pyo3(get)]
    success: f64,
    /// Probability of a collision (by the robot's move or the obstacle's).
    #[pyo3(get)]
    collision: f64,
    /// Probability of reaching the human without the ball.
    #[pyo3(get)]
    empty_handed: f64,
    t: Transitions,
}

#[pymethods]
impl PyTransitions {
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
