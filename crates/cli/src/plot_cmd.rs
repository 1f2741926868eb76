//! `househelper plot`: the learning curves of every run of a policy file, grouped by
//! training configuration, with the optimum success from the solver.

use std::collections::BTreeMap;
use std::time::Instant;

use anyhow::Context as _;
use househelper_core::{Curve, House, Solver, StartDistribution, TrainConfig, solver_bytes, thousands};
use househelper_render::{CurveGroup, Format, HouseColumn, Optimum, Series, write_curves, write_versus};
use househelper_store::PolicyFile;

use crate::args::PlotArgs;

pub(crate) fn run(args: &PlotArgs) -> anyhow::Result<()> {
    Format::of_path(&args.out, &[Format::Png, Format::Svg])?;
    let file = PolicyFile::open(&args.policy)?;
    // A model run's curve is its plans (its blocks count random experience).
    if args.versus || file.runs().iter().any(|r| r.config.learner.learner().curve() == Curve::Plans) {
        return versus(args, file);
    }
    let house = file.house();

    // Runs of one configuration share a panel; the file of one `train` has one.
    let mut groups: Vec<(TrainConfig, Vec<u32>)> = Vec::new();
    for run in file.runs() {
        match groups.iter_mut().find(|(c, _)| *c == run.config) {
            Some((_, ids)) => ids.push(run.run_id),
            None => groups.push((run.config, vec![run.run_id])),
        }
    }

    let limit = crate::memory_limit(None);
    for (config, _) in &groups {
        let bytes = househelper_core::solver_bytes(house, false, config.max_steps);
        househelper_core::check_memory("the optimum's solver layers", bytes, house, limit)?;
    }
    let clock = Instant::now();
    let mut optimum_of: BTreeMap<u32, (f64, Option<f64>)> = BTreeMap::new();
    for (config, _) in &groups {
        optimum_of.entry(config.max_steps).or_insert_with(|| {
            let solution = Solver::new(house).solve(config.max_steps);
            (solution.success_uniform(), solution.success_start())
        });
    }
    let solve_seconds = clock.elapsed().as_secs_f64();

    let mut curves = Vec::new();
    for (config, ids) in &groups {
        let runs = ids.iter().map(|&id| file.blocks(id)).collect::<Result<Vec<_>, _>>()?;
        let (uniform, start) = optimum_of[&config.max_steps];
        let optimum = match config.start {
            StartDistribution::Uniform => Some(uniform),
            StartDistribution::Layout => start,
        }
        .map(|success| Optimum {
            success,
            label: format!("solver, {} starts, {} steps", config.start.name(), config.max_steps),
        });
        let runs_note = if groups.len() > 1 { format!("{} run(s), ", ids.len()) } else { String::new() };
        let title = format!(
            "{runs_note}blocks of {} episodes; {}",
            thousands(u64::from(config.block)),
            crate::train_cmd::describe(config)
        );
        curves.push(CurveGroup { title, runs, optimum });
    }
    let episodes: Vec<u64> = file.runs().iter().map(|r| r.episodes).collect();
    let most = episodes.iter().copied().max().unwrap_or(0);
    let name =
        args.policy.file_name().map_or_else(|| args.policy.display().to_string(), |n| n.to_string_lossy().into());
    let title = format!(
        "Learning curves of {name}: {} run(s) \u{d7} {} episodes, {}x{} house",
        file.runs().len(),
        thousands(most),
        house.grid().width(),
        house.grid().height()
    );
    write_curves(&args.out, &title, &curves, args.size)
        .with_context(|| format!("cannot plot the runs of `{}`", args.policy.display()))?;
    let blocks: usize = curves.iter().map(|g| g.runs.iter().map(Vec::len).max().unwrap_or(0)).sum();
    println!(
        "wrote {}: {} run(s) in {} configuration(s), {blocks} blocks; optimum from the solver in {solve_seconds:.1} s",
        args.out.display(),
        file.runs().len(),
        curves.len()
    );
    Ok(())
}

/// `plot --versus`: the learners compared over every file given.
fn versus(args: &PlotArgs, first: PolicyFile) -> anyhow::Result<()> {
    let mut columns: Vec<ColumnOf> = Vec::new();
    let mut runs = 0;
    let files = std::iter::once(Ok(first)).chain(args.more.iter().map(|p| PolicyFile::open(p)));
    for file in files {
        let file = file?;
        let house = file.house();
        for run in file.runs() {
            runs += 1;
            // A column is a house, a start distribution and a horizon.
            let key = (house.to_toml(), run.config.start, run.config.max_steps);
            let at = if let Some(i) = columns.iter().position(|(k, ..)| *k == key) {
                i
            } else {
                let title = column_title(house, run.config.start, run.config.max_steps);
                let column = HouseColumn { title, series: vec![], optimum: None };
                columns.push((key, house.clone(), column));
                columns.len() - 1
            };
            let learner = run.config.learner.name().to_owned();
            let points: Vec<(u64, f64, f64)> = match run.config.learner.learner().curve() {
                Curve::Blocks => {
                    let e = &run.evaluation;
                    vec![(run.episodes, e.success_rate(), e.collision_rate())]
                }
                Curve::Plans => file
                    .plans(run.run_id)?
                    .iter()
                    .map(|p| (p.episodes, p.evaluation.success_rate(), p.evaluation.collision_rate()))
                    .collect(),
            };
            let column = &mut columns[at].2;
            match column.series.iter_mut().find(|s| s.learner == learner) {
                Some(s) => s.points.extend(points),
                None => column.series.push(Series { learner, points }),
            }
        }
    }
    let limit = crate::memory_limit(None);
    let clock = Instant::now();
    for ((_, start, max_steps), house, column) in &mut columns {
        let bytes = solver_bytes(house, false, *max_steps);
        househelper_core::check_memory("the optimum's solver layers", bytes, house, limit)?;
        let solution = Solver::new(house).solve(*max_steps);
        column.optimum = match start {
            StartDistribution::Uniform => Some(solution.success_uniform()),
            StartDistribution::Layout => solution.success_start(),
        };
    }
    let columns: Vec<HouseColumn> = columns.into_iter().map(|(.., c)| c).collect();
    let title = "Greedy success and collisions against episodes of experience";
    write_versus(&args.out, title, &columns, args.size).context("cannot draw the comparison")?;
    println!(
        "wrote {}: {runs} run(s) on {} house(s); optima from the solver in {:.1} s",
        args.out.display(),
        columns.len(),
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The key of a column of `plot --versus` (house, start, horizon), its house and itself.
type ColumnOf = ((String, StartDistribution, u32), House, HouseColumn);

/// A column's name in a chart: the house's size, obstacles and stay probability, the
/// starts and the horizon.
fn column_title(house: &House, start: StartDistribution, max_steps: u32) -> String {
    let k = house.obstacle_count();
    let stay = if house.stay() > 0.0 { format!(", stay {}", house.stay()) } else { String::new() };
    let s = if k == 1 { "" } else { "s" };
    format!(
        "{}x{}, {k} obstacle{s}{stay}; {} starts, {max_steps} steps",
        house.grid().width(),
        house.grid().height(),
        start.name()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thousands_are_grouped() {
        assert_eq!(thousands(5_000_000u64), "5,000,000");
        assert_eq!(thousands(999u64), "999");
    }
}
