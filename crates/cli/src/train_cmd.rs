//! `househelper train`: learn, evaluate each run, write the policy file, summarise.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use househelper_core::{
    Decay, EVAL_SEED, Evaluation, Exploration, House, Progress, Rewards, Run, StartDistribution, TrainConfig, best_run,
    check_table_memory, evaluate_runs,
};
use househelper_store::{PolicyFile, RunRecord};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::{DecayName, ExplorationName, StartName, TrainArgs};

/// Set by the first Ctrl-C (SIGINT) or SIGTERM: the runs stop at their next look at
/// it (before their next [`househelper_core::BATCH`] of episodes) and what they learned is
/// evaluated and saved, marked interrupted. A second signal exits at once.
static STOP: AtomicBool = AtomicBool::new(false);

/// The exit status of a training stopped by a signal (128 + SIGINT, as shells do).
const EXIT_INTERRUPTED: u8 = 130;

/// What a training starts from: new runs, or the runs of a file to continue.
struct Start {
    house: House,
    /// Each run with the settings it learns with.
    runs: Vec<(Run, TrainConfig)>,
    /// The master seed of each run.
    masters: Vec<u64>,
    /// The file written at the end.
    out: PathBuf,
    /// Whether `out` may be replaced if it exists (`--force`, or it is the resumed file).
    replace: bool,
}

pub(crate) fn run(args: &TrainArgs) -> anyhow::Result<ExitCode> {
    let Start { house, mut runs, masters, out, replace } = match &args.resume {
        Some(file) => resumed(args, file)?,
        None => fresh(args)?,
    };
    househelper_store::check_output(&out, replace)?;
    let threads =
        args.threads.map_or_else(|| std::thread::available_parallelism().map_or(1, usize::from), |t| t as usize);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start worker threads")?;
    stop_on_signals()?;

    let reporter = Reporter::new(runs.len() as u32, args.episodes, args.quiet || args.json);
    let clock = Instant::now();
    pool.install(|| househelper_core::continue_runs(&house, &mut runs, args.episodes, &STOP, &|p| reporter.on(p)))?;
    reporter.finish();
    let train_seconds = clock.elapsed().as_secs_f64();
    let (runs, configs): (Vec<Run>, Vec<TrainConfig>) = runs.into_iter().unzip();
    let interrupted = runs.iter().any(|r| r.interrupted);
    if interrupted && !args.quiet {
        eprintln!("interrupted: evaluating and saving what was learned (press Ctrl-C again to abort)");
    }

    let evaluations = pool.install(|| evaluate_runs(&house, &runs, &configs, args.eval_episodes, EVAL_SEED));
    let best = best_run(&evaluations);
    let records = RunRecord::of_training(&runs, &evaluations, &configs, &masters, EVAL_SEED);
    let save_clock = Instant::now();
    househelper_store::save(&out, &house, &records, replace)
        .with_context(|| format!("cannot write policy file `{}`", out.display()))?;
    let save_seconds = save_clock.elapsed().as_secs_f64();

    let summary = Summary {
        args,
        house: &house,
        config: &configs[0],
        runs: &runs,
        evaluations: &evaluations,
        best,
        out: &out,
        master_seed: masters[0],
        train_seconds,
        save_seconds,
    };
    if args.json {
        println!("{}", summary.json());
    } else {
        summary.print();
    }
    if interrupted {
        if !args.quiet {
            eprintln!(
                "training was interrupted; `{}` holds what was learned, marked interrupted; continue it with \
                 `househelper train --resume {} --episodes N`",
                out.display(),
                out.display()
            );
        }
        return Ok(ExitCode::from(EXIT_INTERRUPTED));
    }
    Ok(ExitCode::SUCCESS)
}

/// New runs from the command line's settings.
fn fresh(args: &TrainArgs) -> anyhow::Result<Start> {
    let house = crate::load_house(args.layout.as_deref())?;
    let config = config_of(args);
    config.check(&house)?;
    check_table_memory(&house, args.seeds)?;
    let runs = (0..args.seeds).map(|i| (Run::new(&house, args.seed, i), config)).collect();
    Ok(Start {
        house,
        runs,
        masters: vec![args.seed; args.seeds as usize],
        out: args.out.clone().unwrap_or_else(|| PathBuf::from("policy.sqlite")),
        replace: args.force,
    })
}

/// The runs of a policy file, exactly as their training left them.
fn resumed(args: &TrainArgs, file: &Path) -> anyhow::Result<Start> {
    let policy = PolicyFile::open(file).with_context(|| format!("cannot resume from `{}`", file.display()))?;
    let house = policy.house().clone();
    check_table_memory(&house, policy.runs().len() as u32)?;
    let mut runs = Vec::with_capacity(policy.runs().len());
    let mut masters = Vec::with_capacity(policy.runs().len());
    for info in policy.runs() {
        let run = policy.load_run(info.run_id).with_context(|| format!("cannot resume from `{}`", file.display()))?;
        runs.push((run, info.config));
        masters.push(info.master_seed);
    }
    let out = args.out.clone().unwrap_or_else(|| file.to_owned());
    let replace = args.force || same_file(&out, file);
    Ok(Start { house, runs, masters, out, replace })
}

/// Whether two paths name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Installs the handler of Ctrl-C and SIGTERM (once per process): the first signal
/// asks the runs to stop, a second one exits at once (the output file is then left
/// as it was: only the temporary file is lost).
fn stop_on_signals() -> anyhow::Result<()> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    let installed = INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            if STOP.swap(true, Ordering::SeqCst) {
                eprintln!(
                    "aborted by a second interrupt (the output file is whole: the old one, or the new one if written)"
                );
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
            eprintln!("interrupt: stopping the runs (press Ctrl-C again to abort without saving)");
        })
        .map_err(|e| e.to_string())
    });
    installed.clone().map_err(|e| anyhow::anyhow!("cannot install the Ctrl-C handler: {e}"))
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
            floor: args.explore_floor.0,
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
        if bar.is_none() && !quiet {
            eprintln!("training {seeds} run(s) x {episodes} episodes (Ctrl-C stops them and saves what they learned)");
        }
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
        Exploration::Epsilon { start, end, decay, episodes, floor } => {
            let floor = floor.map_or_else(String::new, |f| format!(", not exploring Q <= {f}"));
            format!("epsilon {start} -> {end} ({decay:?} over {episodes} episodes{floor})")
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
    out: &'a Path,
    master_seed: u64,
    train_seconds: f64,
    save_seconds: f64,
}

impl Summary<'_> {
    /// The text summary on stdout.
    fn print(&self) {
        let Summary { args, house, config, runs, evaluations, best, out, train_seconds, save_seconds, .. } = *self;
        let what = match &args.resume {
            Some(file) => {
                format!("resumed {} run(s) of {} for {} more episodes each", runs.len(), file.display(), args.episodes)
            }
            None => format!("trained {} run(s) x {} episodes", runs.len(), args.episodes),
        };
        println!("{what} on the {}x{} house in {train_seconds:.2} s", house.width(), house.height());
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
            if run.interrupted {
                println!("     run {} was interrupted after {} episodes in all", run.index, run.episodes);
            }
        }
        println!(
            "evaluation: {} greedy episodes per run from {} starts (seed {EVAL_SEED:#x})",
            args.eval_episodes,
            config.start.name()
        );
        println!("wrote {} in {save_seconds:.2} s (default policy: run {best})", out.display());
    }

    /// The summary as one JSON object.
    fn json(&self) -> serde_json::Value {
        let Summary { args, house, config, runs, evaluations, best, out, master_seed, train_seconds, save_seconds } =
            *self;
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
            "out": out.display().to_string(),
            "resumed_from": args.resume.as_ref().map(|f| f.display().to_string()),
            "interrupted": self.runs.iter().any(|r| r.interrupted),
            "house": { "width": house.width(), "height": house.height(), "states": house.state_count() },
            "config": config,
            "master_seed": master_seed,
            "seeds": runs.len(),
            "episodes": args.episodes,
            "eval_seed": EVAL_SEED,
            "default_run": best,
            "train_seconds": train_seconds,
            "save_seconds": save_seconds,
            "runs": runs,
        })
    }
}
