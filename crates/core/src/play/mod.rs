//! Playing episodes: agents and policies, the controllers that evaluation plays (a Q
//! table read greedily, the baselines, the optimum), their shortest paths, the sampled
//! evaluation, the counts of a block of episodes and what a policy sees of another
//! house's chain.

pub(crate) mod block;
pub(crate) mod controller;
pub(crate) mod ends;
pub(crate) mod episode;
pub(crate) mod paths;
pub(crate) mod planner;
pub(crate) mod sampled;
pub(crate) mod view;
