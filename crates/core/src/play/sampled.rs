//! Sampled evaluation of a policy on fresh episodes with a fixed seed: outcome
//! counts, path efficiency, unvisited states met, and Wilson intervals.

use rand::SeedableRng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Action;
use crate::Humans;
use crate::Outcome;
use crate::RunRng;
use crate::StartDistribution;
use crate::TrainConfig;
use crate::{Controller, Player};
use crate::{End, Ends, Episode, Policy};
use crate::{House, Parts, SlicePolicy, State};

/// The default evaluation seed: every evaluation of the same policy with the same
/// settings plays the same episodes.
pub const EVAL_SEED: u64 = 0x4845_5641_4C00_0001;

/// Counts from evaluating a policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Evaluation {
    /// Episodes played.
    pub episodes: u64,
    /// How many ended each way.
    #[serde(flatten)]
    pub ends: Ends<u64>,
    /// Steps of all episodes.
    pub steps: u64,
    /// Steps of the successful episodes.
    pub success_steps: u64,
    /// The shortest obstacle-free success from each successful episode's start, summed
    /// (see [`Evaluation::path_efficiency`]; 0 where it was not measured).
    pub success_shortest: u64,
    /// Decisions taken in a state the learner never visited (learned policies only).
    pub unvisited_steps: u64,
    /// Episodes that met at least one never-visited state (learned policies only).
    pub unvisited_episodes: u64,
}

impl Evaluation {
    /// Fraction of episodes that succeeded.
    pub fn success_rate(&self) -> f64 {
        self.share(self.ends.success)
    }
    /// Fraction of episodes that collided.
    pub fn collision_rate(&self) -> f64 {
        self.share(self.ends.collision)
    }
    /// Fraction of episodes that ended empty-handed.
    pub fn empty_handed_rate(&self) -> f64 {
        self.share(self.ends.empty_handed)
    }
    /// Fraction of episodes that timed out.
    pub fn timeout_rate(&self) -> f64 {
        self.share(self.ends.timeout)
    }
    /// Mean steps of the successful episodes (0 without any).
    pub fn mean_success_steps(&self) -> f64 {
        if self.ends.success == 0 { 0.0 } else { self.success_steps as f64 / self.ends.success as f64 }
    }
    /// Path efficiency over the successful episodes: steps taken divided by the steps
    /// of the shortest obstacle-free success from the same starts (a ratio of sums;
    /// 1.0 means every success took a shortest path, 0 without any success).
    pub fn path_efficiency(&self) -> f64 {
        if self.success_shortest == 0 { 0.0 } else { self.success_steps as f64 / self.success_shortest as f64 }
    }

    /// The counts of both evaluations together.
    #[must_use]
    pub fn plus(&self, o: &Evaluation) -> Evaluation {
        Evaluation {
            episodes: self.episodes + o.episodes,
            ends: self.ends.plus(&o.ends),
            steps: self.steps + o.steps,
            success_steps: self.success_steps + o.success_steps,
            success_shortest: self.success_shortest + o.success_shortest,
            unvisited_steps: self.unvisited_steps + o.unvisited_steps,
            unvisited_episodes: self.unvisited_episodes + o.unvisited_episodes,
        }
    }

    /// Counts one episode.
    pub fn record(&mut self, episode: Episode) {
        self.episodes += 1;
        self.steps += u64::from(episode.steps);
        self.ends.count(episode.end);
        if episode.end == End::Outcome(Outcome::Success) {
            self.success_steps += u64::from(episode.steps);
        }
    }

    fn share(&self, n: u64) -> f64 {
        if self.episodes == 0 { 0.0 } else { n as f64 / self.episodes as f64 }
    }
}

/// An evaluation as the command line's JSON and Python's dicts show it: the episodes
/// played, the rate of each end, the mean steps of the successes and, for an evaluation
/// that measures it ([`EvalQuery::run`]), the path efficiency. The one summary of an
/// evaluation: `train --json`, `eval --json`, `compare --json` and Python's
/// `Policy.evaluation` all serialise it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvalSummary {
    /// Episodes played (`None` where a table's rows share one count, given once).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub episodes: Option<u64>,
    /// [`Evaluation::success_rate`].
    pub success: f64,
    /// [`Evaluation::collision_rate`].
    pub collision: f64,
    /// [`Evaluation::empty_handed_rate`].
    pub empty_handed: f64,
    /// [`Evaluation::timeout_rate`].
    pub timeout: f64,
    /// [`Evaluation::mean_success_steps`].
    pub mean_steps: f64,
    /// [`Evaluation::path_efficiency`], where it was measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path_efficiency: Option<f64>,
}

impl Evaluation {
    /// Its summary: the episodes, the rates and the mean steps of the successes (add
    /// the path efficiency where it was measured).
    pub fn summary(&self) -> EvalSummary {
        EvalSummary {
            episodes: Some(self.episodes),
            success: self.success_rate(),
            collision: self.collision_rate(),
            empty_handed: self.empty_handed_rate(),
            timeout: self.timeout_rate(),
            mean_steps: self.mean_success_steps(),
            path_efficiency: None,
        }
    }
}

/// Episodes per parallel task of an evaluation (the counts do not depend on it).
pub const EVAL_CHUNK: u64 = 10_000;

/// The episodes of one parallel task when the online planner plays them.
const PLANNER_CHUNK: u64 = 50;

/// The generator of episode `episode` of an evaluation seeded with `seed`: it draws the
/// episode's start, then the obstacles' moves. Episode 0 is the first one an
/// evaluation plays (what `househelper replay --seed` shows).
pub fn eval_rng(seed: u64, episode: u64) -> RunRng {
    RunRng::seed_from_u64(crate::dynamics::seeding::derived_seed(seed, episode))
}

/// What a policy is evaluated on: so many fresh episodes, seeded so, from these starts,
/// truncated after so many steps, and (optionally) only those whose start has one of
/// some humans. The same query gives the same counts, whatever the thread count (the
/// episodes play in parallel chunks of [`EVAL_CHUNK`]). The default is `train`'s
/// evaluation: 100,000 episodes with [`EVAL_SEED`] from uniform starts, at most 100
/// steps, every human.
///
/// ```
/// use househelper_core::{Baseline, Controller, EvalQuery, House};
///
/// let house = House::default();
/// let astar = Controller::Baseline(Baseline::Astar);
/// let e = EvalQuery { episodes: 1000, ..EvalQuery::default() }.run(&house, &astar);
/// assert_eq!(e.episodes, 1000);
/// assert!(e.success_rate() > 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalQuery<'a> {
    /// Episodes drawn (those of other humans are drawn, not played).
    pub episodes: u64,
    /// Episode `i` plays with [`eval_rng`]`(seed, i)`.
    pub seed: u64,
    /// Where episodes start.
    pub start: StartDistribution,
    /// Steps before an episode is truncated.
    pub max_steps: u32,
    /// With some humans, an episode whose start has another human is drawn, so that
    /// every episode is the same as in the whole evaluation, but neither played nor
    /// counted: the evaluations of disjoint sets of humans add up to the whole one.
    pub humans: Option<&'a Humans>,
}

impl Default for EvalQuery<'_> {
    fn default() -> Self {
        let settings = crate::Settings::DEFAULT;
        EvalQuery {
            episodes: crate::TrainSpec::DEFAULT.eval_episodes,
            seed: EVAL_SEED,
            start: settings.start,
            max_steps: settings.max_steps,
            humans: None,
        }
    }
}

impl EvalQuery<'_> {
    /// The default query with a run's start distribution and horizon.
    pub fn of_config(config: &TrainConfig) -> Self {
        EvalQuery { start: config.start, max_steps: config.max_steps, ..EvalQuery::default() }
    }

    /// Plays the episodes with `controller` and counts how they end, the path efficiency
    /// of the successes and (for a learned table) the never-visited states met.
    ///
    /// A policy planned on demand ([`Controller::OnDemand`]) plays the episodes grouped
    /// by their human, the humans in parallel and each human's episodes by ball
    /// ([`EvalQuery::run_on_demand`]): each slice is planned once while it is in use,
    /// whatever the cache's bound, and the counts are the same as in episode order.
    pub fn run(&self, house: &House, controller: &Controller<'_>) -> Evaluation {
        let max_steps = self.max_steps;
        let play = |rng: &mut RunRng, p: Parts, e: &mut Evaluation| {
            let mut player = Player::new(house, controller, p, max_steps);
            let episode = house.play(p, max_steps, rng, &mut player);
            e.record(episode);
            if episode.end == End::Outcome(Outcome::Success) {
                e.success_shortest += u64::from(house.paths().shortest_success(p).unwrap_or(episode.steps));
            }
            e.unvisited_steps += player.unvisited();
            e.unvisited_episodes += u64::from(player.unvisited() > 0);
        };
        if let Some(policy) = controller.on_demand() {
            self.by_human(house, Some(policy), play)
        } else {
            // A planner's episodes cost milliseconds a step: small tasks keep every
            // thread busy (the counts are sums, the same in any grouping).
            let chunk = if matches!(controller, Controller::Planner(_)) { PLANNER_CHUNK } else { EVAL_CHUNK };
            self.chunked(house, chunk, play)
        }
    }

    /// Plays the episodes with the greedy policy planned on demand `policy` (over the
    /// index of `house`'s policy, [`House::policy_house`]) and counts how they end (as [`EvalQuery::run_policy`]: no path efficiency), grouped by
    /// human as [`EvalQuery::run`] groups them: the same counts as in episode order.
    pub fn run_on_demand(&self, house: &House, policy: &SlicePolicy) -> Evaluation {
        let max_steps = self.max_steps;
        // The policy's slices are of its index (SPEC §10: a goal house's without
        // destinations), each decision read through the view.
        let view = house.policy_view();
        self.by_human(house, Some(policy), |rng, p, e| {
            let mut agent = Policy(|_: &mut RunRng, _, p| policy.best_action(view.parts(p)));
            e.record(house.play(p, max_steps, rng, &mut agent));
        })
    }

    /// Plays the episodes of [`EvalQuery::chunked`] (the same starts and generators)
    /// grouped by human, one task a human, each human's episodes by ball, then by
    /// number: every count is a sum, so the same as in episode order. With `policy`,
    /// the phase each ball's episodes read is kept in its cache while they run
    /// ([`SlicePolicy::reading`]), so that no other task's slices push it out.
    fn by_human<P>(&self, house: &House, policy: Option<&SlicePolicy>, play: P) -> Evaluation
    where
        P: Fn(&mut RunRng, Parts, &mut Evaluation) + Sync,
    {
        let EvalQuery { episodes, seed, start, humans, .. } = *self;
        let chunks = episodes.div_ceil(EVAL_CHUNK);
        let mut starts: Vec<(u32, u32, u64)> = (0..chunks)
            .into_par_iter()
            .flat_map_iter(|i| {
                (i * EVAL_CHUNK..episodes.min((i + 1) * EVAL_CHUNK)).filter_map(move |episode| {
                    let p = start.sample(house, &mut eval_rng(seed, episode));
                    humans.is_none_or(|h| h.contains(p.human)).then_some((p.human, p.ball, episode))
                })
            })
            .collect();
        starts.par_sort_unstable();
        let groups: Vec<&[(u32, u32, u64)]> = starts.chunk_by(|a, b| a.0 == b.0).collect();
        let parts: Vec<Evaluation> = groups
            .par_iter()
            .with_max_len(1)
            .map(|group| {
                let mut e = Evaluation::default();
                let view = house.policy_view();
                let mut reading: Option<(u32, crate::Reading<'_>)> = None;
                for &(human, ball, episode) in *group {
                    if let Some(policy) = policy
                        && reading.as_ref().is_none_or(|r| r.0 != ball)
                    {
                        let p = view.parts(Parts { robot: 0, obstacle: 0, human, ball });
                        reading = Some((ball, policy.reading(p.human, p.ball)));
                    }
                    let mut rng = eval_rng(seed, episode);
                    let p = start.sample(house, &mut rng);
                    play(&mut rng, p, &mut e);
                }
                e
            })
            .collect();
        parts.iter().fold(Evaluation::default(), |sum, e| sum.plus(e))
    }

    /// Plays the episodes with the deterministic `policy` and counts how they end (the
    /// fast path of a training's evaluation: no path efficiency, no never-visited
    /// states).
    pub fn run_policy<F>(&self, house: &House, policy: F) -> Evaluation
    where
        F: Fn(State, Parts) -> Action + Sync,
    {
        let max_steps = self.max_steps;
        self.chunked(house, EVAL_CHUNK, |rng, p, e| {
            let mut agent = Policy(|_: &mut RunRng, s, p| policy(s, p));
            e.record(house.play(p, max_steps, rng, &mut agent));
        })
    }

    /// Plays episodes `0..episodes` in tasks of `chunk` on rayon's current pool; `play`
    /// plays one episode from a start with its generator and counts it.
    fn chunked<P>(&self, house: &House, chunk: u64, play: P) -> Evaluation
    where
        P: Fn(&mut RunRng, Parts, &mut Evaluation) + Sync,
    {
        let EvalQuery { episodes, seed, start, humans, .. } = *self;
        let chunks = episodes.div_ceil(chunk);
        let parts: Vec<Evaluation> = (0..chunks)
            .into_par_iter()
            .map(|i| {
                let mut e = Evaluation::default();
                for episode in i * chunk..episodes.min((i + 1) * chunk) {
                    let mut rng = eval_rng(seed, episode);
                    let p = start.sample(house, &mut rng);
                    if humans.is_none_or(|h| h.contains(p.human)) {
                        play(&mut rng, p, &mut e);
                    }
                }
                e
            })
            .collect();
        parts.iter().fold(Evaluation::default(), |sum, e| sum.plus(e))
    }
}

/// The 95% Wilson score interval of `k` successes in `n` trials, as fractions.
pub fn wilson_interval(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    const Z: f64 = 1.959_963_984_540_054;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z * Z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Solver;

    /// A corridor where the obstacle is boxed in by the human: always moving left
    /// grasps the ball and delivers it in 3 steps, every time.
    const CORRIDOR: &str = include_str!("../../tests/data/corridor.toml");

    #[test]
    fn a_sure_policy_always_succeeds() {
        let house = House::from_toml(CORRIDOR).unwrap();
        let query = EvalQuery { episodes: 50, start: StartDistribution::Layout, ..EvalQuery::default() };
        let e = query.run_policy(&house, |_, _| Action::Left);
        assert_eq!((e.episodes, e.ends.success, e.steps, e.success_steps), (50, 50, 150, 150));
        assert_eq!(e.mean_success_steps(), 3.0);
        let short = EvalQuery { max_steps: 2, ..query }.run_policy(&house, |_, _| Action::Left);
        assert_eq!((short.ends.timeout, short.timeout_rate()), (50, 1.0));
        let wrong = query.run_policy(&house, |_, _| Action::Right);
        assert_eq!(wrong.ends.timeout, 50, "bumping on the wall forever times out");
    }

    #[test]
    fn evaluation_is_reproducible_and_counts_every_episode() {
        let house = House::default();
        let solution = Solver::new(&house).solve(20);
        let policy = |s, _| solution.action(s);
        let query = EvalQuery { episodes: 5_000, ..EvalQuery::default() };
        let e = query.run_policy(&house, policy);
        assert_eq!(e.ends.success + e.ends.collision + e.ends.empty_handed + e.ends.timeout, e.episodes);
        assert_eq!(e, query.run_policy(&house, policy));
        assert_ne!(e, EvalQuery { seed: EVAL_SEED + 1, ..query }.run_policy(&house, policy));
    }

    #[test]
    fn counts_do_not_depend_on_the_thread_count() {
        let house = House::default();
        let random = Controller::Baseline(crate::Baseline::Random);
        // 2.5 chunks, so that the last chunk is partial.
        let n = EVAL_CHUNK * 5 / 2;
        let on = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| EvalQuery { episodes: n, ..EvalQuery::default() }.run(&house, &random))
        };
        let one = on(1);
        assert_eq!(one.episodes, n);
        assert_eq!(one, on(2));
        assert_eq!(one, on(3));
    }

    #[test]
    fn a_summary_names_the_rates_as_the_json_does() {
        let e = Evaluation {
            episodes: 4,
            ends: Ends { success: 2, collision: 1, empty_handed: 0, timeout: 1 },
            success_steps: 6,
            ..Evaluation::default()
        };
        let json = serde_json::to_string(&e.summary()).unwrap();
        assert_eq!(
            json,
            r#"{"episodes":4,"success":0.5,"collision":0.25,"empty_handed":0.0,"timeout":0.25,"mean_steps":3.0}"#
        );
        let row = EvalSummary { episodes: None, path_efficiency: Some(1.5), ..e.summary() };
        assert!(serde_json::to_string(&row).unwrap().ends_with(r#""mean_steps":3.0,"path_efficiency":1.5}"#));
    }

    #[test]
    fn wilson_matches_known_values() {
        // Wilson (1927) / standard tables: 0 of 10 -> [0, 0.2775]; 50 of 100 ->
        // [0.4038, 0.5962].
        let (lo, hi) = wilson_interval(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-4, "{hi}");
        let (lo, hi) = wilson_interval(50, 100);
        assert!((lo - 0.4038).abs() < 1e-4 && (hi - 0.5962).abs() < 1e-4, "{lo} {hi}");
        assert_eq!(wilson_interval(0, 0), (0.0, 1.0));
    }

    #[test]
    fn a_sure_controller_has_path_efficiency_one() {
        let house = House::from_toml(CORRIDOR).unwrap();
        let astar = Controller::Baseline(crate::Baseline::Astar);
        let query = EvalQuery { episodes: 20, start: StartDistribution::Layout, ..EvalQuery::default() };
        let e = query.run(&house, &astar);
        assert_eq!((e.ends.success, e.success_shortest, e.path_efficiency()), (20, 60, 1.0));
        assert_eq!(e.unvisited_steps, 0);
        // An untrained table: every decision is in a never-visited state.
        let q = crate::QTable::new(house.states().count());
        let e = query.run(&house, &Controller::Greedy(&q));
        assert_eq!((e.unvisited_episodes, e.unvisited_steps), (20, e.steps));
    }
}
