//! `househelper replay`: one episode played by a policy file's greedy policy or a
//! baseline, drawn or printed step by step.

use std::io::IsTerminal as _;

use anyhow::Context as _;
use househelper_core::{Controller, House, Player, Sees, StartDistribution, eval_rng};
use househelper_render::{Format, Replay, replay_text, write_replay};
use househelper_store::PolicyFile;

use crate::args::ReplayArgs;
use crate::eval_cmd::{LearnedPolicy, baseline_named, learned_policy, start_of};

pub(crate) fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.out {
        Format::of_path(out, &[Format::Gif, Format::Png, Format::Svg])?;
    }
    let baseline = args.policy.as_deref().map(baseline_named).transpose()?;
    let (house, file) = match &args.file {
        Some(path) => {
            let file = PolicyFile::open(path).with_context(|| format!("cannot replay `{}`", path.display()))?;
            (file.house().clone(), Some(file))
        }
        None => (crate::load_house(args.layout.as_deref())?, None),
    };
    let run = file.as_ref().map(|f| f.run(args.run)).transpose()?;
    if run.is_none() && args.run.is_some() {
        anyhow::bail!("--run selects a run of a policy file, and no policy file was given");
    }
    let start = match (args.start, run) {
        (Some(name), _) => start_of(name, &house)?,
        (None, Some(run)) => run.config.start,
        (None, None) => StartDistribution::Uniform,
    };
    let max_steps =
        args.max_steps.or(run.map(|r| r.config.max_steps)).unwrap_or_else(|| house.paths().fitting_max_steps());
    let limit = crate::memory_limit(args.max_memory);
    let learned = match (&file, run) {
        (Some(f), Some(r)) => Some(learned_policy(f, r.run_id, None, limit)?),
        _ => None,
    };
    let own = learned.as_ref().map(|l| match l {
        LearnedPolicy::Table(q) => Controller::Greedy(q),
        LearnedPolicy::OnDemand(p) => Controller::OnDemand(p),
    });
    let (controller, name) = match (&own, baseline) {
        // It decides through its view of the house's states (the identity but on a goal
        // house, whose destinations it does not see: SPEC §10).
        (Some(own), _) => (
            own.seen_through(&house, Sees::of(&house)).context("cannot read the policy in its house")?,
            format!("run {}", run.map_or(0, |r| r.run_id)),
        ),
        (None, Some(b)) => (
            crate::eval_cmd::baseline_controller(&house, b, max_steps, limit, &args.planner.settings()?)?,
            format!("baseline {}", b.name()),
        ),
        (None, None) => unreachable!("clap requires a policy file or --policy"),
    };
    let replay = play(&house, &controller, start, max_steps, args.seed).with_name(name.clone());
    let Some(out) = &args.out else {
        println!("{name}, seed {}, {} start", args.seed, start.name());
        print!("{}", replay_text(&house, &replay, std::io::stdout().is_terminal()));
        return Ok(());
    };
    write_replay(out, &house, &replay, args.cell_px).with_context(|| format!("cannot draw the replay of {name}"))?;
    println!(
        "wrote {} ({} frame(s)): {name}, seed {}, {} start; {}",
        out.display(),
        replay.frames.len(),
        args.seed,
        start.name(),
        replay.outcome_text()
    );
    Ok(())
}

/// The first episode that `EvalQuery::run` plays with this seed (the first of
/// its first chunk, whose generator is seeded from `(seed, 0)`): the same start, the
/// same obstacle moves, the same choices (a learned table's ties go to the lowest
/// action id).
fn play(house: &House, controller: &Controller<'_>, start: StartDistribution, max_steps: u32, seed: u64) -> Replay {
    let mut rng = eval_rng(seed, 0);
    let first = start.sample(house, &mut rng);
    let mut player = Player::new(house, controller, first, max_steps);
    Replay::play(house, first, max_steps, &mut rng, &mut player)
}
