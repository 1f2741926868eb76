//! `househelper simulate`: episodes played by a baseline or a policy file's greedy
//! policy, written as an experience log (what a ceiling camera sees, a frame a step).

use std::path::Path;

use anyhow::{Context as _, bail};
use househelper_core::Baseline;
use househelper_store::{Simulation, check_experience_output, write_experience};

use crate::args::SimulateArgs;
use crate::eval_cmd::{baseline_controller, load_policy, start_of};

pub(crate) fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    // Before any work (solving for `optimal` takes seconds).
    check_experience_output(&args.out, args.force)?;
    let baseline = baseline_of(&args.policy)?;
    let file = baseline.is_none().then_some(args.policy.as_path());
    let (house, learned) = load_policy(file, args.layout.as_deref(), None, args.max_memory, "simulate", None, false)?;
    let start = start_of(args.start, &house)?;
    let max_steps = args.max_steps.unwrap_or_else(|| house.paths().fitting_max_steps());
    // A learned policy decides through its view of the house's states (the identity but
    // on a goal house, whose destinations it does not see: SPEC §10).
    let own = learned.as_ref().map(crate::eval_cmd::Learned::controller);
    let controller = match (&learned, &own, baseline) {
        (Some(l), Some(own), _) => own
            .seen_through(&house, l.sees(&house))
            .with_context(|| format!("cannot read `{}` in this house", l.path.display()))?,
        (Some(_), None, _) => unreachable!("a learned policy has its controller"),
        (None, _, Some(b)) => {
            baseline_controller(&house, b, max_steps, crate::memory_limit(args.max_memory), &args.planner.settings()?)?
        }
        (None, _, None) => unreachable!("a policy that is no baseline is a file"),
    };
    let simulation = Simulation { house: &house, controller: &controller, start, max_steps, seed: args.seed };
    let written = write_experience(&args.out, &simulation, 0..args.episodes, args.force)?;
    let who = match &learned {
        Some(l) => format!("run {} of `{}`", l.run_id, l.path.display()),
        None => format!("baseline {}", controller.name()),
    };
    let plural = |n: u64| if n == 1 { "" } else { "s" };
    println!(
        "wrote {} ({} episode{}, {} frame{}): {who}, seed {}, {} starts, at most {} steps",
        args.out.display(),
        written.episodes,
        plural(written.episodes),
        written.frames,
        plural(written.frames),
        args.seed,
        start.name(),
        max_steps
    );
    Ok(())
}

/// The baseline `--policy` names, or `None` for a policy file; a name that is neither
/// a baseline nor an existing file is refused naming the baselines.
fn baseline_of(policy: &Path) -> anyhow::Result<Option<Baseline>> {
    if let Some(b) = policy.to_str().and_then(<Baseline as househelper_core::Named>::from_name) {
        return Ok(Some(b));
    }
    if !policy.exists() {
        bail!(
            "--policy `{}` is neither a baseline ({}) nor an existing policy file",
            policy.display(),
            <Baseline as househelper_core::Named>::choices()
        );
    }
    Ok(None)
}
