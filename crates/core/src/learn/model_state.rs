//! What a run of the model learner keeps beside its Q table ([`ModelState`]): its
//! estimate of the obstacles' law, its plans ([`PlanPoint`]) and, planned on demand,
//! its last plan's policy.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::{Estimate, Evaluation, SlicePolicy};

/// One plan of a model run: how much experience it had, what planning took and how the
/// planned policy did (greedy, on [`crate::PLAN_EVAL_EPISODES`] episodes with [`crate::EVAL_SEED`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanPoint {
    /// Episodes of experience so far.
    pub episodes: u64,
    /// Obstacle turns observed so far.
    pub observations: f64,
    /// Value-iteration sweeps.
    pub sweeps: u32,
    /// Seconds of planning.
    pub seconds: f64,
    /// The planned policy's evaluation.
    pub evaluation: Evaluation,
}

/// What a model run keeps beside its Q table: its estimate of the obstacles' law (what
/// it continues from), its plans (its learning curve) and, planned on demand, its last
/// plan's policy (in place of a Q table).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelState {
    /// The counts of every obstacle move it saw.
    pub estimate: Estimate,
    /// Its plans, in order.
    pub plans: Vec<PlanPoint>,
    /// Planned on demand ([`crate::TrainConfig::on_demand`]): the last plan, with the slices
    /// its evaluations met in its cache.
    pub on_demand: Option<Arc<SlicePolicy>>,
}

impl ModelState {
    /// Planned on demand: fills the last plan's point in with the run's evaluation
    /// `evaluation`, which planned the slices it met, and with the sweeps and the
    /// `seconds` that took.
    pub fn evaluated(&mut self, evaluation: Evaluation, seconds: f64) {
        let Some(policy) = &self.on_demand else { return };
        if let Some(last) = self.plans.last_mut() {
            *last = PlanPoint { sweeps: policy.sweeps(), seconds, evaluation, ..*last };
        }
    }
}
