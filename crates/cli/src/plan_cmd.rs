//! `househelper plan`: (human, ball) slices of a policy planned on demand planned and
//! added to its file.

use std::io::IsTerminal as _;

use anyhow::{Context as _, bail};
use househelper_core::{House, PLAN_SECONDS_PER_UNIT, bytes_text, thousands};
use househelper_store::{PlanProgress, PolicyFile, plan_slices_watched};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::args::PlanArgs;

pub(crate) fn run(args: &PlanArgs) -> anyhow::Result<()> {
    let path = &args.file;
    let house = {
        let file = PolicyFile::open(path).with_context(|| format!("cannot plan slices of `{}`", path.display()))?;
        if file.on_demand().is_none() {
            bail!(
                "`{}` is a whole-table policy, not one planned on demand: every slice is in it already",
                path.display()
            );
        }
        file.house().clone()
    };
    let slices = slices_of(&house, args)?;
    let limit = crate::memory_limit(args.max_memory);
    let clock = std::time::Instant::now();
    let bar: std::sync::OnceLock<Option<ProgressBar>> = std::sync::OnceLock::new();
    let watch = |p: PlanProgress| {
        let bar = bar.get_or_init(|| {
            // What it will do, before it starts.
            let threads = rayon::current_num_threads().max(1) as f64;
            let units = househelper_core::units_of(p.phase_states as usize, house.obstacle_count());
            let seconds = p.missing as f64 * units * PLAN_SECONDS_PER_UNIT / threads;
            eprintln!(
                "{}: {} slice(s) asked, {} phase(s) to plan of {} states, {} each in the file ({} in all), about \
                 {} on {threads} thread(s); each is committed as it is planned (a kill keeps those)",
                path.display(),
                thousands(slices.len() as u64),
                thousands(p.missing),
                thousands(p.phase_states),
                bytes_text(p.phase_bytes),
                bytes_text(p.missing * p.phase_bytes),
                indicatif::HumanDuration(std::time::Duration::from_secs_f64(seconds)),
            );
            (p.missing > 0 && std::io::stderr().is_terminal()).then(|| {
                let bar = ProgressBar::new(p.missing);
                let style = ProgressStyle::with_template("{elapsed_precise} [{bar:24}] {pos}/{len} phases, ETA {eta}")
                    .expect("a valid template");
                bar.set_style(style.progress_chars("=> "));
                bar
            })
        });
        if let Some(bar) = bar {
            bar.set_position(p.added);
        }
    };
    let done = plan_slices_watched(path, args.run, &slices, limit, &watch).map_err(|e| match e {
        // It names the file and what the slices cannot be planned for.
        e @ househelper_store::Error::Cache { .. } => anyhow::Error::new(e),
        e => anyhow::Error::new(e).context(format!("cannot plan slices of `{}`", path.display())),
    })?;
    if let Some(Some(bar)) = bar.get() {
        bar.finish_and_clear();
    }
    let seconds = clock.elapsed().as_secs_f64();
    if args.json {
        let out = json!({
            "file": path.display().to_string(),
            "run": done.run,
            "slices": slices.len(),
            "phases_added": done.added,
            "phases_present": done.present,
            "phases_planned": done.planned,
            "phases": done.phases,
            "rows": done.rows,
            "seconds": seconds,
        });
        println!("{out}");
    } else {
        println!(
            "{}: run {}, {} slice(s) asked: {} phase(s) planned and added, {} there already; it holds {} phases \
             ({} rows), in {seconds:.2} s",
            path.display(),
            done.run,
            slices.len(),
            done.added,
            done.present,
            done.phases,
            done.rows
        );
    }
    Ok(())
}

/// The (human, ball) slices of `--humans` x `--balls` (or `--all`), as indices, each
/// cell checked against the house (`Situations::slices_of`).
fn slices_of(house: &House, args: &PlanArgs) -> anyhow::Result<Vec<(u32, u32)>> {
    let chosen = |cells: &[(i64, i64)]| (!args.all).then(|| cells.to_vec());
    let (humans, balls) = (chosen(&args.humans), chosen(&args.balls));
    Ok(house.situations().slices_of(humans.as_deref(), balls.as_deref(), ("--humans", "--balls"))?)
}
