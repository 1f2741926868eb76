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
    let Some(difference) = first_difference(first, f)? else { return Ok(()) };
    let what = match difference {
        RunsDiffer::Count => "the numbers of runs".to_owned(),
        RunsDiffer::Seeds(_) => "the seeds".to_owned(),
        // The episodes first: the default epsilon schedule follows them.
        RunsDiffer::Episodes { episodes: [a, b], .. } => format!("the episodes, {a} and {b},"),
        RunsDiffer::Settings(_) => "the settings".to_owned(),
        RunsDiffer::Evaluations(_) => "the evaluations".to_owned(),
        RunsDiffer::Estimates(_) => "the model estimates".to_owned(),
    };
    Err(Error::Merge(format!(
        "`{}` is a part of another training than `{}` ({what} differ)",
        f.path().display(),
        first.path().display()
    )))
}

/// What first differs between the runs of two policy files, run by run in their
/// order; a run's number is that of the first file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RunsDiffer {
    /// They have different numbers of runs.
    Count,
    /// A run's id, seed or master seed.
    Seeds(u32),
    /// A run's episodes.
    Episodes {
        /// The run.
        run: u32,
        /// Its episodes in the first file and in the second.
        episodes: [u64; 2],
    },
    /// A run's settings.
    Settings(u32),
    /// A run's evaluation: its seed or its episodes.
    Evaluations(u32),
    /// A run's model estimate.
    Estimates(u32),
}

/// The first difference of the runs of `a` and `b` ([`RunsDiffer`]): the numbers of
/// runs, then run by run the seeds, the episodes, the settings, the evaluation and
/// the model estimate (read only where all else is the same); `None` when they are
/// the same.
pub(crate) fn first_difference(a: &PolicyFile, b: &PolicyFile) -> Result<Option<RunsDiffer>> {
    if a.runs().len() != b.runs().len() {
        return Ok(Some(RunsDiffer::Count));
    }
    for (x, y) in a.runs().iter().zip(b.runs()) {
        let run = x.run_id;
        let differs = if x.run_id != y.run_id || x.seed != y.seed || x.master_seed != y.master_seed {
            Some(RunsDiffer::Seeds(run))
        } else if x.episodes != y.episodes {
            Some(RunsDiffer::Episodes { run, episodes: [x.episodes, y.episodes] })
        } else if x.config != y.config {
            Some(RunsDiffer::Settings(run))
        } else if x.eval_seed != y.eval_seed || x.eval_episodes != y.eval_episodes {
            Some(RunsDiffer::Evaluations(run))
        } else if a.estimate(x.run_id)? != b.estimate(y.run_id)? {
            Some(RunsDiffer::Estimates(run))
        } else {
            None
        };
        if differs.is_some() {
            return Ok(differs);
        }
    }
    Ok(None)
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
