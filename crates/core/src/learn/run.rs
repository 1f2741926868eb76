//! One learning run ([`Run`]): its seed, Q table, curves and what its learner keeps
//! ([`LearnerState`]), and what it tells while it learns ([`Progress`], [`Phase`]);
//! the run every learner continues.

use std::time::Instant;

use crate::Block;
use crate::Humans;
use crate::QTable;
use crate::Sweeping;
use crate::learn::model_state::{ModelState, PlanPoint};
use crate::{Estimate, SlicePolicy};

/// One learning run: its seed, Q table, curves and what its learner keeps.
#[derive(Debug, Clone)]
pub struct Run {
    /// Its index among the runs of one training (0-based).
    pub index: u32,
    /// The seed its episodes' starts and generators derive from (see [`crate::episode_rng`]), itself
    /// derived from the master seed and the index.
    pub seed: u64,
    /// What it learned.
    pub q: QTable,
    /// One entry per block of episodes, in order.
    pub blocks: Vec<Block>,
    /// Episodes played.
    pub episodes: u64,
    /// Steps taken.
    pub steps: u64,
    /// Seconds spent learning.
    pub seconds: f64,
    /// Whether learning was stopped before the requested episodes.
    pub interrupted: bool,
    /// What its learner keeps beside the table and the curves (nothing for
    /// Q-learning; the model learner's estimate and plans).
    pub state: LearnerState,
    /// The humans whose parts of the table it learns (`None`: all). The episodes whose
    /// start has another human are skipped: not played, not counted in its blocks or
    /// steps. So each of its parts is the same bits as in a run of every human, and the
    /// counts of runs of disjoint sets of humans add up to that run's.
    pub humans: Option<Humans>,
}

/// What a progress callback is told after each batch of episodes, and (the model
/// learner) when a plan begins and when it is made.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// The run.
    pub run: u32,
    /// Episodes of this run played in this call, so far.
    pub episodes: u64,
    /// Steps of this run taken in this call, so far.
    pub steps: u64,
    /// The latest block so far (possibly partial).
    pub block: Block,
    /// What the run is doing now.
    pub phase: Phase,
}

/// What a run is doing when it reports its [`Progress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// Playing episodes (learning, or the model learner's experience).
    Playing,
    /// Planning by value iteration on the estimate of `episodes` episodes of the run
    /// in all (the model learner): reported when the plan begins, then as it sweeps
    /// (at most every [`crate::SWEEP_REPORT_EVERY`]) with how far it has come.
    Planning {
        /// The run's episodes the estimate is made of.
        episodes: u64,
        /// How far the plan has come (`None` when it begins).
        sweeping: Option<Sweeping>,
    },
    /// A plan is made; its greedy evaluation for the learning curve follows.
    Planned {
        /// Sweeps made.
        sweeps: u32,
        /// The largest change of a value in the last sweep but one.
        change: f64,
        /// Seconds spent planning.
        seconds: f64,
    },
}

/// What a run keeps for its learner beside its Q table and curves: what the learner
/// continues from and the policy file records.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum LearnerState {
    /// Q-learning keeps nothing more: its table is all it learns.
    #[default]
    QLearning,
    /// The model learner's estimate of the obstacles' law and its plans (boxed: the
    /// estimate's counts are 640 bytes).
    Model(Box<ModelState>),
}

impl LearnerState {
    /// The model learner's estimate (`None` for another learner).
    pub fn estimate(&self) -> Option<&Estimate> {
        match self {
            LearnerState::Model(m) => Some(&m.estimate),
            LearnerState::QLearning => None,
        }
    }

    /// The policy planned on demand of a model run that plans so (`None` otherwise).
    pub fn on_demand(&self) -> Option<&SlicePolicy> {
        match self {
            LearnerState::Model(m) => m.on_demand.as_deref(),
            LearnerState::QLearning => None,
        }
    }

    /// The model learner's plans, in order (empty for another learner).
    pub fn plans(&self) -> &[PlanPoint] {
        match self {
            LearnerState::Model(m) => &m.plans,
            LearnerState::QLearning => &[],
        }
    }
}

impl Run {
    /// Whether the run learns the part of human `human`.
    #[inline]
    pub fn learns(&self, human: u32) -> bool {
        self.humans.as_ref().is_none_or(|h| h.contains(human))
    }

    /// Begins a call that learns (the run is no longer interrupted).
    pub(crate) fn begin(&mut self) -> Call {
        self.interrupted = false;
        Call { clock: Instant::now(), episodes: self.episodes, steps: self.steps }
    }

    /// The progress of `call` so far.
    pub(crate) fn progress(&self, call: &Call) -> Progress {
        Progress {
            run: self.index,
            episodes: self.episodes - call.episodes,
            steps: self.steps - call.steps,
            block: self.blocks.last().copied().unwrap_or_default(),
            phase: Phase::Playing,
        }
    }

    /// Ends `call`: its seconds count to the run's.
    pub(crate) fn end(&mut self, call: &Call) {
        self.seconds += call.clock.elapsed().as_secs_f64();
    }
}

/// A call that learns on a run: when it began, and the run's counts then (what its
/// progress counts from).
pub(crate) struct Call {
    clock: Instant,
    episodes: u64,
    steps: u64,
}
