//! `househelper merge`: the parts of one training into its policy file.

use househelper_store::{PolicyFile, merge};

use crate::args::MergeArgs;

pub(crate) fn run(args: &MergeArgs) -> anyhow::Result<()> {
    let merged = merge(&args.parts, &args.out, args.force)?;
    let file = PolicyFile::open(&merged.out)?;
    let runs: Vec<serde_json::Value> = file
        .runs()
        .iter()
        .map(|r| {
            serde_json::json!({
                "run_id": r.run_id,
                "seed": r.seed,
                "episodes": r.episodes,
                "steps": r.steps,
                "visited_states": r.visited_states,
                // The one summary of an evaluation, as `train --json` gives it: of the
                // parts' counts summed, so that `mean_steps` is the whole training's
                // (the successes' steps over the successes).
                "eval": r.evaluation.summary(),
                "is_default": r.is_default,
            })
        })
        .collect();
    if args.json {
        let out = merged.out.display().to_string();
        let summary = serde_json::json!({ "out": out, "parts": merged.parts, "rows": merged.rows, "runs": runs });
        println!("{summary}");
        return Ok(());
    }
    println!(
        "merged {} part(s) into {}: {} run(s), {} Q rows",
        merged.parts,
        merged.out.display(),
        merged.runs,
        merged.rows
    );
    for r in file.runs() {
        let e = &r.evaluation;
        println!(
            "  run {}: greedy eval success {:.4} collide {:.4} timeout {:.4} on {} episodes{}",
            r.run_id,
            e.success_rate(),
            e.collision_rate(),
            e.timeout_rate(),
            e.episodes,
            if r.is_default { "  <- default" } else { "" }
        );
    }
    Ok(())
}
