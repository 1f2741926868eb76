//! `househelper eval`: one policy (a file's run or a baseline) evaluated by sampling
//! and exactly, in its own house or in another of the same map (another walk or
//! `stay`: SPEC §10), and the pieces `compare` shares with it.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context as _, bail};
use househelper_core::{
    Baseline, Controller, EVAL_SEED, EvalQuery, EvalSummary, Evaluation, ExactEvaluation, ExactLedger, House,
    HumanEnds, Humans, NoLedger, PLAN_SECONDS_PER_UNIT, Planner, PlannerSettings, QTable, Rates, Sees, SlicePolicy,
    SliceSolver, StartDistribution, State, check_bytes, check_memory, exact_bytes, exact_evaluate_kept, exact_seconds,
    map_difference, policy_bytes, solver_bytes, thousands, wilson_interval,
};
use househelper_store::{ExactRecord, PolicyFile};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};

use crate::args::{EvalArgs, EvalSettings};

/// The most decisions (states times steps) for which `eval` evaluates the online
/// planner exactly.
pub(crate) const PLANNER_EXACT_DECISIONS: u64 = 500_000;

/// Whether `controller`'s exact evaluation is done: always, but for the planner,
/// which decides by a search in every state at every step of it, where those decisions
/// are at most [`PLANNER_EXACT_DECISIONS`].
pub(crate) fn planner_exact_fits(house: &House, controller: &Controller<'_>, max_steps: u32) -> bool {
    let decisions = (house.states().count() as u64).saturating_mul(u64::from(max_steps));
    !matches!(controller, Controller::Planner(_)) || decisions <= PLANNER_EXACT_DECISIONS
}

/// A learned policy read from a file.
pub(crate) struct Learned {
    pub(crate) path: PathBuf,
    pub(crate) run_id: u32,
    pub(crate) policy: LearnedPolicy,
    pub(crate) max_steps: u32,
    /// The humans whose parts were loaded (`None`: all).
    pub(crate) humans: Option<Humans>,
    /// The house the policy was made for, when it is evaluated in another of the same
    /// map (`--layout`): what it sees is what a policy of that house sees.
    pub(crate) made_for: Option<House>,
}

/// What a policy file's run decides with: its Q table, or (planned on demand) its law
/// and the slices planned, more planned as they are needed.
pub(crate) enum LearnedPolicy {
    Table(QTable),
    OnDemand(Box<SlicePolicy>),
}

impl Learned {
    /// What it sees ([`Sees::of`] the house it was made for).
    pub(crate) fn sees(&self, house: &House) -> Sees {
        Sees::of(self.made_for.as_ref().unwrap_or(house))
    }

    /// Its greedy controller, in its own house's index.
    pub(crate) fn controller(&self) -> Controller<'_> {
        match &self.policy {
            LearnedPolicy::Table(q) => Controller::Greedy(q),
            LearnedPolicy::OnDemand(p) => Controller::OnDemand(p),
        }
    }

    /// Its Q table, unless it is planned on demand.
    pub(crate) fn table(&self) -> Option<&QTable> {
        match &self.policy {
            LearnedPolicy::Table(q) => Some(q),
            LearnedPolicy::OnDemand(_) => None,
        }
    }
}

/// The policy of run `run_id` of `policy`: its Q table (the parts of `humans`), once it
/// is known to fit in `limit` bytes, or (planned on demand) its law and slices in a
/// cache of `limit` bytes.
pub(crate) fn learned_policy(
    policy: &PolicyFile,
    run_id: u32,
    humans: Option<&Humans>,
    limit: u64,
) -> anyhow::Result<LearnedPolicy> {
    if policy.on_demand().is_some() {
        if humans.is_some() {
            bail!(
                "`{}` is planned on demand, by (human, ball) slices: --humans reads the parts of a whole table; leave \
                 it out",
                policy.path().display()
            );
        }
        return Ok(LearnedPolicy::OnDemand(Box::new(policy.slice_policy(run_id, limit)?)));
    }
    let whole = policy_bytes(policy.house());
    let bytes = humans.map_or(whole, |h| h.share_of(whole));
    check_memory("the policy's Q table", bytes, policy.house(), limit)?;
    Ok(LearnedPolicy::Table(match humans {
        Some(h) => policy.q_table_of(run_id, h)?,
        None => policy.q_table(run_id)?,
    }))
}

/// The house to evaluate in and the learned policy, if a file was given: a layout
/// other than the file's is the house to evaluate it in, if its map is the file's.
pub(crate) fn load(file: Option<&Path>, settings: &EvalSettings) -> anyhow::Result<(House, Option<Learned>)> {
    if file.is_none() && settings.run.is_some() {
        bail!("--run selects a run of a policy file, and no policy file was given");
    }
    load_policy(file, settings.layout.as_deref(), settings.run, settings.max_memory, "evaluate", None, true)
}

/// The house of `layout` (else of the policy file, else the default house) and the
/// learned policy of `file`'s run `run` (else its default run), if a file was given,
/// once its table is known to fit in `--max-memory`. A layout other than the file's is
/// refused, unless `elsewhere` (evaluation) and its map is the file's: then it is the
/// house returned, and the policy's own house is kept in [`Learned::made_for`]. `verb`
/// (`evaluate`, `simulate`) says what was to be done with the file.
pub(crate) fn load_policy(
    file: Option<&Path>,
    layout: Option<&Path>,
    run: Option<i64>,
    max_memory: Option<u64>,
    verb: &str,
    humans: Option<&str>,
    elsewhere: bool,
) -> anyhow::Result<(House, Option<Learned>)> {
    let house = layout.map(|p| crate::load_house(Some(p))).transpose()?;
    let Some(path) = file else {
        return Ok((house.unwrap_or_default(), None));
    };
    let policy = PolicyFile::open(path).with_context(|| format!("cannot {verb} `{}`", path.display()))?;
    let mut other = None;
    if let (Some(house), Some(layout_path)) = (house, layout)
        && house.layout() != policy.house().layout()
    {
        let (file, layout) = (path.display(), layout_path.display());
        match map_difference(policy.house(), &house) {
            Some(difference) if elsewhere => bail!(
                "policy file `{file}` was trained on another layout than `{layout}`, and a policy is evaluated only in \
                 a house of its own map (another walk or stay): the houses' maps differ: {difference}"
            ),
            _ if !elsewhere => bail!(
                "policy file `{file}` was trained on another layout than `{layout}`; {verb} it without --layout (its \
                 own layout is stored in the file) or train on that layout"
            ),
            _ => other = Some(house),
        }
    }
    let run = policy.run(run)?;
    let (run_id, max_steps) = (run.run_id, run.config.max_steps);
    let limit = crate::memory_limit(max_memory);
    let humans = humans.map(|h| Humans::parse(policy.house(), h)).transpose()?;
    let learned = learned_policy(&policy, run_id, humans.as_ref(), limit)?;
    let own = policy.house().clone();
    let (house, made_for) = match other {
        Some(other) => (other, Some(own)),
        None => (own, None),
    };
    let path = path.to_owned();
    Ok((house, Some(Learned { path, run_id, policy: learned, max_steps, humans, made_for })))
}

/// The chain a learned policy is evaluated on in `house` ([`House::chain_for`] what
/// it sees), if it was made for another house of the map.
pub(crate) fn chain_of(house: &House, learned: Option<&Learned>) -> anyhow::Result<Option<House>> {
    match learned {
        Some(l) if l.made_for.is_some() => {
            Ok(Some(house.chain_for(l.sees(house)).context("cannot build the chain to evaluate the policy on")?))
        }
        _ => Ok(None),
    }
}

/// The start distribution of `--start`, checked against the house.
pub(crate) fn start_of(start: StartDistribution, house: &House) -> anyhow::Result<StartDistribution> {
    if start == StartDistribution::Layout && house.start().is_none() {
        bail!("--start layout needs a layout with a [start] table, and this one has none")
    }
    Ok(start)
}

/// A baseline's controller from its command-line name.
pub(crate) fn baseline_named(name: &str) -> anyhow::Result<Baseline> {
    <Baseline as househelper_core::Named>::from_name(name).with_context(|| {
        format!("unknown policy `{name}`: the baselines are {}", <Baseline as househelper_core::Named>::choices())
    })
}

/// The sampled figures of one policy from one start distribution.
pub(crate) struct Sampled {
    pub(crate) evaluation: Evaluation,
    pub(crate) seconds: f64,
}

/// Plays `episodes` episodes of the seed of `settings` with `controller` (those whose
/// start has one of `humans`, when given).
pub(crate) fn sample(
    house: &House,
    controller: &Controller<'_>,
    start: StartDistribution,
    (max_steps, episodes): (u32, u64),
    settings: &EvalSettings,
    humans: Option<&Humans>,
) -> Sampled {
    let clock = Instant::now();
    let seed = settings.seed.unwrap_or(EVAL_SEED);
    let query = EvalQuery { episodes, seed, start, max_steps, humans };
    Sampled { evaluation: query.run(house, controller), seconds: clock.elapsed().as_secs_f64() }
}

/// `summary` as a JSON object with the keys of `more` beside its own.
pub(crate) fn summary_with(summary: &EvalSummary, more: Value) -> Value {
    let mut out = serde_json::to_value(summary).expect("a summary serialises");
    if let (Some(out), Value::Object(more)) = (out.as_object_mut(), more) {
        out.extend(more);
    }
    out
}

/// The exact rates of `controller` and the seconds they took, once their tables are
/// known to fit in `limit` bytes.
pub(crate) fn exact(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    limit: u64,
) -> anyhow::Result<(ExactEvaluation, f64)> {
    exact_kept(house, controller, max_steps, limit, &NoLedger)
}

/// [`exact`], each human's share kept in (and taken from) `ledger`.
fn exact_kept(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    limit: u64,
    ledger: &dyn ExactLedger,
) -> anyhow::Result<(ExactEvaluation, f64)> {
    check_memory("the exact evaluation's layers", exact_bytes(house, max_steps), house, limit)?;
    let clock = Instant::now();
    let exact = exact_evaluate_kept(house, controller, max_steps, ledger);
    Ok((exact, clock.elapsed().as_secs_f64()))
}

/// A policy file's exact evaluation as it goes: its humans kept in the file, counted on
/// a bar on a terminal.
struct Watched<'a> {
    record: &'a ExactRecord,
    bar: Option<ProgressBar>,
}

impl ExactLedger for Watched<'_> {
    fn done(&self, human: u32) -> Option<HumanEnds> {
        self.record.done(human)
    }

    fn keep(&self, human: u32, ends: &HumanEnds) {
        self.record.keep(human, ends);
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
    }
}

/// The exact evaluation of a policy file's run: what it will do and about how long it
/// takes, said before it starts (where that is a few seconds or more, or the file holds
/// part of it), and each human's share kept in the file as it ends.
fn exact_of_file(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    limit: u64,
    learned: &Learned,
) -> anyhow::Result<(ExactEvaluation, f64)> {
    let file = PolicyFile::open(&learned.path)?;
    let record = file.exact_record(learned.run_id, house, max_steps)?;
    let humans = house.grid().free_cells().len() as u64;
    let left = humans.saturating_sub(record.found() as u64);
    let threads = rayon::current_num_threads().max(1);
    let mut seconds = exact_seconds(house, max_steps, left, threads);
    // A policy planned on demand plans the phases its file lacks as it goes.
    let missing = match controller.on_demand() {
        Some(_) => {
            let all = house.states().slice_count() + humans;
            let stored = file.slices(learned.run_id)?.len() as u64;
            all.saturating_sub(stored) * left / humans.max(1)
        }
        None => 0,
    };
    seconds += missing as f64 * househelper_core::phase_units(house) * PLAN_SECONDS_PER_UNIT / threads as f64;
    drop(file);
    if left == 0 {
        eprintln!("exact evaluation: every human's share ({humans}) kept in the file by an earlier evaluation");
    } else if seconds >= 5.0 || record.found() > 0 {
        eprintln!(
            "exact evaluation: {} of {humans} human(s) to do ({} kept in the file), {} slices of {} states, \
             {max_steps} steps{}: about {} on {threads} thread(s); each human is kept in the file as it ends (a \
             stopped evaluation goes on where it stopped)",
            thousands(left),
            thousands(record.found() as u64),
            thousands(house.states().slice_count() * left / humans.max(1)),
            thousands(house.states().slice_states() as u64),
            if missing > 0 { format!(", {} phase(s) to plan", thousands(missing)) } else { String::new() },
            indicatif::HumanDuration(std::time::Duration::from_secs_f64(seconds)),
        );
    }
    if let Some(why) = record.trouble() {
        eprintln!("note: {why}");
    }
    let bar = (seconds >= 5.0 && left > 0 && std::io::stderr().is_terminal()).then(|| {
        let bar = ProgressBar::new(left);
        let style = ProgressStyle::with_template("{elapsed_precise} [{bar:24}] {pos}/{len} humans, ETA {eta}")
            .expect("a valid template");
        bar.set_style(style.progress_chars("=> "));
        bar
    });
    let watched = Watched { record: &record, bar };
    let done = exact_kept(house, controller, max_steps, limit, &watched)?;
    if let Some(bar) = &watched.bar {
        bar.finish_and_clear();
    }
    if let Some(why) = record.trouble().filter(|_| record.kept() == 0 && left > 0 && record.found() > 0) {
        eprintln!("note: {why}");
    }
    Ok(done)
}

/// The controller of a baseline, once the optimal policy's layers are known to fit in
/// `limit` bytes.
pub(crate) fn baseline_controller<'a>(
    house: &House,
    baseline: Baseline,
    max_steps: u32,
    limit: u64,
    planner: &PlannerSettings,
) -> anyhow::Result<Controller<'a>> {
    if baseline == Baseline::Planner {
        return Ok(Controller::Planner(Planner::new(house, *planner)?));
    }
    if baseline == Baseline::Optimal {
        // The goal walk's optimum sees the destinations (SPEC §10): a bound, which
        // `solve` reports as one, not a policy a robot could play.
        if house.walk().has_destinations() {
            anyhow::bail!(
                "the `optimal` baseline of the `goal` walk would see the obstacles' destinations, which no policy may: `househelper solve` gives its success as an upper bound"
            );
        }
        let bytes = solver_bytes(house, true, max_steps);
        check_memory("the optimal policy (its actions for every step to go)", bytes, house, limit)?;
    }
    Ok(Controller::baseline(house, baseline, max_steps)?)
}

/// The exact rates for one start distribution.
pub(crate) fn rates_for(exact: &ExactEvaluation, start: StartDistribution) -> Rates {
    match start {
        StartDistribution::Uniform => exact.uniform,
        StartDistribution::Layout => exact.layout.unwrap_or(exact.uniform),
    }
}

/// With the goal walk, the full-information optimum's success within `max_steps` from
/// `start` (the destinations seen: an upper bound for every policy, SPEC §10); `None`
/// with the other walks.
pub(crate) fn goal_bound(
    house: &House,
    start: StartDistribution,
    max_steps: u32,
    limit: u64,
) -> anyhow::Result<Option<f64>> {
    if !house.walk().has_destinations() {
        return Ok(None);
    }
    slice_optimum(house, start, max_steps, limit, "the full-information bound").map(Some)
}

/// The optimum's success within `max_steps` from `start` by (human, ball) slices
/// ([`SliceSolver`]), once its slices, one a thread, are known to fit in `limit`
/// (`what` names it in the refusal); from the layout's start, the uniform figure on a
/// layout without one.
pub(crate) fn slice_optimum(
    house: &House,
    start: StartDistribution,
    max_steps: u32,
    limit: u64,
    what: &str,
) -> anyhow::Result<f64> {
    let threads = rayon::current_num_threads() as u64;
    let bytes = SliceSolver::bytes(house, max_steps) * threads;
    check_bytes(&format!("{what}, {threads} slice(s) at once"), bytes, house, limit)?;
    let solver = SliceSolver::new(house, max_steps);
    let uniform = || solver.uniform().success;
    Ok(match start {
        StartDistribution::Uniform => uniform(),
        StartDistribution::Layout => house.starts().layout_start_value(|p| solver.value(p)).unwrap_or_else(uniform),
    })
}

/// Puts the goal walk's full-information bound `bound` into `more`, labelled as one.
fn out_bound(more: &mut Value, bound: f64) {
    more["bound"] = json!({ "success": bound, "upper_bound": true, "sees": "destinations" });
}

/// Live states (situations that can occur) that the learner never visited.
fn unvisited_live(house: &House, table: &QTable) -> (u64, u64) {
    let (mut live, mut unvisited) = (0u64, 0u64);
    for s in 0..house.states().count() as State {
        if house.situations().is_live(house.states().parts_of(s)) {
            live += 1;
            unvisited += u64::from(!table.is_visited(s));
        }
    }
    (unvisited, live)
}

pub(crate) fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let settings = &args.settings;
    let baseline = args.policy.as_deref().map(baseline_named).transpose()?;
    if args.file.is_none() && settings.run.is_some() {
        bail!("--run selects a run of a policy file, and no policy file was given");
    }
    let (house, learned) = load_policy(
        args.file.as_deref(),
        settings.layout.as_deref(),
        settings.run,
        settings.max_memory,
        "evaluate",
        args.humans.as_deref(),
        true,
    )?;
    // A policy made for another house of this map is played on this house's chain,
    // which it sees through a view (SPEC §10).
    let chain = chain_of(&house, learned.as_ref())?;
    let house = chain.unwrap_or(house);
    let humans = learned.as_ref().and_then(|l| l.humans.as_ref());
    // A house past the dense index has no whole table to evaluate exactly: its
    // episodes are sampled only.
    let past_dense = house.states().check_dense("the exact evaluation").err();
    if let (Some(e), false) = (&past_dense, args.no_exact) {
        eprintln!("no exact evaluation, sampled episodes only: {e}");
    }
    // A policy planned on demand is evaluated exactly where the phases its file lacks
    // plan within the default evaluation's bound: every slice is then read or planned.
    let on_demand_skip = match learned.as_ref().filter(|l| l.table().is_none()) {
        Some(l) if past_dense.is_none() && !args.no_exact => {
            let stored = PolicyFile::open(&l.path)?.slices(l.run_id)?.len() as u64;
            let all = house.states().slice_count() + house.grid().free_cells().len() as u64;
            let planning = all.saturating_sub(stored) as f64 * househelper_core::phase_units(&house);
            let fits = planning <= househelper_core::EVAL_PLAN_UNITS || args.exact;
            if !fits {
                eprintln!(
                    "no exact evaluation of this policy planned on demand: it would plan the {} phase(s) its file \
                     lacks of {all} (about {planning:.1e} units, more than the {:.1e} an evaluation plans); sampled \
                     episodes only (`--exact` evaluates it exactly all the same, its time estimated first; \
                     `househelper plan {} --all` first makes that faster)",
                    househelper_core::thousands(all.saturating_sub(stored)),
                    househelper_core::EVAL_PLAN_UNITS,
                    l.path.display()
                );
            }
            !fits
        }
        Some(_) => true,
        None => false,
    };
    let no_exact = args.no_exact || humans.is_some() || past_dense.is_some() || on_demand_skip;
    let start = start_of(args.start, &house)?;
    let max_steps = settings
        .max_steps
        .or(learned.as_ref().map(|l| l.max_steps))
        .unwrap_or_else(|| house.paths().fitting_max_steps());
    let own = learned.as_ref().map(Learned::controller);
    // A learned policy decides through its view of the chain's state: the identity in
    // its own house, the projection onto what it sees in another of its map.
    let controller = match (&learned, &own, baseline) {
        (Some(l), Some(own), _) => own
            .seen_through(&house, l.sees(&house))
            .with_context(|| format!("cannot read `{}` in this house", l.path.display()))?,
        (Some(_), None, _) => unreachable!("a learned policy has its controller"),
        (None, _, Some(b)) => baseline_controller(
            &house,
            b,
            max_steps,
            crate::memory_limit(settings.max_memory),
            &args.planner.settings()?,
        )?,
        (None, _, None) => unreachable!("clap requires a file or --policy"),
    };
    let planner_skip = !planner_exact_fits(&house, &controller, max_steps);
    if planner_skip && !no_exact {
        eprintln!(
            "no exact evaluation of the planner here: it would search in each of {} states at each of {max_steps} \
             steps (exact where that is at most {}); sampled episodes only",
            house.states().count(),
            PLANNER_EXACT_DECISIONS
        );
    }
    let no_exact = no_exact || planner_skip;
    let limit = crate::memory_limit(settings.max_memory);
    if !no_exact {
        // Refused before the sampling, which would be wasted.
        check_memory("the exact evaluation's layers", exact_bytes(&house, max_steps), &house, limit)?;
    }
    let episodes = settings.episodes_for(&house, controller.on_demand().is_some());
    let sampled = sample(&house, &controller, start, (max_steps, episodes), settings, humans);
    let exact = (!no_exact)
        .then(|| match learned.as_ref() {
            Some(l) => exact_of_file(&house, &controller, max_steps, limit, l),
            None => exact(&house, &controller, max_steps, limit),
        })
        .transpose()?;
    // On a goal house, beside a learned policy's exact figure: the full-information
    // optimum, an upper bound for it (SPEC §10).
    let bound = (learned.is_some() && exact.is_some())
        .then(|| goal_bound(&house, start, max_steps, limit))
        .transpose()?
        .flatten();
    // The table's never-visited states are counted in its own house's policy's index.
    let unvisited = learned
        .as_ref()
        .filter(|l| l.humans.is_none())
        .and_then(|l| Some((l.made_for.as_ref().unwrap_or(&house).policy_house(), l.table()?)))
        .map(|(own, table)| unvisited_live(&own, table));
    let slices_planned = match learned.as_ref().map(|l| &l.policy) {
        Some(LearnedPolicy::OnDemand(p)) => Some(p.planned()),
        _ => None,
    };
    if let Some(LearnedPolicy::OnDemand(p)) = learned.as_ref().map(|l| &l.policy)
        && let Some(e) = p.source_error()
    {
        eprintln!("warning: a slice of the policy file could not be read and was planned again: {e}");
    }
    let e = &sampled.evaluation;
    let interval = |k| {
        let (lo, hi) = wilson_interval(k, e.episodes);
        json!([lo, hi])
    };
    let exact_rates = exact.as_ref().map(|(x, _)| rates_for(x, start));
    let summary = EvalSummary { path_efficiency: Some(e.path_efficiency()), ..e.summary() };
    let mut more = json!({
        "policy": controller.name(),
        "file": learned.as_ref().map(|l| l.path.display().to_string()),
        "run": learned.as_ref().map(|l| l.run_id),
        "humans": humans.map(ToString::to_string),
        "start": start.name(),
        "max_steps": max_steps,
        "seed": settings.seed.unwrap_or(EVAL_SEED),
        "interval": {
            "success": interval(e.ends.success),
            "collision": interval(e.ends.collision),
            "empty_handed": interval(e.ends.empty_handed),
            "timeout": interval(e.ends.timeout),
        },
        "exact_success": exact_rates.map(|r| r.success),
        "exact": exact_rates,
        "seconds": { "sampled": sampled.seconds, "exact": exact.as_ref().map(|x| x.1) },
        "phases_planned": slices_planned,
    });
    if let Some(bound) = bound {
        out_bound(&mut more, bound);
    }
    let mut out = summary_with(&summary, more);
    if let Some(l) = learned.as_ref().filter(|l| l.made_for.is_some()) {
        out["elsewhere"] = json!({
            "layout": settings.layout.as_ref().map(|p| p.display().to_string()),
            "walk": house.walk().to_string(),
            "made_for": l.made_for.as_ref().map(|own| own.walk().to_string()),
            "sees": l.sees(&house).name(),
        });
    }
    if let Some((never, live)) = unvisited {
        out["unvisited"] = json!({
            "live_states": live,
            "never_visited": never,
            "steps": e.unvisited_steps,
            "episodes": e.unvisited_episodes,
            "episode_share": share(e.unvisited_episodes, e.episodes),
        });
    }
    if settings.json {
        println!("{out}");
    } else {
        print_text(&out, exact_rates);
    }
    Ok(())
}

fn share(k: u64, n: u64) -> f64 {
    if n == 0 { 0.0 } else { k as f64 / n as f64 }
}

fn print_text(out: &Value, exact: Option<Rates>) {
    let who = match (out["file"].as_str(), out["run"].as_u64()) {
        (Some(file), Some(run)) => format!("run {run} of `{file}`"),
        _ => format!("baseline `{}`", out["policy"].as_str().unwrap_or("?")),
    };
    let of = out["humans"].as_str().map_or_else(String::new, |h| format!(" of humans {h}"));
    if let Some(e) = out["elsewhere"].as_object() {
        println!(
            "in `{}`, walk {}: a policy made for the walk {}, seeing {} (the chain's state projected onto it)",
            e["layout"].as_str().unwrap_or("?"),
            e["walk"].as_str().unwrap_or("?"),
            e["made_for"].as_str().unwrap_or("?"),
            e["sees"].as_str().unwrap_or("?")
        );
    }
    println!(
        "{who}: {} episodes{of} from {} starts, at most {} steps, seed {:#x}",
        out["episodes"],
        out["start"].as_str().unwrap_or("?"),
        out["max_steps"],
        out["seed"].as_u64().unwrap_or(0)
    );
    println!("{:<14} {:>9}  {:<22} {:>9}", "", "sampled", "95% interval", "exact");
    for (label, key) in
        [("success", "success"), ("collision", "collision"), ("empty-handed", "empty_handed"), ("timeout", "timeout")]
    {
        let lo = out["interval"][key][0].as_f64().unwrap_or(0.0);
        let hi = out["interval"][key][1].as_f64().unwrap_or(0.0);
        let exact = exact.map_or("-".to_owned(), |r| {
            let v = match key {
                "success" => r.success,
                "collision" => r.collision,
                "empty_handed" => r.empty_handed,
                _ => r.timeout,
            };
            format!("{v:.6}")
        });
        println!("{label:<14} {:>9.6}  [{lo:.6}, {hi:.6}]   {exact:>9}", out[key].as_f64().unwrap_or(0.0));
    }
    if let Some(bound) = out["bound"]["success"].as_f64() {
        println!(
            "{:<14} {bound:>43.6}  (an upper bound: the full-information optimum, which sees the destinations no \
             policy may)",
            "bound"
        );
    }
    println!("mean steps of successes: {:.2}", out["mean_steps"].as_f64().unwrap_or(0.0));
    println!(
        "path efficiency: {:.3} (steps taken / shortest obstacle-free path, over successes)",
        out["path_efficiency"].as_f64().unwrap_or(0.0)
    );
    if let Some(u) = out.get("unvisited") {
        println!(
            "never-visited states: {} of {} live states; met in {} episodes ({:.3}%), {} decisions",
            u["never_visited"],
            u["live_states"],
            u["episodes"],
            100.0 * u["episode_share"].as_f64().unwrap_or(0.0),
            u["steps"]
        );
    }
    if let Some(n) = out["phases_planned"].as_u64() {
        println!("planned on demand: {n} phase(s) of (human, ball) slices planned (each once), those in the file read");
    }
    let seconds = &out["seconds"];
    match seconds["exact"].as_f64() {
        Some(x) => println!("sampled in {:.2} s, exact in {x:.2} s", seconds["sampled"].as_f64().unwrap_or(0.0)),
        None => println!("sampled in {:.2} s (exact skipped)", seconds["sampled"].as_f64().unwrap_or(0.0)),
    }
}
