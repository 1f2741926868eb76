//! `househelper train`: learn, evaluate each run, write the policy file, summarise.

use std::io::IsTerminal as _;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use househelper_core::{
    Decay, EVAL_SEED, Evaluation, Exploration, House, Progress, Rewards, Run, StartDistribution, TrainConfig, best_run,
    check_table_memory, evaluate_runs,
};
use househelper_store::RunRecord;
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::{DecayName, ExplorationName, StartName, TrainArgs};

pub(crate) fn run(args: &TrainArgs) -> anyhow::Result<()> {
    let house = crate::load_house(args.layout.as_deref())?;
    let config = config_of(args);
    config.check(&house)?;
    check_table_memory(&house, args.seeds)?;
    househelper_store::check_output(&args.out, args.force)?;
    let threads =
        args.threads.map_or_else(|| std::thread::available_parallelism().map_or(1, usize::from), |t| t as usize);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start worker threads")?;

    let reporter = Reporter::new(args.seeds, args.episodes, args.quiet || args.json);
    let clock = Instant::now();
    let stop = AtomicBool::new(false);
    let runs = pool.install(|| {
        househelper_core::train(&house, &config, args.seed, args.seeds, args.episodes, &stop, &|p| reporter.on(p))
    })?;
    reporter.finish();
    let train_seconds = clock.elapsed().as_secs_f64();

    let configs = vec![config; runs.len()];
    let evaluations = pool.install(|| evaluate_runs(&house, &runs, &configs, args.eval_episodes, EVAL_SEED));
    let best = best_run(&evaluations);
    let masters = vec![args.seed; runs.len()];
    let records = RunRecord::of_training(&runs, &evaluations, &configs, &masters, EVAL_SEED);
    let save_clock = Instant::now();
    househelper_store::save(&args.out, &house, &records, args.force)
        .with_context(|| format!("cannot write policy file `{}`", args.out.display()))?;
    let save_seconds = save_clock.elapsed().as_secs_f64();

    let summary = Summary {
        args,
        house: &house,
        config: &config,
        runs: &runs,
        evaluations: &evaluations,
        best,
        train_seconds,
        save_seconds,
    };
    if args.json {
        println!("{}", summary.json());
    } else {
        summary.print();
    }
    Ok(())
}

fn config_of(args: &TrainArgs) -> TrainConfig {
    let exploration = match args.exploration {
        ExplorationName::Paper => Exploration::Paper,
        ExplorationName::Epsilon => Exploration::Epsilon {
            start: args.epsilon_start,
            end: args.epsilon_end,
            decay: match args.epsilon_decay {
                DecayName::Linear => Decay::Linear,
                DecayName::Exponential => Decay::Exponential,
            },
            episodes: args.epsilon_episodes.unwrap_or_else(|| Exploration::default_decay_episodes(args.episodes)),
        },
    };
    TrainConfig {
        alpha: args.alpha,
        gamma: args.gamma,
        exploration,
        start: match args.start {
            StartName::Uniform => StartDistribution::Uniform,
            StartName::Layout => StartDistribution::Layout,
        },
        rewards: Rewards {
            success: args.reward_success,
            collision: args.reward_collision,
            empty_handed: args.reward_empty_handed,
            step: args.reward_step,
        },
        max_steps: args.max_steps,
        block: args.block,
    }
}

/// Progress on stderr: a bar on a terminal, a line every few seconds otherwise.
struct Reporter {
    bar: Option<ProgressBar>,
    quiet: bool,
    total: u64,
    done: Vec<AtomicU64>,
    clock: Instant,
    last_line: Mutex<Instant>,
}

impl Reporter {
    fn new(seeds: u32, episodes: u64, quiet: bool) -> Reporter {
        let total = u64::from(seeds) * episodes;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{wide_bar}] {human_pos}/{human_len} episodes, {per_sec}, ETA {eta} {msg}",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            );
            bar
        });
        Reporter {
            bar,
            quiet,
            total,
            done: (0..seeds).map(|_| AtomicU64::new(0)).collect(),
            clock: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        }
    }

    fn on(&self, p: &Progress) {
        self.done[p.run as usize].store(p.episodes, Ordering::Relaxed);
        if self.quiet {
            return;
        }
        let done: u64 = self.done.iter().map(|d| d.load(Ordering::Relaxed)).sum();
        let success = 100.0 * p.block.success_rate();
        if let Some(bar) = &self.bar {
            bar.set_position(done);
            bar.set_message(format!("block success {success:.1}%"));
            return;
        }
        let mut last = self.last_line.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if last.elapsed() >= Duration::from_secs(5) {
            *last = Instant::now();
            let secs = self.clock.elapsed().as_secs_f64();
            eprintln!(
                "{done}/{} episodes ({:.0}%), {:.0} episodes/s, run {} block success {success:.1}%",
                self.total,
                100.0 * done as f64 / self.total as f64,
                done as f64 / secs,
                p.run
            );
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The training settings in one line (also the learning curves' subtitle).
pub(crate) fn describe(config: &TrainConfig) -> String {
    let exploration = match config.exploration {
        Exploration::Paper => "paper (greedy, random ties)".to_owned(),
        Exploration::Epsilon { start, end, decay, episodes } => {
            format!("epsilon {start} -> {end} ({decay:?} over {episodes} episodes)")
                .replace("Linear", "linear")
                .replace("Exponential", "exponential")
        }
    };
    format!(
        "exploration {exploration}, alpha {}, gamma {}, {} starts, max {} steps",
        config.alpha,
        config.gamma,
        config.start.name(),
        config.max_steps
    )
}

/// What a training produced, for the summary at the end.
#[derive(Clone, Copy)]
struct Summary<'a> {
    args: &'a TrainArgs,
    house: &'a House,
    config: &'a TrainConfig,
    runs: &'a [Run],
    evaluations: &'a [Evaluation],
    best: usize,
    train_seconds: f64,
    save_seconds: f64,
}

impl Summary<'_> {
    /// The text summary on stdout.
    fn print(&self) {
        let Summary { args, house, config, runs, evaluations, best, train_seconds, save_seconds } = *self;
        println!(
            "trained {} run(s) x {} episodes on the {}x{} house in {train_seconds:.2} s",
            runs.len(),
            args.episodes,
            house.width(),
            house.height()
        );
        println!("{}", describe(config));
        println!(
            "{:>4} {:>20} | {:>26} | {:>33} | {:>9} {:>7}",
            "run", "seed", "last block: success collide", "greedy eval: success collide timeout", "Msteps/s", "wall s"
        );
        for (run, e) in runs.iter().zip(evaluations) {
            let last = run.blocks.last().copied().unwrap_or_default();
            println!(
                "{:>4} {:>20} | {:>19.4} {:>6.4} | {:>21.4} {:>7.4} {:>7.4} | {:>9.1} {:>7.2}{}",
                run.index,
                run.seed,
                last.success_rate(),
                last.collision_rate(),
                e.success_rate(),
                e.collision_rate(),
                e.timeout_rate(),
                run.steps as f64 / run.seconds.max(1e-9) / 1e6,
                run.seconds,
                if run.index as usize == best { "  <- default" } else { "" }
            );
        }
        println!(
            "evaluation: {} greedy episodes per run from {} starts (seed {EVAL_SEED:#x})",
            args.eval_episodes,
            config.start.name()
        );
        println!("wrote {} in {save_seconds:.2} s (default policy: run {best})", args.out.display());
    }

    /// The summary as one JSON object.
    fn json(&self) -> serde_json::Value {
        let Summary { args, house, config, runs, evaluations, best, train_seconds, save_seconds } = *self;
        let rates = |e: &Evaluation| {
            serde_json::json!({
                "episodes": e.episodes,
                "success": e.success_rate(),
                "collision": e.collision_rate(),
                "empty_handed": e.empty_handed_rate(),
                "timeout": e.timeout_rate(),
                "mean_steps": e.mean_success_steps(),
            })
        };
        let runs: Vec<serde_json::Value> = runs
            .iter()
            .zip(evaluations)
            .map(|(run, e)| {
                let last = run.blocks.last().copied().unwrap_or_default();
                serde_json::json!({
                    "run_id": run.index,
                    "seed": run.seed,
                    "episodes": run.episodes,
                    "steps": run.steps,
                    "wall_seconds": run.seconds,
                    "steps_per_second": run.steps as f64 / run.seconds.max(1e-9),
                    "interrupted": run.interrupted,
                    "visited_states": run.q.visited(),
                    "last_block": {
                        "episodes": last.episodes,
                        "success": last.success_rate(),
                        "collision": last.collision_rate(),
                        "empty_handed": f64::from(last.empty_handed) / f64::from(last.episodes.max(1)),
                        "timeout": f64::from(last.timeout) / f64::from(last.episodes.max(1)),
                        "mean_length": last.mean_length(),
                    },
                    "eval": rates(e),
                    "is_default": run.index as usize == best,
                })
            })
            .collect();
        serde_json::json!({
            "out": args.out.display().to_string(),
            "house": { "width": house.width(), "height": house.height(), "states": house.state_count() },
            "config": config,
            "master_seed": args.seed,
            "seeds": args.seeds,
            "episodes": args.episodes,
            "eval_seed": EVAL_SEED,
            "default_run": best,
            "train_seconds": train_seconds,
            "save_seconds": save_seconds,
            "runs": runs,
        })
    }
}
