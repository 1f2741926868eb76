//! Playing episodes: agents and policies, the controllers that evaluation plays (a Q
//! table read greedily, the baselines, the optimum), their shortest paths, the sampled
//! evaluation and the counts of a block of episodes.

pub(crate) mod block;
pub(crate) mod controller;
pub(crate) mod ends;
pub(crate) mod episode;
pub(crate) mod paths;
pub(crate) mod sampled;
