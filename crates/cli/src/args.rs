//! The command-line grammar (clap derive): every command, flag and its help text.

use std::path::PathBuf;

use clap::{ArgMatches, Args, Parser, Subcommand};

use househelper_core::{
    Decay, ExplorationKind, LearnerKind, PlannerOptions, PlannerSettings, Settings, StartDistribution, TrainSpec,
    limits, parse_bytes,
};
use househelper_store::TrainRequest;

use crate::parse::{
    BallAt, Floor, cell_px_parser, choice, count, count_u32, parse_ball, parse_floor, parse_size, parse_xy,
};

/// Teach a household robot to fetch a ball and bring it to a person while a moving
/// obstacle wanders the house (tabular Q-learning, SQLite policy files).
#[derive(Debug, Parser)]
#[command(name = "househelper", version, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print a house layout as TOML (or as a plan), after checking it.
    Layout(LayoutArgs),
    /// Learn the house task (tabular Q-learning, or the model learner) and write a SQLite policy file.
    Train(Box<TrainArgs>),
    /// Compute the best success probability any policy can reach (exact dynamic
    /// programming over the transition model, one (human, ball) slice at a time: any
    /// house whose slice fits in memory).
    Solve(SolveArgs),
    /// Evaluate a policy file or a baseline: sampled rates with 95% intervals, the exact
    /// success probability, path efficiency, never-visited states met.
    Eval(EvalArgs),
    /// Compare the baselines, a learned policy and the optimum in one table, from
    /// uniform starts and from the layout's start; with --walks or --layouts, policy
    /// files on each walk of their map beside each walk's optimum (the robustness table).
    Compare(CompareArgs),
    /// Draw the learning curves of a policy file's runs, or compare learners over several files (--versus); PNG or SVG.
    Plot(PlotArgs),
    /// Draw the house as a plan with a situation (PNG or SVG), or print it as text.
    Render(RenderArgs),
    /// Play one episode with a policy file's greedy policy or a baseline, and draw it
    /// (GIF, PNG, SVG) or print it step by step.
    Replay(ReplayArgs),
    /// Play episodes with a baseline or a policy file's greedy policy and write what a
    /// ceiling camera sees, a frame a step, as an experience log (JSON lines).
    Simulate(SimulateArgs),
    /// Merge the parts of one training (`train --humans`) into its policy file: the
    /// same Q values, curves and evaluation as the whole training, bit for bit.
    Merge(MergeArgs),
    /// Plan (human, ball) slices of a policy planned on demand (`train --learner model
    /// --on-demand`, or a house whose whole table does not fit) and add them to the
    /// file, so that plain SQL through its `policy` view answers for them.
    Plan(PlanArgs),
}

/// `househelper plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The policy file planned on demand; each slice is committed into it as soon as it is planned.
    #[arg(value_name = "POLICY")]
    pub file: PathBuf,
    /// The humans' cells (X,Y) whose slices to plan, each with every ball of --balls.
    #[arg(long, value_name = "X,Y", value_delimiter = ' ', num_args = 1.., value_parser = parse_xy, required_unless_present = "all")]
    pub humans: Vec<(i64, i64)>,
    /// The balls' cells (X,Y, ball cells) of the slices to plan.
    #[arg(long, value_name = "X,Y", value_delimiter = ' ', num_args = 1.., value_parser = parse_xy, required_unless_present = "all")]
    pub balls: Vec<(i64, i64)>,
    /// Plan every (human, ball) slice of the house.
    #[arg(long, conflicts_with_all = ["humans", "balls"])]
    pub all: bool,
    /// The run whose slices to plan [default: the default run].
    #[arg(long, allow_negative_numbers = true)]
    pub run: Option<i64>,
    /// The memory the slice cache may take (12G, 512M, ...) [default: half of this
    /// machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `househelper merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The parts: files written by `househelper train --humans` with the same house,
    /// settings and seed, together covering every human exactly once.
    #[arg(value_name = "PART", required = true)]
    pub parts: Vec<PathBuf>,
    /// The policy file to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Replace --out if it exists (only if it is a househelper policy file).
    #[arg(long)]
    pub force: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `househelper layout`.
#[derive(Debug, Args)]
pub struct LayoutArgs {
    /// A layout TOML file to check and print.
    #[arg(value_name = "FILE", required_unless_present_any = ["default", "from_map"], conflicts_with_all = ["default", "from_map"])]
    pub file: Option<PathBuf>,
    /// Print the default house (the paper's Table 1) instead of a file.
    #[arg(long, conflicts_with = "from_map")]
    pub default: bool,
    /// Make the house from an occupancy map: a ROS map_server YAML file and the PGM or
    /// PNG image it names (free, occupied and unknown pixels as map_server reads them;
    /// unknown space is blocked). Prints a layout with a `[map]` table tying its cells
    /// to the map's metres; its blocked pieces are `walls` (those touching the house's
    /// edge) and `furniture 1`, `furniture 2`, ...
    #[arg(long, value_name = "MAP.yaml")]
    pub from_map: Option<PathBuf>,
    /// With --from-map: a cell's side in metres, at least the map's resolution. A cell
    /// is free when every pixel it overlaps is free [default: 0.1].
    #[arg(long, value_name = "METRES", requires = "from_map", allow_negative_numbers = true)]
    pub cell: Option<f64>,
    /// With --from-map: the robot's radius in metres; occupied space grows by it
    /// before cells are made (the robot stays one cell, as in a costmap) [default: 0].
    #[arg(long, value_name = "METRES", requires = "from_map", allow_negative_numbers = true)]
    pub inflate: Option<f64>,
    /// With --from-map: block every piece of free space but the largest, instead of
    /// refusing a map whose free space falls apart.
    #[arg(long, requires = "from_map")]
    pub keep_largest: bool,
    /// Print a text plan of the house with its start and its counts (cells, states,
    /// valid starts, the bytes of a Q table) instead of TOML.
    #[arg(long)]
    pub plan: bool,
    /// Give the house this many obstacles (SPEC §9; `[obstacles] count`). A start's
    /// obstacles must then number as many.
    #[arg(long, value_name = "K", allow_negative_numbers = true)]
    pub obstacles: Option<i64>,
    /// Give the house's obstacles this stay probability (SPEC §9; `[obstacles] stay`),
    /// in [0, 1).
    #[arg(long, value_name = "P", allow_negative_numbers = true)]
    pub stay: Option<f64>,
    /// Refine the house by R (SPEC §9): every cell becomes R x R cells, a start's
    /// objects go to (R*x, R*y).
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(2..=256))]
    pub refine: Option<u32>,
}

/// `househelper solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The house layout (TOML); the default house when absent.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// Episode length limit: success must come within this many steps.
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.max_steps, value_parser = count_u32(limits::STEPS))]
    pub max_steps: u32,
    /// Estimate the uniform figure from this many (human, ball) slices drawn at random
    /// (each as likely as a uniform start falls in it), with its standard error,
    /// instead of solving every slice: 100, 1e3 and 1_000 all work.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = count(limits::SLICES))]
    pub slices: Option<u64>,
    /// Seed of the slices drawn by --slices.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0, requires = "slices", value_parser = count(limits::SEED))]
    pub seed: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The memory its tables may take (12G, 512M, ...), checked before they are
    /// allocated [default: half of this machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
}

impl EvalSettings {
    /// The episodes to sample on `house`: `--episodes`, or the default for a policy of
    /// it, planned on demand when `on_demand` ([`househelper_core::default_eval_episodes`]).
    pub(crate) fn episodes_for(&self, house: &househelper_core::House, on_demand: bool) -> u64 {
        self.episodes.unwrap_or_else(|| househelper_core::default_eval_episodes(house, on_demand))
    }
}

/// What to evaluate and how: shared by `eval` and `compare`.
#[derive(Debug, Args)]
pub struct EvalSettings {
    /// The run of the policy file to evaluate [default: the file's default run].
    #[arg(long, allow_negative_numbers = true, value_name = "ID")]
    pub run: Option<i64>,
    /// The house to evaluate in (TOML) [default: the policy file's layout, or the
    /// default house]. A policy file is evaluated in another layout of its own map
    /// (size, furniture, obstacle count) with another walk or stay, on that house's
    /// chain, seeing what it was made to see; another map is refused.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// Sampled episodes per evaluation: 1e5, 100000 and 100_000 all work [default:
    /// 100000; for a policy planned on demand, as many as plan about 1.2e9
    /// state-obstacle units, from 100 up: `layout --plan` gives the number].
    #[arg(long, allow_negative_numbers = true, value_parser = count(limits::EVAL_EPISODES))]
    pub episodes: Option<u64>,
    /// Seed of the sampled episodes [default: the fixed evaluation seed of `train`].
    #[arg(long, allow_negative_numbers = true, value_parser = count(limits::SEED))]
    pub seed: Option<u64>,
    /// Episode length limit [default: the run's own; for a baseline the house's fitting
    /// horizon, `layout --plan` shows it: 100 for the default house].
    #[arg(long, allow_negative_numbers = true, value_parser = count_u32(limits::STEPS))]
    pub max_steps: Option<u32>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The memory its tables may take (12G, 512M, ...), checked before they are
    /// allocated [default: half of this machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
}

/// The online planner's settings, for `--policy planner`.
#[derive(Debug, Clone, Copy, Args)]
pub struct PlannerArgs {
    /// The planner's expansions a decision (one expansion: one action's outcomes from
    /// one situation): the deterministic budget [default: 4000].
    #[arg(long = "planner-budget", value_name = "N", value_parser = count(limits::PLANNER_BUDGET))]
    pub budget: Option<u64>,
    /// The planner's deepest search, in steps ahead [default: 6].
    #[arg(long = "planner-depth", value_name = "D", value_parser = count_u32(limits::PLANNER_DEPTH))]
    pub depth: Option<u32>,
    /// Also stop each decision after this many milliseconds (for a robot: decisions
    /// then depend on the machine's speed) [default: the budget only].
    #[arg(long = "planner-ms", value_name = "MS")]
    pub ms: Option<f64>,
    /// Draws of the obstacles' law per expansion [default: the exact law where the
    /// obstacles have at most 625 joint moves a step, else 8 draws].
    #[arg(long = "planner-samples", value_name = "S", value_parser = count_u32(limits::PLANNER_SAMPLES))]
    pub samples: Option<u32>,
    /// A leaf's worth per step of its obstacle-free shortest success, in (0, 1]: near 1
    /// the planner takes detours for safety, lower it hurries [default: 0.98].
    #[arg(long = "planner-discount", value_name = "X")]
    pub discount: Option<f64>,
    /// Steps searched past the depth from a leaf where a body could reach the robot
    /// within a step, 0 to 7 [default: 1].
    #[arg(long = "planner-quiescence", value_name = "Q", value_parser = count_u32(limits::PLANNER_QUIESCENCE))]
    pub quiescence: Option<u32>,
}

impl PlannerArgs {
    /// The settings these flags give, the others the defaults, checked by the core.
    pub fn settings(&self) -> househelper_core::Result<PlannerSettings> {
        let PlannerArgs { budget, depth, ms, samples, discount, quiescence } = *self;
        PlannerOptions { budget, depth, ms, samples, discount, quiescence }.settings()
    }
}

/// `househelper eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The policy file to evaluate.
    #[arg(value_name = "POLICY_FILE", required_unless_present = "policy", conflicts_with = "policy")]
    pub file: Option<PathBuf>,
    /// Evaluate a baseline instead of a file: random, astar, astar-replan, optimal or planner.
    #[arg(long, value_name = "NAME")]
    pub policy: Option<String>,
    /// Where episodes start.
    #[arg(long, value_parser = choice::<StartDistribution>(), default_value = StartDistribution::Uniform.name())]
    pub start: StartDistribution,
    /// Skip the exact evaluation (dynamic programming over every state, a few seconds).
    #[arg(long)]
    pub no_exact: bool,
    /// Evaluate exactly also a policy planned on demand whose file lacks more phases
    /// than an evaluation plans by default (its time is estimated first). A policy
    /// file keeps each human's share as it ends: a stopped evaluation goes on where
    /// it stopped.
    #[arg(long, conflicts_with = "no_exact")]
    pub exact: bool,
    /// Load only these humans' parts of the policy file (indices of the free cells in
    /// reading order, by y then x, from 0: `0-15,20`) and count only the episodes whose start has one of
    /// them (the other episodes are drawn as in a whole evaluation, not played). The
    /// exact evaluation, over every start, is skipped.
    #[arg(long, value_name = "LIST", conflicts_with = "policy")]
    pub humans: Option<String>,
    /// What to evaluate and how.
    #[command(flatten)]
    pub settings: EvalSettings,
    /// The planner's settings.
    #[command(flatten)]
    pub planner: PlannerArgs,
}

/// `househelper compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A policy file whose learned policy joins the table; with --walks or --layouts,
    /// any number of them, each file's default run a row.
    #[arg(value_name = "POLICY_FILE")]
    pub files: Vec<PathBuf>,
    /// The robustness table: each policy file's exact success and collisions (and the
    /// optimum's; the goal walk's full-information bound) in the map of the policy
    /// files (else of --layout, else the default house) with each of these walks, one
    /// column a walk: random, heading, goal (comma-separated). No sampled episodes.
    #[arg(long, value_delimiter = ',', value_name = "WALKS", conflicts_with = "layouts")]
    pub walks: Vec<String>,
    /// The robustness table with these layouts (TOML files of the policy files' map) as
    /// its columns, instead of --walks (comma-separated).
    #[arg(long, value_delimiter = ',', value_name = "FILES")]
    pub layouts: Vec<PathBuf>,
    /// --walks heading: the extra probability that an obstacle repeats its last move
    /// [default: 0.6].
    #[arg(long, value_name = "Q")]
    pub keep: Option<f64>,
    /// --walks goal: the destinations, free cells X,Y [default: the free cell nearest
    /// each corner of the house, in reading order on ties].
    #[arg(long, value_name = "X,Y", value_delimiter = ' ', num_args = 1.., value_parser = parse_xy)]
    pub destinations: Vec<(i64, i64)>,
    /// --walks goal: the rationality b [default: 1.5].
    #[arg(long, value_name = "B")]
    pub rationality: Option<f64>,
    /// --walks goal: the probability that an obstacle stays put in its turn [default:
    /// 0.1]; the random and heading columns keep the map's own.
    #[arg(long, value_name = "P")]
    pub goal_stay: Option<f64>,
    /// The robustness table's baseline rows: random, astar, astar-replan
    /// (comma-separated) [default: none].
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub baselines: Vec<String>,
    /// Draw the robustness table too, as bars of success and collisions: PNG or SVG by
    /// the extension.
    #[arg(long, value_name = "FILE")]
    pub picture: Option<PathBuf>,
    /// With --walks or --layouts: also train the model learner for EPISODES episodes
    /// (one run; --seed, default 1) on each column's house itself and tabulate it
    /// there, the row `model (each column's house)`.
    #[arg(long, value_name = "EPISODES", value_parser = count(limits::EPISODES))]
    pub own_model: Option<u64>,
    /// What to evaluate and how.
    #[command(flatten)]
    pub settings: EvalSettings,
    /// Add the online planner's row (with its --planner-* settings): sampled, and exact
    /// where its searches in every state at every step are at most 500,000.
    #[arg(long, conflicts_with_all = ["walks", "layouts"])]
    pub planner: bool,
    /// The planner's settings, with --planner.
    #[command(flatten)]
    pub planner_settings: PlannerArgs,
}

/// `househelper train`.
#[derive(Debug, Args)]
#[allow(clippy::struct_excessive_bools)]
pub struct TrainArgs {
    /// Episodes per run: 5e6, 5000000 and 5_000_000 all work. With --resume: this
    /// many more episodes for every run of the file.
    #[arg(long, allow_negative_numbers = true, default_value_t = TrainSpec::DEFAULT.episodes, value_parser = count(limits::EPISODES))]
    pub episodes: u64,
    /// Continue the runs of this policy file instead of starting new ones: each plays
    /// --episodes more episodes with the settings, house, seed and episode count stored
    /// in the file (the epsilon schedule goes on in the run's own episode numbers), so
    /// that N episodes then M more are the same bits as N + M in one go. Writes back
    /// to FILE unless --out is given. Learning settings cannot be changed on resume.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["seeds", "seed", "layout"], conflicts_with_all = Settings::NAMES)]
    pub resume: Option<PathBuf>,
    /// The learner. `model` plays --episodes episodes of experience with random
    /// actions, estimates from them how the obstacles move (never told the house's
    /// law) and plans on its estimate by value iteration of the discounted task
    /// (--gamma, the rewards), replanning after 100, 200, 500, 1000, ... episodes for
    /// its learning curve; the exploration and alpha settings do not apply to it. With
    /// obstacles that walk like people (SPEC §10) it tests whether their headings change
    /// their moves and plans with the headings only if they do.
    #[arg(long, value_parser = choice::<LearnerKind>(), default_value = Settings::DEFAULT.learner.name())]
    pub learner: LearnerKind,
    /// With --learner model: plan each (human, ball) slice when an evaluation first
    /// meets it, never the whole table, and write a policy planned on demand (the law,
    /// the planner's settings and the slices planned; `househelper plan` adds more). A
    /// house whose whole table does not fit (past the dense index or --max-memory) is
    /// planned so without it, and says so. With the Q learner it is refused.
    #[arg(long)]
    pub on_demand: bool,
    /// Learn from this experience log (JSON lines of a camera's frames, as
    /// `househelper simulate` writes them) instead of playing episodes: the model
    /// learner, one run. Bad lines are reported by number and skipped, unless --strict.
    #[arg(long, value_name = "LOG", conflicts_with_all = ["resume", "episodes", "seeds"])]
    pub experience: Option<PathBuf>,
    /// With --experience: refuse a log with any bad line, naming the first.
    #[arg(long, requires = "experience")]
    pub strict: bool,
    /// Independent runs, trained in parallel; the best one becomes the default policy.
    #[arg(long, allow_negative_numbers = true, default_value_t = TrainSpec::DEFAULT.seeds, value_parser = count_u32(limits::SEEDS))]
    pub seeds: u32,
    /// Master seed; run i is seeded from (seed, i).
    #[arg(long, allow_negative_numbers = true, default_value_t = TrainSpec::DEFAULT.seed, value_parser = count(limits::SEED))]
    pub seed: u64,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long, allow_negative_numbers = true, value_parser = count_u32(limits::THREADS))]
    pub threads: Option<u32>,
    /// The house layout (TOML); the default house when absent.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// Where episodes start.
    #[arg(long, value_parser = choice::<StartDistribution>(), default_value = Settings::DEFAULT.start.name())]
    pub start: StartDistribution,
    /// How the learner explores.
    #[arg(long, value_parser = choice::<ExplorationKind>(), default_value = Settings::DEFAULT.exploration.name())]
    pub exploration: ExplorationKind,
    /// Epsilon at the first episode (with --exploration epsilon).
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.epsilon_start)]
    pub epsilon_start: f64,
    /// Epsilon once the decay is over.
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.epsilon_end)]
    pub epsilon_end: f64,
    /// The shape of epsilon's fall.
    #[arg(long, value_parser = choice::<Decay>(), default_value = Settings::DEFAULT.epsilon_decay.name())]
    pub epsilon_decay: Decay,
    /// Episodes over which epsilon falls [default: 80% of --episodes].
    #[arg(long, allow_negative_numbers = true, value_parser = count(limits::EPSILON_EPISODES))]
    pub epsilon_episodes: Option<u64>,
    /// With --exploration epsilon: a random action whose Q value is at or below this
    /// is not explored (the greedy action is taken instead), so an action that led to
    /// a collision or an empty-handed meeting is not tried at random again until its
    /// value recovers. `none`: explore every random action.
    #[arg(long, allow_negative_numbers = true, default_value_t = Floor(Settings::DEFAULT.explore_floor), value_parser = parse_floor)]
    pub explore_floor: Floor,
    /// Learning rate alpha, in (0, 1].
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.alpha)]
    pub alpha: f32,
    /// Discount gamma, in [0, 1].
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.gamma)]
    pub gamma: f32,
    /// Reward for reaching the human with the ball.
    #[arg(long, default_value_t = Settings::DEFAULT.rewards.success, allow_negative_numbers = true)]
    pub reward_success: f32,
    /// Reward for a collision with the obstacle.
    #[arg(long, default_value_t = Settings::DEFAULT.rewards.collision, allow_negative_numbers = true)]
    pub reward_collision: f32,
    /// Reward for reaching the human without the ball.
    #[arg(long, default_value_t = Settings::DEFAULT.rewards.empty_handed, allow_negative_numbers = true)]
    pub reward_empty_handed: f32,
    /// Reward for any other step.
    #[arg(long, default_value_t = Settings::DEFAULT.rewards.step, allow_negative_numbers = true)]
    pub reward_step: f32,
    /// Steps before an episode is truncated.
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.max_steps, value_parser = count_u32(limits::STEPS))]
    pub max_steps: u32,
    /// Episodes per block of statistics (the learning curves).
    #[arg(long, allow_negative_numbers = true, default_value_t = Settings::DEFAULT.block, value_parser = count_u32(limits::BLOCK))]
    pub block: u32,
    /// Greedy evaluation episodes per run at the end (fixed evaluation seed) [default:
    /// 100000; for a policy planned on demand, as many as plan about 1.2e9 state-obstacle
    /// units, from 100 up: `layout --plan` gives the number].
    #[arg(long, allow_negative_numbers = true, value_parser = count(limits::EVAL_EPISODES))]
    pub eval_episodes: Option<u64>,
    /// The policy file to write [default: policy.sqlite; with --resume, the resumed
    /// file].
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace --out if it exists (only if it is a househelper policy file). Not
    /// needed to write a resumed file back to itself.
    #[arg(long)]
    pub force: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The memory its tables may take (12G, 512M, ...), checked before they are
    /// allocated [default: half of this machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
    /// Learn only the parts of these human cells (indices of the free cells in
    /// reading order, by y then x, from 0; `House.free_cells` in Python: ranges and
    /// commas, `0-15,20`), in memory for those parts only. Episodes whose start has another
    /// human are skipped, so each part is the same bits as in a whole training. --out
    /// is then a part of the training: `househelper merge` makes the parts of every
    /// human one policy file.
    #[arg(long, value_name = "LIST", conflicts_with_all = ["resume", "experience"])]
    pub humans: Option<String>,
}

/// `househelper plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The policy file whose runs to plot (a file of model runs is drawn as with
    /// --versus: its runs' plans, since its blocks count random experience).
    #[arg(value_name = "POLICY_FILE")]
    pub policy: PathBuf,
    /// More policy files, with --versus.
    #[arg(value_name = "MORE", requires = "versus")]
    pub more: Vec<PathBuf>,
    /// Compare learners instead: greedy success and collisions against episodes of
    /// experience (log scale), one column per house, from every run of every file given
    /// (a Q-learning run is one point, its final evaluation; a model run is a point per
    /// plan), one column per house, start distribution and horizon, with the optimum
    /// for them from the solver.
    #[arg(long)]
    pub versus: bool,
    /// The picture to write: `.png` or `.svg`.
    #[arg(long, default_value = "curves.png", value_name = "FILE")]
    pub out: PathBuf,
    /// Picture size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1200x800", value_parser = parse_size)]
    pub size: (u32, u32),
}

/// `househelper render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// A policy file to draw as a policy map (with --policy-map): the greedy action of
    /// its default run (or --run) in every cell the robot can stand on.
    #[arg(value_name = "POLICY_FILE", requires = "policy_map")]
    pub policy: Option<PathBuf>,
    /// Draw the policy file's greedy action in every free robot cell, the obstacles,
    /// the human and the ball where --obstacle, --human and --ball (or --held) put
    /// them, each cell coloured by the action's Q value; `?` marks a state training
    /// never visited.
    #[arg(long, requires = "policy", conflicts_with_all = ["robot", "layout"])]
    pub policy_map: bool,
    /// The run of the policy file to draw [default: the file's default run].
    #[arg(long, value_name = "ID", requires = "policy")]
    pub run: Option<i64>,
    /// The house layout (TOML); the default house when absent. A policy file is drawn
    /// in the house it was trained on.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// The robot's cell [default: the layout's start].
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, allow_hyphen_values = true)]
    pub robot: Option<(i64, i64)>,
    /// The obstacle's cell, once per obstacle of the house [default: the layout's start].
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, allow_hyphen_values = true)]
    pub obstacle: Vec<(i64, i64)>,
    /// The human's cell [default: the layout's start].
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, allow_hyphen_values = true)]
    pub human: Option<(i64, i64)>,
    /// The ball's cell, or `held` when the robot holds it [default: the layout's start].
    #[arg(long, value_name = "X,Y|held", value_parser = parse_ball, allow_hyphen_values = true)]
    pub ball: Option<BallAt>,
    /// The robot holds the ball (the same as `--ball held`).
    #[arg(long, conflicts_with = "ball")]
    pub held: bool,
    /// The picture to write: `.png` or `.svg`, or `.txt` for a policy map's text.
    /// Without it the plan or the map is printed as text.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Pixels per cell.
    #[arg(long, default_value_t = 80, value_parser = cell_px_parser())]
    pub cell_px: u32,
    /// The memory the policy's Q table may take (12G, 512M, ...), checked before it is
    /// read [default: half of this machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes, requires = "policy")]
    pub max_memory: Option<u64>,
    /// Draw the occupancy map the layout was imported from (its `[map] source`, read
    /// beside the layout file or from the working directory) under the cells, the
    /// furniture tinted over it; needs --layout and --out.
    #[arg(long, requires_all = ["layout", "out"], conflicts_with = "policy_map")]
    pub underlay: bool,
}

/// `househelper replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The policy file to play (its default run unless --run).
    #[arg(value_name = "POLICY_FILE", required_unless_present = "policy", conflicts_with = "policy")]
    pub file: Option<PathBuf>,
    /// Play a baseline instead of a file: random, astar, astar-replan, optimal or planner.
    #[arg(long, value_name = "NAME")]
    pub policy: Option<String>,
    /// The house for a baseline (TOML); the default house when absent. A policy file
    /// plays in the house it was trained on.
    #[arg(long, value_name = "FILE", conflicts_with = "file")]
    pub layout: Option<PathBuf>,
    /// The planner's settings.
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// The run to play [default: the file's default run].
    #[arg(long, value_name = "ID")]
    pub run: Option<i64>,
    /// Seed of the episode: its start and the obstacle's moves. Seed S plays the first
    /// episode of a greedy evaluation seeded with S.
    #[arg(long, default_value_t = 1, value_parser = count(limits::SEED))]
    pub seed: u64,
    /// Where the episode starts [default: as the run was trained; uniform for a
    /// baseline].
    #[arg(long, value_parser = choice::<StartDistribution>())]
    pub start: Option<StartDistribution>,
    /// Steps before the episode is truncated [default: the run's; for a baseline the
    /// house's fitting horizon (`layout --plan`; 100 for the default house)].
    #[arg(long, value_parser = count_u32(limits::STEPS))]
    pub max_steps: Option<u32>,
    /// The picture to write: `.gif` (a frame a step), or `.png` / `.svg` (the last
    /// frame with the whole paths). Without it the episode is printed step by step.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Pixels per cell.
    #[arg(long, default_value_t = 80, value_parser = cell_px_parser())]
    pub cell_px: u32,
    /// The memory its tables may take (12G, 512M, ...), checked before they are
    /// allocated [default: half of this machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
}

/// `househelper simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Episodes to play: 5e3, 5000 and 5_000 all work.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1000, value_parser = count(limits::EPISODES))]
    pub episodes: u64,
    /// The experience log to write: one JSON line a frame (docs/commands.md).
    #[arg(long, value_name = "LOG.jsonl")]
    pub out: PathBuf,
    /// Replace --out if it exists (only if it is an experience log).
    #[arg(long)]
    pub force: bool,
    /// Who acts: a baseline (random, astar, astar-replan, optimal, planner), or else a policy
    /// file, whose default run plays greedily (`./random` for a file of that name).
    #[arg(long, value_name = "FILE|NAME", default_value = "random")]
    pub policy: PathBuf,
    /// The house layout (TOML) [default: the policy file's layout, or the default
    /// house]. A policy file from another layout is refused.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// The planner's settings.
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Seed of the episodes: episode E starts and draws as episode E of a training run
    /// whose seed is S.
    #[arg(long, value_name = "S", allow_negative_numbers = true, default_value_t = 1, value_parser = count(limits::SEED))]
    pub seed: u64,
    /// Where episodes start.
    #[arg(long, value_parser = choice::<StartDistribution>(), default_value = StartDistribution::Uniform.name())]
    pub start: StartDistribution,
    /// Steps before an episode is truncated [default: the house's fitting horizon,
    /// `layout --plan` shows it: 100 for the default house].
    #[arg(long, allow_negative_numbers = true, value_parser = count_u32(limits::STEPS))]
    pub max_steps: Option<u32>,
    /// The memory its tables may take (12G, 512M, ...), checked before they are
    /// allocated [default: half of this machine's memory, at most 2 GiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub max_memory: Option<u64>,
}

impl TrainArgs {
    /// The learning settings these flags give.
    pub fn settings(&self) -> Settings {
        Settings {
            learner: self.learner,
            exploration: self.exploration,
            epsilon_start: self.epsilon_start,
            epsilon_end: self.epsilon_end,
            epsilon_decay: self.epsilon_decay,
            epsilon_episodes: self.epsilon_episodes,
            explore_floor: self.explore_floor.0,
            alpha: self.alpha,
            gamma: self.gamma,
            start: self.start,
            max_steps: self.max_steps,
            block: self.block,
            rewards: househelper_core::Rewards {
                success: self.reward_success,
                collision: self.reward_collision,
                empty_handed: self.reward_empty_handed,
                step: self.reward_step,
            },
            on_demand: self.on_demand,
        }
    }

    /// The training these flags ask for: what was given on the command line (`given`:
    /// the `train` subcommand's matches), with the command line's own default of
    /// `--out`; the request fills in the rest and checks what goes together.
    pub fn request(&self, given: &ArgMatches) -> anyhow::Result<TrainRequest> {
        let given = |id: &str| given.value_source(id) == Some(clap::parser::ValueSource::CommandLine);
        let house = self.layout.as_deref().map(|p| crate::load_house(Some(p))).transpose()?;
        let humans = match &self.humans {
            Some(text) => Some(househelper_core::Humans::parse(
                house.as_ref().unwrap_or(&househelper_core::House::default()),
                text,
            )?),
            None => None,
        };
        let out = self.out.clone().or_else(|| self.resume.is_none().then(|| PathBuf::from("policy.sqlite")));
        Ok(TrainRequest {
            episodes: given("episodes").then_some(self.episodes),
            seeds: given("seeds").then_some(self.seeds),
            seed: given("seed").then_some(self.seed),
            house,
            settings: Settings::NAMES.iter().any(|id| given(id)).then(|| self.settings()),
            threads: self.threads,
            eval_episodes: self.eval_episodes,
            max_memory: self.max_memory,
            humans,
            resume: self.resume.clone(),
            experience: self.experience.clone(),
            strict: self.strict,
            out,
            force: self.force,
        })
    }
}
