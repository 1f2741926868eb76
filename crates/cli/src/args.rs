//! The command-line grammar (clap derive): every command, flag and its help text.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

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
    /// Learn the house task with tabular Q-learning and write a SQLite policy file.
    Train(Box<TrainArgs>),
    /// Compute the best success probability any policy can reach (exact dynamic
    /// programming over the transition model).
    Solve(SolveArgs),
}

/// `househelper layout`.
#[derive(Debug, Args)]
pub struct LayoutArgs {
    /// A layout TOML file to check and print.
    #[arg(value_name = "FILE", required_unless_present = "default", conflicts_with = "default")]
    pub file: Option<PathBuf>,
    /// Print the default house (the paper's Table 1) instead of a file.
    #[arg(long)]
    pub default: bool,
    /// Print a text plan of the house with its start and its cell counts instead of TOML.
    #[arg(long)]
    pub plan: bool,
}

/// `househelper solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The house layout (TOML); the default house when absent.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// Episode length limit: success must come within this many steps.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub max_steps: u32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// How the learner explores, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExplorationName {
    /// The paper's method: greedy, ties broken uniformly at random.
    Paper,
    /// Epsilon-greedy with a decaying epsilon (see --epsilon-*).
    Epsilon,
}

/// Where episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StartName {
    /// Uniformly over all valid starts.
    Uniform,
    /// The layout's start (Table 1 for the default house).
    Layout,
}

/// The shape of epsilon's fall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DecayName {
    /// A straight line from start to end.
    Linear,
    /// Geometric, from start to end (both above 0).
    Exponential,
}

/// `househelper train`.
#[derive(Debug, Args)]
#[allow(clippy::struct_excessive_bools)]
pub struct TrainArgs {
    /// Episodes per run: 5e6, 5000000 and 5_000_000 all work. With --resume: this
    /// many more episodes for every run of the file.
    #[arg(long, default_value = "5e6", value_parser = crate::count::parse_count)]
    pub episodes: u64,
    /// Continue the runs of this policy file instead of starting new ones: each plays
    /// --episodes more episodes with the settings, house and generator state stored
    /// in the file (the epsilon schedule goes on in the run's own episode numbers), so
    /// that N episodes then M more are the same bits as N + M in one go. Writes back
    /// to FILE unless --out is given. Learning settings cannot be changed on resume.
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = [
            "seeds", "seed", "layout", "start", "exploration", "epsilon_start", "epsilon_end",
            "epsilon_decay", "epsilon_episodes", "alpha", "gamma", "reward_success",
            "reward_collision", "reward_empty_handed", "reward_step", "max_steps", "block",
        ]
    )]
    pub resume: Option<PathBuf>,
    /// Independent runs, trained in parallel; the best one becomes the default policy.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub seeds: u32,
    /// Master seed; run i is seeded from (seed, i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// The house layout (TOML); the default house when absent.
    #[arg(long, value_name = "FILE")]
    pub layout: Option<PathBuf>,
    /// Where episodes start.
    #[arg(long, value_enum, default_value = "uniform")]
    pub start: StartName,
    /// How the learner explores.
    #[arg(long, value_enum, default_value = "epsilon")]
    pub exploration: ExplorationName,
    /// Epsilon at the first episode (with --exploration epsilon).
    #[arg(long, default_value_t = 1.0)]
    pub epsilon_start: f64,
    /// Epsilon once the decay is over.
    #[arg(long, default_value_t = 0.0)]
    pub epsilon_end: f64,
    /// The shape of epsilon's fall.
    #[arg(long, value_enum, default_value = "linear")]
    pub epsilon_decay: DecayName,
    /// Episodes over which epsilon falls [default: 80% of --episodes].
    #[arg(long, value_parser = crate::count::parse_count)]
    pub epsilon_episodes: Option<u64>,
    /// Learning rate alpha, in (0, 1].
    #[arg(long, default_value_t = 0.3)]
    pub alpha: f32,
    /// Discount gamma, in [0, 1].
    #[arg(long, default_value_t = 0.99)]
    pub gamma: f32,
    /// Reward for reaching the human with the ball.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub reward_success: f32,
    /// Reward for a collision with the obstacle.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub reward_collision: f32,
    /// Reward for reaching the human without the ball.
    #[arg(long, default_value_t = -1.0, allow_negative_numbers = true)]
    pub reward_empty_handed: f32,
    /// Reward for any other step.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub reward_step: f32,
    /// Steps before an episode is truncated.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub max_steps: u32,
    /// Episodes per block of statistics (the learning curves).
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    pub block: u32,
    /// Greedy evaluation episodes per run at the end (fixed evaluation seed).
    #[arg(long, default_value = "100000", value_parser = crate::count::parse_count)]
    pub eval_episodes: u64,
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
}
