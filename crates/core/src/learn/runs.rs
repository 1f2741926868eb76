//! Around training: many seeded runs of the configured learner in parallel
//! ([`train`], [`continue_runs`]), the memory check of the runs' tables, each run's
//! greedy evaluation and the choice of the best run (the policy file's default).

use std::sync::atomic::AtomicBool;

use rayon::prelude::*;

use crate::House;
use crate::Humans;
use crate::Result;
use crate::Run;
use crate::TrainConfig;
use crate::learn::learner::Lesson;
use crate::learn::registry::LearnerKind;
use crate::learn::run::Progress;
use crate::{EvalQuery, Evaluation};

/// Trains `seeds` runs of `episodes` episodes each, in parallel on the current rayon
/// pool. Run `i` is seeded from `(master, i)` and its results do not depend on the
/// number of threads.
pub fn train(
    house: &House,
    config: &TrainConfig,
    master: u64,
    seeds: u32,
    episodes: u64,
    stop: &AtomicBool,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<Vec<Run>> {
    let mut runs: Vec<(Run, TrainConfig)> =
        (0..seeds).map(|i| (Run::new(house, config.learner, master, i), *config)).collect();
    continue_runs(house, &mut runs, episodes, stop, progress)?;
    Ok(runs.into_iter().map(|(run, _)| run).collect())
}

/// Plays `episodes` more episodes of every run, each with its own settings, in
/// parallel on the current rayon pool (a resumed training: runs read back from a
/// policy file continue exactly where they stopped).
pub fn continue_runs(
    house: &House,
    runs: &mut [(Run, TrainConfig)],
    episodes: u64,
    stop: &AtomicBool,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<()> {
    for (_, config) in runs.iter() {
        config.check(house)?;
    }
    runs.par_iter_mut().with_max_len(1).for_each(|(run, config)| {
        config.learner.learner().continue_run(run, &Lesson { house, config, episodes, stop, progress });
    });
    Ok(())
}

/// Bytes `seeds` runs of `learner` need for the parts of `humans` (all with `None`):
/// each run's Q table and visited marks ([`crate::run_bytes`]) and what its learner
/// needs beside them ([`crate::Learner::extra_bytes`]: the model learner's planning),
/// of those parts only (the rest of the table is never touched, so never in memory),
/// and a batch of starts.
pub fn training_bytes(house: &House, seeds: u32, learner: LearnerKind, humans: Option<&Humans>) -> u64 {
    let batch = crate::BATCH * 32;
    let tables = crate::run_bytes(house) - batch + learner.learner().extra_bytes(house);
    let parts = humans.map_or(tables, |h| h.share_of(tables));
    u64::from(seeds) * (parts + batch)
}

/// Refuses `seeds` runs of `learner` that learn the parts of `humans` (all with `None`)
/// when their tables together ([`training_bytes`]) would pass `limit` bytes.
pub fn check_training_memory(
    house: &House,
    seeds: u32,
    learner: LearnerKind,
    humans: Option<&Humans>,
    limit: u64,
) -> Result<()> {
    let what = learner.learner().memory();
    let of = humans.filter(|h| !h.is_all()).map_or_else(String::new, |h| format!(" of humans {h}"));
    let bytes = training_bytes(house, seeds, learner, humans);
    crate::check_memory(&format!("training {seeds} run(s){of} ({what})"), bytes, house, limit)
}

/// Evaluates every run greedily (ties to the lowest action id) on `episodes` fresh
/// episodes from its own configuration's start distribution and horizon (`configs[i]`
/// for `runs[i]`: a resumed file may hold runs of several trainings), all with the same
/// `seed`, in parallel on the current rayon pool. A run planned on demand plans the
/// slices its evaluation meets. A run of some humans counts the
/// episodes of its humans only ([`EvalQuery::humans`]).
pub fn evaluate_runs(
    house: &House,
    runs: &[Run],
    configs: &[TrainConfig],
    episodes: u64,
    seed: u64,
) -> Vec<Evaluation> {
    assert_eq!(runs.len(), configs.len(), "one configuration per run");
    runs.par_iter()
        .zip(configs)
        .map(|(run, config)| {
            let query = EvalQuery { episodes, seed, humans: run.humans.as_ref(), ..EvalQuery::of_config(config) };
            // A table is over the index of the house's policy, read through the view of
            // the house's states (the identity but on a goal house, SPEC §10).
            let view = house.policy_view();
            match run.state.on_demand() {
                Some(policy) => query.run_on_demand(house, policy),
                None => query.run_policy(house, |_, p| run.q.best_action(view.state(p))),
            }
        })
        .collect()
}

/// The run with the best evaluation: most successes, then fewest collisions, then the
/// lowest index (the rule of `is_default` in the policy file). 0 for no runs.
pub fn best_run(evaluations: &[Evaluation]) -> usize {
    let mut best = 0;
    for (i, e) in evaluations.iter().enumerate() {
        let b = &evaluations[best];
        if (e.ends.success, std::cmp::Reverse(e.ends.collision)) > (b.ends.success, std::cmp::Reverse(b.ends.collision))
        {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(success: u64, collision: u64) -> Evaluation {
        Evaluation {
            episodes: 100,
            ends: crate::Ends { success, collision, ..crate::Ends::default() },
            ..Evaluation::default()
        }
    }

    #[test]
    fn the_best_run_succeeds_most_then_collides_least_then_comes_first() {
        assert_eq!(best_run(&[eval(90, 5), eval(95, 5), eval(95, 3), eval(95, 3)]), 2);
        assert_eq!(best_run(&[eval(90, 5), eval(90, 5)]), 0);
        assert_eq!(best_run(&[]), 0);
    }

    #[test]
    fn table_memory_is_limited() {
        let house = House::default();
        assert!(check_training_memory(&house, 1, LearnerKind::Q, None, 1 << 30).is_ok());
        let err = check_training_memory(&house, 1024, LearnerKind::Model, None, 16 << 30).unwrap_err();
        assert!(err.to_string().contains("use fewer seeds"), "{err}");
    }
}
