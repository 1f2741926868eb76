//! Dynamic programming on the exact model: the finite-horizon optimum (the solver, of
//! the whole table or by slices),
//! the exact evaluation of a policy, and value iteration of the discounted task on any
//! obstacle law (the model learner's planner, of the whole table or by slices).

pub(crate) mod backup;
pub(crate) mod optimum;
pub(crate) mod policy_evaluation;
pub(crate) mod slice_cache;
pub(crate) mod slice_plan;
pub(crate) mod slices;
pub(crate) mod value_iteration;
