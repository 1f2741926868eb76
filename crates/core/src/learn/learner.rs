//! The seam of the learners: what every learner is ([`Learner`]: its name, the memory
//! it needs, how it continues a run, what a run of it keeps), what it is asked to do
//! ([`Lesson`]) and what its learning curve is ([`Curve`]). It names no learner: the
//! table of them is `registry.rs`, above both this seam and its implementations.
//!
//! What a learner keeps in a run beside the Q table, if anything, is a variant of
//! [`LearnerState`] (`run.rs`).

use std::sync::atomic::AtomicBool;

use crate::Estimate;
use crate::House;
use crate::Result;
use crate::TrainConfig;
use crate::learn::model_state::PlanPoint;
use crate::learn::run::{LearnerState, Progress, Run};

/// A learner: experience in, Q values out.
pub trait Learner: Sync {
    /// Its name on the command line, in Python and in files.
    fn name(&self) -> &'static str;

    /// What it does, in one line (the command line's help of its choice).
    fn about(&self) -> &'static str;

    /// Refuses settings this learner cannot learn with, beyond those every learner
    /// checks ([`TrainConfig::check`] calls it after its own range checks).
    fn check(&self, _config: &TrainConfig) -> Result<()> {
        Ok(())
    }

    /// Bytes one run of it needs beside its Q table, visited marks and a batch of starts
    /// ([`crate::run_bytes`]).
    fn extra_bytes(&self, _house: &House) -> u64 {
        0
    }

    /// What a run's memory holds, for the memory guard's message.
    fn memory(&self) -> &'static str;

    /// What a fresh run of it keeps beside its Q table and curves.
    fn fresh(&self) -> LearnerState {
        LearnerState::QLearning
    }

    /// What a run read back from a policy file keeps, from what the file recorded of it
    /// (the model learner's estimate and plans; nothing for Q-learning).
    fn restore(&self, _estimate: Option<Estimate>, _plans: Vec<PlanPoint>) -> LearnerState {
        self.fresh()
    }

    /// Plays `lesson.episodes` more episodes of `run` (from `run.episodes` on), learning;
    /// stops early (marking the run interrupted; otherwise it is marked not interrupted)
    /// once `lesson.stop` is set, and calls `lesson.progress` after each batch of
    /// episodes. A run continued in several calls is the same as in one (the model
    /// learner's plans to within their tolerance).
    fn continue_run(&self, run: &mut Run, lesson: &Lesson<'_>);

    /// Its settings in one line (the summary of `househelper train` and the learning
    /// curves' subtitle).
    fn describe(&self, config: &TrainConfig) -> String;

    /// What its learning curve is.
    fn curve(&self) -> Curve;
}

/// What a learner is asked to do with a run: so many more episodes in a house, with a
/// run's settings, stopping once `stop` is set and telling `progress` after each batch.
#[derive(Clone, Copy)]
pub struct Lesson<'a> {
    /// The house.
    pub house: &'a House,
    /// The run's settings.
    pub config: &'a TrainConfig,
    /// Episodes to play.
    pub episodes: u64,
    /// Looked at before each batch of episodes (and each sweep of a plan).
    pub stop: &'a AtomicBool,
    /// Called after each batch.
    pub progress: &'a (dyn Fn(&Progress) + Sync),
}

/// What a learner's learning curve is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curve {
    /// The blocks of the episodes it learns from (Q-learning).
    Blocks,
    /// Its plans' greedy evaluations against its episodes of experience (the model
    /// learner, whose blocks count episodes of random experience).
    Plans,
}
