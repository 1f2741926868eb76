//! `househelper train`: the arguments to the one training pipeline
//! ([`househelper_store::Pipeline`]), its progress on stderr and its summary.

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use househelper_core::{EVAL_SEED, Phase, Progress, TrainConfig, thousands};
use househelper_store::{OnStop, TrainError, Trained, Watch};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::TrainArgs;

/// Set by the first Ctrl-C (SIGINT) or SIGTERM: the runs stop at their next look at
/// it (before their next [`househelper_core::BATCH`] of episodes) and what they learned is
/// evaluated and saved, marked interrupted. A second signal exits at once.
static STOP: AtomicBool = AtomicBool::new(false);

/// The exit status of a training stopped by a signal (128 + SIGINT, as shells do).
const EXIT_INTERRUPTED: u8 = 130;

/// The bad lines of an experience log shown one by one; the rest are counted.
const SHOWN_BAD_LINES: usize = 10;

pub(crate) fn run(args: &TrainArgs, given: &clap::ArgMatches) -> anyhow::Result<ExitCode> {
    let pipeline = args.request(given)?.check()?;
    if let (Some(log), Some(bad)) = (&args.experience, pipeline.bad_lines())
        && !args.quiet
        && !args.json
    {
        for line in bad.iter().take(SHOWN_BAD_LINES) {
            eprintln!("skipped {line}");
        }
        if bad.len() > SHOWN_BAD_LINES {
            eprintln!("... and {} more bad line(s)", bad.len() - SHOWN_BAD_LINES);
        }
        eprintln!(
            "learning from {} episode(s) of `{}`; {} bad line(s) skipped",
            pipeline.episodes(),
            log.display(),
            bad.len()
        );
    }
    stop_on_signals()?;
    let mut reporter = Reporter::new(
        pipeline.run_count(),
        pipeline.episodes(),
        pipeline.eval_episodes(),
        args.quiet || args.json,
        args.experience.is_some(),
    );
    if pipeline.on_demand() && !args.on_demand && !args.quiet && !args.json {
        eprintln!(
            "the model learner's whole table of this house does not fit the memory limit: its policy is planned on \
             demand, by (human, ball) slices, as --on-demand asks (docs/commands.md, \"Planned on demand\")"
        );
    }
    if pipeline.on_demand() {
        let threads = rayon::current_num_threads();
        let (house, episodes) = (pipeline.house(), pipeline.eval_episodes());
        reporter.eval_plan = Some(househelper_core::eval_planning(house, episodes, pipeline.run_count(), threads));
    }
    let out = pipeline.out().map(Path::to_owned);
    let trained = pipeline.run(&STOP, &reporter, OnStop::Save).map_err(|e| match (e, &out) {
        (TrainError::Store(e), Some(out)) => {
            anyhow::Error::new(e).context(format!("cannot write policy file `{}`", out.display()))
        }
        (e, _) => e.into(),
    })?;
    let summary = Summary { trained: &trained, log: args.experience.as_deref() };
    if args.json {
        println!("{}", summary.json());
    } else {
        summary.print();
    }
    let out = trained.out.as_deref().unwrap_or(Path::new("")).display();
    if trained.interrupted {
        if !args.quiet {
            eprintln!(
                "training was interrupted; `{out}` holds what was learned, marked interrupted; continue it with \
                 `househelper train --resume {out} --episodes N`"
            );
        }
        return Ok(ExitCode::from(EXIT_INTERRUPTED));
    }
    Ok(ExitCode::SUCCESS)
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

/// Progress on stderr: a bar on a terminal, otherwise a line every few seconds and
/// one at each plan's beginning and end; then the evaluation and the writing.
struct Reporter {
    bar: Option<ProgressBar>,
    quiet: bool,
    total: u64,
    eval_episodes: u64,
    done: Vec<AtomicU64>,
    clock: Instant,
    last_line: Mutex<Instant>,
    /// Whether a plan was reported: the episodes' pace then says nothing of the time
    /// left, so the bar stops showing an ETA.
    planning: AtomicBool,
    /// For policies planned on demand: the phases their evaluation plans, about, and
    /// the seconds that takes.
    eval_plan: Option<(u64, f64)>,
}

/// The bar's template: a bar of fixed width, then the message ([`Reporter::line`])
/// filling the rest of the line, cut to fit, so that the line never wraps.
const TEMPLATE: &str = "{elapsed_precise} [{bar:12}] {wide_msg}";

impl Reporter {
    /// A reporter of `seeds` runs of `episodes` each; `from_log` when they learn from an
    /// experience log (whose episodes the caller names).
    fn new(seeds: u32, episodes: u64, eval_episodes: u64, quiet: bool, from_log: bool) -> Reporter {
        let total = u64::from(seeds) * episodes;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(ProgressStyle::with_template(TEMPLATE).expect("a valid template").progress_chars("=> "));
            bar
        });
        if bar.is_none() && !quiet && !from_log {
            eprintln!("training {seeds} run(s) x {episodes} episodes (Ctrl-C stops them and saves what they learned)");
        }
        Reporter {
            bar,
            quiet,
            total,
            eval_episodes,
            done: (0..seeds).map(|_| AtomicU64::new(0)).collect(),
            clock: Instant::now(),
            last_line: Mutex::new(Instant::now()),
            planning: AtomicBool::new(false),
            eval_plan: None,
        }
    }

    /// The bar's message: the episodes so far, then the rate and the time left while
    /// episodes are the work; or what a run's plan is doing, then the episodes, once
    /// the runs plan (their episodes' pace then says nothing of the time left).
    fn line(&self, done: u64, p: &Progress, phase: Option<String>) -> String {
        let counts = format!("{}/{} episodes", thousands(done), thousands(self.total));
        if let Some(text) = phase {
            return format!("{text} ({counts})");
        }
        if self.planning.load(Ordering::Relaxed) {
            return format!("{counts}, run {}: playing episodes", p.run);
        }
        let rate = done as f64 / self.clock.elapsed().as_secs_f64().max(1e-9);
        let left = Duration::from_secs_f64((self.total.saturating_sub(done)) as f64 / rate.max(1e-9));
        format!(
            "{counts}, {}/s, ETA {}, block success {:.1}%",
            thousands(rate.round() as u64),
            indicatif::HumanDuration(left),
            100.0 * p.block.success_rate()
        )
    }

    /// A phase's line: what a run's plan is doing, or `None` while it plays.
    fn phase_text(p: &Progress) -> Option<String> {
        match p.phase {
            Phase::Playing => None,
            Phase::Planning { episodes, sweeping: None } => {
                Some(format!("run {}: planning on the estimate of {} episodes", p.run, thousands(episodes)))
            }
            // What changes first, so that a narrow bar keeps it.
            Phase::Planning { episodes, sweeping: Some(s) } => Some(format!(
                "run {}: planning, sweep {}, change {:.1e}, {}/{} humans done, estimate of {} episodes",
                p.run,
                s.sweeps,
                s.change,
                s.done,
                s.parts,
                thousands(episodes)
            )),
            Phase::Planned { sweeps, change, seconds } => Some(format!(
                "run {}: planned in {sweeps} sweeps, {seconds:.1} s (last change {change:.1e}); evaluating it",
                p.run
            )),
        }
    }
}

impl Watch for Reporter {
    fn progress(&self, p: &Progress) {
        self.done[p.run as usize].store(p.episodes, Ordering::Relaxed);
        if self.quiet {
            return;
        }
        let done: u64 = self.done.iter().map(|d| d.load(Ordering::Relaxed)).sum();
        let phase = Self::phase_text(p);
        if phase.is_some() {
            self.planning.store(true, Ordering::Relaxed);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(done);
            bar.set_message(self.line(done, p, phase));
            return;
        }
        let mut last = self.last_line.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(text) = phase {
            // A plan's beginning and end always print (a plan can take minutes), its
            // sweeps every 5 s.
            let sweeping = matches!(p.phase, Phase::Planning { sweeping: Some(_), .. });
            if !sweeping || last.elapsed() >= Duration::from_secs(5) {
                *last = Instant::now();
                eprintln!("{text}");
            }
            return;
        }
        if last.elapsed() >= Duration::from_secs(5) {
            *last = Instant::now();
            let secs = self.clock.elapsed().as_secs_f64();
            eprintln!(
                "{done}/{} episodes ({:.0}%), {} episodes/s, run {} block success {:.1}%",
                self.total,
                100.0 * done as f64 / self.total as f64,
                thousands((done as f64 / secs.max(1e-9)).round() as u64),
                p.run,
                100.0 * p.block.success_rate()
            );
        }
    }

    fn learned(&self, interrupted: bool) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        if self.quiet {
            return;
        }
        if interrupted {
            eprintln!("interrupted: evaluating and saving what was learned (press Ctrl-C again to abort)");
        }
        match self.eval_plan {
            Some((phases, seconds)) => eprintln!(
                "evaluating each run greedily on {} episodes, planning about {} phase(s) of the slices they meet: \
                 about {}",
                thousands(self.eval_episodes),
                thousands(phases),
                indicatif::HumanDuration(Duration::from_secs_f64(seconds))
            ),
            None => eprintln!("evaluating each run greedily on {} episodes", thousands(self.eval_episodes)),
        }
    }

    fn saving(&self, out: &Path) {
        if !self.quiet {
            eprintln!("writing {}", out.display());
        }
    }
}

/// The training settings in one line (also the learning curves' subtitle): the
/// learner's own description of them.
pub(crate) fn describe(config: &TrainConfig) -> String {
    config.learner.learner().describe(config)
}

/// A training's summary at the end.
#[derive(Clone, Copy)]
struct Summary<'a> {
    trained: &'a Trained,
    /// The experience log the run learned from, if it did: it has no blocks of its
    /// own episodes to report.
    log: Option<&'a Path>,
}

impl Summary<'_> {
    /// The text summary on stdout, then what to run next.
    fn print(&self) {
        let Trained { house, runs, configs, evaluations, best, eval_episodes, train_seconds, eval_seconds, .. } =
            self.trained;
        println!(
            "{} on the {}x{} house in {train_seconds:.2} s; evaluated in {eval_seconds:.2} s{}",
            self.headline(),
            house.grid().width(),
            house.grid().height(),
            if configs[0].on_demand { " (planning the slices its episodes met)" } else { "" }
        );
        let config = &configs[0];
        let part = runs.first().and_then(|r| r.humans.as_ref());
        match self.log {
            Some(_) => println!("{}", househelper_core::ModelLearner::describe_log(config)),
            None => println!("{}", describe(config)),
        }
        let block_head =
            if self.log.is_some() { String::new() } else { format!(" {:>26} |", "last block: success collide") };
        println!(
            "{:>4} {:>20} |{block_head} {:>33} | {:>9} {:>7}",
            "run", "seed", "greedy eval: success collide timeout", "Msteps/s", "wall s"
        );
        for (run, e) in runs.iter().zip(evaluations) {
            let last = run.blocks.last().copied().unwrap_or_default();
            let block = if self.log.is_some() {
                String::new()
            } else {
                format!(" {:>19.4} {:>6.4} |", last.success_rate(), last.collision_rate())
            };
            println!(
                "{:>4} {:>20} |{block} {:>21.4} {:>7.4} {:>7.4} | {:>9.1} {:>7.2}{}",
                run.index,
                run.seed,
                e.success_rate(),
                e.collision_rate(),
                e.timeout_rate(),
                run.steps as f64 / run.seconds.max(1e-9) / 1e6,
                run.seconds,
                if run.index as usize == *best && part.is_none() { "  <- default" } else { "" }
            );
            if run.interrupted {
                println!("     run {} was interrupted after {} episodes in all", run.index, run.episodes);
            }
            if let Some(test) = run.state.estimate().and_then(househelper_core::Estimate::heading_test) {
                println!("     run {} heading test: {test}", run.index);
                if let Some(cells) = test.headings_matter().then(|| run.state.estimate()?.cell_test()).flatten() {
                    println!("     run {} cell test: {}", run.index, cells.cells_text());
                }
            }
        }
        match (part, evaluations.first()) {
            (Some(humans), Some(e)) => println!(
                "evaluation: {} of {eval_episodes} greedy episodes per run, those whose start has humans {humans}, \
                 from {} starts (seed {EVAL_SEED:#x})",
                e.episodes,
                config.start.name()
            ),
            _ => println!(
                "evaluation: {eval_episodes} greedy episodes per run from {} starts (seed {EVAL_SEED:#x})",
                config.start.name()
            ),
        }
        if let (Some(out), Some(seconds)) = (&self.trained.out, self.trained.save_seconds) {
            if let Some(humans) = self.trained.runs.first().and_then(|r| r.humans.as_ref()) {
                {
                    println!(
                        "wrote {} in {seconds:.2} s: the part of humans {humans} of {} (the figures above count \
                         their episodes only)",
                        out.display(),
                        humans.free()
                    );
                    println!("next: househelper merge PART... --out policy.sqlite, with the parts of the other humans");
                }
            } else {
                {
                    println!("wrote {} in {seconds:.2} s (default policy: run {best})", out.display());
                    println!("{}", next_steps(out));
                }
            }
        }
    }

    /// The first line: what was trained, from what, and whether an interrupt stopped
    /// it (then the episodes the runs did play, not those asked for).
    fn headline(&self) -> String {
        let Trained { runs, episodes, interrupted, .. } = self.trained;
        let played: Vec<String> = runs.iter().map(|r| r.episodes.to_string()).collect();
        let played = played.join(", ");
        match (&self.trained.resumed_from, self.log) {
            // A log's one plan is never stopped (a table of zeros is of no use).
            (_, Some(log)) => format!("learned from {episodes} episode(s) of the experience log `{}`", log.display()),
            (Some(file), None) if *interrupted => format!(
                "resumed {} run(s) of {} for {episodes} more episodes each, stopped by an interrupt: the runs \
                 now have {played} episodes in all",
                runs.len(),
                file.display()
            ),
            (Some(file), None) => {
                format!("resumed {} run(s) of {} for {episodes} more episodes each", runs.len(), file.display())
            }
            (None, None) if *interrupted => {
                let done: u64 = runs.iter().map(|r| r.episodes).sum();
                format!(
                    "stopped by an interrupt: trained {done} of {} episodes ({} run(s) of {episodes} asked, \
                     {played} played)",
                    episodes * runs.len() as u64,
                    runs.len()
                )
            }
            (None, None) => format!("trained {} run(s) x {episodes} episodes", runs.len()),
        }
    }

    /// The summary as one JSON object.
    fn json(&self) -> serde_json::Value {
        let t = self.trained;
        let json_runs: Vec<serde_json::Value> = t
            .runs
            .iter()
            .zip(&t.evaluations)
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
                    "last_block": self.log.is_none().then(|| serde_json::json!({
                        "episodes": last.episodes,
                        "success": last.success_rate(),
                        "collision": last.collision_rate(),
                        "empty_handed": f64::from(last.ends.empty_handed) / f64::from(last.episodes.max(1)),
                        "timeout": f64::from(last.ends.timeout) / f64::from(last.episodes.max(1)),
                        "mean_length": last.mean_length(),
                    })),
                    "eval": e.summary(),
                    "heading_test": run.state.estimate().and_then(househelper_core::Estimate::heading_test).map(|t| serde_json::json!({
                        "statistic": t.statistic,
                        "degrees_of_freedom": t.degrees_of_freedom,
                        "p_value": t.p_value,
                        "turns": t.turns,
                        "sees_headings": t.headings_matter(),
                    })),
                    "cell_test": run.state.estimate().and_then(househelper_core::Estimate::cell_test).map(|c| serde_json::json!({
                        "statistic": c.statistic,
                        "degrees_of_freedom": c.degrees_of_freedom,
                        "p_value": c.p_value,
                    })),
                    "is_default": run.index as usize == t.best,
                })
            })
            .collect();
        serde_json::json!({
            "out": t.out.as_ref().map(|f| f.display().to_string()),
            "resumed_from": t.resumed_from.as_ref().map(|f| f.display().to_string()),
            "interrupted": t.interrupted,
            "bad_lines": t.bad_lines.as_ref().map(Vec::len),
            "experience": self.log.map(|f| f.display().to_string()),
            "humans": t.runs.first().and_then(|r| r.humans.as_ref()).map(ToString::to_string),
            "house": { "width": t.house.grid().width(), "height": t.house.grid().height(), "states": t.house.states().count() },
            "config": t.configs[0],
            "master_seed": t.masters[0],
            "seeds": t.runs.len(),
            "episodes": t.episodes,
            "eval_seed": EVAL_SEED,
            "default_run": t.best,
            "train_seconds": t.train_seconds,
            "eval_seconds": t.eval_seconds,
            "save_seconds": t.save_seconds.unwrap_or(0.0),
            "runs": json_runs,
        })
    }
}

/// What to run next with the policy file `out`.
fn next_steps(out: &Path) -> String {
    let f = shell_word(&out.display().to_string());
    let commands = [
        (format!("househelper eval {f}"), "the default run's exact and sampled rates"),
        (format!("househelper compare {f}"), "against the baselines and the optimum"),
        (format!("househelper plot {f}"), "the learning curves, into curves.png"),
        (format!("househelper replay {f}"), "one episode, step by step"),
    ];
    let width = commands.iter().map(|(c, _)| c.len()).max().unwrap_or(0);
    let mut text = String::from("next:");
    for (command, what) in &commands {
        let _ = write!(text, "\n  {command:width$}  {what}");
    }
    let _ = write!(
        text,
        "\n  Python: househelper.Policy.load({:?}).best_action(robot=..., ...)",
        out.display().to_string()
    );
    text
}

/// `text` as one shell word: as it is when it has no special characters, else quoted.
fn shell_word(text: &str) -> String {
    if !text.is_empty() && text.chars().all(|c| c.is_ascii_alphanumeric() || "-_./+,:@".contains(c)) {
        text.to_owned()
    } else {
        format!("'{}'", text.replace('\'', "'\\''"))
    }
}
