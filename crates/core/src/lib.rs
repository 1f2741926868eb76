//! The house task of the househelper robot: the grid model, situations and their
//! dense state index, the sampled step and the exact transition model of
//! `docs/SPEC.md`, and the finite-horizon solver.
//!
//! ```
//! use househelper_core::{House, Solver};
//!
//! let house = House::default();
//! assert_eq!(house.free_cells().len(), 33);
//! assert_eq!(house.valid_start_count(), 1_309_440);
//! let solution = Solver::new(&house).solve(10);
//! assert!(solution.success_uniform() > 0.0);
//! ```
#![deny(missing_docs)]

mod block;
mod config;
mod controller;
mod episode;
mod error;
mod estimate;
mod eval;
mod exact;
mod experience;
mod geometry;
mod house;
mod humans;
mod layout;
mod memory;
mod model;
mod model_learner;
mod plan;
mod planner;
mod qtable;
mod runs;
mod seeding;
mod solver;
mod start;
mod step;
mod train;

pub use block::Block;
pub use config::{
    Decay, Exploration, ExplorationKind, Learner, Rewards, Settings, TrainConfig, TrainSpec, check_count,
    check_threads, limits, thread_count,
};
pub use controller::{Baseline, Controller, Memory, Player};
pub use episode::{Agent, End, Episode, Next, Policy};
pub use error::Error;
pub use estimate::{Estimate, EstimatedLaw, MOVE_NAMES, PICTURES, PRIOR_WEIGHT, Unexplained, explain_step};
pub use eval::{
    EVAL_CHUNK, EVAL_SEED, Evaluation, eval_rng, evaluate, evaluate_controller, evaluate_controller_humans,
    evaluate_humans, wilson_interval,
};
pub use exact::{ExactEvaluation, Rates, exact_evaluate};
pub use experience::{BadLine, ExperienceLog, Frame, frame_line, read_experience, simulate, simulate_episode};
pub use geometry::{Action, Cell};
pub use house::{House, MoveLaw, OBJECT_LETTERS, Obstacles, Parts, Situation, SpecLaw, State};
pub use humans::Humans;
pub use layout::{DEFAULT_LAYOUT_TOML, FurnitureSpec, Layout, ObstaclesSpec, StartSpec, Xy};
pub use memory::{
    bytes_text, check_memory, default_max_memory, exact_bytes, parse_bytes, plan_bytes, policy_bytes, run_bytes,
    solver_bytes, thousands,
};
pub use model::Transitions;
pub use model_learner::{PLAN_EVAL_EPISODES, PlanPoint, observe_segments, plan_schedule};
pub use planner::{Criterion, Planned, Until, plan, plan_or_stop};
pub use qtable::{QTable, best_lowest, best_random_tie, max4};
pub use runs::{best_run, check_part_memory, check_table_memory, evaluate_runs, training_bytes};
pub use seeding::{RunRng, episode_rng, run_seed, start_of, start_with};
pub use solver::{Solution, Solver};
pub use start::StartDistribution;
pub use step::{Outcome, Step};
pub use train::{BATCH, Progress, Run, continue_runs, train};

/// A `Result` whose error is this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
