//! The seam of the learners: what every learner is ([`Learner`]: its name, the memory
//! it needs, how it continues a run, what a run of it keeps) and the one table of them
//! ([`LearnerKind`]), from which the command line's and Python's choices come.
//!
//! **To add a learner**: write its `impl Learner` in a file of its own (as
//! `q_learning.rs` and `model_learner.rs` do), then add its variant to [`LearnerKind`]
//! and its row to [`LearnerKind::learner`] here; what it keeps in a run beside the Q
//! table, if anything, is a variant of [`LearnerState`]. The command line, Python, the
//! memory guard, the training pipeline and the pictures go through this table; only
//! the policy file, which keeps the model learner's estimate and plans in tables of
//! their own (`crates/store`), and learning from an experience log, which is the model
//! learner's, name one.

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::House;
use crate::Named;
use crate::Result;
use crate::TrainConfig;
use crate::learn::model_learner::{ModelLearner, ModelState};
use crate::learn::q_learning::QLearning;
use crate::{Estimate, PlanPoint};
use crate::{Progress, Run};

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

/// Which learner a run is: the table of the learners (named on the command line, in
/// Python and in files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnerKind {
    /// The paper's tabular Q-learning (SPEC §5): [`QLearning`].
    #[default]
    Q,
    /// Learns how the obstacles move from what it observes ([`crate::Estimate`]) and
    /// plans on its estimate: [`ModelLearner`].
    Model,
}

impl LearnerKind {
    /// The learner of this kind.
    pub fn learner(self) -> &'static dyn Learner {
        match self {
            LearnerKind::Q => &QLearning,
            LearnerKind::Model => &ModelLearner,
        }
    }

    /// Its name: `q` or `model`.
    pub fn name(self) -> &'static str {
        self.learner().name()
    }
}

impl Named for LearnerKind {
    const ALL: &'static [LearnerKind] = &[LearnerKind::Q, LearnerKind::Model];
    const SETTING: &'static str = "learner";

    fn name(self) -> &'static str {
        self.learner().name()
    }

    fn about(self) -> &'static str {
        self.learner().about()
    }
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
    pub fn on_demand(&self) -> Option<&crate::SlicePolicy> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_each_learner_once() {
        let names: Vec<&str> = LearnerKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names, ["q", "model"]);
        for &kind in LearnerKind::ALL {
            assert_eq!(LearnerKind::from_name(kind.name()), Some(kind));
            // The name in files is serde's.
            assert_eq!(serde_json::to_value(kind).unwrap(), kind.name());
        }
        assert_eq!(LearnerKind::from_name("deep"), None);
        assert_eq!(LearnerKind::choices(), "q, model");
    }
}
