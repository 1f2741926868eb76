//! `househelper solve`: the best success probability within `max_steps`, one (human,
//! ball) slice at a time. With the goal walk (SPEC §10) it is the full-information
//! optimum, the destinations seen: an upper bound for every policy, and labelled so.

use std::time::Instant;

use househelper_core::{SliceSolver, bytes_text, check_bytes, thousands};

use crate::args::SolveArgs;

pub(crate) fn run(args: &SolveArgs) -> anyhow::Result<()> {
    let house = crate::load_house(args.layout.as_deref())?;
    let threads = rayon::current_num_threads() as u64;
    let bytes = SliceSolver::bytes(&house, args.max_steps) * threads;
    let what = format!("solving {threads} slice(s) at once (one a thread)");
    check_bytes(&what, bytes, &house, crate::memory_limit(args.max_memory))?;
    let solver = SliceSolver::new(&house, args.max_steps);
    let clock = Instant::now();
    // The uniform figure: every slice solved, or an estimate from the drawn ones.
    let (success_uniform, slices_solved, sampled) = match args.slices {
        None => {
            let u = solver.uniform();
            (u.success, u.slices, None)
        }
        Some(n) => {
            let s = solver.sample(n, args.seed);
            (s.success, s.slices, Some(s))
        }
    };
    // With the goal walk a start may be several equally likely states (its
    // destinations drawn): their mean.
    let success_start = house.starts().layout_start_value(|p| solver.value(p));
    let upper_bound = house.walk().has_destinations();
    let seconds = clock.elapsed().as_secs_f64();
    if args.json {
        let out = serde_json::json!({
            "max_steps": args.max_steps,
            "success_uniform": success_uniform,
            "success_uniform_se": sampled.map(|s| s.standard_error),
            "slices_drawn": sampled.map(|s| s.draws),
            "success_start": success_start,
            "valid_starts": house.starts().valid_start_count(),
            "states": house.states().count(),
            "slice_states": house.states().slice_states(),
            "slices_solved": slices_solved,
            "seconds": seconds,
        });
        let mut out = out;
        // A random walk's output is as it always was; the others name their walk.
        if house.walk().random().is_none() {
            out["walk"] = house.walk().name().into();
            out["upper_bound"] = upper_bound.into();
        }
        println!("{out}");
        return Ok(());
    }
    println!(
        "{}x{} house, {} states, at most {} steps; slices of {} states a phase, {} solved ({} a thread)",
        house.grid().width(),
        house.grid().height(),
        thousands(house.states().count() as u64),
        args.max_steps,
        thousands(house.states().slice_states() as u64),
        thousands(slices_solved),
        bytes_text(SliceSolver::bytes(&house, args.max_steps)),
    );
    if house.walk().random().is_none() {
        println!("obstacles walk: {}", house.walk());
    }
    if let Some(body) = house.body().summary() {
        println!("obstacle bodies: {body}");
    }
    if upper_bound {
        println!(
            "the full-information optimum (the policy sees the destinations): an upper bound for every policy, which sees cells and headings only"
        );
    }
    let best = if upper_bound { "bound on success" } else { "best success" };
    if let Some(s) = sampled {
        println!(
            "{best} from uniform starts:  {:.6} ± {:.2e}  (estimated from {} slices drawn, {} distinct; ± one standard error)",
            s.success, s.standard_error, s.draws, s.slices
        );
    } else {
        println!(
            "{best} from uniform starts:  {success_uniform:.6}  (mean over {} valid starts)",
            house.starts().valid_start_count()
        );
    }
    match success_start {
        Some(p) => println!("{best} from the layout start: {p:.6}"),
        None => println!("{best} from the layout start: - (the layout has no start)"),
    }
    println!("solved in {seconds:.2} s");
    Ok(())
}
