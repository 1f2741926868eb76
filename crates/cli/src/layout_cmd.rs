//! `househelper layout`: check a layout, derive another from it (obstacles, stay,
//! refinement), and print it as TOML or as a plan with its counts.

use househelper_core::{
    DEFAULT_LAYOUT_TOML, House, Layout, ObstaclesSpec, Settings, SliceSolver, bytes_text, run_bytes, solver_bytes,
    thousands,
};

use anyhow::Context as _;

use crate::args::LayoutArgs;

pub(crate) fn run(args: &LayoutArgs) -> anyhow::Result<()> {
    // clap lets `requires` pass when a conflicting argument is given (clap #4520).
    if args.from_map.is_none() && (args.cell.is_some() || args.inflate.is_some() || args.keep_largest) {
        anyhow::bail!("--cell, --inflate and --keep-largest are for --from-map MAP.yaml: a house made from a map");
    }
    let (layout, whence) = match (&args.from_map, &args.file) {
        (Some(map), _) => (imported(map, args)?, format!("the house imported from `{}`", map.display())),
        (None, Some(file)) => (crate::load_layout(file)?, format!("layout file `{}`", file.display())),
        (None, None) => (House::default().layout().clone(), "the default house".to_owned()),
    };
    let changed = args.obstacles.is_some() || args.stay.is_some() || args.refine.is_some();
    let layout = with_obstacles(layout, args);
    // Checked once, after the changes: a variant of a house that does not load as
    // written (three walkers too many for its tables) is one command.
    let house = House::from_layout(layout.clone()).with_context(|| in_(&whence, changed))?;
    let (house, layout) = match args.refine {
        Some(r) => (house.refine(r).with_context(|| in_(&whence, changed))?, layout.refine(r)?),
        None => (house, layout),
    };
    if args.plan {
        print!("{}", house.plan(house.start().as_ref()));
        println!(
            "{}x{} house, {} obstacle(s) staying put with probability {}: {} free cells, {} ball cells, {} states, {} valid starts",
            house.grid().width(),
            house.grid().height(),
            house.obstacle_count(),
            house.stay(),
            house.grid().free_cells().len(),
            house.grid().ball_cells().len(),
            house.states().total(),
            house.starts().valid_start_count()
        );
        // SPEC §10's walks add each obstacle's heading (and destination) to the state.
        if house.walk().random().is_none() {
            println!("obstacles walk: {}; a state holds each obstacle's heading too", house.walk());
        }
        // SPEC §11: where a body fits, as a plan counts it.
        if let Some(body) = house.body().summary() {
            println!(
                "obstacle bodies: {body}; a body fits at {} of the {} free cells",
                house.body().cells_count(),
                house.grid().free_cells().len()
            );
        }
        if let Some(map) = &house.layout().map {
            println!(
                "map: cells of {} m, the house's bottom-left corner at ({}, {}) m{}",
                map.cell,
                map.origin[0],
                map.origin[1],
                if map.yaw == 0.0 { String::new() } else { format!(", turned {} rad", map.yaw) }
            );
        }
        print!("{}", table_lines(&house, crate::memory_limit(None)));
        if house.start().is_none() {
            println!("no start situation (episodes start uniformly)");
        }
    } else if args.default && !changed {
        // The shipped file itself, with its comments.
        print!("{DEFAULT_LAYOUT_TOML}");
    } else {
        // The layout as written (rectangles stay rectangles), with the changes.
        print!("{}", layout.to_toml());
    }
    Ok(())
}

fn in_(whence: &str, changed: bool) -> String {
    if changed { format!("in {whence}, with the command line's changes") } else { format!("in {whence}") }
}

/// The house a map makes, with a line on standard error saying what was made.
fn imported(map: &std::path::Path, args: &LayoutArgs) -> anyhow::Result<Layout> {
    let how = househelper_map::Resample {
        inflate: args.inflate.unwrap_or(0.0),
        keep_largest: args.keep_largest,
        ..househelper_map::Resample::new(args.cell.unwrap_or(househelper_map::DEFAULT_CELL))
    };
    let made = househelper_map::import(map, &how)?;
    let (w, h) = made.pixels;
    eprintln!(
        "`{}`: {w} x {h} pixels at {} m; the house is {} x {} cells of {} m, {} free, {}{} furniture piece(s){}",
        map.display(),
        made.resolution,
        made.layout.width,
        made.layout.height,
        how.cell,
        thousands(made.free as u64),
        if made.layout.furniture.iter().any(|p| p.name == househelper_map::WALLS) { "walls and " } else { "" },
        made.furniture,
        if made.dropped > 0 {
            format!(
                "; {} free cell(s) apart from the largest piece blocked (--keep-largest)",
                thousands(made.dropped as u64)
            )
        } else {
            String::new()
        }
    );
    Ok(made.layout)
}

/// The layout with the command line's obstacle count and stay. A start of another
/// number of obstacles than asked for cannot be kept: the variant starts uniformly.
fn with_obstacles(mut layout: Layout, args: &LayoutArgs) -> Layout {
    if args.obstacles.is_none() && args.stay.is_none() {
        return layout;
    }
    let given = layout.obstacles.clone().unwrap_or_default();
    layout.obstacles =
        Some(ObstaclesSpec { count: args.obstacles.or(given.count), stay: args.stay.or(given.stay), ..given });
    let start_count = layout.start_obstacles().map(|o| o.len() as i64);
    if let (Some(k), Some(n)) = (args.obstacles, start_count)
        && k != n
        && (1..=4).contains(&k)
    {
        eprintln!("the start has {n} obstacle(s), not {k}: the derived house has no start (episodes start uniformly)");
        layout.start = None;
    }
    layout
}

/// What the house's tables take and which fit under `limit`: a whole Q table (only where
/// the dense state index covers the house), a training run's, the whole-table solver's,
/// and the slices (`solve` plans one a thread).
fn table_lines(house: &House, limit: u64) -> String {
    let fits = |bytes: u64| if bytes <= limit { "fits" } else { "does not fit" };
    let mut out = Vec::new();
    out.push(format!(
        "slices: {} (human, ball) slices of {} states a phase (obstacle sets{} x robot cells); a human's held phase is shared by its balls\n",
        thousands(house.states().slice_count()),
        thousands(house.states().slice_states() as u64),
        house.walk().carries(),
    ));
    // What a policy planned on demand costs: five bytes a state of a phase, in memory
    // and on disk, and the evaluation that plans a bounded amount by default.
    let phase = househelper_core::PhaseRows::bytes(house.states().slice_states());
    out.push(format!(
        "a policy planned on demand: {} a phase in its cache and its file; its default evaluation plays {} \
         episodes (`train`'s --eval-episodes, `eval`'s --episodes)\n",
        bytes_text(phase),
        thousands(househelper_core::default_eval_episodes(house, true)),
    ));
    let longest = house.paths().longest_fetch();
    out.push(format!(
        "a horizon that fits: {} steps (twice its longest fetch-and-deliver of {longest} moves, at least {}), the \
         baselines' and simulate's default --max-steps\n",
        house.paths().fitting_max_steps(),
        Settings::DEFAULT.max_steps
    ));
    let steps = Settings::DEFAULT.max_steps;
    let slice = SliceSolver::bytes(house, steps);
    out.push(format!(
        "solving a slice ({steps} steps): {}, {} in the memory limit of {}\n",
        bytes_text(slice),
        fits(slice),
        bytes_text(limit)
    ));
    match house.states().check_dense("no whole table (Q-learning, the whole-table solver)") {
        Ok(()) => {
            // A Q table is over what a policy sees (a goal house's: no destination).
            let q = house.policy_view().state_count() as u64 * 16;
            let (run, solver) = (run_bytes(house), solver_bytes(house, false, steps));
            out.push(format!(
                "a Q table: {}; a training run's tables (Q values, visited marks, a batch of starts): {}, {}; the whole-table solver: {}, {}\n",
                bytes_text(q),
                bytes_text(run),
                fits(run),
                bytes_text(solver),
                fits(solver)
            ));
        }
        Err(e) => out.push(format!("{e}\n")),
    }
    out.concat()
}
