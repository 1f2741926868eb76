//! `househelper plan`: (human, ball) slices of a policy planned on demand planned and
//! added to its file.

use anyhow::{Context as _, bail};
use househelper_core::House;
use househelper_store::{PolicyFile, plan_slices};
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
    let done = plan_slices(path, args.run, &slices, limit)
        .with_context(|| format!("cannot plan slices of `{}`", path.display()))?;
    let seconds = clock.elapsed().as_secs_f64();
    if args.json {
        let out = json!({
            "file": path.display().to_string(),
            "run": done.run,
            "slices": slices.len(),
            "phases_added": done.added,
            "phases_present": done.present,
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
/// cell checked against the house: a human on a free cell, a ball on a ball cell other
/// than the human's.
fn slices_of(house: &House, args: &PlanArgs) -> anyhow::Result<Vec<(u32, u32)>> {
    if args.all {
        let humans = house.free_cells().len() as u32;
        return Ok((0..humans).flat_map(|human| house.slice_balls(human).map(move |ball| (human, ball))).collect());
    }
    let mut humans = Vec::new();
    for &(x, y) in &args.humans {
        let cell = house.cell_at("human", x, y).context("--humans")?;
        let index = house.free_index(cell).with_context(|| {
            format!(
                "--humans: cell ({x},{y}) is on furniture `{}`, not a free cell",
                house.furniture_at(cell).unwrap_or("?")
            )
        })?;
        humans.push((index, cell));
    }
    let mut balls = Vec::new();
    for &(x, y) in &args.balls {
        let cell = house.cell_at("ball", x, y).context("--balls")?;
        let index = house.ball_index(cell).with_context(|| {
            format!(
                "--balls: cell ({x},{y}) is not a ball cell (furniture `{}` with no free neighbour)",
                house.furniture_at(cell).unwrap_or("?")
            )
        })?;
        balls.push((index, cell));
    }
    let mut slices = Vec::new();
    for &(h, hc) in &humans {
        for &(b, bc) in &balls {
            if hc == bc {
                bail!("--balls: the ball at ({},{}) is on the human's cell: no episode has that slice", bc.x, bc.y);
            }
            slices.push((h, b));
        }
    }
    Ok(slices)
}
