//! `househelper layout`: check a layout, derive another from it (obstacles, stay,
//! refinement), and print it as TOML or as a plan with its counts.

use househelper_core::{
    DEFAULT_LAYOUT_TOML, House, HouseWalk, Layout, ObstaclesSpec, Settings, SliceSolver, bytes_text, run_bytes,
    solver_bytes, thousands,
};

use crate::args::LayoutArgs;

pub(crate) fn run(args: &LayoutArgs) -> anyhow::Result<()> {
    let house = derived(crate::load_house(args.file.as_deref())?, args)?;
    if args.plan {
        print!("{}", house.plan(house.start().as_ref()));
        println!(
            "{}x{} house, {} obstacle(s) staying put with probability {}: {} free cells, {} ball cells, {} states, {} valid starts",
            house.width(),
            house.height(),
            house.obstacle_count(),
            house.stay(),
            house.free_cells().len(),
            house.ball_cells().len(),
            house.state_total(),
            house.valid_start_count()
        );
        // SPEC §10's walks add each obstacle's heading (and destination) to the state.
        if house.walk().random().is_none() {
            println!("obstacles walk: {}; a state holds each obstacle's heading too", house.walk());
        }
        // SPEC §11: where a body fits, as a plan counts it.
        if let Some(body) = house.body_summary() {
            println!(
                "obstacle bodies: {body}; a body fits at {} of the {} free cells",
                house.body_cells_count(),
                house.free_cells().len()
            );
        }
        print!("{}", table_lines(&house, crate::memory_limit(None)));
        if house.start().is_none() {
            println!("no start situation (episodes start uniformly)");
        }
    } else if args.default && args.obstacles.is_none() && args.stay.is_none() && args.refine.is_none() {
        // The shipped file itself, with its comments.
        print!("{DEFAULT_LAYOUT_TOML}");
    } else {
        print!("{}", house.to_toml());
    }
    Ok(())
}

/// The house with the command line's changes: the obstacles' count and stay, then the
/// refinement. Without any, the house as read.
fn derived(house: House, args: &LayoutArgs) -> anyhow::Result<House> {
    let mut house = house;
    if args.obstacles.is_some() || args.stay.is_some() {
        let mut layout: Layout = house.layout().clone();
        let given = layout.obstacles.unwrap_or_default();
        layout.obstacles =
            Some(ObstaclesSpec { count: args.obstacles.or(given.count), stay: args.stay.or(given.stay), ..given });
        // A start of another number of obstacles than asked for cannot be kept: the
        // derived house starts uniformly.
        let start_count = layout.start_obstacles().map(|o| o.len() as i64);
        if let (Some(k), Some(n)) = (args.obstacles, start_count)
            && k != n
            && (1..=4).contains(&k)
        {
            eprintln!(
                "the start has {n} obstacle(s), not {k}: the derived house has no start (episodes start uniformly)"
            );
            layout.start = None;
        }
        house = House::from_layout(layout)?;
    }
    if let Some(r) = args.refine {
        house = house.refine(r)?;
    }
    Ok(house)
}

/// What the house's tables take and which fit under `limit`: a whole Q table (only where
/// the dense state index covers the house), a training run's, the whole-table solver's,
/// and the slices (`solve` plans one a thread).
fn table_lines(house: &House, limit: u64) -> String {
    let fits = |bytes: u64| if bytes <= limit { "fits" } else { "does not fit" };
    let mut out = Vec::new();
    out.push(format!(
        "slices: {} (human, ball) slices of {} states a phase (obstacle sets{} x robot cells); a human's held phase is shared by its balls\n",
        thousands(house.slice_count()),
        thousands(house.slice_states() as u64),
        match house.walk() {
            HouseWalk::Random(_) => "",
            HouseWalk::Heading(_) => " with their headings",
            HouseWalk::Goal(_) => " with their headings and destinations",
        },
    ));
    // What a policy planned on demand costs: five bytes a state of a phase, in memory
    // and on disk, and the evaluation that plans a bounded amount by default.
    let phase = househelper_core::PhaseRows::bytes(house.slice_states());
    out.push(format!(
        "a policy planned on demand: {} a phase in its cache and its file; its default evaluation plays {} \
         episodes (`train`'s --eval-episodes, `eval`'s --episodes)\n",
        bytes_text(phase),
        thousands(househelper_core::default_eval_episodes(house, true)),
    ));
    let longest = house.longest_fetch();
    out.push(format!(
        "a horizon that fits: {} steps (twice its longest fetch-and-deliver of {longest} moves, at least {}), the \
         baselines' and simulate's default --max-steps\n",
        house.fitting_max_steps(),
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
    match house.check_dense("no whole table (Q-learning, the whole-table solver)") {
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
