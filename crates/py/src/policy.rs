//! `Policy`: a learned Q table in memory, read from a policy file or fresh from
//! training, and the greedy move for one situation or a numpy batch of them.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use househelper_core::{
    Action, Block, Cell, Evaluation, House, Humans, Obstacles, Parts, QTable, Situation, SlicePolicy, TrainConfig,
    policy_bytes,
};
use househelper_store::PolicyFile;
use numpy::{
    PyArray1, PyArrayDescrMethods as _, PyArrayMethods as _, PyReadonlyArray2, PyUntypedArray,
    PyUntypedArrayMethods as _,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple};
use rayon::prelude::*;

use crate::args::{humans_arg, max_memory_arg};
use crate::convert::{self, BallArg, Headings, Lookup};
use crate::errors;
use crate::house::PyHouse;
use crate::results::{config_dict, evaluation_dict, rates_dict};

/// What is known about the run a policy comes from, as a policy is made of it.
#[derive(Debug, Clone)]
pub struct About {
    pub run_id: u32,
    pub seed: u64,
    pub master_seed: u64,
    pub episodes: u64,
    pub steps: u64,
    pub config: TrainConfig,
    pub evaluation: Evaluation,
    pub blocks: Vec<Block>,
    pub path: Option<PathBuf>,
    pub run_ids: Vec<u32>,
}

/// A greedy policy: a Q table over the dense states of a house.
///
/// The greedy action is the one with the highest Q value, ties to the lowest action id
/// (``UP`` first): the rule of the command line's evaluation and of the policy file's
/// ``best_actions`` view. A situation training never visited has all values 0, so its
/// action is ``UP``.
#[pyclass(name = "Policy", module = "househelper", frozen)]
pub struct PyPolicy {
    /// The house whose index its table uses, where its lookups are read
    /// ([`House::policy_house`] of `made_for`: a goal house's without destinations).
    pub house: Arc<House>,
    /// The house it was made for (trained on).
    pub made_for: Arc<House>,
    pub q: Arc<QTable>,
    /// The id of its run in the policy file (its index among the runs of a training).
    #[pyo3(get)]
    pub run_id: u32,
    /// The ids of all runs in its policy file (of its training).
    #[pyo3(get)]
    pub run_ids: Vec<u32>,
    /// The policy file it was read from, or ``None`` when it comes from ``train``.
    #[pyo3(get)]
    pub path: Option<PathBuf>,
    /// The run's generator seed.
    #[pyo3(get)]
    pub seed: u64,
    /// The master seed of the training the run belongs to.
    #[pyo3(get)]
    pub master_seed: u64,
    /// Episodes the run learned from.
    #[pyo3(get)]
    pub episodes: u64,
    /// Steps the run learned from.
    #[pyo3(get)]
    pub steps: u64,
    /// Its training's settings, greedy evaluation and learning curves' blocks.
    pub config: TrainConfig,
    pub evaluation: Evaluation,
    pub blocks: Vec<Block>,
    /// The greedy action of every state, made on the first batch lookup.
    pub greedy: OnceLock<Vec<Action>>,
    /// The humans whose parts of the table it holds (`None`: all); a lookup of another
    /// human is a `SituationError`.
    pub humans: Option<Humans>,
    /// A policy too large for its memory limit answers from its file (`q` is then
    /// empty): one search of the primary key a lookup.
    pub file: Option<FileTable>,
    /// A policy planned on demand (`q` is then empty): its law and a cache of the
    /// slices planned, each planned by the first lookup that needs it.
    pub on_demand: Option<Arc<SlicePolicy>>,
}

/// The policy file a policy answers from, and what it knows of its run.
pub struct FileTable {
    file: Mutex<PolicyFile>,
    visited: u64,
    /// The bytes loading it would take, and the limit it was given.
    bytes: u64,
    limit: u64,
}

impl PyPolicy {
    /// The policy of `q`, a table over the index of the policy of `made_for` (the house
    /// it was trained on): its lookups read situations of that index, which hold cells
    /// and headings, never a destination (SPEC §10).
    pub fn new(made_for: Arc<House>, q: Arc<QTable>, about: About, humans: Option<Humans>) -> Self {
        let humans = humans.filter(|h| !h.is_all());
        let house = crate::house::policy_index(&made_for);
        let About { run_id, seed, master_seed, episodes, steps, config, evaluation, blocks, path, run_ids } = about;
        Self {
            house,
            made_for,
            q,
            run_id,
            run_ids,
            path,
            seed,
            master_seed,
            episodes,
            steps,
            config,
            evaluation,
            blocks,
            greedy: OnceLock::new(),
            humans,
            file: None,
            on_demand: None,
        }
    }

    /// The greedy action in situation `p` (ties to the lowest id), once its human is
    /// known to be loaded; a slice planned on demand is planned without the GIL.
    fn best_of(&self, py: Python<'_>, p: Parts) -> PyResult<Action> {
        if let Some(policy) = &self.on_demand {
            if policy.has(p.human, p.ball) {
                return Ok(policy.best_action(p));
            }
            return Ok(py.detach(|| policy.best_action(p)));
        }
        Ok(househelper_core::best_lowest(&self.row_of(py, p)?))
    }

    /// The Q values of situation `p`, once its human is known to be loaded; a policy
    /// planned on demand keeps each phase's greedy actions and values only, so the
    /// phase's Q rows are planned, without the GIL (the last phase's kept).
    fn row_of(&self, py: Python<'_>, p: Parts) -> PyResult<[f32; 4]> {
        if let Some(policy) = &self.on_demand {
            return Ok(py.detach(|| policy.q_values(p)));
        }
        let state = self.state_of(p)?;
        match &self.file {
            None => Ok(*self.q.row(state)),
            Some(t) => {
                let file = t.file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                let row = file.q_row(self.run_id, p).map_err(|e| errors::store(&e, true))?;
                Ok(row.unwrap_or([0.0; 4]))
            }
        }
    }

    /// A `ValueError` for a policy that answers from its file, whose table `what` needs.
    fn check_in_memory(&self, what: &str) -> PyResult<()> {
        if self.on_demand.is_some() {
            return Err(PyValueError::new_err(format!(
                "this policy is planned on demand, (human, ball) slice by slice: it has no whole Q table, so {what} \
                 is not available (best_action, q_values, best_actions and act plan the slices they need)"
            )));
        }
        match &self.file {
            Some(t) => Err(PyValueError::new_err(format!(
                "this policy answers from its file: its Q table takes {} bytes, more than the memory limit of {} \
                 given to Policy.load, so {what} is not available",
                t.bytes, t.limit
            ))),
            None => Ok(()),
        }
    }

    /// The greedy action of dense state `state` of `states` (ties to the lowest id).
    fn action_of(&self, state: i128) -> Result<Action, ActError> {
        // Dense indices are 32-bit: a house past them (a policy planned on demand) has
        // no observation beyond, whatever its number of states.
        let dense = (self.house.states().count() as i128).min(1 << 32);
        if !(0..dense).contains(&state) {
            return Err(ActError::Range(state.to_string()));
        }
        let p = self.house.states().parts_of(state as u32);
        if let Some(h) = &self.humans {
            h.check(&self.house, p.human).map_err(|e| ActError::Situation(e.to_string()))?;
        }
        if let Some(policy) = &self.on_demand {
            return Ok(if self.house.situations().is_live(p) { policy.best_action(p) } else { Action::Up });
        }
        match &self.file {
            None => Ok(match self.greedy.get() {
                Some(greedy) => greedy[state as usize],
                None => househelper_core::best_lowest(self.q.row(state as u32)),
            }),
            Some(t) => {
                let file = t.file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                let row = file.q_row(self.run_id, p).map_err(|e| ActError::File(e.to_string()))?;
                Ok(row.map_or(Action::Up, |r| househelper_core::best_lowest(&r)))
            }
        }
    }

    /// The state of situation `p`, once its human is known to be loaded.
    fn state_of(&self, p: Parts) -> PyResult<u32> {
        if let Some(h) = &self.humans {
            h.check(&self.house, p.human).map_err(|e| errors::situation(&e))?;
        }
        Ok(self.house.states().index(p))
    }
}

/// The members of `househelper.Action`, by id, fetched once.
static ACTIONS: PyOnceLock<Py<PyTuple>> = PyOnceLock::new();

/// The `househelper.Action` member of `a`.
pub fn action_member(py: Python<'_>, a: Action) -> PyResult<Bound<'_, PyAny>> {
    let members = ACTIONS.get_or_try_init(py, || -> PyResult<Py<PyTuple>> {
        Ok(py.import("househelper._action")?.getattr("ACTIONS")?.cast_into::<PyTuple>()?.unbind())
    })?;
    members.bind(py).get_item(a.id() as usize)
}

#[pymethods]
impl PyPolicy {
    /// Reads run ``run`` (the file's default run when ``None``) of a policy file into a
    /// dense in-memory table. The GIL is released while the file is read.
    ///
    /// With ``humans`` (human cells ``[(x, y), ...]``, or indices of ``House.free_cells``
    /// as ints or a string of ranges like ``"0-15,20"``), only those humans' parts of
    /// the table are read (the human never moves during an episode), through the file's
    /// index: memory and time for those parts only. A lookup of another human then
    /// raises ``SituationError`` naming it.
    ///
    /// A table (or those parts) larger than ``max_memory`` bytes (default: half of this
    /// machine's memory, at most 2 GiB) is not loaded: the policy then answers each lookup from the
    /// file itself, by one search of its primary key (``from_file`` is ``True``;
    /// ``q_table()`` and ``q_rows()`` are refused). A policy of some humans refuses
    /// ``q_table()`` too (the others' rows would read as zeros); ``q_rows()`` gives its
    /// rows with their states.
    ///
    /// A policy planned on demand (``househelper train --learner model --on-demand``,
    /// or a house whose whole table does not fit) reads its law (``on_demand`` is
    /// ``True``; on a heading-walk house the law by heading or per cell its training
    /// planned with); the first lookup in a (human, ball) slice reads it from the file, or
    /// plans it if the file lacks it, without the GIL, and later ones read the cache of
    /// at most ``max_memory`` bytes; ``humans`` is refused, and so are ``q_table()``,
    /// ``q_rows()`` and ``policy_map()``. Each slice it plans is committed into the file
    /// (as ``househelper plan`` does), so that the next ``load`` reads it instead of
    /// planning it again, unless ``read_only=True`` or the file or its folder is
    /// read-only (``keeps_slices`` says which).
    ///
    /// Raises ``FileNotFoundError`` for a missing file, ``PolicyFileError`` (a
    /// ``ValueError``) for a file that is not a househelper policy file, has another
    /// schema version or is damaged, and ``UnknownRunError`` (a ``PolicyFileError`` and a
    /// ``KeyError``) for a run the file does not have.
    #[staticmethod]
    #[pyo3(signature = (path, run=None, humans=None, max_memory=None, *, read_only=false))]
    fn load(
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        run: Option<i64>,
        humans: Option<&Bound<'_, PyAny>>,
        max_memory: Option<&Bound<'_, PyAny>>,
        read_only: bool,
    ) -> PyResult<Self> {
        let path: PathBuf = path.extract()?;
        let limit = max_memory.map(max_memory_arg).transpose()?.unwrap_or_else(househelper_core::default_max_memory);
        // The humans are read from the file's house, so the file is opened first.
        let file = py.detach(|| PolicyFile::open(&path)).map_err(|e| errors::store(&e, true))?;
        let humans = humans.map(|h| humans_arg(file.house(), h)).transpose()?;
        if let (Some(h), Some(_)) = (&humans, file.on_demand()) {
            return Err(PyValueError::new_err(format!(
                "`{}` is planned on demand, by (human, ball) slices: humans= loads the parts of a whole table; leave \
                 it out (humans {h} were given)",
                path.display()
            )));
        }
        let read = move || -> househelper_store::Result<PyPolicy> {
            let info = file.run(run)?.clone();
            let house = Arc::new(file.house().clone());
            let whole = policy_bytes(&house);
            let bytes = humans.as_ref().map_or(whole, |h| h.share_of(whole));
            let about = About {
                run_id: info.run_id,
                seed: info.seed,
                master_seed: info.master_seed,
                episodes: info.episodes,
                steps: info.steps,
                config: info.config,
                evaluation: info.evaluation,
                blocks: file.blocks(info.run_id)?,
                path: Some(path.clone()),
                run_ids: file.runs().iter().map(|r| r.run_id).collect(),
            };
            if file.on_demand().is_some() {
                // Kept in the file where it can be written, else planned in memory only.
                let keeping = (!read_only).then(|| file.slice_policy_keeping(info.run_id, limit).ok()).flatten();
                let slices = match keeping {
                    Some(p) => p,
                    None => file.slice_policy(info.run_id, limit)?,
                };
                let mut policy = PyPolicy::new(house, Arc::new(QTable::new(0)), about, None);
                policy.on_demand = Some(Arc::new(slices));
                return Ok(policy);
            }
            if bytes > limit {
                // Too large to load: answered from the file, a search a lookup.
                let visited = info.visited_states;
                let table = FileTable { file: Mutex::new(file), visited, bytes, limit };
                let mut policy = PyPolicy::new(house, Arc::new(QTable::new(0)), about, humans);
                policy.file = Some(table);
                return Ok(policy);
            }
            let q = match &humans {
                Some(h) => file.q_table_of(info.run_id, h)?,
                None => file.q_table(info.run_id)?,
            };
            Ok(PyPolicy::new(house, Arc::new(q), about, humans))
        };
        py.detach(read).map_err(|e| errors::store(&e, true))
    }

    /// The greedy action (an ``Action``) in a situation. Positions are ``(x, y)`` cells:
    /// tuples, lists or numpy integer arrays of shape ``(2,)`` (read from the array's
    /// memory, as fast as a tuple). ``ball`` must be given: its cell, or ``None`` (or
    /// ``(-1, -1)``, the batch's spelling) when the robot holds it; ``holding``, if given,
    /// must say the same. In a house of several obstacles give them as
    /// ``obstacles=[(x, y), ...]`` in any order; an ``obstacle=`` given beside them must
    /// be one of them, so that a situation dict (``House.decode``, ``HouseEnv.situation``,
    /// which hold both) can be passed as keywords: ``best_action(**situation)``.
    ///
    /// The arguments are checked in the order of the signature, each named as given:
    /// ``TypeError`` for a missing one, a position that is not a pair of integers
    /// (booleans, floats and strings are refused) or a ``holding`` that is not a
    /// boolean; ``SituationError`` (a ``ValueError``) naming the argument and the cell
    /// for a position outside the house or on furniture (the ball may lie on furniture
    /// with a free neighbour), a wrong number of obstacles, then two objects on one cell
    /// or a ``holding`` that contradicts ``ball``.
    ///
    /// On a house whose obstacles walk with headings (``house.walk == "heading"``, SPEC
    /// §10), ``headings=[...]`` gives each obstacle's, in the order the obstacles are
    /// given: ``None`` (it stayed, or the episode just began), ``"up"``, ``"down"``,
    /// ``"left"``, ``"right"`` (or an ``Action``); without them it is a
    /// ``SituationError``. On a random-walk house headings are checked and ignored: no
    /// policy there depends on them.
    #[pyo3(signature = (robot, obstacle=None, human=None, ball=BallArg::Missing, holding=None, *, obstacles=None, headings=None))]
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
    ) -> PyResult<Bound<'py, PyAny>> {
        let headings = Headings::Given(headings);
        let p = Lookup { robot, obstacle, human, ball, holding, obstacles, headings }.parts(&self.house)?;
        action_member(py, self.best_of(py, p)?)
    }

    /// The four Q values ``(up, down, left, right)`` of a situation, checked as in
    /// ``best_action`` (``headings=`` too). A policy planned on demand keeps each
    /// phase's greedy actions and values only: its situation's phase is planned for its
    /// Q values (the same bits as ever; the last phase's are kept for the next call).
    #[pyo3(signature = (robot, obstacle=None, human=None, ball=BallArg::Missing, holding=None, *, obstacles=None, headings=None))]
    #[allow(clippy::too_many_arguments)]
    fn q_values(
        &self,
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        obstacle: Option<&Bound<'_, PyAny>>,
        human: Option<&Bound<'_, PyAny>>,
        ball: BallArg<'_>,
        holding: Option<&Bound<'_, PyAny>>,
        obstacles: Option<&Bound<'_, PyAny>>,
        headings: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(f32, f32, f32, f32)> {
        let headings = Headings::Given(headings);
        let p = Lookup { robot, obstacle, human, ball, holding, obstacles, headings }.parts(&self.house)?;
        let [u, d, l, r] = self.row_of(py, p)?;
        Ok((u, d, l, r))
    }

    /// The greedy action ids of a batch: an integer array of shape ``(N, 8)``, one row
    /// per situation ``robot x, y, obstacle x, y, human x, y, ball x, y`` with ball
    /// ``-1, -1`` when held (``(N, 6 + 2K)`` with each obstacle's ``x, y``, in any order,
    /// in a house of ``K`` obstacles). On a house whose obstacles walk with headings
    /// (SPEC §10), each obstacle's ``x, y`` is followed by its heading's code, ``-1`` for
    /// none, else the action id of its last move (``(N, 6 + 3K)``, as the policy file's
    /// key). Returns an ``int64`` array of ``N`` action ids (empty for an
    /// empty batch, ``[]`` included). The GIL is released for the lookups.
    ///
    /// Raises ``TypeError`` for a non-integer array, ``ValueError`` for another shape, and
    /// ``SituationError`` naming the first bad row, its object and its cell (the objects
    /// checked in the order of the columns).
    fn best_actions<'py>(
        &self,
        py: Python<'py>,
        situations: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let columns = batch_columns(&self.house);
        let array = batch_array(py, situations, columns)?;
        let flat = array.as_slice()?;
        let mut out = vec![0i64; flat.len() / columns];
        let (house, q) = (&*self.house, &*self.q);
        py.detach(|| match &self.file {
            None if self.on_demand.is_some() => {
                let policy = self.on_demand.as_deref().expect("planned on demand");
                best_rows(house, |_, p| policy.best_action(p), self.humans.as_ref(), flat, &mut out)
            }
            None => {
                let greedy = self.greedy.get_or_init(|| q.best_actions());
                best_rows(house, |s, _| greedy[s as usize], self.humans.as_ref(), flat, &mut out)
            }
            Some(t) => {
                // One search of the file's key a row (a row the file cannot answer,
                // which its checks on opening make unlikely, counts as unvisited).
                let run = self.run_id;
                let greedy = |_, p| {
                    let file = t.file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    file.q_row(run, p).ok().flatten().map_or(Action::Up, |r| househelper_core::best_lowest(&r))
                };
                best_rows(house, greedy, self.humans.as_ref(), flat, &mut out)
            }
        })
        .map_err(|(row, e)| errors::SituationError::new_err(format!("situations row {row}: {e}")))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// The greedy action of an observation of ``HouseEnv`` (a dense state index, as
    /// ``House.encode`` gives it), or the action ids of a batch of them, so that a
    /// Gymnasium loop runs the policy in one line: ``env.step(policy.act(obs))``, or
    /// ``envs.step(policy.act(obs))`` for a vector env.
    ///
    /// An int (Python's or a numpy integer) gives an ``Action``; an integer array (or a
    /// list or a tuple) of any shape gives an ``int64`` array of action ids of that shape. Ties go to
    /// the lowest id, as in ``best_action``, whose answer it is for every state a step
    /// starts from. A terminal step's observation (the robot on an obstacle's or the
    /// human's cell) has no move to make: it gives the greedy action of its Q row, never
    /// learned (``UP``), which a vector env's autoreset ignores.
    ///
    /// Raises ``TypeError`` for anything but integers, ``ValueError`` naming the first
    /// observation outside ``range(house.state_count)`` or past the 32-bit dense index
    /// (``2**32 - 1``: a larger house is asked by situation, ``best_action``), and ``SituationError`` for a
    /// state whose human ``Policy.load(humans=...)`` did not load.
    fn act<'py>(&self, py: Python<'py>, observation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if let Some(state) = one_observation(observation)? {
            let action = self.action_of(state).map_err(|e| observation_error(e, None))?;
            return action_member(py, action);
        }
        let numpy = py.import("numpy")?;
        let array = numpy.call_method1("asarray", (observation,))?;
        let untyped = array.cast::<PyUntypedArray>()?;
        let kind = untyped.dtype().kind();
        if untyped.len() > 0 && kind != b'i' && kind != b'u' {
            return Err(PyTypeError::new_err(format!(
                "observations must be integers (states of HouseEnv), not dtype {}",
                untyped.dtype().str().map_or_else(|_| "?".to_owned(), |s| s.to_string())
            )));
        }
        let shape = untyped.shape().to_vec();
        // As int64: a negative observation is named as given.
        let flat = numpy.call_method1("ascontiguousarray", (&array, "int64"))?.call_method1("ravel", ())?;
        let flat = flat.cast_into::<PyArray1<i64>>()?;
        let view = flat.readonly();
        let obs = view.as_slice()?;
        let mut out = vec![0i64; obs.len()];
        let acted = py.detach(|| -> Result<(), (usize, ActError)> {
            for (i, (&o, slot)) in obs.iter().zip(out.iter_mut()).enumerate() {
                *slot = i64::from(self.action_of(i128::from(o)).map_err(|e| (i, e))?.id());
            }
            Ok(())
        });
        acted.map_err(|(i, e)| observation_error(e, Some(i)))?;
        Ok(PyArray1::from_vec(py, out).reshape(shape)?.into_any())
    }

    /// The policy map of one situation of the others: the greedy action and its Q
    /// value in every cell of the house, the robot standing there, the obstacles
    /// (``obstacle=`` or ``obstacles=``), the human and the ball (``None`` when held)
    /// where given and checked as in ``best_action``. Returns ``(actions, values)``,
    /// arrays of shape ``(height, width)`` indexed ``[y, x]``: ``actions`` (``int8``)
    /// holds the greedy action's id (ties to the lowest, as ``best_action``), ``-1``
    /// for a state training never visited and ``-2`` for a cell the robot cannot stand
    /// on (furniture, an obstacle, the human, the ball); ``values`` (``float32``) the
    /// greedy action's Q value, ``nan`` where ``actions`` is negative. With ``out``,
    /// also writes the map as ``househelper render POLICY --policy-map`` draws it:
    /// ``.png``, ``.svg`` or ``.txt`` (one arrow a cell), ``cell_px`` pixels a cell.
    ///
    /// Raises ``TypeError`` for a missing argument, ``SituationError`` naming the
    /// argument and the cell for a bad position, ``ValueError`` for a policy that
    /// answers from its file, a bad ``out`` name or ``cell_px``, ``OSError`` when
    /// ``out`` cannot be written.
    #[pyo3(signature = (obstacle=None, human=None, ball=BallArg::Missing, *, obstacles=None, out=None, cell_px=40))]
    #[allow(clippy::type_complexity, clippy::too_many_arguments)]
    fn policy_map<'py>(
        &self,
        py: Python<'py>,
        obstacle: Option<&Bound<'py, PyAny>>,
        human: Option<&Bound<'py, PyAny>>,
        ball: BallArg<'py>,
        obstacles: Option<&Bound<'py, PyAny>>,
        out: Option<PathBuf>,
        cell_px: u32,
    ) -> PyResult<(Bound<'py, numpy::PyArray2<i8>>, Bound<'py, numpy::PyArray2<f32>>)> {
        let house = &*self.house;
        let (human, ball) = convert::required_others(human, ball, obstacle, obstacles)?;
        let obstacles = convert::obstacles_of(house, obstacle, obstacles)?;
        let human = convert::free_cell(house, human, "human")?;
        let ball = convert::ball_cell(house, &ball)?;
        self.check_in_memory("policy_map()")?;
        if let (Some(h), Some(index)) = (&self.humans, house.grid().free_index(human)) {
            h.check(house, index).map_err(|e| errors::situation(&e))?;
        }
        let map = househelper_render::PolicyMap::new(house, &self.q, obstacles, human, ball).map_err(|e| match e {
            househelper_render::Error::House(e) => errors::situation(&e),
            e => crate::picture::error(&e),
        })?;
        if let Some(path) = out {
            let name = format!("run {}", self.run_id);
            // The house it was made for is drawn (a goal house's destinations marked).
            py.detach(|| househelper_render::write_policy_map(&path, &self.made_for, &map, &name, cell_px))
                .map_err(|e| crate::picture::error(&e))?;
        }
        let (actions, values): (Vec<i8>, Vec<f32>) = map
            .cells
            .iter()
            .map(|c| match *c {
                househelper_render::MapCell::Greedy { action, value } => (action as i8, value),
                househelper_render::MapCell::Unvisited => (-1, f32::NAN),
                _ => (-2, f32::NAN),
            })
            .unzip();
        let shape = [house.grid().height() as usize, house.grid().width() as usize];
        Ok((PyArray1::from_vec(py, actions).reshape(shape)?, PyArray1::from_vec(py, values).reshape(shape)?))
    }

    /// The whole Q table as a new ``float32`` array of shape ``(state_count, 4)``,
    /// indexed by dense state (see ``House.encode``).
    ///
    /// Refused (``ValueError``) for a policy that holds only some humans' parts
    /// (``Policy.load(humans=...)``): the others' rows would read as zeros, whose
    /// ``argmax`` is ``UP``, where a lookup raises; ``q_rows()`` gives the rows it holds
    /// with their states. Refused too for a policy that answers from its file.
    fn q_table<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f32>>> {
        self.check_in_memory("q_table()")?;
        if let Some(h) = &self.humans {
            return Err(PyValueError::new_err(format!(
                "this policy holds only the parts of humans {h} (loaded with humans=): q_table() would give rows of \
                 zeros for the others; q_rows() gives the rows it holds with their states"
            )));
        }
        let flat: Vec<f32> = self.q.rows().iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([self.q.len(), 4])
    }

    /// The rows of the Q table the policy holds, with their states: ``(states,
    /// values)``, an ``int64`` array of dense states in increasing order and a
    /// ``float32`` array of shape ``(len(states), 4)`` of their values. For a whole
    /// policy every state (``values`` is ``q_table()``); for one loaded with
    /// ``humans=``, the states of those humans (each human's states are one contiguous
    /// range). Refused (``ValueError``) for a policy that answers from its file.
    #[allow(clippy::type_complexity)]
    fn q_rows<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, numpy::PyArray2<f32>>)> {
        self.check_in_memory("q_rows()")?;
        let per_human = self.q.len() / self.house.grid().free_cells().len();
        let whole = std::iter::once(0..self.q.len());
        let ranges: Vec<std::ops::Range<usize>> = match &self.humans {
            None => whole.collect(),
            Some(h) => h.indices().map(|i| i as usize * per_human..(i as usize + 1) * per_human).collect(),
        };
        let states: Vec<i64> = ranges.iter().cloned().flatten().map(|s| s as i64).collect();
        let rows = self.q.rows();
        let flat: Vec<f32> = ranges.iter().flat_map(|r| rows[r.clone()].iter().flatten().copied()).collect();
        let n = states.len();
        Ok((PyArray1::from_vec(py, states), PyArray1::from_vec(py, flat).reshape([n, 4])?))
    }

    /// Whether the policy answers from its file (too large for the memory it was given)
    /// rather than from a table in memory.
    #[getter(from_file)]
    fn answers_from_file(&self) -> bool {
        self.file.is_some()
    }

    /// The house the policy was trained on.
    #[getter]
    fn house(&self) -> PyHouse {
        PyHouse::of(Arc::clone(&self.made_for))
    }

    /// States with at least one training step (the rows of the policy file).
    #[getter]
    fn visited_states(&self) -> usize {
        if let Some(policy) = &self.on_demand {
            return policy
                .cached()
                .iter()
                .map(|&((h, b), _)| self.house.situations().phase_live_states(h, b) as usize)
                .sum();
        }
        self.file.as_ref().map_or_else(|| self.q.visited(), |t| t.visited as usize)
    }

    /// Whether the policy is planned on demand: each (human, ball) slice planned by
    /// the first lookup that needs it (about a second for the largest houses), the
    /// later ones reading the cache, which holds at most ``max_memory`` bytes.
    #[getter]
    fn on_demand(&self) -> bool {
        self.on_demand.is_some()
    }

    /// Whether this policy planned on demand commits the slices it plans into its file
    /// (``Policy.load`` without ``read_only=True``, the file and its folder writable).
    #[getter]
    fn keeps_slices(&self) -> bool {
        self.on_demand.as_ref().is_some_and(|p| p.keeps())
    }

    /// For a policy planned on demand, what was wrong with the first phase its file
    /// held that could not be read (a value out of range, a lost row, ...): that phase
    /// was planned again, to the bits it should have held. ``None`` when none was.
    #[getter]
    fn damage(&self) -> Option<String> {
        self.on_demand.as_ref().and_then(|p| p.source_error())
    }

    /// Phases of (human, ball) slices this policy planned (a slice is its fetch phase
    /// and its human's held phase; those read from its file are not counted): 0 for a
    /// policy not planned on demand.
    #[getter]
    fn slices_planned(&self) -> u64 {
        self.on_demand.as_ref().map_or(0, |p| p.planned())
    }

    /// The training settings (rewards, exploration, ...) as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        config_dict(py, &self.config)
    }

    /// The greedy evaluation at the end of training: ``episodes`` and the fractions
    /// ``success``, ``collision``, ``empty_handed``, ``timeout``, plus ``mean_steps`` of
    /// the successful episodes.
    #[getter]
    fn evaluation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        evaluation_dict(py, &self.evaluation)
    }

    /// The run's learning curves, one entry per block of episodes.
    #[getter]
    fn curves(&self) -> Curves {
        Curves { blocks: self.blocks.clone() }
    }

    /// The exact outcome probabilities of this policy's greedy play (as ``househelper
    /// eval`` computes them) in episodes of at most ``max_steps`` steps (default: its
    /// training's), in ``house``: its own house by default, or another house of the same
    /// map (a ``House``, or a layout file's path, of the goal walk too) with another walk
    /// or ``stay`` (SPEC §10), as ``househelper eval --layout`` does. The chain is that house's (its
    /// headings and the goal walk's hidden destinations included); the policy sees what
    /// it was made to see (``sees``: ``"cells"``, or ``"headings"`` for a policy made on a
    /// heading-walk house, whose headings a random-walk house's chain then tracks).
    /// Returns a dict of ``success``, ``collision``, ``empty_handed`` and ``timeout``
    /// from uniform starts, ``layout_start`` (the same from the house's start, or
    /// ``None``), ``walk`` (the house's walk, as ``eval`` names it), ``sees`` and
    /// ``max_steps``. Works without the GIL. Another map is a ``ValueError`` naming the
    /// first difference; layers larger than ``max_memory`` bytes (default: half of this
    /// machine's memory, at most 2 GiB), a policy planned on demand or answered from its file, or one
    /// that holds some humans only: ``ValueError``.
    #[pyo3(signature = (house=None, max_steps=None, max_memory=None))]
    fn exact_evaluation<'py>(
        &self,
        py: Python<'py>,
        house: Option<&Bound<'py, PyAny>>,
        max_steps: Option<u32>,
        max_memory: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use househelper_core::{Controller, Sees, check_memory, exact_bytes, exact_evaluate_elsewhere};
        // A house of any walk: the goal walk's chain holds destinations, which the
        // policy never sees.
        let other = crate::house::house_opt(house, "house")?.unwrap_or_else(|| Arc::clone(&self.made_for));
        let limit = max_memory.map(max_memory_arg).transpose()?.unwrap_or_else(househelper_core::default_max_memory);
        let refused = |why: &str| Err(PyValueError::new_err(format!("no exact evaluation of this policy: {why}")));
        if self.on_demand.is_some() {
            return refused("it is planned on demand, and an exact evaluation would plan every slice");
        }
        if self.file.is_some() {
            return refused("it is answered from its file (larger than its max_memory), not held in memory");
        }
        if let Some(h) = &self.humans {
            return refused(&format!("it holds humans {h} only; load it whole"));
        }
        let sees = Sees::of(&self.made_for);
        let max_steps = max_steps.unwrap_or(self.config.max_steps);
        let chain = other.chain_for(sees).map_err(|e| errors::config(&e))?;
        check_memory("the exact evaluation's layers", exact_bytes(&chain, max_steps), &chain, limit)
            .map_err(|e| errors::config(&e))?;
        let controller = Controller::Greedy(&self.q);
        let exact = py
            .detach(|| exact_evaluate_elsewhere(&self.house, &controller, sees, &other, max_steps))
            .map_err(|e| errors::config(&e))?;
        let out = rates_dict(py, &exact.uniform)?;
        out.set_item("layout_start", exact.layout.as_ref().map(|r| rates_dict(py, r)).transpose()?)?;
        out.set_item("walk", other.walk().to_string())?;
        out.set_item("sees", sees.name())?;
        out.set_item("max_steps", max_steps)?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        let where_ = self.path.as_ref().map_or_else(|| "trained".to_owned(), |p| format!("{:?}", p.display()));
        format!(
            "Policy({where_}, run {}, {} episodes, {}x{} house)",
            self.run_id,
            self.episodes,
            self.house.grid().width(),
            self.house.grid().height()
        )
    }
}

/// Why `Policy.act` has no action for an observation.
enum ActError {
    /// Outside the state space (the value as given).
    Range(String),
    /// Its human was not loaded.
    Situation(String),
    /// The policy file failed to answer.
    File(String),
}

/// An `ActError` as the exception of `Policy.act`, naming the observation (`at`: its
/// index in a batch).
fn observation_error(e: ActError, at: Option<usize>) -> PyErr {
    let which = at.map_or_else(|| "observation".to_owned(), |i| format!("observations[{i}]"));
    match e {
        ActError::Range(shown) => PyValueError::new_err(format!(
            "{which} `{shown}` is not a state of the house: HouseEnv's observations are 0 to state_count - 1, \
             and at most 2^32 - 1 (a house past the 32-bit dense index is asked by situation: best_action)"
        )),
        ActError::Situation(m) => errors::SituationError::new_err(format!("{which}: {m}")),
        ActError::File(m) => errors::PolicyFileError::new_err(format!("{which}: {m}")),
    }
}

/// One observation: a Python int (not a bool) or a numpy integer scalar, as given;
/// `None` for a batch (a numpy array, a list or a tuple); a `TypeError` for anything
/// else.
fn one_observation(obj: &Bound<'_, PyAny>) -> PyResult<Option<i128>> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err("observation must be an integer (a state of HouseEnv), not a bool"));
    }
    if obj.is_instance_of::<pyo3::types::PyInt>() || convert::is_numpy_integer(obj) {
        return obj.extract::<i128>().map(Some);
    }
    let batch = obj.is_instance_of::<PyUntypedArray>()
        || obj.is_instance_of::<pyo3::types::PyList>()
        || obj.is_instance_of::<pyo3::types::PyTuple>();
    if batch {
        return Ok(None);
    }
    let shown = obj.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    Err(PyTypeError::new_err(format!(
        "observation must be an integer (a state of HouseEnv) or an array of them, not {shown}"
    )))
}

/// A batch as a readonly `int64` array of shape `(N, columns)`, converting other integer
/// dtypes and array-likes, refusing anything else with a message.
fn batch_array<'py>(py: Python<'py>, obj: &Bound<'py, PyAny>, columns: usize) -> PyResult<PyReadonlyArray2<'py, i64>> {
    let array = if obj.is_instance_of::<PyUntypedArray>() {
        obj.clone()
    } else {
        py.import("numpy")?.call_method1("asarray", (obj,))?
    };
    let untyped = array.cast::<PyUntypedArray>()?;
    let numpy = py.import("numpy")?;
    if untyped.len() == 0 && untyped.ndim() <= 2 && untyped.shape().get(1).is_none_or(|&n| n == columns) {
        // An empty batch (`[]` is a float array of shape (0,)): an empty answer.
        return numpy.call_method1("zeros", ((0, columns), "int64"))?.extract();
    }
    let dtype = untyped.dtype();
    let kind = dtype.kind();
    if kind != b'i' && kind != b'u' {
        return Err(PyTypeError::new_err(format!(
            "situations must be an integer array, not dtype {}",
            dtype.str().map_or_else(|_| "?".to_owned(), |s| s.to_string())
        )));
    }
    let shape = untyped.shape();
    if shape.len() != 2 || shape[1] != columns {
        let obstacles = if columns == 8 { "obstacle x, y" } else { "each obstacle's x, y" };
        return Err(PyValueError::new_err(format!(
            "situations must have shape (N, {columns}): robot x, y, {obstacles}, human x, y, ball x, y; got shape {shape:?}"
        )));
    }
    // Contiguous int64 rows: the same array when it already is one, else a copy (other
    // integer dtypes, strided views, Fortran order).
    numpy.call_method1("ascontiguousarray", (array, "int64"))?.extract()
}

/// Rows per parallel chunk of a batch lookup.
const CHUNK_ROWS: usize = 1 << 15;

/// The greedy action of each row; the first bad row's index and error otherwise.
fn best_rows(
    house: &House,
    greedy: impl Fn(u32, Parts) -> Action + Sync,
    humans: Option<&Humans>,
    flat: &[i64],
    out: &mut [i64],
) -> Result<(), (usize, String)> {
    let columns = batch_columns(house);
    let one = |r: &[i64]| -> Result<i64, String> {
        let p = match fast_parts(house, r) {
            Some(p) => p,
            None => checked_parts(house, r)?,
        };
        if let Some(h) = humans {
            h.check(house, p.human).map_err(|e| e.to_string())?;
        }
        Ok(i64::from(greedy(house.states().index(p), p).id()))
    };
    // Chunks in parallel: a lookup is a cache miss on a random state, and misses on
    // several cores overlap. The first error in row order wins, as in one loop.
    let chunks: Vec<Result<(), (usize, String)>> = flat
        .par_chunks(columns * CHUNK_ROWS)
        .zip(out.par_chunks_mut(CHUNK_ROWS))
        .enumerate()
        .map(|(c, (rows, out))| {
            for (i, (r, slot)) in rows.chunks_exact(columns).zip(out.iter_mut()).enumerate() {
                *slot = one(r).map_err(|e| (c * CHUNK_ROWS + i, e))?;
            }
            Ok(())
        })
        .collect();
    chunks.into_iter().find(Result::is_err).unwrap_or(Ok(()))
}

/// The columns of a batch's row: `6 + 2K`, or `6 + 3K` with headings.
fn batch_columns(house: &House) -> usize {
    let per = if house.walk().has_headings() { 3 } else { 2 };
    6 + per * house.obstacle_count() as usize
}

/// A row's parts: `robot x, y`, each obstacle's `x, y` (and heading code, with
/// headings), `human x, y`, `ball x, y`.
fn split_row(house: &House, r: &[i64]) -> ([i64; 2], Vec<[i64; 2]>, [i64; 2], [i64; 2]) {
    let k = house.obstacle_count() as usize;
    let per = if house.walk().has_headings() { 3 } else { 2 };
    let at = |i: usize| [r[i], r[i + 1]];
    (at(0), (0..k).map(|i| at(2 + per * i)).collect(), at(2 + per * k), at(4 + per * k))
}

/// A row's headings (each obstacle's code after its `x, y`), or what is wrong.
fn row_headings(house: &House, r: &[i64]) -> Result<Vec<househelper_core::Heading>, String> {
    let k = house.obstacle_count() as usize;
    if !house.walk().has_headings() {
        return Ok(vec![None; k]);
    }
    (0..k)
        .map(|i| match r[4 + 3 * i] {
            -1 => Ok(None),
            code @ 0..=3 => Ok(Action::from_id(code as u8)),
            code => Err(format!(
                "obstacle {i}'s heading `{code}` is not -1 (none) or an action id (0 up, 1 down, 2 left, 3 right)"
            )),
        })
        .collect()
}

/// The indices of a live row by table lookups alone, or `None` for any problem (the
/// checked path then names it).
#[inline]
fn fast_parts(house: &House, r: &[i64]) -> Option<Parts> {
    let cell = |[x, y]: [i64; 2]| Some(Cell::new(u32::try_from(x).ok()?, u32::try_from(y).ok()?));
    let free = |xy| house.grid().free_index(cell(xy)?);
    let k = house.obstacle_count() as usize;
    if house.walk().has_headings() {
        // The checked path reads the headings.
        return None;
    }
    let (robot, _, human, ball) = split_row(house, r);
    let ball = if ball == [-1, -1] { house.grid().held() } else { house.grid().ball_index(cell(ball)?)? };
    let obstacle = if k == 1 {
        u64::from(free([r[2], r[3]])?)
    } else {
        let mut cells = [0u32; 4];
        for i in 0..k {
            let c = free([r[2 + 2 * i], r[3 + 2 * i]])?;
            if cells[..i].contains(&c) {
                return None;
            }
            cells[i] = c;
        }
        house.sets().set_rank(&cells[..k])
    };
    let p = Parts { robot: free(robot)?, obstacle, human: free(human)?, ball };
    house.situations().is_live(p).then_some(p)
}

/// The situation of a row, each object checked in the order of the columns (robot,
/// obstacles, human, ball: a free cell each, a ball cell for the ball), then the
/// situation as a whole ([`Situations::live_parts`]); what is wrong otherwise.
fn checked_parts(house: &House, r: &[i64]) -> Result<Parts, String> {
    let (robot, obstacles, human, ball) = split_row(house, r);
    let robot = convert::free_at(house, "robot", robot[0], robot[1])?;
    let cells =
        obstacles.iter().map(|&[x, y]| convert::free_at(house, "obstacle", x, y)).collect::<Result<Vec<_>, _>>()?;
    for (i, c) in cells.iter().enumerate() {
        if cells[..i].contains(c) {
            return Err(
                househelper_core::Error::Overlap { first: "obstacle", second: "obstacle", cell: *c }.to_string()
            );
        }
    }
    let human = convert::free_at(house, "human", human[0], human[1])?;
    let ball = if ball == [-1, -1] { None } else { Some(convert::ball_at(house, ball[0], ball[1])?) };
    let headings = row_headings(house, r)?;
    let obstacles = Obstacles::with_headings(&cells, &headings).expect("one to four obstacles, a heading each");
    let situation = Situation { robot, obstacles, human, ball };
    house.situations().live_parts(&situation).map_err(|e| e.to_string())
}

/// Learning curves (SPEC §6): per block of episodes, how many ended in each way and the
/// mean episode length, each as a numpy array with one entry per block.
#[pyclass(module = "househelper", frozen)]
pub struct Curves {
    pub blocks: Vec<Block>,
}

impl Curves {
    fn column<'py, T: numpy::Element>(
        &self,
        py: Python<'py>,
        mut f: impl FnMut(&Block) -> T,
    ) -> Bound<'py, PyArray1<T>> {
        PyArray1::from_vec(py, self.blocks.iter().map(&mut f).collect())
    }
}

#[pymethods]
impl Curves {
    /// The first episode of each block (0-based, counted over the run).
    #[getter]
    fn first_episode<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let mut first = 0u64;
        self.column(py, |b| {
            let f = first;
            first += u64::from(b.episodes);
            f
        })
    }

    /// Episodes in each block (the block size; the last block may be shorter).
    #[getter]
    fn episodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.column(py, |b| b.episodes)
    }

    /// Episodes of each block that ended in success.
    #[getter]
    fn success<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.column(py, |b| b.ends.success)
    }

    /// Episodes of each block that ended in a collision.
    #[getter]
    fn collision<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.column(py, |b| b.ends.collision)
    }

    /// Episodes of each block that met the human empty-handed.
    #[getter]
    fn empty_handed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.column(py, |b| b.ends.empty_handed)
    }

    /// Episodes of each block truncated at ``max_steps``.
    #[getter]
    fn timeout<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.column(py, |b| b.ends.timeout)
    }

    /// The fraction of each block's episodes that succeeded.
    #[getter]
    fn success_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, Block::success_rate)
    }

    /// The fraction of each block's episodes that collided.
    #[getter]
    fn collision_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, Block::collision_rate)
    }

    /// The mean episode length of each block.
    #[getter]
    fn mean_length<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, Block::mean_length)
    }

    /// Number of blocks.
    fn __len__(&self) -> usize {
        self.blocks.len()
    }

    fn __repr__(&self) -> String {
        format!("Curves({} blocks)", self.blocks.len())
    }
}
