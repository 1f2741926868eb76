//! `househelper compare`: every baseline, a learned policy and the optimum in one
//! table, from uniform starts and from the layout's start; with `--walks` or
//! `--layouts`, the robustness table of `robustness.rs`.

use anyhow::{Context as _, bail};
use std::time::Instant;

use househelper_core::{
    Baseline, Controller, EvalSummary, Evaluation, House, Planner, PlannerSettings, Settings, StartDistribution,
};
use serde_json::{Value, json};

use crate::args::CompareArgs;
use crate::eval_cmd::{
    baseline_controller, chain_of, exact, goal_bound, load, planner_exact_fits, rates_for, sample, slice_optimum,
    summary_with,
};

pub(crate) fn run(args: &CompareArgs) -> anyhow::Result<()> {
    if !args.walks.is_empty() || !args.layouts.is_empty() {
        return crate::robustness::run(args);
    }
    for (flag, given) in [
        ("--keep", args.keep.is_some()),
        ("--destinations", !args.destinations.is_empty()),
        ("--rationality", args.rationality.is_some()),
        ("--goal-stay", args.goal_stay.is_some()),
        ("--picture", args.picture.is_some()),
        ("--baselines", !args.baselines.is_empty()),
    ] {
        if given {
            bail!("{flag} sets a column of the robustness table: give it with --walks");
        }
    }
    let file = match &args.files[..] {
        [] => None,
        [file] => Some(file.as_path()),
        [_, second, ..] => bail!(
            "compare takes one policy file, and `{}` is a second: several files are the rows of the robustness table \
             (--walks or --layouts)",
            second.display()
        ),
    };
    let settings = &args.settings;
    let (house, learned) = load(file, settings)?;
    // A policy made for another house of this map plays on this house's chain.
    let house = chain_of(&house, learned.as_ref())?.unwrap_or(house);
    let own = learned.as_ref().map(crate::eval_cmd::Learned::controller);
    let max_steps = settings.max_steps.or(learned.as_ref().map(|l| l.max_steps)).unwrap_or(Settings::DEFAULT.max_steps);
    let mut starts = vec![StartDistribution::Uniform];
    if house.start().is_some() {
        starts.push(StartDistribution::Layout);
    }
    let mut controllers: Vec<Controller<'_>> =
        [Baseline::Random, Baseline::Astar, Baseline::AstarReplan].map(Controller::Baseline).into();
    // Every decision through the policy's view: the identity in its own house.
    if let (Some(l), Some(own)) = (&learned, &own) {
        controllers.push(own.seen_through(&house, l.sees(&house)).context("cannot read the policy in this house")?);
    }
    if args.planner {
        controllers.push(Controller::Planner(Planner::new(&house, args.planner_settings.settings()?)?));
    }
    let limit = crate::memory_limit(settings.max_memory);
    // The goal walk's optimum sees the destinations (SPEC §10): not a policy to play,
    // but a bound, given below the table for each start.
    let goal = house.walk().has_destinations();
    let mut bound = serde_json::Map::new();
    if goal {
        for &start in &starts {
            let b = goal_bound(&house, start, max_steps, limit)?.expect("a goal house has a bound");
            bound.insert(start.name().to_owned(), b.into());
        }
    }
    // One number of episodes for every row (the same starts): the default of the
    // learned policy when it is planned on demand.
    let episodes = settings.episodes_for(&house, controllers.iter().any(|c| c.on_demand().is_some()));
    let mut rows = Vec::new();
    for controller in &controllers {
        let exact = if planner_exact_fits(&house, controller, max_steps) {
            Some(exact(&house, controller, max_steps, limit)?)
        } else {
            eprintln!("{}: no exact evaluation (a search in every state at every step)", controller.name());
            None
        };
        let clock = Instant::now();
        for &start in &starts {
            let e = sample(&house, controller, start, (max_steps, episodes), settings, None).evaluation;
            rows.push(row(&e, controller.name(), start, exact.as_ref().map(|(x, _)| rates_for(x, start).success)));
        }
        if let Some((exact, seconds)) = &exact {
            eprintln!(
                "{}: exact success {:.6} in {seconds:.1} s, sampled in {:.1} s",
                controller.name(),
                exact.uniform.success,
                clock.elapsed().as_secs_f64()
            );
        }
    }
    if !goal {
        rows.extend(optimum_rows(&house, &starts, (max_steps, episodes), settings, limit)?);
    }
    let out = json!({
        "file": learned.as_ref().map(|l| l.path.display().to_string()),
        "run": learned.as_ref().map(|l| l.run_id),
        "max_steps": max_steps,
        "episodes": episodes,
        "seed": settings.seed.unwrap_or(househelper_core::EVAL_SEED),
        "rows": rows,
    });
    let mut out = out;
    if goal {
        out["bound"] = json!({ "success": bound, "upper_bound": true, "sees": "destinations" });
    }
    if settings.json {
        println!("{out}");
    } else {
        print_table(&out);
    }
    Ok(())
}

/// A row of the table: a sampled evaluation's summary, with its exact success.
fn row(e: &Evaluation, policy: &str, start: StartDistribution, exact_success: Option<f64>) -> Value {
    // The rows share one episode count, given once at the top.
    let summary = EvalSummary { episodes: None, path_efficiency: Some(e.path_efficiency()), ..e.summary() };
    let more = json!({ "policy": policy, "start": start.name(), "exact_success": exact_success });
    summary_with(&summary, more)
}

/// The optimum's rows: its exact success by (human, ball) slices ([`SliceSolver`]:
/// one slice's memory a thread), and its sampled episodes when its whole policy (its
/// action at every step to go of every state) fits in `limit` bytes; on a house where
/// it does not, the sampled columns are left out and a line says why.
fn optimum_rows(
    house: &House,
    starts: &[StartDistribution],
    (max_steps, episodes): (u32, u64),
    settings: &crate::args::EvalSettings,
    limit: u64,
) -> anyhow::Result<Vec<Value>> {
    let name = Baseline::Optimal.name();
    let clock = Instant::now();
    let exact: Vec<f64> = (starts.iter())
        .map(|&start| slice_optimum(house, start, max_steps, limit, "the optimum by slices"))
        .collect::<anyhow::Result<_>>()?;
    eprintln!("{name}: exact success {:.6} by slices in {:.1} s", exact[0], clock.elapsed().as_secs_f64());
    let sampled = match baseline_controller(house, Baseline::Optimal, max_steps, limit, &PlannerSettings::DEFAULT) {
        Ok(optimal) => Some(optimal),
        Err(e) => {
            eprintln!("{name}: exact success only, no sampled episodes: {e:#}");
            None
        }
    };
    let mut rows = Vec::new();
    for (&start, &exact) in starts.iter().zip(&exact) {
        rows.push(match &sampled {
            Some(optimal) => {
                let e = sample(house, optimal, start, (max_steps, episodes), settings, None).evaluation;
                row(&e, name, start, Some(exact))
            }
            None => json!({ "policy": name, "start": start.name(), "exact_success": exact }),
        });
    }
    Ok(rows)
}

fn print_table(out: &Value) {
    println!(
        "{} sampled episodes per row (seed {:#x}), at most {} steps; exact success by dynamic programming",
        out["episodes"],
        out["seed"].as_u64().unwrap_or(0),
        out["max_steps"]
    );
    println!(
        "| {:<12} | {:<7} | {:>7} | {:>13} | {:>9} | {:>12} | {:>7} | {:>10} | {:>15} |",
        "policy",
        "start",
        "success",
        "exact success",
        "collision",
        "empty-handed",
        "timeout",
        "mean steps",
        "path efficiency"
    );
    println!(
        "|{:-<14}|{:-<9}|{:->9}|{:->15}|{:->11}|{:->14}|{:->9}|{:->12}|{:->17}|",
        "", "", ":", ":", ":", ":", ":", ":", ":"
    );
    // A figure the row does not have (the optimum's sampled ones on a house whose
    // whole policy does not fit) is a dash.
    let f = |row: &Value, key: &str, width: usize, digits: usize| match row[key].as_f64() {
        Some(v) => format!("{v:>width$.digits$}"),
        None => format!("{:>width$}", "-"),
    };
    for row in out["rows"].as_array().into_iter().flatten() {
        println!(
            "| {:<12} | {:<7} | {} | {} | {} | {} | {} | {} | {} |",
            row["policy"].as_str().unwrap_or("?"),
            row["start"].as_str().unwrap_or("?"),
            f(row, "success", 7, 4),
            f(row, "exact_success", 13, 6),
            f(row, "collision", 9, 4),
            f(row, "empty_handed", 12, 4),
            f(row, "timeout", 7, 4),
            f(row, "mean_steps", 10, 2),
            f(row, "path_efficiency", 15, 3),
        );
    }
    if let Some(bound) = out["bound"]["success"].as_object() {
        let each: Vec<String> = ["uniform", "layout"]
            .into_iter()
            .filter_map(|start| Some(format!("{start} {:.6}", bound.get(start)?.as_f64()?)))
            .collect();
        println!(
            "full-information bound on exact success (the optimum that sees the destinations no policy may: an upper \
             bound, not a policy): {}",
            each.join(", ")
        );
    }
}
