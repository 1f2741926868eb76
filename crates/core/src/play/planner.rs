//! The online planner: the robot's move chosen when it is asked, by a depth-bounded
//! expectimax over the house's own law from the situation it is in, its leaves valued
//! by the shortest success the obstacles leave open.
//!
//! A decision searches depth 1, 2, ... (iterative deepening) within a budget of
//! expansions (one expansion: one action's outcomes from one situation), and answers
//! with the deepest search that finished. An expansion reads the exact outcomes
//! ([`House::next_parts_of`]: the robot's half-step, then the obstacles' law with its
//! passes) where the obstacles branch little, else `samples` draws of the obstacles'
//! sampled law ([`House::step`]'s own), the same draws for every action (common random
//! numbers, seeded by the situation: a decision is a function of the situation, the
//! steps left and the settings, whatever the thread or the run).
//!
//! A leaf where a body could reach the robot within a step is searched `quiescence`
//! steps further (1 by default), as a chess program searches on where pieces hang:
//! the quiet leaves' guess is good, the others' is not.
//!
//! A success `k` steps ahead is worth `discount^(k-1)`; a collision, an empty-handed
//! meeting and the end of the horizon 0; a leaf `discount^d` when the obstacle-free
//! shortest success from it takes `d <= steps left` steps ([`Paths::shortest_success`]'s
//! rules, for every robot cell of the decision's (human, ball) at once), else 0. With a
//! discount near 1 the search maximises the chance of success within the horizon, as
//! the table policies do, and of two equally safe ways takes the shorter.

use std::cell::RefCell;
use std::collections::HashMap;
use std::time::{Duration, Instant};

use rand::SeedableRng;

use crate::dynamics::seeding::derived_seed;
use crate::{Action, Error, House, Outcome, Parts, Result, limits};

/// The outcomes an expansion reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcomes {
    /// Every outcome of the law with its probability.
    Exact,
    /// This many draws of the obstacles' sampled law, each weighing the same.
    Sampled(u32),
}

/// How a planner decides: its budget, depth and leaf values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSettings {
    /// The expansions a decision may use (deterministic: the same decision on every
    /// machine).
    pub budget: u64,
    /// A wall-clock limit a decision stops at as well (for a robot; then decisions
    /// depend on the machine's speed). `None`: only the budget.
    pub deadline: Option<Duration>,
    /// The deepest search (steps ahead).
    pub max_depth: u32,
    /// The draws per expansion where the law is sampled; `None`: exact outcomes where
    /// the obstacles have at most [`EXACT_BRANCHING`] joint moves a step, else 8 draws.
    pub samples: Option<u32>,
    /// A leaf's worth per step of its shortest success (in (0, 1]).
    pub discount: f64,
    /// Steps searched past the depth from a leaf where a body could reach the robot
    /// within a step (a quiescence search: quiet leaves are valued as they are).
    pub quiescence: u32,
}

/// The most joint moves a step (`5^(obstacles * pace)`) for which the planner reads
/// the exact law by default.
pub const EXACT_BRANCHING: u64 = 625;

impl PlannerSettings {
    /// The defaults: 4,000 expansions, at most 6 steps deep, exact outcomes where they
    /// are few, a leaf discount of 0.98, one step more from a leaf a body could reach.
    pub const DEFAULT: PlannerSettings =
        PlannerSettings { budget: 4_000, deadline: None, max_depth: 6, samples: None, discount: 0.98, quiescence: 1 };

    /// Checks the settings, naming the one out of range.
    pub fn check(&self) -> Result<()> {
        limits::PLANNER_BUDGET.check(self.budget)?;
        limits::PLANNER_DEPTH.check(u64::from(self.max_depth))?;
        if let Some(s) = self.samples {
            limits::PLANNER_SAMPLES.check(u64::from(s))?;
        }
        limits::PLANNER_QUIESCENCE.check(u64::from(self.quiescence))?;
        if !(self.discount > 0.0 && self.discount <= 1.0) {
            return Err(Error::Config(format!("planner discount `{}` must be in (0, 1]", self.discount)));
        }
        if self.deadline.is_some_and(|d| d.is_zero()) {
            return Err(Error::Config("planner deadline `0` must be a positive time (or none)".into()));
        }
        Ok(())
    }

    /// The outcomes an expansion reads in `house`.
    pub fn outcomes(&self, house: &House) -> Outcomes {
        if let Some(s) = self.samples {
            return Outcomes::Sampled(s);
        }
        let moves = house.obstacle_count() * house.body().pace();
        if 5u64.checked_pow(moves).is_some_and(|b| b <= EXACT_BRANCHING) {
            Outcomes::Exact
        } else {
            Outcomes::Sampled(8)
        }
    }
}

/// A planner's settings as a person gives them (the command line's `--planner-*` flags,
/// Python's `Planner` keywords): each one left out takes its default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlannerOptions {
    /// [`PlannerSettings::budget`].
    pub budget: Option<u64>,
    /// [`PlannerSettings::max_depth`].
    pub depth: Option<u32>,
    /// [`PlannerSettings::deadline`], in milliseconds.
    pub ms: Option<f64>,
    /// [`PlannerSettings::samples`].
    pub samples: Option<u32>,
    /// [`PlannerSettings::discount`].
    pub discount: Option<f64>,
    /// [`PlannerSettings::quiescence`].
    pub quiescence: Option<u32>,
}

/// The longest wall-clock limit of a decision, in milliseconds (an hour).
const MAX_MS: f64 = 3_600_000.0;

impl PlannerOptions {
    /// The settings these options give, the defaults for the others, checked
    /// ([`PlannerSettings::check`]; a time that is not one is named too).
    pub fn settings(&self) -> Result<PlannerSettings> {
        let d = PlannerSettings::DEFAULT;
        let deadline = match self.ms {
            None => None,
            Some(ms) if ms > 0.0 && ms <= MAX_MS => Some(Duration::from_secs_f64(ms / 1000.0)),
            Some(ms) => {
                return Err(Error::Config(format!(
                    "planner ms `{ms}` must be a time in milliseconds above 0 and at most {MAX_MS} (an hour)"
                )));
            }
        };
        let settings = PlannerSettings {
            budget: self.budget.unwrap_or(d.budget),
            max_depth: self.depth.unwrap_or(d.max_depth),
            deadline,
            samples: self.samples.or(d.samples),
            discount: self.discount.unwrap_or(d.discount),
            quiescence: self.quiescence.unwrap_or(d.quiescence),
        };
        settings.check()?;
        Ok(settings)
    }
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings::DEFAULT
    }
}

/// An online planner for one house: its settings, checked.
#[derive(Debug, Clone)]
pub struct Planner {
    settings: PlannerSettings,
    outcomes: Outcomes,
}

/// What one decision did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The move.
    pub action: Action,
    /// The searched chance of success of each action, at the deepest finished depth.
    pub values: [f64; 4],
    /// The deepest search that finished.
    pub depth: u32,
    /// The expansions used, the unfinished depth's included.
    pub expansions: u64,
}

impl Planner {
    /// A planner with `settings` for `house`; the goal walk's destinations are hidden
    /// from a policy (SPEC §10), and a planner that read them would plan on what no
    /// robot sees: refused.
    pub fn new(house: &House, settings: PlannerSettings) -> Result<Planner> {
        settings.check()?;
        if house.walk().has_destinations() {
            return Err(Error::Config(
                "the planner plans with the walk's law, and the goal walk's destinations are hidden from a policy \
                 (SPEC §10): plan this house with a learned policy (`househelper train --learner model`)"
                    .into(),
            ));
        }
        Ok(Planner { outcomes: settings.outcomes(house), settings })
    }

    /// Its settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// The outcomes its expansions read.
    pub fn outcomes(&self) -> Outcomes {
        self.outcomes
    }

    /// The move in situation `p` (a live one of `house`, the planner's) with
    /// `steps_left` steps to go.
    pub fn best_action(&self, house: &House, p: Parts, steps_left: u32) -> Action {
        self.decide(house, p, steps_left).action
    }

    /// The decision in situation `p` with `steps_left` steps to go, and what it cost.
    pub fn decide(&self, house: &House, p: Parts, steps_left: u32) -> Decision {
        DISTANCES.with_borrow_mut(|cache| {
            let key = (house.sets.id(), p.human, if p.ball == house.grid().held() { u32::MAX } else { p.ball });
            if cache.0 != Some(key) {
                success_distances(house, p, &mut cache.1);
                cache.0 = Some(key);
            }
            let mut search = Search {
                house,
                outcomes: self.outcomes,
                discount: self.settings.discount,
                distances: &cache.1,
                memo: HashMap::new(),
                quiescence: self.settings.quiescence,
                expansions: 0,
                limit: u64::MAX,
                deadline: self.settings.deadline.map(|d| Instant::now() + d),
                stopped: false,
            };
            self.deepen(&mut search, p, steps_left.max(1))
        })
    }

    /// Depth 1, 2, ... until the budget, the deadline or the horizon stops it.
    fn deepen(&self, search: &mut Search<'_>, p: Parts, steps_left: u32) -> Decision {
        let mut best = Decision { action: Action::Up, values: [0.0; 4], depth: 0, expansions: 0 };
        let mut last_cost = 0u64;
        for depth in 1..=self.settings.max_depth.min(steps_left) {
            let used = search.expansions;
            search.limit = if depth == 1 { u64::MAX } else { self.settings.budget };
            search.memo.clear();
            let mut values = [0.0; 4];
            for a in Action::ALL {
                values[a as usize] = search.q(p, a, depth, steps_left, search.quiescence);
            }
            if search.stopped {
                break;
            }
            let mut action = Action::Up;
            for a in Action::ALL {
                if values[a as usize] > values[action as usize] {
                    action = a;
                }
            }
            let cost = search.expansions - used;
            best = Decision { action, values, depth, expansions: search.expansions };
            // The next depth costs about this one times its growth: not started when
            // that cannot fit (it would stop unfinished).
            let growth = cost.checked_div(last_cost).map_or(4, |g| g.max(2));
            last_cost = cost;
            if search.expansions.saturating_add(cost.saturating_mul(growth)) > self.settings.budget {
                break;
            }
        }
        best.expansions = search.expansions;
        best
    }
}

/// The (house, human, ball or held) a table of [`success_distances`] is of.
type DistanceKey = (u64, u32, u32);

thread_local! {
    /// The last decision's shortest successes on this thread, keyed by (house, human,
    /// ball or held): an episode's decisions share them.
    static DISTANCES: RefCell<(Option<DistanceKey>, Vec<u16>)> = const { RefCell::new((None, Vec::new())) };
}

/// Unreachable in [`success_distances`].
const FAR: u16 = u16::MAX;

/// Per node `robot * 2 + holding` of `p`'s (human, ball): the steps of the shortest
/// obstacle-free success (SPEC §3's robot half: a move landing within distance 1 of
/// the ball grasps it, entering the human's cell ends the episode), [`FAR`] where there
/// is none. One breadth-first search backwards from the human.
fn success_distances(house: &House, p: Parts, out: &mut Vec<u16>) {
    let free = house.grid().free_cells().len();
    let nodes = free * 2;
    let human = p.human as usize;
    // With the ball held its row is all true; `p.ball` names the ball's cell otherwise.
    let ball = if p.ball == house.grid().held() { house.grid().held() } else { p.ball };
    let holds = |cell: usize, holding: bool| holding || house.grid.holds_at(ball)[cell];
    out.clear();
    out.resize(nodes, FAR);
    // Predecessors in compressed rows: for each node, the nodes one move leads from.
    let mut count = vec![0u32; nodes + 1];
    let mut edges = Vec::with_capacity(nodes * 4);
    let mut queue = Vec::with_capacity(nodes);
    for (node, steps) in out.iter_mut().enumerate() {
        let (robot, holding) = (node / 2, node % 2 == 1);
        if robot == human {
            continue;
        }
        for a in Action::ALL {
            let to = house.grid().robot_target(robot as u32, a) as usize;
            let held = holds(to, holding);
            if to == human {
                if held && *steps == FAR {
                    *steps = 1;
                    queue.push(node as u32);
                }
            } else {
                let next = to * 2 + usize::from(held);
                edges.push((next as u32, node as u32));
                count[next + 1] += 1;
            }
        }
    }
    for i in 0..nodes {
        count[i + 1] += count[i];
    }
    let mut from = vec![0u32; edges.len()];
    let mut fill = count.clone();
    for &(next, node) in &edges {
        from[fill[next as usize] as usize] = node;
        fill[next as usize] += 1;
    }
    let mut head = 0;
    while head < queue.len() {
        let node = queue[head] as usize;
        head += 1;
        let d = out[node].saturating_add(1);
        for &prev in &from[count[node] as usize..count[node + 1] as usize] {
            if out[prev as usize] == FAR {
                out[prev as usize] = d;
                queue.push(prev);
            }
        }
    }
}

/// One decision's search.
struct Search<'a> {
    house: &'a House,
    outcomes: Outcomes,
    discount: f64,
    distances: &'a [u16],
    /// Values found at this depth: (situation, depth to go; the steps left follow
    /// from it).
    memo: HashMap<(Parts, u32), f64>,
    quiescence: u32,
    expansions: u64,
    limit: u64,
    deadline: Option<Instant>,
    stopped: bool,
}

impl Search<'_> {
    /// The chance of success from live `p` with `depth` steps searched and `left` to go.
    fn value(&mut self, p: Parts, depth: u32, left: u32, ext: u32) -> f64 {
        if left == 0 {
            return 0.0;
        }
        let (depth, ext) = if depth == 0 {
            if ext == 0 || !self.near(p) {
                return self.leaf(p, left);
            }
            (1, ext - 1)
        } else {
            (depth, ext)
        };
        let key = (p, depth * 8 + ext);
        if let Some(&v) = self.memo.get(&key) {
            return v;
        }
        let mut best = 0.0f64;
        for a in Action::ALL {
            best = best.max(self.q(p, a, depth, left, ext));
            if self.stopped {
                return 0.0;
            }
        }
        self.memo.insert(key, best);
        best
    }

    /// Whether a body could reach the robot within a step from `p`: its cells at most
    /// `pace` moves from the robot's (a leaf there is searched one step further).
    fn near(&self, p: Parts) -> bool {
        let house = self.house;
        let (reach, pace) = (i64::from(house.body.reach()), i64::from(house.body.pace()));
        let robot = house.grid().free_cells()[p.robot as usize];
        let gap = |a: u32, b: u32| ((i64::from(a) - i64::from(b)).abs() - reach).max(0);
        house.sets().set_cells(p.obstacle).iter().any(|&o| {
            let at = house.grid().free_cells()[usize::from(o)];
            gap(at.x, robot.x) + gap(at.y, robot.y) <= pace
        })
    }

    /// A leaf's guess: `discount^d` for the shortest success in `d <= left` steps.
    fn leaf(&self, p: Parts, left: u32) -> f64 {
        let node = p.robot as usize * 2 + usize::from(p.ball == self.house.grid().held());
        let d = self.distances[node];
        if d == FAR || u32::from(d) > left {
            return 0.0;
        }
        self.discount.powi(i32::from(d))
    }

    /// The chance of success of `action` from live `p`, then the best with `depth - 1`.
    fn q(&mut self, p: Parts, action: Action, depth: u32, left: u32, ext: u32) -> f64 {
        if self.stopped {
            return 0.0;
        }
        self.expansions += 1;
        if self.expansions > self.limit
            || (self.expansions.is_multiple_of(64) && self.deadline.is_some_and(|d| Instant::now() >= d))
        {
            self.stopped = true;
            return 0.0;
        }
        let draws = match self.outcomes {
            Outcomes::Exact => {
                // The robot's half-step and the obstacles' law in one: a step that
                // ends at once has no next state.
                let (terminal, next) = self.house.next_parts_of(p, action);
                let mut later = 0.0;
                for (n, share) in next {
                    later += share * self.value(n, depth - 1, left - 1, ext);
                }
                return terminal[0] + self.discount * later;
            }
            Outcomes::Sampled(draws) => draws,
        };
        let moved = match self.house.robot_half(p, action) {
            Ok(moved) => moved,
            Err(Outcome::Success) => return 1.0,
            Err(_) => return 0.0,
        };
        // The same draws for every action from `p`: seeded by the obstacles and the
        // human, not the robot.
        let seed = derived_seed(p.obstacle ^ (u64::from(p.human) << 40), u64::from(depth) << 32 | u64::from(left));
        let mut total = 0.0;
        for i in 0..draws {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(derived_seed(seed, u64::from(i)));
            let (obstacle, passed) =
                self.house.turns().sample_obstacles(moved.human, moved.obstacle, moved.robot, &mut rng);
            if passed || self.house.bodies().set_has(obstacle, moved.robot) {
                continue;
            }
            total += self.value(Parts { obstacle, ..moved }, depth - 1, left - 1, ext);
        }
        self.discount * total / f64::from(draws)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dp::policy_evaluation::tests::small;
    use crate::{Baseline, Controller, EvalQuery, Solver, StartDistribution, exact_evaluate};

    #[test]
    fn distances_agree_with_the_shortest_success() {
        let house = House::default();
        let p = house.start_parts().unwrap();
        let mut d = Vec::new();
        success_distances(&house, p, &mut d);
        for robot in 0..house.grid().free_cells().len() as u32 {
            if robot == p.human {
                continue;
            }
            for ball in [p.ball, house.grid().held()] {
                let q = Parts { robot, ball, ..p };
                let node = robot as usize * 2 + usize::from(ball == house.grid().held());
                let want = house.paths().shortest_success(q).map_or(FAR, |d| d as u16);
                assert_eq!(d[node], want, "robot {robot} ball {ball}");
            }
        }
    }

    /// On a house small enough to evaluate exactly, the planner's success is near the
    /// optimum's, far above astar-replan's, and its exact rates are what its sampled
    /// episodes give.
    #[test]
    fn near_the_optimum_on_a_small_house_and_exact_as_sampled() {
        let house = small();
        let steps = 8;
        let optimum = Solver::new(&house).solve(steps).success_uniform();
        let planner = Controller::baseline(&house, Baseline::Planner, steps).unwrap();
        let exact = exact_evaluate(&house, &planner, steps).uniform;
        let replan = exact_evaluate(&house, &Controller::Baseline(Baseline::AstarReplan), steps).uniform;
        assert!(exact.success > optimum - 0.01, "planner {} optimum {optimum}", exact.success);
        assert!(exact.success > replan.success + 0.02, "planner {} replan {}", exact.success, replan.success);
        let e =
            EvalQuery { episodes: 4_000, seed: 3, start: StartDistribution::Uniform, max_steps: steps, humans: None }
                .run(&house, &planner);
        let sd = (exact.success * (1.0 - exact.success) / 4_000.0).sqrt();
        assert!(
            (e.success_rate() - exact.success).abs() < 5.0 * sd + 1e-9,
            "{} vs {}",
            e.success_rate(),
            exact.success
        );
    }

    /// A decision is a function of the situation, the steps left and the settings: the
    /// same evaluation on one thread and on two, sampled outcomes included, and the
    /// budget bounds the expansions.
    #[test]
    fn decisions_are_the_same_on_any_thread_count_and_keep_the_budget() {
        let house = House::default();
        let settings = PlannerSettings { budget: 300, samples: Some(3), ..PlannerSettings::DEFAULT };
        let planner = Planner::new(&house, settings).unwrap();
        assert_eq!(planner.outcomes(), Outcomes::Sampled(3));
        let controller = Controller::Planner(planner.clone());
        let query =
            EvalQuery { episodes: 120, seed: 9, start: StartDistribution::Uniform, max_steps: 60, humans: None };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| query.run(&house, &controller))
        };
        assert_eq!(run(1), run(2));
        for e in 0..40 {
            let p = crate::start_with(&house, StartDistribution::Uniform, 1, e);
            let d = planner.decide(&house, p, 50);
            assert!(d.expansions <= settings.budget + 1, "{d:?}");
            assert!(d.depth >= 1);
            assert_eq!(d, planner.decide(&house, p, 50));
        }
        // The default reads the exact law in the default house.
        assert_eq!(Planner::new(&house, PlannerSettings::DEFAULT).unwrap().outcomes(), Outcomes::Exact);
    }

    #[test]
    fn bad_settings_and_the_goal_walk_are_refused_by_name() {
        let house = House::default();
        let d = PlannerSettings::DEFAULT;
        for (bad, name) in [
            (PlannerSettings { budget: 3, ..d }, "planner budget"),
            (PlannerSettings { max_depth: 0, ..d }, "planner depth"),
            (PlannerSettings { samples: Some(0), ..d }, "planner samples"),
            (PlannerSettings { discount: 0.0, ..d }, "planner discount"),
            (PlannerSettings { discount: f64::NAN, ..d }, "planner discount"),
            (PlannerSettings { deadline: Some(Duration::ZERO), ..d }, "planner deadline"),
            (PlannerSettings { quiescence: 8, ..d }, "planner quiescence"),
        ] {
            let e = Planner::new(&house, bad).unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        for (ms, shown) in [(-1.0, "-1"), (0.0, "0"), (f64::NAN, "NaN"), (4e6, "4000000")] {
            let e = PlannerOptions { ms: Some(ms), ..PlannerOptions::default() }.settings().unwrap_err().to_string();
            assert!(e.contains(&format!("planner ms `{shown}` must be a time in milliseconds")), "{e}");
        }
        let given = PlannerOptions { budget: Some(9), ms: Some(20.0), ..PlannerOptions::default() }.settings().unwrap();
        assert_eq!((given.budget, given.deadline, given.max_depth), (9, Some(Duration::from_millis(20)), d.max_depth));
        let goal = House::from_toml(include_str!("../../layouts/people-goal.toml")).unwrap();
        let e = Planner::new(&goal, d).unwrap_err().to_string();
        assert!(e.contains("goal walk") && e.contains("--learner model"), "{e}");
    }
}
