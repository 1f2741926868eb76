//! `househelper.Planner`: the core's online planner, a decision searched for the
//! situation it is asked about.

use househelper_core::{Controller, EVAL_SEED, EvalQuery, House, Planner, PlannerOptions, StartDistribution};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

use crate::convert::{BallArg, Headings, Lookup};
use crate::errors;
use crate::policy::action_member;
use crate::results::evaluation_dict;

/// The online planner: the robot's move searched for the situation it is asked
/// about, over the house's own law (exact outcomes where the obstacles branch little,
/// else seeded draws), within a budget of expansions: depth-bounded expectimax,
/// deepened step by step, its leaves valued by the obstacle-free shortest success.
/// Needs no table, so it plans in houses too large for one. A decision is a function
/// of the situation, ``steps_left`` and the settings (unless ``ms`` is given).
///
/// ``Planner(house=None, *, budget=None, depth=None, ms=None, samples=None,
/// discount=None, quiescence=None)``: ``house`` a ``House`` or a layout path (the default house when
/// absent); ``budget`` the expansions a decision (4000), ``depth`` the deepest search
/// (6), ``ms`` a wall-clock limit a decision stops at as well (none), ``samples`` the
/// draws an expansion (the exact law where the obstacles have at most 625 joint moves
/// a step, else 8), ``discount`` a leaf's worth per step (0.98), ``quiescence`` the
/// steps searched past the depth from a leaf a body could reach (1): as ``eval --policy
/// planner``'s ``--planner-*`` flags. Settings out of range are a ``ValueError`` naming
/// the setting; so is a house of the goal walk, whose destinations a policy never sees.
#[pyclass(name = "Planner", module = "househelper._native", frozen)]
pub struct PyPlanner {
    house: Arc<House>,
    planner: Planner,
}

#[pymethods]
impl PyPlanner {
    /// A planner for `house` (a `House` or a layout path; the default house when
    /// absent) with the core's defaults for every setting not given.
    #[new]
    #[pyo3(signature = (house=None, *, budget=None, depth=None, ms=None, samples=None, discount=None, quiescence=None))]
    fn new(
        house: Option<&Bound<'_, PyAny>>,
        budget: Option<u64>,
        depth: Option<u32>,
        ms: Option<f64>,
        samples: Option<u32>,
        discount: Option<f64>,
        quiescence: Option<u32>,
    ) -> PyResult<Self> {
        let house = crate::house::house_or_default(house, "house")?;
        let settings = PlannerOptions { budget, depth, ms, samples, discount, quiescence }
            .settings()
            .map_err(|e| errors::config(&e))?;
        let planner = Planner::new(&house, settings).map_err(|e| errors::config(&e))?;
        Ok(PyPlanner { house, planner })
    }

    /// The house it plans in.
    #[getter]
    fn house(&self) -> crate::house::PyHouse {
        crate::house::PyHouse::of(Arc::clone(&self.house))
    }

    /// Its settings: ``budget``, ``depth``, ``ms`` (or ``None``), ``samples`` (``None``:
    /// the exact law), ``discount`` and ``quiescence``.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.planner.settings();
        let d = PyDict::new(py);
        d.set_item("budget", s.budget)?;
        d.set_item("depth", s.max_depth)?;
        d.set_item("ms", s.deadline.map(|t| t.as_secs_f64() * 1000.0))?;
        d.set_item(
            "samples",
            match self.planner.outcomes() {
                househelper_core::Outcomes::Exact => None,
                househelper_core::Outcomes::Sampled(n) => Some(n),
            },
        )?;
        d.set_item("discount", s.discount)?;
        d.set_item("quiescence", s.quiescence)?;
        Ok(d)
    }

    /// The planner's move (an ``Action``) in a situation given as ``Policy.best_action``
    /// takes it, with ``steps_left`` steps to go (at least 1: a ``ValueError`` else). A
    /// bad position is a ``SituationError`` naming it. Works without the GIL while it
    /// searches.
    #[pyo3(signature = (robot, obstacle=None, human=None, ball=BallArg::Missing, holding=None, *, obstacles=None, headings=None, steps_left=100))]
    #[allow(clippy::too_many_arguments)]
    fn best_action<'py>(
        &self,
        py: Python<'py>,
        robot: &Bound<'py, PyAny>,
        obstacle: Option<&Bound<'py, PyAny>>,
        human: Option<&Bound<'py, PyAny>>,
        ball: BallArg<'py>,
        holding: Option<&Bound<'py, PyAny>>,
        obstacles: Option<&Bound<'py, PyAny>>,
        headings: Option<&Bound<'py, PyAny>>,
        steps_left: u32,
    ) -> PyResult<Bound<'py, PyAny>> {
        let headings = Headings::Given(headings);
        let p = Lookup { robot, obstacle, human, ball, holding, obstacles, headings }.parts(&self.house)?;
        if steps_left == 0 {
            return Err(PyValueError::new_err("steps_left `0`: a decision needs at least 1 step to go"));
        }
        let action = py.detach(|| self.planner.best_action(&self.house, p, steps_left));
        action_member(py, action)
    }

    /// ``episodes`` sampled episodes of at most ``max_steps`` steps played by the
    /// planner, from ``start`` (``"uniform"`` or ``"layout"``), as ``househelper eval
    /// --policy planner`` plays them (the same ``seed``, the same episodes): a dict of
    /// ``episodes``, ``success``, ``collision``, ``empty_handed``, ``timeout`` and
    /// ``mean_steps``. Works without the GIL.
    #[pyo3(signature = (episodes=1000, max_steps=100, seed=None, start="uniform"))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        episodes: u64,
        max_steps: u32,
        seed: Option<u64>,
        start: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        use househelper_core::Named as _;
        househelper_core::limits::EVAL_EPISODES.check(episodes).map_err(|e| errors::config(&e))?;
        househelper_core::limits::STEPS.check(u64::from(max_steps)).map_err(|e| errors::config(&e))?;
        let start = StartDistribution::from_name(start).ok_or_else(|| {
            PyValueError::new_err(format!("unknown start `{start}`: the starts are {}", StartDistribution::choices()))
        })?;
        if start == StartDistribution::Layout && self.house.start().is_none() {
            return Err(PyValueError::new_err("start `layout` needs a layout with a [start] table"));
        }
        let controller = Controller::Planner(self.planner.clone());
        let query = EvalQuery { episodes, seed: seed.unwrap_or(EVAL_SEED), start, max_steps, humans: None };
        let e = py.detach(|| query.run(&self.house, &controller));
        evaluation_dict(py, &e)
    }

    fn __repr__(&self) -> String {
        let s = self.planner.settings();
        format!("Planner(budget={}, depth={}, outcomes={:?})", s.budget, s.max_depth, self.planner.outcomes())
    }
}
