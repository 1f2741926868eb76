//! `train`: the command line's training pipeline from Python
//! ([`househelper_store::Pipeline`]: same settings, defaults and limits, same
//! evaluation and default-run choice, same policy file), with the GIL released.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use househelper_core::{
    Decay, Evaluation, ExplorationKind, House, LearnerKind, LearnerState, MOVE_NAMES, Named, Run, Settings,
    StartDistribution, TrainConfig, limits,
};
use househelper_store::{OnStop, Pipeline, Silent, TrainError, TrainRequest};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

use crate::args::{count, count_u32, max_memory_arg, type_name};
use crate::errors;
use crate::house::PyHouse;
use crate::policy::{About, Curves, PyPolicy};
use crate::results::{config_dict, evaluation_dict};

fn number<T: for<'a, 'py> FromPyObject<'a, 'py>>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<T> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!("{name} must be a number, not a bool")));
    }
    obj.extract::<T>().map_err(|_| PyTypeError::new_err(format!("{name} must be a number, not {}", type_name(obj))))
}

/// A choice of the core's table of `T` ([`Named`]) by its name; a name not in the table
/// gets the core's message ([`Named::parse`]).
fn name<T: Named>(obj: &Bound<'_, PyAny>, setting: &str) -> PyResult<T> {
    let text: String = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{setting} must be a string, not {}", type_name(obj))))?;
    T::parse(&text).map_err(|e| errors::config(&e))
}

/// The learning settings of `**config`: [`Settings::DEFAULT`], then the given ones.
fn settings_of(config: Option<&Bound<'_, PyDict>>) -> PyResult<Settings> {
    let mut s = Settings::DEFAULT;
    let Some(config) = config else { return Ok(s) };
    for (key, value) in config.iter() {
        let key: String = key.extract()?;
        let v = &value;
        match key.as_str() {
            "learner" => s.learner = name::<LearnerKind>(v, &key)?,
            "alpha" => s.alpha = number(v, &key)?,
            "gamma" => s.gamma = number(v, &key)?,
            "exploration" => s.exploration = name::<ExplorationKind>(v, &key)?,
            "epsilon_start" => s.epsilon_start = number(v, &key)?,
            "epsilon_end" => s.epsilon_end = number(v, &key)?,
            "epsilon_decay" => s.epsilon_decay = name::<Decay>(v, &key)?,
            "epsilon_episodes" => {
                s.epsilon_episodes = if v.is_none() { None } else { Some(count(v, &key, limits::EPSILON_EPISODES)?) };
            }
            "explore_floor" => s.explore_floor = if v.is_none() { None } else { Some(number(v, &key)?) },
            "start" => s.start = name::<StartDistribution>(v, &key)?,
            "max_steps" => s.max_steps = count_u32(v, &key, limits::STEPS)?,
            "block" => s.block = count_u32(v, &key, limits::BLOCK)?,
            "reward_success" => s.rewards.success = number(v, &key)?,
            "reward_collision" => s.rewards.collision = number(v, &key)?,
            "reward_empty_handed" => s.rewards.empty_handed = number(v, &key)?,
            "reward_step" => s.rewards.step = number(v, &key)?,
            "on_demand" => {
                s.on_demand = v.extract::<bool>().map_err(|_| {
                    PyTypeError::new_err(format!("setting `on_demand` must be a bool, not {}", v.get_type()))
                })?;
            }
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "train() got an unknown setting `{key}`; the settings are {}",
                    Settings::NAMES.join(", ")
                )));
            }
        }
    }
    Ok(s)
}

/// A pipeline error as a Python exception: settings (and arguments that do not go
/// together) as `ValueError`, files as `OSError`s or `PolicyFileError`.
fn train_error(e: &TrainError) -> PyErr {
    match e {
        TrainError::Config(e) => errors::config(e),
        TrainError::Store(e) | TrainError::Resume { source: e, .. } => errors::store(e, false),
        e @ (TrainError::Refused(_) | TrainError::Experience { .. }) => PyValueError::new_err(e.to_string()),
        // A missing log is a `FileNotFoundError`, as `read_experience` raises it.
        e @ TrainError::ExperienceIo { source, .. } => errors::io(source, e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// The arguments of :func:`train` and :func:`check_training` as Python gave them, the
/// keyword settings in `config`: what [`TrainArgs::request`] makes a request of.
struct TrainArgs<'a, 'py> {
    episodes: Option<&'a Bound<'py, PyAny>>,
    seeds: Option<&'a Bound<'py, PyAny>>,
    seed: Option<&'a Bound<'py, PyAny>>,
    house: Option<&'a Bound<'py, PyAny>>,
    threads: Option<&'a Bound<'py, PyAny>>,
    eval_episodes: Option<&'a Bound<'py, PyAny>>,
    max_memory: Option<&'a Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    force: bool,
    experience: Option<PathBuf>,
    strict: bool,
    humans: Option<&'a Bound<'py, PyAny>>,
    resume: Option<PathBuf>,
    config: Option<&'a Bound<'py, PyDict>>,
}

/// A `#[pyfunction]` taking the arguments of :func:`train`: its Python signature, written
/// here once for the two functions that take them (`train` and `check_training`, which
/// checks the same request), the body seeing them as `$args` ([`TrainArgs`]).
macro_rules! train_function {
    ($(#[$attr:meta])* pub fn $name:ident($py:ident, $args:ident) -> $ret:ty $body:block) => {
        $(#[$attr])*
        #[pyfunction]
        #[pyo3(signature = (episodes=None, seeds=None, *, seed=None, house=None, threads=None, eval_episodes=None, max_memory=None, out=None, force=false, experience=None, strict=false, humans=None, resume=None, **config))]
        #[allow(clippy::too_many_arguments)]
        pub fn $name(
            $py: Python<'_>,
            episodes: Option<&Bound<'_, PyAny>>,
            seeds: Option<&Bound<'_, PyAny>>,
            seed: Option<&Bound<'_, PyAny>>,
            house: Option<&Bound<'_, PyAny>>,
            threads: Option<&Bound<'_, PyAny>>,
            eval_episodes: Option<&Bound<'_, PyAny>>,
            max_memory: Option<&Bound<'_, PyAny>>,
            out: Option<PathBuf>,
            force: bool,
            experience: Option<PathBuf>,
            strict: bool,
            humans: Option<&Bound<'_, PyAny>>,
            resume: Option<PathBuf>,
            config: Option<&Bound<'_, PyDict>>,
        ) -> $ret {
            let $args = TrainArgs {
                episodes,
                seeds,
                seed,
                house,
                threads,
                eval_episodes,
                max_memory,
                out,
                force,
                experience,
                strict,
                humans,
                resume,
                config,
            };
            $body
        }
    };
}

train_function! {
    /// Trains ``seeds`` runs (default 1) of ``episodes`` Q-learning episodes each, in parallel, through
    /// the pipeline of ``househelper train``: the same settings, defaults and limits, then a
    /// greedy evaluation of each run on ``eval_episodes`` episodes (default 100,000; for a
    /// policy planned on demand as many as plan a bounded amount: ``househelper layout
    /// --plan`` gives the number) and the choice of the default run (most successes, then
    /// fewest collisions). ``house`` is a ``House`` or
    /// the path of a layout file (the default house when ``None``).
    ///
    /// ``**config`` takes the command line's settings in Python spelling (``learner``:
    /// ``"q"`` or ``"model"``, ``alpha``,
    /// ``gamma``, ``exploration``, ``epsilon_start``, ``epsilon_end``, ``epsilon_decay``,
    /// ``epsilon_episodes``, ``explore_floor`` (a number, or ``None`` for none), ``start``,
    /// ``max_steps``, ``block``, ``reward_success``, ``reward_collision``,
    /// ``reward_empty_handed``, ``reward_step``, ``on_demand``: the model learner plans each
    /// (human, ball) slice when an evaluation first meets it, as a house whose whole table
    /// does not fit always is, and the policy plans the others when a lookup needs them;
    /// a ``ValueError`` with the Q learner) with its defaults (``househelper train
    /// --help`` lists them). Run ``i`` is seeded from ``(seed, i)``: the same arguments give
    /// the same bits whatever ``threads`` is. With ``out``, writes the policy file there (an
    /// existing file only with ``force=True`` and only if it is a policy file; checked
    /// before training). A value out of range raises ``ValueError`` naming it, and so do
    /// tables larger than ``max_memory`` bytes (default: half of this machine's memory, at most 2 GiB).
    ///
    /// ``learner="model"`` estimates how the obstacles move from the episodes it plays
    /// (random actions) and plans on its estimate; with ``experience`` (the path of an
    /// experience log, as :func:`simulate` writes it) it learns from the log's episodes
    /// instead (``episodes`` and ``seeds`` may not be given then), skipping bad
    /// lines (counted in ``Training.bad_lines``), or with ``strict=True`` raising
    /// ``ValueError`` at the first; a missing log raises ``FileNotFoundError`` (as
    /// :func:`read_experience` does), and a file that is not a log (a binary file such as
    /// a policy file) or a log with no step of the house ``ValueError``.
    ///
    /// ``humans`` (indices of ``House.free_cells`` as ints, cells ``(x, y)``, or a string of
    /// ranges like ``"0-15,20"``) learns only those humans' parts of the table, as
    /// ``househelper train --humans`` does: episodes whose start has another human are
    /// skipped, so each part is the same bits as in a whole training, in memory for those
    /// parts only; ``out`` is then a part of the training, which :func:`merge` makes whole,
    /// and each run's evaluation and curves count its humans' episodes only.
    ///
    /// ``resume`` (a policy file) continues every run of the file for ``episodes`` more
    /// episodes, as ``househelper train --resume`` does (N then M episodes are the same bits
    /// as N + M in one go), written to ``out`` or back to the file; the settings, house and
    /// seeds are the file's, so they may not be given.
    ///
    /// The GIL is released while Rust works; Ctrl-C stops the training and raises
    /// ``KeyboardInterrupt`` without writing anything.
    #[allow(clippy::result_large_err)] // the pipeline's one result, moved once
    pub fn train(py, args) -> PyResult<Training> {
        let request = args.request()?;
        let pipeline = py.detach(|| request.check()).map_err(|e| train_error(&e))?;
        run_pipeline(py, pipeline)
    }
}

train_function! {
    /// Checks a training as :func:`train` would, without training: the same arguments, the
    /// same refusals (the arguments that do not go together, every value, the memory of
    /// the tables, ``out`` as the writer will check it, the file to resume and the log to
    /// learn from), and ``None`` when all of them pass. The Ray layer checks a training with
    /// it before Ray starts.
    #[allow(clippy::result_large_err)] // the pipeline's one result, dropped at once
    pub fn check_training(py, args) -> PyResult<()> {
        let request = args.request()?;
        // The pipeline's tables are allocated zeroed and never touched: making it and
        // dropping it costs no memory to speak of.
        py.detach(|| request.check().map(drop)).map_err(|e| train_error(&e))
    }
}

impl TrainArgs<'_, '_> {
    /// The request of :func:`train`'s arguments.
    fn request(self) -> PyResult<TrainRequest> {
        // Python's `train` has no default episode count (a call that forgot it would train
        // for minutes): the one rule of its own. Which arguments go together is the
        // request's to check.
        if self.episodes.is_none_or(PyAnyMethods::is_none) && self.experience.is_none() {
            let needs = if self.resume.is_some() {
                "train(resume=...) needs episodes: how many more"
            } else {
                "train() needs episodes, or an experience log"
            };
            return Err(PyTypeError::new_err(needs));
        }
        let house = crate::house::house_opt(self.house, "house")?;
        let default = House::default();
        let humans = match self.humans {
            Some(h) if self.resume.is_none() => Some(crate::args::humans_arg(house.as_deref().unwrap_or(&default), h)?),
            // A resumed training refuses them, whatever they are (its house is the file's,
            // not known yet to read them in).
            Some(_) => Some(househelper_core::Humans::all(default.grid().free_cells().len())),
            None => None,
        };
        Ok(TrainRequest {
            episodes: self
                .episodes
                .filter(|e| !e.is_none())
                .map(|e| count(e, "episodes", limits::EPISODES))
                .transpose()?,
            seeds: self.seeds.filter(|s| !s.is_none()).map(|s| count_u32(s, "seeds", limits::SEEDS)).transpose()?,
            seed: self.seed.map(|s| count(s, "seed", limits::SEED)).transpose()?,
            house: house.map(|h| House::clone(&h)),
            settings: self.config.filter(|c| !c.is_empty()).map(|c| settings_of(Some(c))).transpose()?,
            threads: self.threads.map(|t| count_u32(t, "threads", limits::THREADS)).transpose()?,
            eval_episodes: self.eval_episodes.map(|e| count(e, "eval_episodes", limits::EVAL_EPISODES)).transpose()?,
            max_memory: self.max_memory.map(max_memory_arg).transpose()?,
            humans,
            resume: self.resume,
            experience: self.experience,
            strict: self.strict,
            out: self.out,
            force: self.force,
        })
    }
}

/// Runs a training's pipeline with the GIL released (Ctrl-C stops it) and makes its
/// `Training`.
#[allow(clippy::result_large_err)]
fn run_pipeline(py: Python<'_>, pipeline: Pipeline) -> PyResult<Training> {
    let house = Arc::new(pipeline.house().clone());
    let clock = Instant::now();
    let stop = AtomicBool::new(false);
    let (result, interrupt) = run_interruptibly(py, || pipeline.run(&stop, &Silent, OnStop::Discard), &stop);
    if let Some(e) = interrupt {
        return Err(e);
    }
    let trained = result.map_err(|e| train_error(&e))?;
    let seconds = clock.elapsed().as_secs_f64();
    let best = trained.best;
    let ids: Vec<u32> = trained.runs.iter().map(|r| r.index).collect();
    let config = trained.configs[0];
    let runs: Vec<TrainedRun> = trained
        .runs
        .into_iter()
        .zip(trained.evaluations)
        .zip(trained.configs.iter().zip(&trained.masters))
        .map(|((run, evaluation), (config, &master))| {
            TrainedRun::new(&house, run, config, master, evaluation, best, &ids)
        })
        .collect::<PyResult<_>>()?;
    let runs = runs.into_iter().map(|r| Py::new(py, r)).collect::<PyResult<Vec<_>>>()?;
    let bad_lines = trained.bad_lines.map(|b| b.into_iter().map(|l| (l.line, l.reason)).collect());
    Ok(Training {
        house: PyHouse::of(house),
        config,
        runs,
        best,
        seed: trained.masters[0],
        seconds,
        path: trained.out,
        bad_lines,
    })
}

/// Merges the parts of one training (files written by ``train(humans=..., out=...)``
/// or ``househelper train --humans``) into the policy file ``out``, as ``househelper
/// merge`` does: the parts must come from the same house, settings and seed and cover
/// every human exactly once (``ValueError`` naming a missing, repeated or foreign
/// part); the file has the same Q values, curves and greedy evaluation as the whole
/// training, bit for bit. An existing ``out`` is replaced only with ``force=True``.
/// Returns the ``Training`` read back from the file (its runs' ``seconds``: the parts'
/// learning seconds summed).
#[pyfunction]
#[pyo3(signature = (parts, out, force=false))]
#[allow(clippy::needless_pass_by_value)] // pyo3 extracts the list
pub fn merge(py: Python<'_>, parts: Vec<PathBuf>, out: PathBuf, force: bool) -> PyResult<Training> {
    let clock = Instant::now();
    let read = || -> househelper_store::Result<_> {
        househelper_store::merge(&parts, &out, force)?;
        let file = househelper_store::PolicyFile::open(&out)?;
        let runs: househelper_store::Result<Vec<_>> =
            file.runs().iter().map(|info| file.load_run(info.run_id).map(|r| (r, info.clone()))).collect();
        runs.map(|runs| (file.house().clone(), runs))
    };
    let (house, runs) = py.detach(read).map_err(|e| match e {
        househelper_store::Error::Merge(m) => PyValueError::new_err(format!("cannot merge: {m}")),
        e => errors::store(&e, false),
    })?;
    let house = Arc::new(house);
    let best = runs.iter().position(|(_, info)| info.is_default).unwrap_or(0);
    let ids: Vec<u32> = runs.iter().map(|(r, _)| r.index).collect();
    let (config, seed) = (runs[0].1.config, runs[0].1.master_seed);
    let runs = runs
        .into_iter()
        .map(|(run, info)| TrainedRun::new(&house, run, &info.config, info.master_seed, info.evaluation, best, &ids))
        .collect::<PyResult<Vec<_>>>()?;
    let runs = runs.into_iter().map(|r| Py::new(py, r)).collect::<PyResult<Vec<_>>>()?;
    Ok(Training {
        house: PyHouse::of(house),
        config,
        runs,
        best,
        seed,
        seconds: clock.elapsed().as_secs_f64(),
        path: Some(out),
        bad_lines: None,
    })
}

/// The bytes a training of ``seeds`` runs of ``learner`` (``"q"`` or ``"model"``) on
/// ``house`` (a ``House`` or a layout file's path; the default house when ``None``)
/// needs for the parts of ``humans`` (all
/// when ``None``; as ``train`` takes them): what ``train(max_memory=...)`` is checked
/// against before anything is allocated.
///
/// (``learner``'s default is ``DEFAULT_LEARNER``, spelt out for the signature Python
/// shows; `test_train.py` holds the two together.)
#[pyfunction]
#[pyo3(signature = (house=None, humans=None, seeds=1, learner="q"))]
pub fn training_bytes(
    house: Option<&Bound<'_, PyAny>>,
    humans: Option<&Bound<'_, PyAny>>,
    seeds: u32,
    learner: &str,
) -> PyResult<u64> {
    limits::SEEDS.check(u64::from(seeds)).map_err(|e| errors::config(&e))?;
    let house = crate::house::house_or_default(house, "house")?;
    let humans = humans.map(|h| crate::args::humans_arg(&house, h)).transpose()?;
    let learner = LearnerKind::parse(learner).map_err(|e| errors::config(&e))?;
    Ok(househelper_core::training_bytes(&house, seeds, learner, humans.as_ref()))
}

/// Checks ``parts``, the number of parts of a training of ``house`` (a ``House`` or a
/// layout file's path; the default house when ``None``) spread over workers, by the
/// core's rule: a whole number from 2 to the house's humans (a training of every human
/// in one part is a whole policy file, which the merge does not take). Returns it as an
/// ``int``; raises ``ValueError`` with the rule's message.
#[pyfunction]
#[pyo3(signature = (parts, house=None))]
pub fn check_parts(parts: &Bound<'_, PyAny>, house: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    let house = crate::house::house_or_default(house, "house")?;
    count(parts, "parts", limits::parts(house.grid().free_cells().len() as u64))
}

#[allow(clippy::redundant_closure_for_method_calls)] // the closure is needed for the lifetime
/// Runs `work` on another thread with the GIL released, checking for Ctrl-C (and
/// other signals) every 50 ms; on a signal, sets `stop` and returns its exception.
fn run_interruptibly<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send,
    stop: &AtomicBool,
) -> (T, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|s| {
            let handle = s.spawn(work);
            let mut interrupt = None;
            while !handle.is_finished() {
                std::thread::sleep(Duration::from_millis(50));
                if interrupt.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
            let value = match handle.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            };
            (value, interrupt)
        })
    })
}

/// One trained run: its seed, counts, greedy evaluation, learning curves and policy.
#[pyclass(module = "househelper", frozen)]
pub struct TrainedRun {
    policy: Py<PyPolicy>,
    /// Its index among the runs (its ``run_id`` in the policy file).
    #[pyo3(get)]
    index: u32,
    /// Its generator seed, derived from the master seed and the index.
    #[pyo3(get)]
    seed: u64,
    /// Episodes played.
    #[pyo3(get)]
    episodes: u64,
    /// Steps taken.
    #[pyo3(get)]
    steps: u64,
    /// Seconds spent learning.
    #[pyo3(get)]
    seconds: f64,
    /// Whether learning stopped before all episodes were played.
    #[pyo3(get)]
    interrupted: bool,
    /// Whether it is the default run (the best evaluation).
    #[pyo3(get)]
    is_default: bool,
    /// What its learner kept (the model learner's estimate and plans).
    state: LearnerState,
}

impl TrainedRun {
    fn new(
        house: &Arc<House>,
        run: Run,
        config: &TrainConfig,
        master_seed: u64,
        evaluation: Evaluation,
        best: usize,
        ids: &[u32],
    ) -> PyResult<Self> {
        let Run { index, seed, q, blocks, episodes, steps, seconds, interrupted, state, humans } = run;
        let about: About = About {
            run_id: index,
            seed,
            master_seed,
            episodes,
            steps,
            config: *config,
            evaluation,
            blocks,
            path: None,
            run_ids: ids.to_vec(),
        };
        let mut policy = PyPolicy::new(Arc::clone(house), Arc::new(q), about, humans);
        if let LearnerState::Model(m) = &state {
            policy.on_demand.clone_from(&m.on_demand);
        }
        Python::attach(|py| {
            let policy = Py::new(py, policy)?;
            let is_default = index as usize == best;
            Ok(Self { policy, index, seed, episodes, steps, seconds, interrupted, is_default, state })
        })
    }
}

#[pymethods]
impl TrainedRun {
    /// The model learner's estimate of how the obstacles move: a dict from each local
    /// picture (its open sides, e.g. ``"up left"``; ``""`` for none) to the counts of
    /// the moves seen there (``stay``, ``up``, ``down``, ``left``, ``right``), and
    /// ``stay_rate`` with its standard error; on a house whose obstacles walk with
    /// headings (SPEC §10) also ``heading_test`` and ``cell_test``, each a dict of
    /// ``statistic``, ``degrees_of_freedom``, ``p_value`` and ``matters`` (whether it
    /// is below 0.01); ``None`` for Q-learning.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(e) = self.state.estimate() else { return Ok(None) };
        let d = PyDict::new(py);
        let pictures = PyDict::new(py);
        for (picture, counts) in e.counts().iter().enumerate() {
            let open: Vec<&str> = (0..4).filter(|k| picture & (1 << k) != 0).map(|k| MOVE_NAMES[1 + k]).collect();
            let row = PyDict::new(py);
            for (name, c) in MOVE_NAMES.iter().zip(counts) {
                row.set_item(name, c)?;
            }
            pictures.set_item(open.join(" "), row)?;
        }
        d.set_item("pictures", pictures)?;
        d.set_item("stay_rate", e.stay_rate())?;
        d.set_item("observations", e.observations())?;
        for (key, test) in [("heading_test", e.heading_test()), ("cell_test", e.cell_test())] {
            if let Some(t) = test {
                let row = PyDict::new(py);
                row.set_item("statistic", t.statistic)?;
                row.set_item("degrees_of_freedom", t.degrees_of_freedom)?;
                row.set_item("p_value", t.p_value)?;
                row.set_item("matters", t.headings_matter())?;
                d.set_item(key, row)?;
            }
        }
        Ok(Some(d))
    }

    /// The model learner's plans, in order: dicts of ``episodes`` (of experience so
    /// far), ``observations``, ``sweeps``, ``seconds`` and ``evaluation`` (the planned
    /// policy's greedy rates on 10,000 episodes); empty for Q-learning.
    #[getter]
    fn plans<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.state
            .plans()
            .iter()
            .map(|p| {
                let d = PyDict::new(py);
                d.set_item("episodes", p.episodes)?;
                d.set_item("observations", p.observations)?;
                d.set_item("sweeps", p.sweeps)?;
                d.set_item("seconds", p.seconds)?;
                d.set_item("evaluation", evaluation_dict(py, &p.evaluation)?)?;
                Ok(d)
            })
            .collect()
    }

    /// Its greedy evaluation, as ``Policy.evaluation``.
    #[getter]
    fn evaluation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        evaluation_dict(py, &self.policy.borrow(py).evaluation)
    }

    /// Its learning curves (one entry per block of episodes).
    #[getter]
    fn curves(&self, py: Python<'_>) -> Curves {
        Curves { blocks: self.policy.borrow(py).blocks.clone() }
    }

    /// What it learned, as a ``Policy`` (shares the Q table; nothing is copied).
    #[getter]
    fn policy(&self, py: Python<'_>) -> Py<PyPolicy> {
        self.policy.clone_ref(py)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let p = self.policy.borrow(py);
        format!(
            "TrainedRun(index={}, episodes={}, eval success={:.4}{})",
            p.run_id,
            p.episodes,
            p.evaluation.success_rate(),
            if self.is_default { ", default" } else { "" }
        )
    }
}

/// What ``train`` returns: the runs, the default one, the settings and the house.
#[pyclass(module = "househelper", frozen)]
pub struct Training {
    house: PyHouse,
    config: TrainConfig,
    runs: Vec<Py<TrainedRun>>,
    best: usize,
    /// The master seed.
    #[pyo3(get)]
    seed: u64,
    /// Wall seconds of the whole training: learning, evaluation and writing the file.
    #[pyo3(get)]
    seconds: f64,
    /// The policy file written, or ``None`` without ``out``.
    #[pyo3(get)]
    path: Option<PathBuf>,
    /// The experience log's bad lines that were skipped, as ``(line, reason)`` pairs;
    /// ``None`` for a training that did not learn from a log.
    #[pyo3(get)]
    bad_lines: Option<Vec<(usize, String)>>,
}

#[pymethods]
impl Training {
    /// The runs, by index.
    #[getter]
    fn runs(&self, py: Python<'_>) -> Vec<Py<TrainedRun>> {
        self.runs.iter().map(|r| r.clone_ref(py)).collect()
    }

    /// The default run: the best greedy evaluation.
    #[getter]
    fn default(&self, py: Python<'_>) -> Py<TrainedRun> {
        self.runs[self.best].clone_ref(py)
    }

    /// The house trained on.
    #[getter]
    fn house(&self) -> PyHouse {
        PyHouse::of(Arc::clone(&self.house.house))
    }

    /// The training settings as a dict (as stored in the policy file).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        config_dict(py, &self.config)
    }

    fn __len__(&self) -> usize {
        self.runs.len()
    }

    fn __repr__(&self) -> String {
        format!("Training({} runs, default run {})", self.runs.len(), self.best)
    }
}
