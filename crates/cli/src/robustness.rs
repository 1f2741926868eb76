//! `househelper compare --walks` and `--layouts`: the robustness table. Each policy
//! file's exact success and collisions in one map with each walk as a column (SPEC
//! §10: what a policy made for one walk scores on people-like walkers), beside each
//! column's optimum (the goal walk's full-information bound).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context as _, bail};
use househelper_core::{
    Baseline, Controller, ExactEvaluation, House, LearnerKind, ObstaclesSpec, Sees, Settings, Xy, check_memory,
    check_training_memory, exact_bytes, exact_evaluate, map_difference, solver_bytes, train,
};
use househelper_render::{Robustness, WalkBars, write_robustness};
use househelper_store::PolicyFile;
use serde_json::{Value, json};

use crate::args::CompareArgs;
use crate::eval_cmd::{LearnedPolicy, learned_policy};

/// The heading column's `keep`, the goal column's rationality and stay, by default
/// (issue 24's measurements).
const KEEP: f64 = 0.6;
const RATIONALITY: f64 = 1.5;
const GOAL_STAY: f64 = 0.1;

/// A column: a house of the map.
struct Column {
    /// The walk's name, or the layout file's.
    name: String,
    house: House,
    /// The chain a policy that sees headings is evaluated on ([`House::chain_for`]),
    /// built once for every row that needs it.
    heading_chain: std::cell::OnceCell<House>,
}

impl Column {
    fn new(name: String, house: House) -> Column {
        Column { name, house, heading_chain: std::cell::OnceCell::new() }
    }

    /// The chain on which a policy that sees `sees` is evaluated in this column.
    fn chain(&self, sees: Sees) -> anyhow::Result<&House> {
        if sees == Sees::Cells || self.house.walk().has_headings() {
            return Ok(&self.house);
        }
        if let Some(chain) = self.heading_chain.get() {
            return Ok(chain);
        }
        let chain = self.house.chain_for(sees)?;
        Ok(self.heading_chain.get_or_init(|| chain))
    }
}

/// A row: a policy file's run, made for a house of the map.
struct Row {
    label: String,
    file: String,
    run_id: u32,
    policy: LearnedPolicy,
    made_for: House,
}

/// One cell of the table.
enum Cell {
    Rates { exact: ExactEvaluation, seconds: f64 },
    NotAvailable(String),
}

impl Cell {
    fn to_json(&self) -> Value {
        match self {
            Cell::Rates { exact, seconds } => json!({
                "success": exact.uniform.success,
                "collision": exact.uniform.collision,
                "uniform": exact.uniform,
                "layout": exact.layout,
                "seconds": seconds,
            }),
            Cell::NotAvailable(reason) => json!({ "not_available": reason }),
        }
    }
}

/// The cell of the model learner trained on the column's house itself for `episodes`
/// episodes (one run of seed `seed`), evaluated exactly there; not available without
/// `--own-model`. Its table is over the index of the house's policy
/// ([`househelper_core::House::policy_house`]: on the goal walk, no destination), read
/// through the view of the house's states.
fn own_house_cell(
    column: &Column,
    episodes: Option<u64>,
    seed: u64,
    max_steps: u32,
    limit: u64,
) -> anyhow::Result<Cell> {
    let Some(episodes) = episodes else {
        return Ok(Cell::NotAvailable("give --own-model EPISODES to train it on each column's house".to_owned()));
    };
    let house = &column.house;
    check_training_memory(house, 1, LearnerKind::Model, None, limit)?;
    check_memory("the exact evaluation's layers", exact_bytes(house, max_steps), house, limit)?;
    let config = Settings { learner: LearnerKind::Model, max_steps, ..Settings::DEFAULT }.config(episodes);
    let clock = Instant::now();
    let mut runs = train(house, &config, seed, 1, episodes, &AtomicBool::new(false), &|_| {})
        .with_context(|| format!("cannot train the model learner on the `{}` column's house", column.name))?;
    let run = runs.pop().expect("one run");
    let trained = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let own = Controller::Greedy(&run.q);
    let seen = own.seen_through(house, Sees::of(house)).context("cannot read the model learner's table")?;
    let exact = exact_evaluate(house, &seen, max_steps);
    let seconds = clock.elapsed().as_secs_f64();
    eprintln!(
        "model (trained {episodes} episodes on it in {trained:.1} s) in the `{}` column: {:.6} ({seconds:.1} s)",
        column.name, exact.uniform.success
    );
    Ok(Cell::Rates { exact, seconds })
}

pub(crate) fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let settings = &args.settings;
    let limit = crate::memory_limit(settings.max_memory);
    if settings.run.is_some() && args.files.len() != 1 {
        bail!("--run selects a run of one policy file, and {} were given", args.files.len());
    }
    if settings.layout.is_some() && !args.files.is_empty() {
        bail!(
            "the robustness table's map is the policy files'; give its columns with --walks or --layouts, not --layout"
        );
    }
    let mut rows = Vec::new();
    let mut max_steps = None;
    for path in &args.files {
        let file = PolicyFile::open(path).with_context(|| format!("cannot compare `{}`", path.display()))?;
        let run = file.run(settings.run)?;
        max_steps.get_or_insert(run.config.max_steps);
        let policy = learned_policy(&file, run.run_id, None, limit)?;
        rows.push(Row {
            label: format!("{} ({})", run.config.learner.name(), file.house().walk().name()),
            file: path.display().to_string(),
            run_id: run.run_id,
            policy,
            made_for: file.house().clone(),
        });
    }
    let map = match rows.first() {
        Some(row) => row.made_for.clone(),
        None => crate::load_house(settings.layout.as_deref())?,
    };
    for row in &rows {
        if let Some(difference) = map_difference(&map, &row.made_for) {
            bail!("`{}` is of another map than `{}`: {difference}", row.file, rows[0].file);
        }
    }
    let max_steps = settings.max_steps.or(max_steps).unwrap_or(Settings::DEFAULT.max_steps);
    let columns = if args.layouts.is_empty() { walk_columns(args, &map)? } else { layout_columns(args, &map)? };

    let baselines = args
        .baselines
        .iter()
        .map(|name| match crate::eval_cmd::baseline_named(name.trim())? {
            Baseline::Optimal => bail!("--baselines: the optimum is a row of the table already"),
            b => Ok(b),
        })
        .collect::<anyhow::Result<Vec<Baseline>>>()?;
    let mut table: Vec<Vec<Cell>> = rows.iter().map(|_| Vec::new()).collect();
    let mut baseline_cells: Vec<Vec<Cell>> = baselines.iter().map(|_| Vec::new()).collect();
    let (mut optimum, mut own_house) = (Vec::new(), Vec::new());
    for column in &columns {
        for (row, cells) in rows.iter().zip(&mut table) {
            cells.push(evaluate(row, column, max_steps, limit)?);
        }
        for (&baseline, cells) in baselines.iter().zip(&mut baseline_cells) {
            cells.push(evaluate_baseline(baseline, column, max_steps, limit)?);
        }
        optimum.push(evaluate_optimum(column, max_steps, limit)?);
        own_house.push(own_house_cell(column, args.own_model, settings.seed.unwrap_or(1), max_steps, limit)?);
    }

    let row_json = |label: &str, file: Option<&Row>, cells: &[Cell]| {
        json!({
            "policy": label,
            "file": file.map(|r| r.file.clone()),
            "run": file.map(|r| r.run_id),
            "sees": file.map(|r| Sees::of(&r.made_for).name()),
            "cells": cells.iter().map(Cell::to_json).collect::<Vec<_>>(),
        })
    };
    let mut out_rows: Vec<Value> = rows.iter().zip(&table).map(|(r, c)| row_json(&r.label, Some(r), c)).collect();
    for (baseline, cells) in baselines.iter().zip(&baseline_cells) {
        out_rows.push(row_json(baseline.name(), None, cells));
    }
    out_rows.push(row_json("model (each column's house)", None, &own_house));
    out_rows.push(row_json("optimum", None, &optimum));
    let losses: Vec<Value> = rows
        .iter()
        .zip(&table)
        .map(|(row, cells)| {
            let own = columns.iter().position(|c| c.house.walk() == row.made_for.walk());
            let success = |cell: &Cell| match cell {
                Cell::Rates { exact, .. } => Some(exact.uniform.success),
                Cell::NotAvailable(_) => None,
            };
            let mine = own.and_then(|j| success(&cells[j]));
            let points = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| 100.0 * (a - b));
            json!({
                "policy": row.label,
                "against_its_own_walk": cells.iter().map(|c| points(mine, success(c))).collect::<Vec<_>>(),
                "below_the_optimum": cells.iter().zip(&optimum).map(|(c, o)| points(success(o), success(c))).collect::<Vec<_>>(),
            })
        })
        .collect();
    let out = json!({
        "map": format!("{}x{}, {} obstacle(s)", map.grid().width(), map.grid().height(), map.obstacle_count()),
        "max_steps": max_steps,
        "columns": columns.iter().map(|c| json!({
            "name": c.name,
            "walk": c.house.walk().to_string(),
            "bound": c.house.walk().has_destinations(),
            "destinations": c.house.layout().obstacles.as_ref().and_then(|o| o.destinations.clone()),
        })).collect::<Vec<_>>(),
        "rows": out_rows,
        "loss_points": losses,
    });
    if let Some(path) = &args.picture {
        let title = format!(
            "exact success and collisions within {max_steps} steps, uniform starts, map {}",
            out["map"].as_str().unwrap_or("?")
        );
        write_robustness(path, &title, &picture(&out), (1000, 680)).context("cannot draw the robustness table")?;
    }
    if settings.json {
        println!("{out}");
    } else {
        print_table(&out);
    }
    Ok(())
}

/// The rows of the table that have rates, as the picture's bars.
fn picture(out: &Value) -> Robustness {
    let rows: Vec<&Value> = out["rows"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|r| r["cells"].as_array().into_iter().flatten().any(|c| c["success"].is_f64()))
        .collect();
    let columns = out["columns"].as_array().cloned().unwrap_or_default();
    let walks = columns
        .iter()
        .enumerate()
        .map(|(j, c)| WalkBars {
            walk: format!(
                "{}{}",
                c["name"].as_str().unwrap_or("?"),
                if c["bound"] == true { " (optimum: a bound)" } else { "" }
            ),
            rates: rows
                .iter()
                .map(|r| {
                    let cell = &r["cells"][j];
                    cell["success"].as_f64().zip(cell["collision"].as_f64())
                })
                .collect(),
        })
        .collect();
    Robustness { policies: rows.iter().map(|r| r["policy"].as_str().unwrap_or("?").to_owned()).collect(), walks }
}

/// The columns of `--walks`: the map with each walk, from the flags or their defaults.
fn walk_columns(args: &CompareArgs, map: &House) -> anyhow::Result<Vec<Column>> {
    let names: Vec<&str> = args.walks.iter().map(|w| w.trim()).collect();
    for (flag, walk, given) in [
        ("--keep", "heading", args.keep.is_some()),
        ("--destinations", "goal", !args.destinations.is_empty()),
        ("--rationality", "goal", args.rationality.is_some()),
        ("--goal-stay", "goal", args.goal_stay.is_some()),
    ] {
        if given && !names.contains(&walk) {
            bail!("{flag} sets the `{walk}` column, and --walks has none");
        }
    }
    let stay = Some(map.stay());
    let mut columns = Vec::with_capacity(names.len());
    for (i, &name) in names.iter().enumerate() {
        if names[..i].contains(&name) {
            bail!("--walks names `{name}` twice");
        }
        let spec = match name {
            "random" => ObstaclesSpec { stay, ..ObstaclesSpec::default() },
            "heading" => ObstaclesSpec {
                walk: Some(name.to_owned()),
                keep: Some(args.keep.unwrap_or(KEEP)),
                stay,
                ..ObstaclesSpec::default()
            },
            "goal" => ObstaclesSpec {
                walk: Some(name.to_owned()),
                destinations: Some(if args.destinations.is_empty() {
                    corner_cells(map)
                } else {
                    args.destinations.iter().map(|&(x, y)| Xy([x, y])).collect()
                }),
                rationality: Some(args.rationality.unwrap_or(RATIONALITY)),
                stay: Some(args.goal_stay.unwrap_or(GOAL_STAY)),
                ..ObstaclesSpec::default()
            },
            other => bail!("--walks: `{other}` is not a walk: the walks are random, heading, goal"),
        };
        let house = map.with_walk(&spec).with_context(|| format!("the `{name}` column"))?;
        columns.push(Column::new(name.to_owned(), house));
    }
    Ok(columns)
}

/// The columns of `--layouts`, each checked to be of the map.
fn layout_columns(args: &CompareArgs, map: &House) -> anyhow::Result<Vec<Column>> {
    args.layouts
        .iter()
        .map(|path: &PathBuf| {
            let house = crate::load_house(Some(path))?;
            if let Some(difference) = map_difference(map, &house) {
                bail!("layout `{}` is of another map than the policies': {difference}", path.display());
            }
            let name = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into());
            Ok(Column::new(name, house))
        })
        .collect()
}

/// The free cell nearest each corner of `map` (top left, top right, bottom left,
/// bottom right; Manhattan distance, the first in reading order on ties), each once.
fn corner_cells(map: &House) -> Vec<Xy> {
    let (w, h) = (i64::from(map.grid().width()) - 1, i64::from(map.grid().height()) - 1);
    let mut out: Vec<Xy> = Vec::new();
    for (cx, cy) in [(0, 0), (w, 0), (0, h), (w, h)] {
        let nearest = map
            .grid()
            .free_cells()
            .iter()
            .map(|c| (i64::from(c.x), i64::from(c.y)))
            .min_by_key(|&(x, y)| ((x - cx).abs() + (y - cy).abs(), y, x));
        if let Some((x, y)) = nearest
            && !out.contains(&Xy([x, y]))
        {
            out.push(Xy([x, y]));
        }
    }
    out
}

/// A row's cell in a column: its exact evaluation on the column's chain, read through
/// its view (a policy planned on demand is not evaluated exactly: not available).
fn evaluate(row: &Row, column: &Column, max_steps: u32, limit: u64) -> anyhow::Result<Cell> {
    let LearnedPolicy::Table(q) = &row.policy else {
        return Ok(Cell::NotAvailable("a policy planned on demand is not evaluated exactly".to_owned()));
    };
    let sees = Sees::of(&row.made_for);
    let chain = column.chain(sees)?;
    check_memory("the exact evaluation's layers", exact_bytes(chain, max_steps), chain, limit)?;
    let own = Controller::Greedy(q);
    let seen = own.seen_through(chain, sees).with_context(|| format!("cannot read `{}`", row.file))?;
    let clock = Instant::now();
    let exact = exact_evaluate(chain, &seen, max_steps);
    let seconds = clock.elapsed().as_secs_f64();
    eprintln!("{} in the `{}` column: {:.6} ({seconds:.1} s)", row.label, column.name, exact.uniform.success);
    Ok(Cell::Rates { exact, seconds })
}

/// A baseline's cell: its exact evaluation on the column's house (a baseline reads
/// the cells as they are, on any walk).
fn evaluate_baseline(baseline: Baseline, column: &Column, max_steps: u32, limit: u64) -> anyhow::Result<Cell> {
    let house = &column.house;
    check_memory("the exact evaluation's layers", exact_bytes(house, max_steps), house, limit)?;
    let clock = Instant::now();
    let exact = exact_evaluate(house, &Controller::Baseline(baseline), max_steps);
    let seconds = clock.elapsed().as_secs_f64();
    eprintln!("{} in the `{}` column: {:.6} ({seconds:.1} s)", baseline.name(), column.name, exact.uniform.success);
    Ok(Cell::Rates { exact, seconds })
}

/// A column's optimum (SPEC §10: with the goal walk, the full-information bound): the
/// exact evaluation of the solver's policy.
fn evaluate_optimum(column: &Column, max_steps: u32, limit: u64) -> anyhow::Result<Cell> {
    let house = &column.house;
    let bytes = solver_bytes(house, true, max_steps) + exact_bytes(house, max_steps);
    check_memory("the optimum and its exact evaluation", bytes, house, limit)?;
    let clock = Instant::now();
    let optimal = Controller::baseline(house, Baseline::Optimal, max_steps)?;
    let exact = exact_evaluate(house, &optimal, max_steps);
    let seconds = clock.elapsed().as_secs_f64();
    eprintln!("optimum of the `{}` column: {:.6} ({seconds:.1} s)", column.name, exact.uniform.success);
    Ok(Cell::Rates { exact, seconds })
}

fn print_table(out: &Value) {
    let columns = out["columns"].as_array().cloned().unwrap_or_default();
    println!(
        "exact success / collisions within {} steps from uniform starts, map {}; (bound): the full-information \
         optimum, an upper bound",
        out["max_steps"],
        out["map"].as_str().unwrap_or("?")
    );
    let head: Vec<String> = columns
        .iter()
        .map(|c| format!("{}: {}", c["name"].as_str().unwrap_or("?"), c["walk"].as_str().unwrap_or("?")))
        .collect();
    println!("| policy | {} |", head.join(" | "));
    println!("|---|{}", "---:|".repeat(columns.len()));
    for row in out["rows"].as_array().into_iter().flatten() {
        let policy = row["policy"].as_str().unwrap_or("?");
        let cells: Vec<String> = row["cells"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(&columns)
            .map(|(cell, column)| match cell["success"].as_f64() {
                Some(s) => {
                    let bound = if policy == "optimum" && column["bound"] == true { " (bound)" } else { "" };
                    format!("{s:.6} / {:.6}{bound}", cell["collision"].as_f64().unwrap_or(0.0))
                }
                None => "not available".to_owned(),
            })
            .collect();
        println!("| {policy} | {} |", cells.join(" | "));
    }
    for row in out["rows"].as_array().into_iter().flatten() {
        let reasons: Vec<String> = row["cells"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(&columns)
            .filter_map(|(cell, column)| {
                Some(format!("{}: {}", column["name"].as_str()?, cell["not_available"].as_str()?))
            })
            .collect();
        if !reasons.is_empty() {
            println!("not available, {}: {}", row["policy"].as_str().unwrap_or("?"), reasons.join("; "));
        }
    }
    let points = |v: &Value| v.as_f64().map_or("-".to_owned(), |p| format!("{p:.2}"));
    for loss in out["loss_points"].as_array().into_iter().flatten() {
        let of = |key: &str| -> String {
            loss[key]
                .as_array()
                .into_iter()
                .flatten()
                .zip(&columns)
                .map(|(p, c)| format!("{} {}", c["name"].as_str().unwrap_or("?"), points(p)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "{}, points of success lost against its own walk: {}; below each column's optimum: {}",
            loss["policy"].as_str().unwrap_or("?"),
            of("against_its_own_walk"),
            of("below_the_optimum")
        );
    }
}
