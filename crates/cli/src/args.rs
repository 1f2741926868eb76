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
