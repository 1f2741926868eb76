//! `train`: the command line's trainer from Python (same core calls, same settings,
//! same evaluation and default-run choice, same policy file), with the GIL released.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use househelper_core::{
    DEFAULT_FLOOR, Decay, EVAL_SEED, Evaluation, Exploration, House, Run, StartDistribution, TrainConfig, best_run,
    check_table_memory, evaluate_runs,
};
use househelper_store::RunRecord;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat};

use crate::errors;
use crate::house::PyHouse;
use crate::policy::{About, Curves, PyPolicy, config_dict, evaluation_dict};

/// The settings `train(**config)` takes, as the command line's flags (`--reward-step`
/// is `reward_step`).
const SETTINGS: [&str; 15] = [
    "alpha",
    "gamma",
    "exploration",
    "epsilon_start",
    "epsilon_end",
    "epsilon_decay",
    "epsilon_episodes",
    "explore_floor",
    "start",
    "max_steps",
    "block",
    "reward_success",
    "reward_collision",
    "reward_empty_handed",
    "reward_step",
];

/// Greedy evaluation episodes per run unless `eval_episodes` is given (the command
/// line's default).
const DEFAULT_EVAL_EPISODES: u64 = 100_000;

/// A whole positive count: an int, or a float with no fraction (``5e6``).
fn count(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    let value = if let Ok(f) = obj.cast::<PyFloat>() {
        let x = f.value();
        if !(x.fract() == 0.0 && (0.0..1.9e19).contains(&x)) {
            return Err(PyValueError::new_err(format!("{name} `{x}` must be a whole number of at least 1")));
        }
        x as u64
    } else {
        obj.extract::<i128>()
            .map_err(|_| PyTypeError::new_err(format!("{name} must be a whole number, not {}", type_name(obj))))
            .and_then(|v| {
                u64::try_from(v).map_err(|_| PyValueError::new_err(format!("{name} `{v}` must be at least 1")))
            })?
    };
    if value == 0 {
        return Err(PyValueError::new_err(format!("{name} must be at least 1")));
    }
    Ok(value)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string())
}

fn number<T: for<'a, 'py> FromPyObject<'a, 'py>>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<T> {
    obj.extract::<T>().map_err(|_| PyTypeError::new_err(format!("{name} must be a number, not {}", type_name(obj))))
}

fn name(obj: &Bound<'_, PyAny>, setting: &str, choices: &[&'static str]) -> PyResult<&'static str> {
    let text: String = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{setting} must be a string, not {}", type_name(obj))))?;
    choices
        .iter()
        .copied()
        .find(|c| *c == text)
        .ok_or_else(|| PyValueError::new_err(format!("{setting} `{text}` must be one of {}", choices.join(", "))))
}

/// The training configuration of `**config`: the command line's defaults, then the
/// given settings; epsilon falls over 80% of `episodes` unless `epsilon_episodes`.
fn config_of(episodes: u64, config: Option<&Bound<'_, PyDict>>) -> PyResult<TrainConfig> {
    let mut c = TrainConfig::default();
    let (mut epsilon, mut explore) = ((1.0, 0.0, Decay::Linear, None), "epsilon");
    let mut floor = Some(DEFAULT_FLOOR);
    if let Some(config) = config {
        for (key, value) in config.iter() {
            let key: String = key.extract()?;
            let v = &value;
            match key.as_str() {
                "alpha" => c.alpha = number(v, &key)?,
                "gamma" => c.gamma = number(v, &key)?,
                "exploration" => explore = name(v, &key, &["paper", "epsilon"])?,
                "epsilon_start" => epsilon.0 = number(v, &key)?,
                "epsilon_end" => epsilon.1 = number(v, &key)?,
                "epsilon_decay" => {
                    epsilon.2 = match name(v, &key, &["linear", "exponential"])? {
                        "linear" => Decay::Linear,
                        _ => Decay::Exponential,
                    }
                }
                "epsilon_episodes" => epsilon.3 = Some(count(v, &key)?),
                "explore_floor" => floor = if v.is_none() { None } else { Some(number(v, &key)?) },
                "start" => {
                    c.start = StartDistribution::from_name(name(v, &key, &["uniform", "layout"])?)
                        .unwrap_or(StartDistribution::Uniform);
                }
                "max_steps" => c.max_steps = u32::try_from(count(v, &key)?).unwrap_or(u32::MAX),
                "block" => c.block = u32::try_from(count(v, &key)?).unwrap_or(u32::MAX),
                "reward_success" => c.rewards.success = number(v, &key)?,
                "reward_collision" => c.rewards.collision = number(v, &key)?,
                "reward_empty_handed" => c.rewards.empty_handed = number(v, &key)?,
                "reward_step" => c.rewards.step = number(v, &key)?,
                _ => {
                    return Err(PyTypeError::new_err(format!(
                        "train() got an unknown setting `{key}`; the settings are {}",
                        SETTINGS.join(", ")
                    )));
                }
            }
        }
    }
    c.exploration = match explore {
        "paper" => Exploration::Paper,
        _ => Exploration::Epsilon {
            start: epsilon.0,
            end: epsilon.1,
            decay: epsilon.2,
            episodes: epsilon.3.unwrap_or_else(|| Exploration::default_decay_episodes(episodes)),
            floor,
        },
    };
    Ok(c)
}

/// Trains ``seeds`` runs of ``episodes`` Q-learning episodes each, in parallel, exactly
/// as ``househelper train`` does, then evaluates each run greedily on ``eval_episodes``
/// episodes and picks the default run (most successes, then fewest collisions).
///
/// ``**config`` takes the command line's settings in Python spelling (``alpha``,
/// ``gamma``, ``exploration``, ``epsilon_start``, ``epsilon_end``, ``epsilon_decay``,
/// ``epsilon_episodes``, ``explore_floor`` (a number, or ``None`` for none), ``start``, ``max_steps``, ``block``, ``reward_success``,
/// ``reward_collision``, ``reward_empty_handed``, ``reward_step``) with its defaults.
/// Run ``i`` is seeded from ``(seed, i)``: the same arguments give the same bits
/// whatever ``threads`` is. With ``out``, writes the policy file there (an existing file
/// only with ``force=True`` and only if it is a policy file; checked before training).
///
/// The GIL is released while Rust works; Ctrl-C stops the training and raises
/// ``KeyboardInterrupt`` without writing anything.
#[pyfunction]
#[pyo3(signature = (episodes, seeds=1, *, seed=1, house=None, threads=None, eval_episodes=None, out=None, force=false, **config))]
#[allow(clippy::too_many_arguments)]
pub fn train(
    py: Python<'_>,
    episodes: &Bound<'_, PyAny>,
    seeds: u32,
    seed: u64,
    house: Option<&PyHouse>,
    threads: Option<usize>,
    eval_episodes: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    force: bool,
    config: Option<&Bound<'_, PyDict>>,
) -> PyResult<Training> {
    let episodes = count(episodes, "episodes")?;
    let eval_episodes = eval_episodes.map_or(Ok(DEFAULT_EVAL_EPISODES), |e| count(e, "eval_episodes"))?;
    if seeds == 0 {
        return Err(PyValueError::new_err("seeds must be at least 1"));
    }
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1"));
    }
    let house = house.map_or_else(|| Arc::new(House::default()), |h| Arc::clone(&h.house));
    let config = config_of(episodes, config)?;
    config.check(&house).map_err(|e| errors::config(&e))?;
    check_table_memory(&house, seeds).map_err(|e| errors::config(&e))?;
    if let Some(out) = &out {
        househelper_store::check_output(out, force).map_err(|e| errors::store(&e, false))?;
    }
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start worker threads: {e}")))?;

    let clock = Instant::now();
    let stop = AtomicBool::new(false);
    let learn = || {
        pool.install(|| {
            let runs = househelper_core::train(&house, &config, seed, seeds, episodes, &stop, &|_| {})?;
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let configs = vec![config; runs.len()];
            let evaluations = evaluate_runs(&house, &runs, &configs, eval_episodes, EVAL_SEED);
            Ok(Some((runs, evaluations)))
        })
    };
    let (result, interrupt) = run_interruptibly(py, learn, &stop);
    if let Some(e) = interrupt {
        return Err(e);
    }
    let Some((runs, evaluations)) = result.map_err(|e| errors::config(&e))? else {
        return Err(PyRuntimeError::new_err("training stopped"));
    };
    let seconds = clock.elapsed().as_secs_f64();
    if let Some(out) = &out {
        let (configs, masters) = (vec![config; runs.len()], vec![seed; runs.len()]);
        let records = RunRecord::of_training(&runs, &evaluations, &configs, &masters, EVAL_SEED);
        py.detach(|| househelper_store::save(out, &house, &records, force)).map_err(|e| errors::store(&e, false))?;
    }
    let best = best_run(&evaluations);
    let ids: Vec<u32> = runs.iter().map(|r| r.index).collect();
    let runs: Vec<TrainedRun> = runs
        .into_iter()
        .zip(evaluations)
        .map(|(run, evaluation)| TrainedRun::new(&house, run, &config, seed, evaluation, best, &ids))
        .collect::<PyResult<_>>()?;
    let runs = runs.into_iter().map(|r| Py::new(py, r)).collect::<PyResult<Vec<_>>>()?;
    Ok(Training { house: PyHouse { house }, config, runs, best, seed, seconds, path: out })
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
    seconds: f64,
    is_default: bool,
    interrupted: bool,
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
        let Run { index, seed, q, blocks, episodes, steps, seconds, interrupted, .. } = run;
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
        let policy = PyPolicy::new(Arc::clone(house), Arc::new(q), about);
        Python::attach(|py| {
            Ok(Self { policy: Py::new(py, policy)?, seconds, is_default: index as usize == best, interrupted })
        })
    }
}

#[pymethods]
impl TrainedRun {
    /// Its index among the runs (its ``run_id`` in the policy file).
    #[getter]
    fn index(&self, py: Python<'_>) -> u32 {
        self.policy.borrow(py).about.run_id
    }

    /// Its generator seed, derived from the master seed and the index.
    #[getter]
    fn seed(&self, py: Python<'_>) -> u64 {
        self.policy.borrow(py).about.seed
    }

    /// Episodes played.
    #[getter]
    fn episodes(&self, py: Python<'_>) -> u64 {
        self.policy.borrow(py).about.episodes
    }

    /// Steps taken.
    #[getter]
    fn steps(&self, py: Python<'_>) -> u64 {
        self.policy.borrow(py).about.steps
    }

    /// Seconds spent learning.
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    /// Whether learning stopped before all episodes were played.
    #[getter]
    fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// Whether it is the default run (the best evaluation).
    #[getter]
    fn is_default(&self) -> bool {
        self.is_default
    }

    /// Its greedy evaluation, as ``Policy.evaluation``.
    #[getter]
    fn evaluation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        evaluation_dict(py, &self.policy.borrow(py).about.evaluation)
    }

    /// Its learning curves (one entry per block of episodes).
    #[getter]
    fn curves(&self, py: Python<'_>) -> Curves {
        Curves { blocks: self.policy.borrow(py).about.blocks.clone() }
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
            p.about.run_id,
            p.about.episodes,
            p.about.evaluation.success_rate(),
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
    seed: u64,
    seconds: f64,
    path: Option<PathBuf>,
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
        PyHouse { house: Arc::clone(&self.house.house) }
    }

    /// The training settings as a dict (as stored in the policy file).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        config_dict(py, &self.config)
    }

    /// The master seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Wall seconds of learning and evaluation.
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    /// The policy file written, or ``None`` without ``out``.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    fn __len__(&self) -> usize {
        self.runs.len()
    }

    fn __repr__(&self) -> String {
        format!("Training({} runs, default run {})", self.runs.len(), self.best)
    }
}
