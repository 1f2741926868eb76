//! The model learner ([`ModelLearner`]): plays episodes of experience (or reads them
//! from a camera's log), estimates how the obstacles move from every move it sees
//! ([`Estimate`]) and plans on its estimate ([`crate::plan`]), replanning on a schedule
//! of episodes; a run of it keeps its estimate and plans ([`ModelState`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::Block;
use crate::End;
use crate::Estimate;
use crate::Result;
use crate::TrainConfig;
use crate::learn::learner::{Curve, Learner, Lesson};
use crate::learn::model_state::{ModelState, PlanPoint};
use crate::learn::run::{LearnerState, Phase, Progress, Run};
use crate::simulate_episode;
use crate::{Baseline, Controller};
use crate::{Criterion, PlanQuery, Until};
use crate::{Error, EvalQuery, Evaluation};
use crate::{House, Parts};
use crate::{QTable, SlicePolicy};

/// Episodes of experience played by one task; their counts are added in task order,
/// so the estimate is the same whatever the thread count.
const CHUNK: u64 = 1000;

/// Greedy evaluation episodes of each plan of the learning curve (the last plan is
/// also evaluated on the training's evaluation episodes, as every run is).
pub const PLAN_EVAL_EPISODES: u64 = 10_000;

/// The model learner: [`Run::learn_model`] (and [`Run::learn_from_log`] for a camera's
/// log).
#[derive(Debug, Clone, Copy)]
pub struct ModelLearner;

impl Learner for ModelLearner {
    fn name(&self) -> &'static str {
        "model"
    }

    fn about(&self) -> &'static str {
        "Estimates how the obstacles move from the episodes it plays (or from --experience) and plans on its \
         estimate by value iteration"
    }

    fn check(&self, config: &TrainConfig) -> Result<()> {
        if config.gamma >= 1.0 {
            return Err(Error::Config(format!(
                "gamma `{}` must be below 1 for the model learner: undiscounted, a plan values a success \
                 reached late as much as one reached soon, and its greedy policy wanders",
                config.gamma
            )));
        }
        Ok(())
    }

    fn extra_bytes(&self, house: &House) -> u64 {
        crate::plan_bytes(house)
    }

    fn memory(&self) -> &'static str {
        "Q tables, visited marks, a batch of starts and planning"
    }

    fn fresh(&self) -> LearnerState {
        LearnerState::Model(Box::default())
    }

    fn restore(&self, estimate: Option<Estimate>, plans: Vec<PlanPoint>) -> LearnerState {
        LearnerState::Model(Box::new(ModelState { estimate: estimate.unwrap_or_default(), plans, on_demand: None }))
    }

    fn continue_run(&self, run: &mut Run, l: &Lesson<'_>) {
        run.learn_model(l.house, l.config, l.episodes, l.stop, l.progress);
    }

    fn describe(&self, config: &TrainConfig) -> String {
        describe_with("random-action experience", config)
    }

    fn curve(&self) -> Curve {
        Curve::Plans
    }
}

impl ModelLearner {
    /// The settings of a run that learned from an experience log
    /// ([`Run::learn_from_log`]) in one line: [`Learner::describe`] with the log's
    /// episodes in place of the random-action experience it did not play.
    pub fn describe_log(config: &TrainConfig) -> String {
        describe_with("the experience log's episodes", config)
    }
}

/// The model learner's settings in one line, learning from `experience`.
fn describe_with(experience: &str, config: &TrainConfig) -> String {
    format!(
        "model learner: {experience}, value iteration of gamma {} on the estimated law, {} starts, max {} steps",
        config.gamma,
        config.start.name(),
        config.max_steps
    )
}

/// The episode counts after which the model learner plans, for a run of `total`
/// episodes: 1, 2 and 5 times each power of ten from 100 on below `total`, and `total`.
pub fn plan_schedule(total: u64) -> Vec<u64> {
    let mut points = Vec::new();
    let mut decade = 100u64;
    'outer: loop {
        for m in [1, 2, 5] {
            let p = decade.saturating_mul(m);
            if p >= total {
                break 'outer;
            }
            points.push(p);
        }
        decade = decade.saturating_mul(10);
    }
    points.push(total);
    points
}

impl Run {
    /// Plays episodes `self.episodes..self.episodes + episodes` of experience with the
    /// uniformly random policy (the obstacles move as they do whatever the robot does,
    /// and random episodes last long, so each one shows many moves), counting every
    /// obstacle move into the run's estimate, and plans at each point of
    /// [`plan_schedule`] of the run's total episodes passed, warm-starting from the
    /// previous plan. The last plan's Q values become the run's table. Episode `e` is
    /// [`crate::simulate`]'s episode `e` of the `random` baseline with the run's seed,
    /// so that a log `househelper simulate` writes holds the same episodes. Once `stop`
    /// is set it stops at the next batch of episodes or sweep of a plan, marks the run
    /// interrupted, and keeps the plan it has.
    pub(crate) fn learn_model(
        &mut self,
        house: &House,
        config: &TrainConfig,
        episodes: u64,
        stop: &AtomicBool,
        progress: &(dyn Fn(&Progress) + Sync),
    ) {
        let call = self.begin();
        let target = self.episodes + episodes;
        let ModelState { mut estimate, mut plans, mut on_demand } = self.model_state();
        let mut warm = None;
        // The plans' table: the index of the house's policy (SPEC §10: on a goal house,
        // the headings and no destination).
        let index = house.policy_house();
        // Planned on demand, a plan is made of the slices its evaluation meets, each
        // planned cold: one plan, at the end, rather than a learning curve of them.
        let schedule: Vec<u64> = if config.on_demand {
            vec![target]
        } else {
            plan_schedule(target).into_iter().filter(|&p| p > self.episodes).collect()
        };
        for point in schedule {
            while self.episodes < point {
                if stop.load(Ordering::Relaxed) {
                    self.interrupted = true;
                    break;
                }
                let n = (point - self.episodes).min(crate::BATCH);
                let (seen, ends) = experience(house, config, self.seed, self.episodes..self.episodes + n);
                estimate.add(&seen);
                self.record(config, &ends);
                self.episodes += n;
                progress(&self.progress(&call));
            }
            // The curve's plans converge to 1e-3, the run's last one to 1e-4.
            let last = point == target || self.interrupted || stop.load(Ordering::Relaxed);
            let until = if last { Until::MODEL } else { Until { tolerance: 1e-3, ..Until::MODEL } };
            progress(&Progress {
                phase: Phase::Planning { episodes: self.episodes, sweeping: None },
                ..self.progress(&call)
            });
            let report = |run: &Run, phase| progress(&Progress { phase, ..run.progress(&call) });
            if config.on_demand {
                on_demand = Some(self.replan_on_demand(house, config, &estimate, &mut plans, until));
            } else {
                let values =
                    self.replan(house, &index, config, &estimate, &mut plans, warm.take(), until, stop, &report);
                warm = Some(values);
            }
            if self.interrupted {
                break;
            }
        }
        self.state = LearnerState::Model(Box::new(ModelState { estimate, plans, on_demand }));
        self.end(&call);
    }

    /// What the model learner kept of this run so far (nothing for a fresh run), taken
    /// out of it.
    fn model_state(&mut self) -> ModelState {
        match std::mem::take(&mut self.state) {
            LearnerState::Model(m) => *m,
            LearnerState::QLearning => ModelState::default(),
        }
    }

    /// Plans on `estimate` (from `warm` values) a table over `index`, the index of
    /// `house`'s policy ([`House::policy_house`]), reports how far it has come while it
    /// sweeps ([`Phase::Planning`]) and [`Phase::Planned`] to `report`, evaluates the plan, makes it the run's table and adds its point to
    /// `plans`; returns the plan's values.
    #[allow(clippy::too_many_arguments)]
    fn replan(
        &mut self,
        house: &House,
        index: &House,
        config: &TrainConfig,
        estimate: &Estimate,
        plans: &mut Vec<PlanPoint>,
        warm: Option<Vec<f64>>,
        until: Until,
        stop: &AtomicBool,
        report: &(dyn Fn(&Run, Phase) + Sync),
    ) -> Vec<f64> {
        let criterion = Criterion::discounted(&config.rewards, config.gamma);
        // A stop that came before this plan lets it finish (a table of zeros is of no
        // use); one that comes while it sweeps ends it with the values it reached.
        let never = AtomicBool::new(false);
        let stopped_before = stop.load(Ordering::Relaxed);
        let stop = if stopped_before { &never } else { stop };
        let humans = self.humans.as_ref();
        let (run, episodes) = (&*self, self.episodes);
        let on_sweep = |sweeping| report(run, Phase::Planning { episodes, sweeping: Some(sweeping) });
        let query = PlanQuery { criterion, until, humans, stop: Some(stop), on_sweep: Some(&on_sweep) };
        // On the index of the house's policy (the estimated law carries no destination),
        // with headings when the estimate's heading test finds they change the moves.
        let planned = query.run(index, &estimate.plan_law(), warm);
        if stop.load(Ordering::Relaxed) {
            self.interrupted = true;
        }
        report(self, Phase::Planned { sweeps: planned.sweeps, change: planned.change, seconds: planned.seconds });
        // Played on the house itself, each decision read through the view of its state.
        let query = EvalQuery { episodes: PLAN_EVAL_EPISODES, humans, ..EvalQuery::of_config(config) };
        let view = house.policy_view();
        let evaluation = query.run_policy(house, |_, p| planned.q.best_action(view.state(p)));
        plans.push(PlanPoint {
            episodes: self.episodes,
            observations: estimate.observations(),
            sweeps: planned.sweeps,
            seconds: planned.seconds,
            evaluation,
        });
        self.q = planned.q;
        planned.values
    }

    /// The plan on demand of `estimate`'s plan law ([`Estimate::plan_law`], as the
    /// whole-table plan's): a [`SlicePolicy`] whose slices are
    /// planned when a decision first needs them, so nothing is planned yet. Its point
    /// is added to `plans` with an empty evaluation, which the run's evaluation fills
    /// in ([`ModelState::evaluated`]: the slices it meets are the ones planned). The
    /// run's Q table is left empty.
    fn replan_on_demand(
        &mut self,
        house: &House,
        config: &TrainConfig,
        estimate: &Estimate,
        plans: &mut Vec<PlanPoint>,
        until: Until,
    ) -> Arc<SlicePolicy> {
        let criterion = Criterion::discounted(&config.rewards, config.gamma);
        let budget = config.cache_memory.unwrap_or_else(crate::default_max_memory);
        // Its slices are of the policy's index (a goal house's without destinations,
        // SPEC §10); the run's evaluation plays the house through the view.
        let house = &house.policy_house();
        let budget = budget.max(SlicePolicy::slice_bytes(house));
        // The law the whole-table plan uses: with headings (or per cell) when the
        // estimate's tests find they change the moves (SPEC §10).
        let policy =
            SlicePolicy::new(house, estimate.plan_law(), criterion, until, budget).expect("a budget of one slice");
        plans.push(PlanPoint {
            episodes: self.episodes,
            observations: estimate.observations(),
            sweeps: 0,
            seconds: 0.0,
            evaluation: Evaluation::default(),
        });
        self.q = QTable::new(0);
        Arc::new(policy)
    }

    /// Counts episodes' ends into the run's blocks and steps (those of its humans).
    fn record(&mut self, config: &TrainConfig, ends: &[Ended]) {
        let block = u64::from(config.block);
        for (i, e) in (self.episodes..).zip(ends) {
            let b = (i / block) as usize;
            while self.blocks.len() <= b {
                self.blocks.push(Block::default());
            }
            if self.learns(e.human) {
                self.blocks[b].record(e.end, e.steps);
                self.steps += u64::from(e.steps);
            }
        }
    }

    /// Learns from a log's episodes (each a run of consecutive situations) instead of
    /// playing: counts their moves and plans once, telling `progress` when the plan
    /// begins ([`Phase::Planning`]) and when it is made. `episodes` is the number of
    /// distinct episodes of the log.
    pub fn learn_from_log(
        &mut self,
        house: &House,
        config: &TrainConfig,
        segments: &[Vec<Parts>],
        episodes: u64,
        progress: &(dyn Fn(&Progress) + Sync),
    ) {
        let call = self.begin();
        let ModelState { mut estimate, mut plans, mut on_demand } = self.model_state();
        estimate.add(&observe_segments(house, segments));
        self.episodes += episodes;
        let learned = segments.iter().filter(|s| s.first().is_some_and(|p| self.learns(p.human)));
        self.steps += learned.map(|s| s.len().saturating_sub(1) as u64).sum::<u64>();
        progress(&Progress {
            phase: Phase::Planning { episodes: self.episodes, sweeping: None },
            ..self.progress(&call)
        });
        let report = |run: &Run, phase| progress(&Progress { phase, ..run.progress(&call) });
        if config.on_demand {
            on_demand = Some(self.replan_on_demand(house, config, &estimate, &mut plans, Until::MODEL));
        } else {
            let never = AtomicBool::new(false);
            let index = house.policy_house();
            self.replan(house, &index, config, &estimate, &mut plans, None, Until::MODEL, &never, &report);
        }
        self.state = LearnerState::Model(Box::new(ModelState { estimate, plans, on_demand }));
        self.end(&call);
    }
}

/// The estimate of consecutive situations' moves; steps that no move explains are
/// left out (a log's reader reports them).
///
/// A log's frames hold cells only: on a house whose situations hold headings (SPEC
/// §10), each frame's headings are read from the frame before it
/// ([`crate::seen_headings`]), and a move from a frame whose headings no frame shows
/// (a segment's first, whose step before is not in the log, or one after an ambiguous
/// step) is counted by picture only, never as if its heading were none.
pub fn observe_segments(house: &House, segments: &[Vec<Parts>]) -> Estimate {
    let mut estimate = Estimate::new();
    let headings = house.walk().has_headings();
    for segment in segments {
        let mut seen: Option<Parts> = None;
        for pair in segment.windows(2) {
            let before = seen.unwrap_or(pair[0]);
            let _ = estimate.observe_seen(house, before, pair[1], seen.is_some());
            seen = if headings { crate::seen_headings(house, before, pair[1]) } else { None };
        }
    }
    estimate
}

/// How an episode of experience ended, its steps and its human.
struct Ended {
    end: End,
    steps: u32,
    human: u32,
}

/// Plays `episodes` of experience with the random policy: the moves seen, and each
/// episode's end in episode order.
fn experience(
    house: &House,
    config: &TrainConfig,
    seed: u64,
    episodes: std::ops::Range<u64>,
) -> (Estimate, Vec<Ended>) {
    let chunks: Vec<u64> = (episodes.start..episodes.end).step_by(CHUNK as usize).collect();
    let random = Controller::Baseline(Baseline::Random);
    let parts: Vec<(Estimate, Vec<Ended>)> = chunks
        .par_iter()
        .map(|&first| {
            let mut estimate = Estimate::new();
            let mut ends = Vec::new();
            for e in first..(first + CHUNK).min(episodes.end) {
                let mut before = None;
                let episode = simulate_episode(house, &random, config.start, config.max_steps, seed, e, &mut |_, p| {
                    if let Some(b) = before {
                        estimate.observe(house, b, p).expect("a simulated step follows the rules");
                    }
                    before = Some(p);
                });
                ends.push(Ended { end: episode.end, steps: episode.steps, human: before.map_or(0, |p| p.human) });
            }
            (estimate, ends)
        })
        .collect();
    let mut estimate = Estimate::new();
    let mut ends = Vec::with_capacity((episodes.end - episodes.start) as usize);
    for (e, list) in parts {
        estimate.add(&e);
        ends.extend(list);
    }
    (estimate, ends)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LearnerKind, Settings};

    #[test]
    fn plans_come_at_one_two_and_five_times_the_powers_of_ten() {
        assert_eq!(plan_schedule(20_000), [100, 200, 500, 1000, 2000, 5000, 10_000, 20_000]);
        assert_eq!(plan_schedule(100), [100]);
        assert_eq!(plan_schedule(7), [7]);
        assert_eq!(plan_schedule(150), [100, 150]);
    }

    fn config() -> TrainConfig {
        Settings { learner: LearnerKind::Model, ..Settings::DEFAULT }.config(3000)
    }

    /// A small lazy house of two obstacles (123,552 states): quick to plan.
    fn small() -> House {
        House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nstay = 0.25\n").unwrap()
    }

    #[test]
    fn a_log_of_the_same_episodes_gives_the_same_estimate() {
        let house = small();
        let mut run = Run::new(&house, LearnerKind::Model, 3, 0);
        run.learn_model(&house, &config(), 700, &AtomicBool::new(false), &|_| {});
        let mut text = String::new();
        let random = Controller::Baseline(Baseline::Random);
        crate::simulate(&house, &random, config().start, config().max_steps, run.seed, 0..700, &mut |e, t, p| {
            text.push_str(&crate::frame_line(&house, e, t, p));
            text.push('\n');
        });
        let log = crate::read_experience(&house, text.as_bytes(), true).unwrap();
        let segments: Vec<Vec<Parts>> = log.segments.iter().map(|s| s.iter().map(|f| f.parts).collect()).collect();
        assert_eq!(segments.len(), 700);
        assert_eq!(Some(&observe_segments(&house, &segments)), run.state.estimate());
        let mut from_log = Run::new(&house, LearnerKind::Model, 3, 0);
        from_log.learn_from_log(&house, &config(), &segments, 700, &|_| ());
        assert_eq!(from_log.state.estimate(), run.state.estimate());
        assert_eq!((from_log.episodes, from_log.steps), (run.episodes, run.steps));
    }

    #[test]
    fn the_estimate_does_not_depend_on_the_threads_nor_on_the_cut_into_calls() {
        let house = small();
        let run = |threads: usize, cuts: &[u64]| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut run = Run::new(&house, LearnerKind::Model, 3, 0);
            for &n in cuts {
                pool.install(|| run.learn_model(&house, &config(), n, &AtomicBool::new(false), &|_| {}));
            }
            run
        };
        let a = run(1, &[3000]);
        let b = run(2, &[3000]);
        assert_eq!((&a.q, a.state.estimate(), &a.blocks), (&b.q, b.state.estimate(), &b.blocks), "bit for bit");
        assert_eq!(a.episodes, 3000);
        assert_eq!(a.state.plans().iter().map(|p| p.episodes).collect::<Vec<_>>(), [100, 200, 500, 1000, 2000, 3000]);
        // Resumed: the same estimate and blocks; the plan, warm-started from other
        // values, agrees to within the planning tolerance.
        let c = run(2, &[1200, 1800]);
        assert_eq!((a.state.estimate(), &a.blocks), (c.state.estimate(), &c.blocks));
        let gap =
            a.q.rows().iter().zip(c.q.rows()).map(|(x, y)| (0..4).map(|i| (x[i] - y[i]).abs()).fold(0.0, f32::max));
        assert!(gap.fold(0.0, f32::max) < 0.02);
    }

    /// A small house whose obstacle keeps going the way it went (SPEC §10, `keep`):
    /// 112,320 states with headings.
    fn heading_house(keep: f64) -> House {
        House::from_toml(&format!("width = 4\nheight = 3\n[obstacles]\nwalk = \"heading\"\nkeep = {keep}\n")).unwrap()
    }

    #[test]
    fn on_a_heading_house_the_learner_finds_that_headings_matter_and_plans_with_them() {
        let (keep, house) = (0.8, heading_house(0.8));
        let (estimate, _) = experience(&house, &config(), 3, 0..2000);
        assert_eq!(estimate.inconsistency(), None, "a reader takes back what training counts");
        let test = estimate.heading_test().unwrap();
        assert!(test.headings_matter() && test.p_value < 1e-6, "{test}");
        let cells = estimate.cell_test().unwrap();
        assert!(cells.degrees_of_freedom > 0, "the cell test compares something: {}", cells.cells_text());
        assert!(!cells.headings_matter(), "a heading walk's moves do not depend on the cell: {}", cells.cells_text());
        let crate::PlanLaw::Heading(law) = estimate.plan_law() else { panic!("planned on cells alone: {test}") };
        // The law by heading is SPEC §10's where it was seen often: the heading's side
        // `keep + (1 - keep) / n`, each other `(1 - keep) / n` (the obstacles never stay).
        let counts = estimate.headed_counts().unwrap();
        let mut checked = 0;
        for picture in 1..16u8 {
            let n = f64::from(picture.count_ones());
            for heading in 1..5u8 {
                let seen: f64 = counts[usize::from(picture)][usize::from(heading)].iter().sum();
                if picture & (1 << (heading - 1)) == 0 || seen < 300.0 {
                    continue;
                }
                checked += 1;
                for d in 0..4u8 {
                    if picture & (1 << d) != 0 {
                        let want = (1.0 - keep) / n + if d + 1 == heading { keep } else { 0.0 };
                        let share = law.shares(picture, heading)[usize::from(d) + 1];
                        let se = (want * (1.0 - want) / seen).sqrt();
                        assert!((share - want).abs() < 5.0 * se + 0.01, "{picture:04b} {heading} {d}: {share} {want}");
                    }
                }
            }
        }
        assert!(checked >= 5, "only {checked} (picture, heading) pairs seen 300 times");
        // Planned with headings, the policy does better within 6 steps than planned on
        // cells alone from the same counts (0.9143 against 0.9113; the optimum 0.9392).
        let criterion = Criterion::discounted(&config().rewards, config().gamma);
        let success = |law: &dyn crate::ObstacleLaw| {
            let q = PlanQuery::new(criterion).run(&house, law, None).q;
            crate::exact_evaluate(&house, &Controller::Greedy(&q), 6).uniform.success
        };
        let (headed, plain) = (success(&law), success(&estimate.law()));
        assert!(headed > plain + 0.002, "{headed} {plain}");
    }

    #[test]
    fn on_a_goal_house_the_learner_finds_that_cells_matter_and_plans_with_a_law_per_cell() {
        // SPEC §10's goal walk: the walker heads for hidden places, so its moves depend
        // on where it is, beyond its picture and heading.
        let house = House::from_toml(
            "width = 5\nheight = 3\n[obstacles]\nwalk = \"goal\"\ndestinations = [[0, 0], [4, 2]]\nrationality = 2.0\n",
        )
        .unwrap();
        let (estimate, _) = experience(&house, &config(), 3, 0..2000);
        let (headings, cells) = (estimate.heading_test().unwrap(), estimate.cell_test().unwrap());
        assert!(headings.headings_matter() && cells.headings_matter(), "{headings}; {}", cells.cells_text());
        let crate::PlanLaw::Cell(law) = estimate.plan_law() else { panic!("no law per cell") };
        let criterion = Criterion::discounted(&config().rewards, config().gamma);
        let success = |law: &dyn crate::ObstacleLaw, steps: u32| {
            let q = PlanQuery::new(criterion).run(&house, law, None).q;
            crate::exact_evaluate(&house, &Controller::Greedy(&q), steps).uniform.success
        };
        // Within 6 steps: 0.8451 per cell, 0.8443 by (picture, heading), 0.8416 by
        // picture alone, the full-information bound 0.8854.
        let (celled, plain) = (success(&law, 6), success(&estimate.law(), 6));
        assert!(celled > plain + 0.002, "{celled} {plain}");
    }

    #[test]
    fn two_alike_walkers_are_counted_by_picture_heading_and_cell_alike() {
        // Two obstacles with headings: every move is counted by picture, by heading and
        // by cell alike (a step two readings explain, half for each), so the tables agree.
        let house = House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nwalk = \"heading\"\nkeep = 0.6\n")
            .unwrap();
        let (estimate, _) = experience(&house, &config(), 3, 0..300);
        assert!(estimate.observations() > 1000.0, "{}", estimate.observations());
        assert_eq!(estimate.inconsistency(), None);
        let mut more = estimate.clone();
        more.add(&estimate);
        assert_eq!(more.inconsistency(), None);
        let mut counts = *estimate.counts();
        counts[15][1] -= 1.0;
        let fewer = Estimate::from_counts(counts).unwrap().with_headed_counts(*estimate.headed_counts().unwrap());
        let err = fewer.unwrap().inconsistency().unwrap();
        assert!(err.starts_with("picture 15 counts") && err.ends_with("in all"), "{err}");
    }

    #[test]
    fn on_a_goal_house_the_learner_plans_on_its_policys_index() {
        // SPEC §10: the plan's table holds cells and headings, never a destination: the
        // policy house's states, half the goal chain's with two destinations. Its
        // evaluations play the goal house through the view, and the run's last plan
        // scores on the goal chain what its point of the curve says it sampled.
        let house = House::from_toml(
            "width = 4\nheight = 3\n[obstacles]\nwalk = \"goal\"\ndestinations = [[0, 0], [3, 2]]\nrationality = 2.0\n",
        )
        .unwrap();
        let index = house.policy_house();
        let mut run = Run::new(&house, LearnerKind::Model, 3, 0);
        run.learn_model(&house, &config(), 1000, &AtomicBool::new(false), &|_| {});
        assert_eq!((run.q.len(), run.q.len() * 2), (index.states().count(), house.states().count()));
        let sees = crate::Sees::of(&house);
        let exact = crate::exact_evaluate_elsewhere(&index, &Controller::Greedy(&run.q), sees, &house, 100).unwrap();
        let last = run.state.plans().last().unwrap().evaluation;
        let (sampled, n) = (last.success_rate(), last.episodes as f64);
        let se = (exact.uniform.success * (1.0 - exact.uniform.success) / n).sqrt();
        assert!((sampled - exact.uniform.success).abs() < 5.0 * se + 1e-3, "{sampled} {:?}", exact.uniform);
        assert!(exact.uniform.success > 0.9, "{:?}", exact.uniform);
    }

    #[test]
    fn on_a_heading_house_that_keeps_nothing_the_learner_plans_on_cells_alone() {
        // keep = 0: the heading walk moves as SPEC §9's (SPEC §10).
        let house = heading_house(0.0);
        let mut run = Run::new(&house, LearnerKind::Model, 3, 0);
        run.learn_model(&house, &config(), 2000, &AtomicBool::new(false), &|_| {});
        let estimate = run.state.estimate().unwrap();
        let test = estimate.heading_test().unwrap();
        assert!(!test.headings_matter() && test.degrees_of_freedom > 20 && test.turns > 5000.0, "{test}");
        assert!(matches!(estimate.plan_law(), crate::PlanLaw::Picture(_)));
    }

    #[test]
    fn a_log_of_a_heading_house_counts_by_heading_every_move_but_each_segments_first() {
        let house = heading_house(0.8);
        let (played, _) = experience(&house, &config(), 3, 0..300);
        let mut text = String::new();
        let random = Controller::Baseline(Baseline::Random);
        crate::simulate(&house, &random, config().start, config().max_steps, 3, 0..300, &mut |e, t, p| {
            text.push_str(&crate::frame_line(&house, e, t, p));
            text.push('\n');
        });
        let log = crate::read_experience(&house, text.as_bytes(), true).unwrap();
        let segments: Vec<Vec<Parts>> = log.segments.iter().map(|s| s.iter().map(|f| f.parts).collect()).collect();
        let from_log = observe_segments(&house, &segments);
        // The log holds cells only, and shows the same moves.
        assert_eq!(from_log.counts(), played.counts());
        // Its frames show each heading but the first frame's: the first move of each
        // episode is counted by picture only, every other one by the heading the frames
        // show, which is the heading the simulator had.
        let mut first = Estimate::new();
        for s in segments.iter().filter(|s| s.len() > 1) {
            first.observe(&house, s[0], s[1]).unwrap();
        }
        let first_turns = first.observations();
        let (log, played, first) =
            (from_log.headed_counts().unwrap(), played.headed_counts().unwrap(), first.headed_counts().unwrap());
        for ((l, p), f) in log.iter().flatten().zip(played.iter().flatten()).zip(first.iter().flatten()) {
            for o in 0..5 {
                assert!((l[o] - (p[o] - f[o])).abs() < 1e-9, "{l:?} {p:?} {f:?}");
            }
        }
        assert!(first_turns >= 250.0 && from_log.heading_test().unwrap().headings_matter());
    }

    #[test]
    fn a_stop_before_the_first_plan_still_plans_and_marks_the_run_interrupted() {
        let house = small();
        let mut run = Run::new(&house, LearnerKind::Model, 3, 0);
        run.learn_model(&house, &config(), 3000, &AtomicBool::new(true), &|_| {});
        assert!(run.interrupted && run.episodes == 0);
        assert_eq!(run.state.plans().len(), 1, "one plan, on no experience: the prior's law");
        assert!(run.state.plans()[0].sweeps > 10 && run.q.visited() > 0);
    }
}
