//! Merging the parts of a training (`train --humans`) into the policy file of the
//! whole training: the same `q_values` rows, curves and evaluation, bit for bit.

use std::path::{Path, PathBuf};

use househelper_core::{Block, Evaluation, Humans, PlanPoint, best_run};

use crate::read::PolicyFile;
use crate::write::{KeyOrder, KeyedRow, PAGE_SIZE, RunRow, write_file};
use crate::{Error, Result};

/// What a merge wrote.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The policy file.
    pub out: PathBuf,
    /// The parts merged.
    pub parts: usize,
    /// The runs of the training.
    pub runs: usize,
    /// The `q_values` rows written.
    pub rows: u64,
}

/// Merges the parts `parts` of one training into the policy file `out` (an existing
/// file replaced only with `force`, and only if it is a policy file or a part).
///
/// The parts must come from the same house, settings, seeds and episodes and cover
/// every human exactly once; anything else is refused naming the part. Each human's
/// rows are copied from its part in key order, one human at a time (memory: one
/// human's part of the table), so the rows are those of the whole training; the
/// blocks, steps, visited states and greedy evaluations of the parts add up to the
/// whole training's, and the default run is chosen from the sums as training chooses
/// it. Learning seconds are summed over the parts.
pub fn merge(parts: &[PathBuf], out: &Path, force: bool) -> Result<Merged> {
    let files = parts.iter().map(|p| PolicyFile::open_part(p)).collect::<Result<Vec<_>>>()?;
    if let Some(p) = parts.iter().find(|p| same_file(p, out)) {
        return Err(Error::Merge(format!("the output `{}` is one of the parts", p.display())));
    }
    crate::check_output(out, force)?;
    let first = files.first().ok_or_else(|| Error::Merge("no part was given".to_owned()))?;
    let house = first.house().clone();
    let name = |f: &PolicyFile| format!("`{}`", f.path().display());
    // Which part holds each human.
    let free = house.grid().free_cells().len();
    let mut owner: Vec<Option<usize>> = vec![None; free];
    for (i, f) in files.iter().enumerate() {
        let humans = f
            .humans()
            .ok_or_else(|| Error::Merge(format!("{} is a whole policy file, not a part of a training", name(f))))?;
        if f.meta().get("layout_toml") != first.meta().get("layout_toml") {
            return Err(Error::Merge(format!("{} is of another house than {}", name(f), name(first))));
        }
        same_training(first, f)?;
        let repeated: Vec<u64> = humans.indices().filter(|&h| owner[h as usize].is_some()).map(u64::from).collect();
        if let Some(&h) = repeated.first() {
            let other = &files[owner[h as usize].expect("repeated")];
            if same_file(f.path(), other.path()) {
                return Err(Error::Merge(format!("{} is given twice", name(f))));
            }
            let shown = humans_text(free, repeated);
            return Err(Error::Merge(format!("{} repeats {shown} of {}", name(f), name(other))));
        }
        for h in humans.indices() {
            owner[h as usize] = Some(i);
        }
    }
    let missing: Vec<u64> = (0..free as u64).filter(|&h| owner[h as usize].is_none()).collect();
    if !missing.is_empty() {
        let (shown, verb) = (humans_text(free, missing.clone()), if missing.len() == 1 { "is" } else { "are" });
        return Err(Error::Merge(format!("{shown} {verb} in no part (the house has {free} free cells)")));
    }
    // The runs' sums.
    let mut sums = Vec::with_capacity(first.runs().len());
    for info in first.runs() {
        let id = info.run_id;
        let mut sum = Sum::default();
        for f in &files {
            sum.add(f, id)?;
        }
        sums.push(sum);
    }
    let evaluations: Vec<Evaluation> = sums.iter().map(|s| s.evaluation).collect();
    let best = best_run(&evaluations);
    let estimates = first.runs().iter().map(|r| first.estimate(r.run_id)).collect::<Result<Vec<_>>>()?;
    let rows: Vec<RunRow<'_>> = first
        .runs()
        .iter()
        .zip(&sums)
        .zip(&estimates)
        .enumerate()
        .map(|(i, ((info, sum), estimate))| RunRow {
            index: info.run_id,
            seed: info.seed,
            master_seed: info.master_seed,
            config: &info.config,
            episodes: info.episodes,
            steps: sum.steps,
            seconds: sum.seconds,
            interrupted: sum.interrupted,
            visited: sum.visited,
            evaluation: sum.evaluation,
            eval_episodes: info.eval_episodes,
            eval_seed: info.eval_seed,
            is_default: i == best,
            estimate: estimate.as_ref(),
            plans: &sum.plans,
            blocks: &sum.blocks,
            on_demand: None,
        })
        .collect();
    // The rows are keyed by the index of the house's policy (a goal house's without
    // destinations, SPEC §10).
    let index = first.index_house().clone();
    let order = KeyOrder::new(&index);
    let expected: u64 = sums.iter().map(|s| s.visited).sum();
    let mut written = 0u64;
    write_file(out, &house, &rows, None, force, PAGE_SIZE, |emit| {
        let mut part = Vec::new();
        for info in first.runs() {
            for &(human, _) in &order.by_column {
                let f = &files[owner[human as usize].expect("every human is in a part")];
                let got = f.human_rows(info.run_id, human)?;
                order
                    .human_rows(&index, human, &got, &mut part, |row: &KeyedRow| {
                        written += 1;
                        emit(info.run_id, row)
                    })
                    .map_err(|source| Error::Io {
                        what: "cannot write the Q values of",
                        path: out.to_owned(),
                        source,
                    })?;
            }
        }
        // Checked before the file is put in place: parts whose rows and counts
        // disagree leave `out` as it was.
        if written != expected {
            return Err(Error::Merge(format!(
                "the parts hold {written} rows of their humans but count {expected} visited states"
            )));
        }
        Ok(())
    })?;
    Ok(Merged { out: out.to_owned(), parts: files.len(), runs: rows.len(), rows: written })
}

/// `humans 3-5` or `human 3`.
fn humans_text(free: usize, list: Vec<u64>) -> String {
    let n = list.len();
    let shown = Humans::from_indices(free, list).map(|h| h.to_string()).unwrap_or_default();
    if n == 1 { format!("human {shown}") } else { format!("humans {shown}") }
}

/// Whether two paths name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Refuses `f` unless its runs are those of `first`'s training: the same ids, seeds,
/// settings, episodes, evaluation and model estimate.
fn same_training(first: &PolicyFile, f: &PolicyFile) -> Result<()> {
    let other = |what: &str| {
        Error::Merge(format!(
            "`{}` is a part of another training than `{}` ({what} differ)",
            f.path().display(),
            first.path().display()
        ))
    };
    if first.runs().len() != f.runs().len() {
        return Err(other("the numbers of runs"));
    }
    for (a, b) in first.runs().iter().zip(f.runs()) {
        if a.run_id != b.run_id || a.seed != b.seed || a.master_seed != b.master_seed {
            return Err(other("the seeds"));
        }
        // The episodes first: the default epsilon schedule follows them.
        if a.episodes != b.episodes {
            return Err(other(&format!("the episodes, {} and {},", a.episodes, b.episodes)));
        }
        if a.config != b.config {
            return Err(other("the settings"));
        }
        if a.eval_seed != b.eval_seed || a.eval_episodes != b.eval_episodes {
            return Err(other("the evaluations"));
        }
        if first.estimate(a.run_id)? != f.estimate(b.run_id)? {
            return Err(other("the model estimates"));
        }
    }
    Ok(())
}

/// A run's figures summed over the parts.
#[derive(Debug, Default)]
struct Sum {
    steps: u64,
    seconds: f64,
    interrupted: bool,
    visited: u64,
    evaluation: Evaluation,
    blocks: Vec<Block>,
    plans: Vec<PlanPoint>,
}

impl Sum {
    /// Adds run `id` of part `f`.
    fn add(&mut self, f: &PolicyFile, id: u32) -> Result<()> {
        let info = f.run(Some(i64::from(id)))?;
        let mismatch =
            |what: &str| Error::Merge(format!("`{}`: run {id} has {what} of the other parts", f.path().display()));
        self.steps += info.steps;
        self.seconds += info.wall_seconds;
        self.interrupted |= info.interrupted;
        self.visited += info.visited_states;
        self.evaluation = self.evaluation.plus(&info.evaluation);
        let blocks = f.blocks(id)?;
        if self.blocks.is_empty() {
            self.blocks = vec![Block::default(); blocks.len()];
        } else if self.blocks.len() != blocks.len() {
            return Err(mismatch("another number of blocks than those"));
        }
        for (s, b) in self.blocks.iter_mut().zip(&blocks) {
            s.add(b);
        }
        let plans = f.plans(id)?;
        if self.plans.is_empty() {
            self.plans = plans
                .iter()
                .map(|p| PlanPoint { evaluation: Evaluation::default(), seconds: 0.0, sweeps: 0, ..*p })
                .collect();
        } else if self.plans.len() != plans.len() {
            return Err(mismatch("another number of plans than those"));
        }
        for (s, p) in self.plans.iter_mut().zip(&plans) {
            if (s.episodes, s.observations.to_bits()) != (p.episodes, p.observations.to_bits()) {
                return Err(mismatch("plans after other experience than those"));
            }
            s.evaluation = s.evaluation.plus(&p.evaluation);
            s.sweeps = s.sweeps.max(p.sweeps);
            s.seconds += p.seconds;
        }
        Ok(())
    }
}
