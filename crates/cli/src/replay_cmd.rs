//! `househelper replay`: one episode played greedily with a policy, drawn or printed
//! step by step.

use std::io::IsTerminal as _;

use anyhow::{Context as _, bail};
use househelper_core::{Policy, RunRng, StartDistribution};
use househelper_render::{Format, Replay, replay_text, write_replay};
use househelper_store::PolicyFile;
use rand::SeedableRng as _;

use crate::args::{ReplayArgs, StartName};

pub(crate) fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.out {
        Format::of_path(out, &[Format::Gif, Format::Png, Format::Svg])?;
    }
    let file = PolicyFile::open(&args.policy)?;
    let house = file.house();
    let run = file.run(args.run)?;
    let start = match args.start {
        None => run.config.start,
        Some(StartName::Uniform) => StartDistribution::Uniform,
        Some(StartName::Layout) => StartDistribution::Layout,
    };
    if start == StartDistribution::Layout && house.start().is_none() {
        bail!("`--start layout` needs a layout with a [start] table; this policy file's house has none");
    }
    let q = file.q_table(run.run_id)?;
    // The same draws as the first episode of `evaluate` with this seed: the start,
    // then the obstacle's moves; ties go to the lowest action id, as in evaluation.
    let mut rng = RunRng::seed_from_u64(args.seed);
    let first = start.sample(house, &mut rng);
    let mut greedy = Policy(|_: &mut RunRng, s, _| q.best_action(s));
    let replay = Replay::play(house, first, run.config.max_steps, &mut rng, &mut greedy);
    let Some(out) = &args.out else {
        println!("run {} of {}, seed {}, {} start", run.run_id, args.policy.display(), args.seed, start.name());
        print!("{}", replay_text(house, &replay, std::io::stdout().is_terminal()));
        return Ok(());
    };
    write_replay(out, house, &replay, args.cell_px)
        .with_context(|| format!("cannot draw the replay of run {}", run.run_id))?;
    println!(
        "wrote {} ({} frame(s)): run {}, seed {}, {} start; {}",
        out.display(),
        replay.frames.len(),
        run.run_id,
        args.seed,
        start.name(),
        replay.outcome_text()
    );
    Ok(())
}
