//! Learning: the settings of a training, the learners (the [`crate::Learner`] seam in
//! `learner.rs`, a run of one in `run.rs`; Q-learning, the model learner with its
//! estimate of the obstacles' law; their table in `registry.rs`, above them all), the Q
//! table, the experience log, the memory guard and the runs of a training.

pub(crate) mod ambiguous;
pub(crate) mod estimate;
pub(crate) mod experience;
pub(crate) mod heading;
pub(crate) mod learner;
pub(crate) mod memory;
pub(crate) mod model_learner;
pub(crate) mod model_state;
pub(crate) mod q_learning;
pub(crate) mod qtable;
pub(crate) mod registry;
pub(crate) mod run;
pub(crate) mod runs;
pub(crate) mod settings;
