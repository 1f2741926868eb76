//! The one training pipeline of the command line and Python: check, train the runs on
//! a thread pool, evaluate each greedily, choose the default run, write the policy
//! file. The front-ends only translate their arguments into a [`crate::TrainRequest`],
//! whose check makes the [`Pipeline`], and show the result.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use househelper_core::{
    BadLine, EVAL_SEED, Evaluation, House, Humans, LearnerKind, Progress, Run, TrainConfig, TrainSpec, best_run,
    check_count, check_threads, check_training_memory, continue_runs, evaluate_runs, limits, read_experience,
    thread_count,
};

use crate::{PolicyFile, RunRecord, check_output, save};

/// What can stop a training.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A setting out of range, or a house the settings do not fit.
    #[error(transparent)]
    Config(#[from] househelper_core::Error),
    /// Arguments that do not go together (see [`crate::TrainRequest::check`]).
    #[error("{0}")]
    Refused(String),
    /// The policy file to resume, or the one to write.
    #[error(transparent)]
    Store(#[from] crate::Error),
    /// The policy file to resume could not be read.
    #[error("cannot resume from `{file}`")]
    Resume {
        /// The file.
        file: PathBuf,
        /// Why.
        source: crate::Error,
    },
    /// The experience log could not be opened or read (missing, unreadable).
    #[error("cannot read the experience log `{file}`: {source}")]
    ExperienceIo {
        /// The log.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The experience log is not one (a binary file), has (strict) a bad line, or
    /// holds no step of the house.
    #[error("cannot learn from the experience log `{file}`: {reason}")]
    Experience {
        /// The log.
        file: PathBuf,
        /// Why.
        reason: String,
    },
    /// The worker threads could not be started.
    #[error("cannot start worker threads: {0}")]
    Threads(String),
    /// Stopped by a signal with [`OnStop::Discard`]: nothing was evaluated or written.
    #[error("the training was stopped before its end; nothing was written")]
    Stopped,
}

/// What to do with runs stopped by the stop flag before their last episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnStop {
    /// Evaluate them and write them, marked interrupted (the command line).
    Save,
    /// Give up: evaluate and write nothing, return [`TrainError::Stopped`] (Python,
    /// where Ctrl-C raises `KeyboardInterrupt`).
    Discard,
}

/// What a front-end is told while a training goes on. Both methods default to nothing.
pub trait Watch: Sync {
    /// After each batch of a run's episodes, and when a model run's plan begins and
    /// when it is made ([`Progress::phase`]).
    fn progress(&self, _progress: &Progress) {}
    /// Once learning is over, before the evaluation; `interrupted` when the stop flag
    /// stopped a run.
    fn learned(&self, _interrupted: bool) {}
    /// Once the runs are evaluated, before the policy file `out` is written.
    fn saving(&self, _out: &Path) {}
}

/// A [`Watch`] that shows nothing.
pub struct Silent;

impl Watch for Silent {}

/// A training ready to run: the house, each run with its settings, and where the
/// result goes. Made by [`crate::TrainRequest::check`], which checks everything
/// (settings, memory, the output path) before anything is learned.
pub struct Pipeline {
    /// The episodes of a camera's log the (model) runs learn from instead of playing.
    experience: Option<Experience>,
    house: House,
    runs: Vec<(Run, TrainConfig)>,
    masters: Vec<u64>,
    episodes: u64,
    eval_episodes: u64,
    threads: usize,
    out: Option<PathBuf>,
    replace: bool,
    resumed_from: Option<PathBuf>,
}

impl Pipeline {
    /// New runs of `spec` on `house`, written to `out` if given (an existing file
    /// only with `force`, and only if it is a policy file). With `humans` (not all of
    /// them), the runs learn the parts of those humans only: the memory limit applies
    /// to those parts, and `out` becomes a part of the training, which
    /// [`crate::merge`] makes whole with the parts of the other humans.
    pub(crate) fn fresh(
        house: House,
        spec: &TrainSpec,
        humans: Option<Humans>,
        out: Option<PathBuf>,
        force: bool,
    ) -> Result<Pipeline, TrainError> {
        let humans = humans.filter(|h| !h.is_all());
        let config = spec.check(&house, humans.as_ref())?;
        if let Some(out) = &out {
            check_output(out, force)?;
        }
        let runs = (0..spec.seeds)
            .map(|i| {
                if config.on_demand {
                    (Run::on_demand(spec.seed, i), config)
                } else {
                    (Run { humans: humans.clone(), ..Run::new(&house, config.learner, spec.seed, i) }, config)
                }
            })
            .collect();
        Ok(Pipeline {
            experience: None,
            house,
            runs,
            masters: vec![spec.seed; spec.seeds as usize],
            episodes: spec.episodes,
            eval_episodes: spec.eval_episodes,
            threads: thread_count(spec.threads),
            out,
            replace: force,
            resumed_from: None,
        })
    }

    /// Every run of the policy file `file`, exactly as its training left it, for
    /// `episodes` more episodes each; written back to `file`, or to `out` (an existing
    /// other file only with `force`, and only if it is a policy file).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn resume(
        file: &Path,
        episodes: u64,
        threads: Option<u32>,
        eval_episodes: u64,
        max_memory: Option<u64>,
        out: Option<&Path>,
        force: bool,
    ) -> Result<Pipeline, TrainError> {
        check_count("episodes", episodes, limits::MAX_EPISODES)?;
        check_threads(threads)?;
        check_count("evaluation episodes", eval_episodes, limits::MAX_EPISODES)?;
        let unreadable = |source| TrainError::Resume { file: file.to_owned(), source };
        let policy = PolicyFile::open(file).map_err(unreadable)?;
        let house = policy.house().clone();
        let limit = max_memory.unwrap_or_else(househelper_core::default_max_memory);
        // The runs may be of several learners: each is held to the most memory any needs.
        let learner = policy.runs().iter().map(|r| r.config.learner).max_by_key(|l| l.learner().extra_bytes(&house));
        check_training_memory(&house, policy.runs().len() as u32, learner.unwrap_or_default(), None, limit)?;
        let mut runs = Vec::with_capacity(policy.runs().len());
        let mut masters = Vec::with_capacity(policy.runs().len());
        for info in policy.runs() {
            runs.push((policy.load_run(info.run_id).map_err(unreadable)?, info.config));
            masters.push(info.master_seed);
        }
        let out = out.map_or_else(|| file.to_owned(), Path::to_owned);
        let replace = force || same_file(&out, file);
        check_output(&out, replace)?;
        Ok(Pipeline {
            experience: None,
            house,
            runs,
            masters,
            episodes,
            eval_episodes,
            threads: thread_count(threads),
            out: Some(out),
            replace,
            resumed_from: Some(file.to_owned()),
        })
    }

    /// One model run of `spec`'s settings that learns from the experience log at `log`
    /// instead of playing episodes (`spec.episodes` is not used: the log's episodes are
    /// the experience). Bad lines are skipped and counted, or with `strict` refused
    /// naming the first.
    pub(crate) fn from_experience(
        house: House,
        spec: &TrainSpec,
        log: &Path,
        strict: bool,
        out: Option<PathBuf>,
        force: bool,
    ) -> Result<Pipeline, TrainError> {
        let spec = TrainSpec {
            settings: househelper_core::Settings { learner: LearnerKind::Model, ..spec.settings },
            seeds: 1,
            ..*spec
        };
        let mut pipeline = Pipeline::fresh(house, &spec, None, out, force)?;
        let refused = |reason: String| TrainError::Experience { file: log.to_owned(), reason };
        let unreadable = |source| TrainError::ExperienceIo { file: log.to_owned(), source };
        let file = std::fs::File::open(log).map_err(unreadable)?;
        let read = read_experience(&pipeline.house, std::io::BufReader::new(file), strict).map_err(|e| match e {
            househelper_core::Error::ExperienceRead { line, reason } => {
                refused(format!("the reader failed after line {line}: {reason}"))
            }
            e => refused(e.to_string()),
        })?;
        if !read.segments.iter().any(|s| s.len() > 1) {
            let first = read.bad.first().map_or_else(String::new, |b| format!("; the first bad one: {b}"));
            return Err(refused(format!(
                "it holds no step of this house ({} line(s), {} bad{first})",
                read.lines,
                read.bad.len()
            )));
        }
        let mut episodes: Vec<u64> = read.segments.iter().filter_map(|s| s.first().map(|f| f.episode)).collect();
        episodes.dedup();
        let segments = read.segments.iter().map(|s| s.iter().map(|f| f.parts).collect()).collect();
        pipeline.episodes = episodes.len() as u64;
        pipeline.experience = Some(Experience { segments, episodes: episodes.len() as u64, bad: read.bad });
        Ok(pipeline)
    }

    /// The log's lines that were skipped as bad, when learning from one.
    pub fn bad_lines(&self) -> Option<&[BadLine]> {
        self.experience.as_ref().map(|e| e.bad.as_slice())
    }

    /// The house the runs learn in.
    pub fn house(&self) -> &House {
        &self.house
    }

    /// How many runs there are.
    pub fn run_count(&self) -> u32 {
        self.runs.len() as u32
    }

    /// The policy file the result is written to, if any.
    pub fn out(&self) -> Option<&Path> {
        self.out.as_deref()
    }

    /// Episodes each run plays.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Greedy evaluation episodes per run, played once learning is over.
    pub fn eval_episodes(&self) -> u64 {
        self.eval_episodes
    }

    /// Whether the runs' policies are planned on demand (their evaluation plans the
    /// slices it meets).
    pub fn on_demand(&self) -> bool {
        self.runs.iter().any(|(_, config)| config.on_demand)
    }

    /// Plays the runs on a pool of the configured threads (their results do not depend
    /// on it), stopping at the next batch once `stop` is set; evaluates each greedily
    /// on the evaluation episodes with [`EVAL_SEED`]; chooses the default run; writes
    /// the policy file if there is one to write. With [`OnStop::Discard`], a stopped
    /// training returns [`TrainError::Stopped`] instead.
    pub fn run(self, stop: &AtomicBool, watch: &dyn Watch, on_stop: OnStop) -> Result<Trained, TrainError> {
        let Pipeline {
            experience,
            house,
            mut runs,
            masters,
            episodes,
            eval_episodes,
            threads,
            out,
            replace,
            resumed_from,
        } = self;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| TrainError::Threads(e.to_string()))?;
        let clock = Instant::now();
        match &experience {
            Some(log) => pool.install(|| {
                for (run, config) in &mut runs {
                    run.learn_from_log(&house, config, &log.segments, log.episodes, &|p| watch.progress(p));
                }
            }),
            None => pool.install(|| continue_runs(&house, &mut runs, episodes, stop, &|p| watch.progress(p)))?,
        }
        let train_seconds = clock.elapsed().as_secs_f64();
        let (runs, configs): (Vec<Run>, Vec<TrainConfig>) = runs.into_iter().unzip();
        let interrupted = runs.iter().any(|r| r.interrupted);
        watch.learned(interrupted);
        // A stop that came after the runs' last look at the flag counts too: with
        // `Discard`, nothing is evaluated or written once it is set.
        if on_stop == OnStop::Discard && (interrupted || stop.load(Ordering::Relaxed)) {
            return Err(TrainError::Stopped);
        }
        let clock = Instant::now();
        let evaluations = pool.install(|| evaluate_runs(&house, &runs, &configs, eval_episodes, EVAL_SEED));
        let eval_seconds = clock.elapsed().as_secs_f64();
        // A run planned on demand planned the slices its evaluation met: that is its plan.
        let mut runs = runs;
        for (run, &e) in runs.iter_mut().zip(&evaluations) {
            if let househelper_core::LearnerState::Model(m) = &mut run.state {
                m.evaluated(e, clock.elapsed().as_secs_f64());
            }
        }
        let best = best_run(&evaluations);
        let save_seconds = match &out {
            Some(out) => {
                watch.saving(out);
                let clock = Instant::now();
                let records = RunRecord::of_training(&runs, &evaluations, &configs, &masters, eval_episodes, EVAL_SEED);
                save(out, &house, &records, replace)?;
                Some(clock.elapsed().as_secs_f64())
            }
            None => None,
        };
        Ok(Trained {
            house,
            runs,
            configs,
            masters,
            evaluations,
            best,
            episodes,
            eval_episodes,
            train_seconds,
            eval_seconds,
            save_seconds,
            out,
            resumed_from,
            interrupted,
            bad_lines: experience.map(|e| e.bad),
        })
    }
}

/// A log's episodes, read and checked.
struct Experience {
    segments: Vec<Vec<househelper_core::Parts>>,
    episodes: u64,
    bad: Vec<BadLine>,
}

/// What a training produced.
#[derive(Debug)]
pub struct Trained {
    /// The house.
    pub house: House,
    /// The runs, by index.
    pub runs: Vec<Run>,
    /// Each run's settings.
    pub configs: Vec<TrainConfig>,
    /// Each run's master seed.
    pub masters: Vec<u64>,
    /// Each run's greedy evaluation.
    pub evaluations: Vec<Evaluation>,
    /// The index of the default run (the best evaluation).
    pub best: usize,
    /// Episodes each run was asked to play in this training.
    pub episodes: u64,
    /// Greedy evaluation episodes per run.
    pub eval_episodes: u64,
    /// Seconds of learning.
    pub train_seconds: f64,
    /// Seconds of the greedy evaluations (for a policy planned on demand, with the
    /// planning of the slices they met).
    pub eval_seconds: f64,
    /// Seconds of writing the policy file, if one was written.
    pub save_seconds: Option<f64>,
    /// The policy file written, if any.
    pub out: Option<PathBuf>,
    /// The policy file the runs were resumed from, if they were.
    pub resumed_from: Option<PathBuf>,
    /// Whether the stop flag stopped a run.
    pub interrupted: bool,
    /// The bad lines skipped, when the run learned from an experience log.
    pub bad_lines: Option<Vec<BadLine>>,
}

/// Whether two paths name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use househelper_core::Settings;

    fn spec() -> TrainSpec {
        TrainSpec {
            episodes: 2000,
            eval_episodes: 50,
            settings: Settings { block: 300, ..Settings::DEFAULT },
            ..TrainSpec::DEFAULT
        }
    }

    #[test]
    fn a_training_is_evaluated_and_saved() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("p.sqlite");
        let pipeline =
            Pipeline::fresh(House::default(), &TrainSpec { seeds: 2, ..spec() }, None, Some(out.clone()), false);
        let trained = pipeline.unwrap().run(&AtomicBool::new(false), &Silent, OnStop::Discard).unwrap();
        assert!(!trained.interrupted && trained.runs.len() == 2 && trained.evaluations.len() == 2);
        assert_eq!(trained.evaluations[0].episodes, 50);
        let file = PolicyFile::open(&out).unwrap();
        assert_eq!(file.default_run().run_id as usize, trained.best);
        assert_eq!(file.runs().len(), 2);
    }

    #[test]
    fn a_stopped_training_is_saved_or_discarded_as_asked() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("p.sqlite");
        let stopped = AtomicBool::new(true);
        let pipeline = Pipeline::fresh(House::default(), &spec(), None, Some(out.clone()), false).unwrap();
        assert!(matches!(pipeline.run(&stopped, &Silent, OnStop::Discard), Err(TrainError::Stopped)));
        assert!(!out.exists(), "nothing written");
        let pipeline = Pipeline::fresh(House::default(), &spec(), None, Some(out.clone()), false).unwrap();
        let trained = pipeline.run(&stopped, &Silent, OnStop::Save).unwrap();
        assert!(trained.interrupted && trained.runs[0].episodes == 0);
        assert!(PolicyFile::open(&out).unwrap().runs()[0].interrupted);
    }

    #[test]
    fn everything_is_checked_before_anything_is_learned() {
        let dir = tempfile::tempdir().unwrap();
        let existing = dir.path().join("p.sqlite");
        std::fs::write(&existing, b"not a policy file").unwrap();
        let bad = TrainSpec { seeds: 0, ..spec() };
        assert!(matches!(Pipeline::fresh(House::default(), &bad, None, None, false), Err(TrainError::Config(_))));
        let refused = Pipeline::fresh(House::default(), &spec(), None, Some(existing.clone()), true);
        assert!(matches!(refused, Err(TrainError::Store(_))), "only a policy file is replaced");
        assert_eq!(std::fs::read(&existing).unwrap(), b"not a policy file");
        let missing = dir.path().join("missing.sqlite");
        let err = Pipeline::resume(&missing, 10, None, 10, None, None, false).err().unwrap();
        assert_eq!(err.to_string(), format!("cannot resume from `{}`", missing.display()));
        assert!(std::error::Error::source(&err).unwrap().to_string().contains("does not exist"));
    }
}
