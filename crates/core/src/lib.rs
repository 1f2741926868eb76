//! The house task of the househelper robot (`docs/SPEC.md`), by concept:
//! - `world`: the grid, the layout, the checked house, obstacle sets, situations and
//!   their dense state index, starts, sets of humans;
//! - `dynamics`: one step: the robot's half, the obstacles' walk (sampled and exact),
//!   the sampled step, the exact transitions, seeding;
//! - `dp`: dynamic programming on the exact model: the optimum, exact policy
//!   evaluation, value iteration;
//! - `play`: episodes, controllers, shortest paths, sampled evaluation, block counts;
//! - `learn`: settings and their names, the learners (one [`Learner`] seam, its table
//!   [`LearnerKind`]; Q-learning, the model learner and its estimate), the Q table, the
//!   experience log, memory, runs.
//!
//! Every public item is re-exported here, at the crate's root.
//!
//! ```
//! use househelper_core::{House, Solver};
//!
//! let house = House::default();
//! assert_eq!(house.grid().free_cells().len(), 33);
//! assert_eq!(house.starts().valid_start_count(), 1_309_440);
//! let solution = Solver::new(&house).solve(10);
//! assert!(solution.success_uniform() > 0.0);
//! ```
#![deny(missing_docs)]

mod dp;
mod dynamics;
mod error;
mod learn;
mod play;
mod world;

pub use dp::optimum::{Solution, Solver};
pub use dp::policy_evaluation::{
    EXACT_SECONDS_PER_STATE_STEP, ExactEvaluation, ExactLedger, HumanEnds, NoLedger, Rates, exact_bytes,
    exact_evaluate, exact_evaluate_kept, exact_seconds, house_key,
};
pub use dp::slice_cache::{HumanPhases, PhaseRows, Reading, SlicePolicy, SliceRows, SliceSink, SliceSource};
pub use dp::slice_plan::{HeldPlan, PhasePlan, SlicePlanner};
pub use dp::slices::{HeldPhase, SampledOptimum, SliceSolver, UniformOptimum};
pub use dp::value_iteration::{Criterion, PlanQuery, Planned, SWEEP_REPORT_EVERY, Sweeping, Until};
pub use dynamics::seeding::{RunRng, episode_rng, run_seed, start_of, start_with};
pub use dynamics::step::{Outcome, Step};
pub use dynamics::transitions::Transitions;
pub use dynamics::turns::Turns;
pub use dynamics::walk::{ObstacleLaw, Walk};
pub use dynamics::walks::{GoalWalk, HeadingWalk, HouseWalk, RandomWalk};
pub use error::Error;
pub use learn::ambiguous::{Ambiguous, ReadTurn, Readings};
pub use learn::estimate::{
    Estimate, EstimatedLaw, MOVE_NAMES, PICTURES, PRIOR_WEIGHT, Unexplained, explain_step, seen_headings,
};
pub use learn::experience::{BadLine, ExperienceLog, Frame, frame_line, read_experience, simulate, simulate_episode};
pub use learn::heading::{
    CELL_PRIOR_WEIGHT, CellLaw, HEADING_NAMES, HEADING_PRIOR_WEIGHT, HEADING_TEST_LEVEL, HEADINGS, HeadedCounts,
    HeadingLaw, HeadingTest, PlanLaw, chi_square_survival,
};
pub use learn::learner::{Curve, Learner, Lesson};
pub use learn::memory::{
    DEFAULT_MAX_MEMORY_CAP, EVAL_PLAN_UNITS, EVAL_SECONDS_MOST, PLAN_SECONDS_PER_UNIT, bytes_text, cache_budget,
    check_bytes, check_cache_room, check_memory, default_eval_episodes, default_max_memory, eval_episodes_that_fit,
    eval_planning, parse_bytes, phase_units, plan_bytes, policy_bytes, run_bytes, solver_bytes, thousands, units_of,
};
pub use learn::model_learner::{ModelLearner, PLAN_EVAL_EPISODES, observe_segments, plan_schedule};
pub use learn::model_state::{ModelState, PlanPoint};
pub use learn::q_learning::{BATCH, QLearning};
pub use learn::qtable::{QTable, best_lowest, best_random_tie, max4};
pub use learn::registry::LearnerKind;
pub use learn::run::{LearnerState, Phase, Progress, Run};
pub use learn::runs::{best_run, check_training_memory, continue_runs, evaluate_runs, train, training_bytes};
pub use learn::settings::{
    Count, Decay, Exploration, ExplorationKind, Named, Rewards, Settings, TrainConfig, TrainSpec, check_count,
    check_threads, limits, thread_count,
};
pub use play::block::Block;
pub use play::controller::{Baseline, Controller, Memory, Player};
pub use play::ends::Ends;
pub use play::episode::{Agent, End, Episode, Next, Policy};
pub use play::paths::Paths;
pub use play::planner::{Decision, EXACT_BRANCHING, Outcomes, Planner, PlannerOptions, PlannerSettings};
pub use play::sampled::{EVAL_CHUNK, EVAL_SEED, EvalQuery, EvalSummary, Evaluation, eval_rng, wilson_interval};
pub use play::view::{PolicyView, Sees, exact_evaluate_elsewhere, map_difference};
pub use world::body::Body;
pub use world::geometry::{Action, Cell};
pub use world::grid::Grid;
pub use world::house::{House, MAX_FREE_CELLS, MAX_SIDE};
pub use world::humans::Humans;
pub use world::index::StateIndex;
pub use world::layout::{DEFAULT_LAYOUT_TOML, FurnitureSpec, Layout, MapSpec, ObstaclesSpec, StartSpec, Xy};
pub use world::obstacles::{Bodies, Heading, Obstacles};
pub use world::sets::Sets;
pub use world::start::{StartDistribution, Starts};
pub use world::state::{Parts, Situation, Situations, State};
pub use world::text::OBJECT_LETTERS;

/// A `Result` whose error is this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
