//! The table of the learners ([`LearnerKind`]), from which the command line's and
//! Python's choices come, and what goes through it: a fresh run of a kind
//! ([`Run::new`]). It sits above the seam ([`crate::Learner`], `learner.rs`) and its
//! implementations (`q_learning.rs`, `model_learner.rs`), which know nothing of it.
//!
//! **To add a learner**: write its `impl Learner` in a file of its own, then add its
//! variant to [`LearnerKind`] and its row to [`LearnerKind::learner`] here. The command
//! line, Python, the memory guard, the training pipeline and the pictures go through
//! this table; only the policy file, which keeps the model learner's estimate and plans
//! in tables of their own (`crates/store`), and learning from an experience log, which
//! is the model learner's, name one.

use serde::{Deserialize, Serialize};

use crate::House;
use crate::Named;
use crate::QTable;
use crate::learn::learner::Learner;
use crate::learn::model_learner::ModelLearner;
use crate::learn::q_learning::QLearning;
use crate::learn::run::Run;
use crate::run_seed;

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

impl Run {
    /// A fresh run of `learner`: all Q values 0 over the index of the house's policy
    /// ([`House::policy_house`]), seeded from `(master, index)`.
    pub fn new(house: &House, learner: LearnerKind, master: u64, index: u32) -> Run {
        Run {
            index,
            seed: run_seed(master, index),
            q: QTable::new(house.policy_view().state_count()),
            blocks: Vec::new(),
            episodes: 0,
            steps: 0,
            seconds: 0.0,
            interrupted: false,
            state: learner.learner().fresh(),
            humans: None,
        }
    }

    /// A fresh run of the model learner planned on demand: no Q table (its policy is
    /// planned by slices, [`crate::ModelState::on_demand`]), seeded as [`Run::new`].
    pub fn on_demand(master: u64, index: u32) -> Run {
        Run {
            index,
            seed: run_seed(master, index),
            q: QTable::new(0),
            blocks: Vec::new(),
            episodes: 0,
            steps: 0,
            seconds: 0.0,
            interrupted: false,
            state: LearnerKind::Model.learner().fresh(),
            humans: None,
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
