//! The `househelper` command line: argument parsing and the commands, over the core
//! and store crates. The binary at the workspace root only calls [`main`].

mod args;
mod compare_cmd;
mod eval_cmd;
mod layout_cmd;
mod merge_cmd;
mod parse;
mod plan_cmd;
mod plot_cmd;
mod render_cmd;
mod replay_cmd;
mod robustness;
mod simulate_cmd;
mod solve_cmd;
mod train_cmd;

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{ArgMatches, CommandFactory as _, FromArgMatches as _};
use househelper_core::House;

pub use args::Cli;

/// Runs the command line and returns the process exit code: 0 on success, 1 on an
/// error (printed with its whole chain of causes), 2 on bad usage (clap's), 130 when
/// Ctrl-C stopped a training (after saving what it learned).
pub fn main() -> ExitCode {
    quiet_on_closed_output();
    // The matches are kept beside the parsed arguments: they tell which flags were given
    // (a training's request holds only those).
    let parsed = Cli::command()
        .try_get_matches()
        .and_then(|matches| Ok((Cli::from_arg_matches(&matches)?, matches)))
        .map_err(|e| e.format(&mut Cli::command()));
    let (cli, matches) = match parsed {
        Ok(parsed) => parsed,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    match run(cli, &matches) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli, matches: &ArgMatches) -> anyhow::Result<ExitCode> {
    match cli.command {
        args::Command::Layout(a) => layout_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Solve(a) => solve_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        // 130 when a signal stopped the training (what was learned is saved).
        args::Command::Train(a) => {
            train_cmd::run(&a, matches.subcommand_matches("train").expect("the matches of `train`"))
        }
        args::Command::Eval(a) => eval_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Compare(a) => compare_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Plot(a) => plot_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Render(a) => render_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Replay(a) => replay_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Simulate(a) => simulate_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Merge(a) => merge_cmd::run(&a).map(|()| ExitCode::SUCCESS),
        args::Command::Plan(a) => plan_cmd::run(&a).map(|()| ExitCode::SUCCESS),
    }
}

/// The house of a layout file, or the default house.
/// The memory limit of a command: `--max-memory`, else half of this machine's.
pub(crate) fn memory_limit(max_memory: Option<u64>) -> u64 {
    max_memory.unwrap_or_else(househelper_core::default_max_memory)
}

pub(crate) fn load_house(layout: Option<&Path>) -> anyhow::Result<House> {
    let Some(path) = layout else { return Ok(House::default()) };
    House::from_layout(load_layout(path)?).with_context(|| format!("in layout file `{}`", path.display()))
}

/// A layout file read and parsed, not yet checked as a house.
pub(crate) fn load_layout(path: &Path) -> anyhow::Result<househelper_core::Layout> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read layout file `{}`", path.display()))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| anyhow::anyhow!("layout file `{}` is not UTF-8 text: {e}", path.display()))?;
    househelper_core::Layout::from_toml(&text).with_context(|| format!("in layout file `{}`", path.display()))
}

/// Output into a closed pipe (`househelper eval FILE | head -1`) ends the process
/// quietly with status 141, as SIGPIPE ends other Unix tools, instead of as a panic
/// of `println!`; every other panic is reported as before.
fn quiet_on_closed_output() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let text =
            payload.downcast_ref::<String>().map(String::as_str).or_else(|| payload.downcast_ref::<&str>().copied());
        if text.is_some_and(|t| t.starts_with("failed printing to stdout") && t.contains("Broken pipe")) {
            std::process::exit(141);
        }
        report(info);
    }));
}
