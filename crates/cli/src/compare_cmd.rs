//! `househelper compare`: every baseline, a learned policy and the optimum in one
//! table, from uniform starts and from the layout's start.

use househelper_core::{Baseline, Controller, EvalSummary, Settings, StartDistribution};
use serde_json::{Value, json};

use crate::args::CompareArgs;
use crate::eval_cmd::{baseline_controller, exact, load, rates_for, sample, summary_with};

pub(crate) fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let settings = &args.settings;
    let (house, learned) = load(args.file.as_deref(), settings)?;
    let max_steps = settings.max_steps.or(learned.as_ref().map(|l| l.max_steps)).unwrap_or(Settings::DEFAULT.max_steps);
    let mut starts = vec![StartDistribution::Uniform];
    if house.start().is_some() {
        starts.push(StartDistribution::Layout);
    }
    let mut controllers: Vec<Controller<'_>> =
        [Baseline::Random, Baseline::Astar, Baseline::AstarReplan].map(Controller::Baseline).into();
    if let Some(l) = &learned {
        controllers.push(l.controller());
    }
    let limit = crate::memory_limit(settings.max_memory);
    controllers.push(baseline_controller(&house, Baseline::Optimal, max_steps, limit)?);
    let mut rows = Vec::new();
    for controller in &controllers {
        let (exact, _) = exact(&house, controller, max_steps, limit)?;
        for &start in &starts {
            let e = sample(&house, controller, start, max_steps, settings, None).evaluation;
            // The rows share one episode count, given once at the top.
            let summary = EvalSummary { episodes: None, path_efficiency: Some(e.path_efficiency()), ..e.summary() };
            let more = json!({
                "policy": controller.name(),
                "start": start.name(),
                "exact_success": rates_for(&exact, start).success,
            });
            rows.push(summary_with(&summary, more));
        }
    }
    let out = json!({
        "file": learned.as_ref().map(|l| l.path.display().to_string()),
        "run": learned.as_ref().map(|l| l.run_id),
        "max_steps": max_steps,
        "episodes": settings.episodes,
        "seed": settings.seed.unwrap_or(househelper_core::EVAL_SEED),
        "rows": rows,
    });
    if settings.json {
        println!("{out}");
    } else {
        print_table(&out);
    }
    Ok(())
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
    let f = |row: &Value, key: &str| row[key].as_f64().unwrap_or(0.0);
    for row in out["rows"].as_array().into_iter().flatten() {
        println!(
            "| {:<12} | {:<7} | {:>7.4} | {:>13.6} | {:>9.4} | {:>12.4} | {:>7.4} | {:>10.2} | {:>15.3} |",
            row["policy"].as_str().unwrap_or("?"),
            row["start"].as_str().unwrap_or("?"),
            f(row, "success"),
            f(row, "exact_success"),
            f(row, "collision"),
            f(row, "empty_handed"),
            f(row, "timeout"),
            f(row, "mean_steps"),
            f(row, "path_efficiency"),
        );
    }
}
