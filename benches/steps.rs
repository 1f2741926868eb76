//! Step throughput (`cargo bench -p househelper-bench`): environment steps alone, training steps (step,
//! action choice, update) on one thread, and K seeds on all threads (one seed spreads
//! its humans over the threads). Criterion
//! reports elements/s, an element being one environment step.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use househelper_core::{Action, House, Run, RunRng, StartDistribution, Step, TrainConfig};
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

/// Episodes a timed call plays: one batch, as the real command plays them.
const EPISODES: u64 = househelper_core::BATCH;

fn env_steps(c: &mut Criterion) {
    let n = 1_000_000u64;
    let mut g = c.benchmark_group("env");
    g.throughput(Throughput::Elements(n));
    // The default house; SPEC §11's studio (a 3 x 3 body, two moves a step) and the
    // flat at 10 cm (three 5 x 5 bodies, three moves a step, past every table).
    for (name, house) in [
        ("step_random_actions", House::default()),
        (
            "step_random_actions_body_studio",
            House::from_toml(include_str!("../crates/core/layouts/body-studio.toml")).unwrap(),
        ),
        ("step_random_actions_flat", House::from_toml(include_str!("../crates/core/layouts/flat-60x40.toml")).unwrap()),
    ] {
        g.bench_function(name, |b| {
            let mut rng = RunRng::seed_from_u64(1);
            b.iter(|| {
                let mut p = StartDistribution::Uniform.sample(&house, &mut rng);
                for _ in 0..n {
                    let a = Action::ALL[rng.random_range(0..4usize)];
                    p = match house.step(p, a, &mut rng) {
                        Step::Continue(next) => next,
                        Step::End(_) => StartDistribution::Uniform.sample(&house, &mut rng),
                    };
                }
                black_box(p)
            });
        });
    }
    g.finish();
}

/// A run after `episodes` episodes of the default settings, and the steps its next
/// `EPISODES` episodes take (deterministic, so known before timing).
fn warmed(house: &House, config: &TrainConfig, episodes: u64, index: u32) -> (Run, u64) {
    let stop = AtomicBool::new(false);
    let mut run = Run::new(house, config.learner, 7, index);
    run.train(house, config, episodes, &stop, &|_| {});
    let mut probe = run.clone();
    probe.train(house, config, EPISODES, &stop, &|_| {});
    let steps = probe.steps - run.steps;
    (run, steps)
}

fn train_steps(c: &mut Criterion) {
    let house = House::default();
    let config = TrainConfig::default();
    let stop = AtomicBool::new(false);
    let mut g = c.benchmark_group("train");
    g.sample_size(10);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    // Early (epsilon near 1, long episodes) and late (epsilon 0, short episodes).
    for (name, before) in [("one_thread_early", 0), ("one_thread_late", 4_000_000)] {
        let (run, steps) = warmed(&house, &config, before, 0);
        g.throughput(Throughput::Elements(steps));
        g.bench_function(name, |b| {
            b.iter_batched(
                || run.clone(),
                |mut r| {
                    one.install(|| r.train(&house, &config, EPISODES, &stop, &|_| {}));
                    r
                },
                BatchSize::PerIteration,
            );
        });
    }
    for k in [1usize, 2] {
        let runs: Vec<(Run, u64)> = (0..k).map(|i| warmed(&house, &config, 4_000_000, i as u32)).collect();
        g.throughput(Throughput::Elements(runs.iter().map(|r| r.1).sum()));
        g.bench_function(format!("{k}_seeds_all_threads_late"), |b| {
            b.iter_batched(
                || runs.iter().map(|r| r.0.clone()).collect::<Vec<_>>(),
                |mut rs| {
                    rs.par_iter_mut().for_each(|r| r.train(&house, &config, EPISODES, &stop, &|_| {}));
                    rs
                },
                BatchSize::PerIteration,
            );
        });
    }
    g.finish();
}

criterion_group!(benches, env_steps, train_steps);
criterion_main!(benches);
