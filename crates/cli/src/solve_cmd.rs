//! `househelper solve`: the best success probability within `max_steps`, one (human,
//! ball) slice at a time.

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
    let success_start = house.start_parts().map(|p| solver.value(p));
    let seconds = clock.elapsed().as_secs_f64();
    if args.json {
        let out = serde_json::json!({
            "max_steps": args.max_steps,
            "success_uniform": success_uniform,
            "success_uniform_se": sampled.map(|s| s.standard_error),
            "slices_drawn": sampled.map(|s| s.draws),
            "success_start": success_start,
            "valid_starts": house.valid_start_count(),
            "states": house.state_count(),
            "slice_states": house.slice_states(),
            "slices_solved": slices_solved,
            "seconds": seconds,
        });
        println!("{out}");
        return Ok(());
    }
    println!(
        "{}x{} house, {} states, at most {} steps; slices of {} states a phase, {} solved ({} a thread)",
        house.width(),
        house.height(),
        thousands(house.state_count() as u64),
        args.max_steps,
        thousands(house.slice_states() as u64),
        thousands(slices_solved),
        bytes_text(SliceSolver::bytes(&house, args.max_steps)),
    );
    if let Some(s) = sampled {
        println!(
            "best success from uniform starts:  {:.6} ± {:.2e}  (estimated from {} slices drawn, {} distinct; ± one standard error)",
            s.success, s.standard_error, s.draws, s.slices
        );
    } else {
        println!(
            "best success from uniform starts:  {success_uniform:.6}  (mean over {} valid starts)",
            house.valid_start_count()
        );
    }
    match success_start {
        Some(p) => println!("best success from the layout start: {p:.6}"),
        None => println!("best success from the layout start: - (the layout has no start)"),
    }
    println!("solved in {seconds:.2} s");
    Ok(())
}
