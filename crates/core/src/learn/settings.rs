//! What a training is asked to do: the learning configuration of a run
//! ([`TrainConfig`], stored with it), the settings as a person gives them
//! ([`Settings`], one per command-line flag and Python keyword) and a whole new
//! training ([`TrainSpec`]), with the one set of defaults, limits and refusals that the
//! command line, Python and the Ray layer share.

use serde::{Deserialize, Serialize};

use crate::House;
use crate::LearnerKind;
use crate::Outcome;
use crate::{Baseline, StartDistribution};
use crate::{Error, Result};

/// The limits of a training's settings, and the rules of its whole-number settings
/// ([`Count`]). The command line's parsers, Python's keywords, the Ray layer and
/// [`TrainSpec::check`] all refuse a value by them, so every front-end accepts the
/// same values and refuses a bad one with the same message.
pub mod limits {
    use super::Count;

    /// Most episodes of a training, of an epsilon schedule and of an evaluation (a
    /// trillion episodes would take days).
    pub const MAX_EPISODES: u64 = 1_000_000_000_000;
    /// Most runs of one training.
    pub const MAX_SEEDS: u32 = 1024;
    /// Most worker threads.
    pub const MAX_THREADS: u32 = 1024;
    /// Longest episode, in steps.
    pub const MAX_STEPS: u32 = 100_000;
    /// Largest block of statistics, in episodes.
    pub const MAX_BLOCK: u32 = 100_000_000;
    /// Largest size of a reward or an explore floor.
    pub const MAX_REWARD: f32 = 1e6;

    /// Episodes per run of a training (and of a simulation).
    pub const EPISODES: Count = Count::new("episodes", 1, MAX_EPISODES);
    /// Greedy evaluation episodes (of a training and of an evaluation).
    pub const EVAL_EPISODES: Count = Count::new("evaluation episodes", 1, MAX_EPISODES);
    /// Episodes over which epsilon falls.
    pub const EPSILON_EPISODES: Count = Count::new("epsilon decay episodes", 1, MAX_EPISODES);
    /// Runs of one training.
    pub const SEEDS: Count = Count::new("seeds", 1, MAX_SEEDS as u64);
    /// Worker threads.
    pub const THREADS: Count = Count::new("threads", 1, MAX_THREADS as u64);
    /// An episode's step limit.
    pub const STEPS: Count = Count::new("max steps", 1, MAX_STEPS as u64);
    /// A block of statistics, in episodes.
    pub const BLOCK: Count = Count::new("block", 1, MAX_BLOCK as u64);
    /// The online planner's expansions a decision (4: one decision's actions).
    pub const PLANNER_BUDGET: Count = Count::new("planner budget", 4, 1 << 40);
    /// The online planner's deepest search, in steps.
    pub const PLANNER_DEPTH: Count = Count::new("planner depth", 1, 64);
    /// The online planner's draws of the obstacles' law per expansion.
    pub const PLANNER_SAMPLES: Count = Count::new("planner samples", 1, 1024);
    /// The online planner's steps past the depth from a leaf a body could reach.
    pub const PLANNER_QUIESCENCE: Count = Count::new("planner quiescence", 0, 7);
    /// The (human, ball) slices drawn to estimate a uniform figure.
    pub const SLICES: Count = Count::new("slices", 1, MAX_EPISODES);
    /// A master seed: any 64-bit number.
    pub const SEED: Count = Count::new("seed", 0, u64::MAX);

    /// The parts of a training spread over workers: a part is a range of humans, so a
    /// house of `humans` humans has at most `humans` parts, and at least 2, since a
    /// training of every human is written as a whole policy file, not as a part that
    /// the merge takes.
    pub const fn parts(humans: u64) -> Count {
        Count::new("parts", 2, humans)
    }
}

/// The rule of a whole-number setting: its name in messages and its range. One bad
/// value gets one message, wherever it is given: [`Count::check`] for a count,
/// [`Count::check_int`] for an integer as given (negative too) and [`Count::check_float`]
/// for a number such as `5e6`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count {
    /// Its name in messages, in the task's words (`max steps`, `evaluation episodes`).
    pub name: &'static str,
    /// The least value.
    pub min: u64,
    /// The greatest value.
    pub max: u64,
}

impl Count {
    /// The rule of `name`, from `min` to `max`.
    pub const fn new(name: &'static str, min: u64, max: u64) -> Count {
        Count { name, min, max }
    }

    /// The message of a value out of range, shown as it was given (`0`, `-5`, `1e30`).
    pub fn refuse(&self, shown: impl std::fmt::Display) -> Error {
        let Count { name, min, max } = self;
        Error::Config(format!("{name} `{shown}` must be between {min} and {max}"))
    }

    /// The message of a number that is not whole (`2.5`, `NaN`), shown as it was given.
    pub fn not_whole(&self, shown: impl std::fmt::Display) -> Error {
        let Count { name, min, max } = self;
        Error::Config(format!("{name} `{shown}` must be a whole number between {min} and {max}"))
    }

    /// `value`, if it is in range.
    pub fn check(&self, value: u64) -> Result<u64> {
        if (self.min..=self.max).contains(&value) { Ok(value) } else { Err(self.refuse(value)) }
    }

    /// An integer as given (a negative one too), if it is in range.
    pub fn check_int(&self, value: i128) -> Result<u64> {
        u64::try_from(value).ok().filter(|v| (self.min..=self.max).contains(v)).ok_or_else(|| self.refuse(value))
    }

    /// A number as given (`5e6`), if it is a whole number in range; `shown` is how it
    /// was written, for the message.
    pub fn check_float(&self, value: f64, shown: impl std::fmt::Display) -> Result<u64> {
        if !value.is_finite() && !value.is_nan() {
            return Err(self.refuse(shown));
        }
        if value.fract() != 0.0 || value.is_nan() {
            return Err(self.not_whole(shown));
        }
        // `max as f64` may round up (2^64 - 1 does): the comparison after the cast
        // catches that.
        if value >= self.min as f64 && value <= self.max as f64 {
            let v = value as u64;
            if v <= self.max {
                return Ok(v);
            }
        }
        Err(self.refuse(shown))
    }
}

/// The reward of each kind of step (SPEC §4 defaults: `+1, -1, -1, 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rewards {
    /// Reaching the human with the ball.
    pub success: f32,
    /// Sharing a cell with the obstacle.
    pub collision: f32,
    /// Reaching the human without the ball.
    pub empty_handed: f32,
    /// Any other step.
    pub step: f32,
}

impl Default for Rewards {
    fn default() -> Self {
        Rewards::SPEC
    }
}

impl Rewards {
    /// SPEC §4's rewards.
    pub const SPEC: Rewards = Rewards { success: 1.0, collision: -1.0, empty_handed: -1.0, step: 0.0 };

    /// The reward of a terminal outcome.
    #[inline]
    pub fn of(&self, outcome: Outcome) -> f32 {
        match outcome {
            Outcome::Success => self.success,
            Outcome::Collision => self.collision,
            Outcome::EmptyHanded => self.empty_handed,
        }
    }
}

/// How epsilon falls from `start` to `end` over the first `episodes` episodes of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Decay {
    /// A straight line, then `end`.
    Linear,
    /// Geometric interpolation (`start * (end/start)^(e/episodes)`), then `end`.
    Exponential,
}

/// How the learner explores (SPEC §5): named and recorded with every run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Exploration {
    /// The paper's method: always the action with the highest Q value, ties broken
    /// uniformly at random.
    Paper,
    /// Epsilon-greedy: a uniformly random action with probability epsilon, else the
    /// paper's greedy choice; epsilon follows a schedule over episodes.
    Epsilon {
        /// Epsilon at episode 0.
        start: f64,
        /// Epsilon from episode `episodes` on.
        end: f64,
        /// The shape of the fall.
        decay: Decay,
        /// Episodes over which epsilon falls (counted from the run's first episode,
        /// so a resumed run continues the schedule).
        episodes: u64,
        /// If set, a random action whose Q value is at or below it is not explored:
        /// the greedy choice is taken instead. With the default `-0.25`, an action
        /// that led to a collision or an empty-handed meeting is not tried at random
        /// again until its value recovers, so exploring episodes last longer and
        /// teach more (see `docs/tuning.md`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        floor: Option<f32>,
    },
}

impl Exploration {
    /// The name used on the command line and in files: `paper` or `epsilon`.
    pub const fn name(&self) -> &'static str {
        match self {
            Exploration::Paper => "paper",
            Exploration::Epsilon { .. } => "epsilon",
        }
    }

    /// The value at or below which a random action is not explored (minus infinity
    /// when every random action is).
    pub fn floor(&self) -> f32 {
        match *self {
            Exploration::Epsilon { floor: Some(f), .. } => f,
            _ => f32::NEG_INFINITY,
        }
    }

    /// Epsilon for the run's episode number `episode` (0 for `paper`).
    pub fn epsilon(&self, episode: u64) -> f64 {
        match *self {
            Exploration::Paper => 0.0,
            Exploration::Epsilon { start, end, decay, episodes, .. } => {
                if episode >= episodes {
                    return end;
                }
                let t = episode as f64 / episodes as f64;
                match decay {
                    Decay::Linear => start + (end - start) * t,
                    Decay::Exponential => start * (end / start).powf(t),
                }
            }
        }
    }
}

/// Everything a run's learning depends on, apart from the house and the seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// The learner (Q-learning in files written before it was recorded).
    #[serde(default)]
    pub learner: LearnerKind,
    /// Learning rate `alpha`, in `(0, 1]`.
    pub alpha: f32,
    /// Discount `gamma`, in `[0, 1]`.
    pub gamma: f32,
    /// The action choice while learning.
    pub exploration: Exploration,
    /// Where episodes start.
    pub start: StartDistribution,
    /// Rewards.
    pub rewards: Rewards,
    /// Steps before an episode is truncated.
    pub max_steps: u32,
    /// Episodes per block of statistics (SPEC §6: 10,000).
    pub block: u32,
    /// The model learner plans on demand: each (human, ball) slice when a decision
    /// first needs it ([`crate::SlicePolicy`]), never the whole table; its policy file
    /// holds the law and the slices planned. Left out of files when false, so that a
    /// whole-table run's configuration is written as before.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub on_demand: bool,
    /// The bytes each run's slice cache may take when it plans on demand (`None`: half
    /// of this machine's memory). Results do not depend on it, so files do not record
    /// it.
    #[serde(skip)]
    pub cache_memory: Option<u64>,
}

impl Default for TrainConfig {
    /// The configuration of [`Settings::DEFAULT`] for [`TrainSpec::DEFAULT`]'s 5e6
    /// episodes: epsilon-greedy falling linearly from 1 to 0 over the first 4e6
    /// episodes, not exploring actions valued at or below -0.25, alpha 0.6, gamma 0.99
    /// (the settings measured to learn best, see `docs/tuning.md`).
    fn default() -> Self {
        Settings::DEFAULT.config(TrainSpec::DEFAULT.episodes)
    }
}

impl TrainConfig {
    /// The largest size a Q value of this training can have: the largest ending reward
    /// in size, and the step reward's over the longest discounted sum of steps
    /// (`1 / (1 - gamma)`, or `max_steps` undiscounted), with a margin of 1e-5 of it for
    /// the rounding of `f32` sums. A value beyond it in a policy file is damage.
    pub fn value_bound(&self) -> f64 {
        let r = &self.rewards;
        let ends = [r.success, r.collision, r.empty_handed].into_iter().map(|v| f64::from(v).abs()).fold(0.0, f64::max);
        let gamma = f64::from(self.gamma);
        let horizon = if gamma < 1.0 { 1.0 / (1.0 - gamma) } else { f64::from(self.max_steps) };
        let bound = ends + f64::from(r.step).abs() * horizon;
        bound * (1.0 + 1e-5)
    }

    /// Checks every value, naming the first one out of range.
    pub fn check(&self, house: &House) -> Result<()> {
        let bad = |what: String| Err(Error::Config(what));
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return bad(format!("alpha `{}` must be in (0, 1]", self.alpha));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad(format!("gamma `{}` must be in [0, 1]", self.gamma));
        }
        self.learner.learner().check(self)?;
        if self.learner == LearnerKind::Model && house.body().pace() > 1 {
            return bad(format!(
                "learner `model` counts one move of the obstacles' walk a step, and this house's obstacles make {} (SPEC §11 `pace`), which its counts do not model: train with `--learner q`, or plan on the house's own law with `househelper solve` or `plan`",
                house.body().pace()
            ));
        }
        // SPEC §10: every learner's table, whole or by slices, is over the index of the
        // house's policy (`House::policy_house`: the headings, never a destination).
        let r = &self.rewards;
        for (name, v) in
            [("success", r.success), ("collision", r.collision), ("empty-handed", r.empty_handed), ("step", r.step)]
        {
            if !v.is_finite() || v.abs() > limits::MAX_REWARD {
                return bad(format!(
                    "{name} reward `{v}` must be a finite number of at most {:e} in size",
                    limits::MAX_REWARD
                ));
            }
        }
        limits::STEPS.check(u64::from(self.max_steps))?;
        limits::BLOCK.check(u64::from(self.block))?;
        if let Exploration::Epsilon { start, end, decay, episodes, floor } = self.exploration {
            if let Some(f) = floor
                && !(f.is_finite() && f.abs() <= limits::MAX_REWARD)
            {
                return bad(format!(
                    "explore floor `{f}` must be a finite number of at most {:e} in size",
                    limits::MAX_REWARD
                ));
            }
            for (name, v) in [("start", start), ("end", end)] {
                if !(0.0..=1.0).contains(&v) {
                    return bad(format!("epsilon {name} `{v}` must be in [0, 1]"));
                }
            }
            limits::EPSILON_EPISODES.check(episodes)?;
            if decay == Decay::Exponential && (start <= 0.0 || end <= 0.0) {
                return bad(format!(
                    "exponential decay needs epsilon start and end above 0, not `{start}` and `{end}`"
                ));
            }
        }
        if self.start == StartDistribution::Layout && house.start().is_none() {
            return bad("start `layout` needs a layout with a [start] table".to_owned());
        }
        Ok(())
    }
}

/// Refuses a count outside `1..=max`, naming it, with the message of a [`Count`] of
/// that name and range (the rules of [`limits`] are such counts).
pub fn check_count(name: &'static str, value: u64, max: u64) -> Result<()> {
    Count::new(name, 1, max).check(value).map(drop)
}

/// A setting chosen by name from a fixed table (the learners, the ways of exploring, the
/// decays, the start distributions): the one list of names, each with a line saying
/// what it is, that the command line's choices and Python's accepted strings come from.
pub trait Named: Copy + Sized + 'static {
    /// Every choice, in the order they are listed.
    const ALL: &'static [Self];

    /// The setting's name in messages, in the task's words (`learner`, `epsilon decay`).
    const SETTING: &'static str;

    /// Its name on the command line, in Python and in files.
    fn name(self) -> &'static str;

    /// What it is, in one line (the command line's help of the choice).
    fn about(self) -> &'static str;

    /// The choice of this name.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.name() == name)
    }

    /// The names, comma-separated: `q, model`.
    fn choices() -> String {
        Self::ALL.iter().map(|c| c.name()).collect::<Vec<_>>().join(", ")
    }

    /// The choice of this name, or the one message of a name not in the table (the
    /// command line's, Python's and the Ray layer's).
    fn parse(name: &str) -> Result<Self> {
        Self::from_name(name)
            .ok_or_else(|| Error::Config(format!("{} `{name}` must be one of {}", Self::SETTING, Self::choices())))
    }
}

/// The way a learner explores, by name (the settings of `epsilon` are in [`Settings`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExplorationKind {
    /// [`Exploration::Paper`].
    Paper,
    /// [`Exploration::Epsilon`].
    Epsilon,
}

impl ExplorationKind {
    /// The name used on the command line, in Python and in files.
    pub const fn name(self) -> &'static str {
        match self {
            ExplorationKind::Paper => "paper",
            ExplorationKind::Epsilon => "epsilon",
        }
    }
}

impl Decay {
    /// The name used on the command line and in Python: `linear` or `exponential`.
    pub const fn name(self) -> &'static str {
        match self {
            Decay::Linear => "linear",
            Decay::Exponential => "exponential",
        }
    }
}

/// Implements [`Named`] for an enum with a `name` of its own, from its variants, each
/// with its line of help (the `match` makes the list whole).
macro_rules! named {
    ($t:ident $setting:literal { $($choice:ident: $about:literal,)+ }) => {
        impl Named for $t {
            const ALL: &'static [$t] = &[$($t::$choice),+];
            const SETTING: &'static str = $setting;

            fn name(self) -> &'static str {
                $t::name(self)
            }

            fn about(self) -> &'static str {
                match self {
                    $($t::$choice => $about),+
                }
            }
        }
    };
}

named!(ExplorationKind "exploration" {
    Paper: "The paper's method: greedy, ties broken uniformly at random",
    Epsilon: "Epsilon-greedy with a decaying epsilon (see --epsilon-*)",
});

named!(Decay "epsilon decay" {
    Linear: "A straight line from start to end",
    Exponential: "Geometric, from start to end (both above 0)",
});

named!(Baseline "baseline" {
    Random: "Each action uniformly at random",
    Astar: "A shortest path to the ball and then the human, planned once, ignoring the obstacles",
    AstarReplan: "A shortest path replanned every step around the obstacles (their bodies) and where they can move next",
    Optimal: "The solver's optimal policy for the episode's horizon",
    Planner: "The online planner: a search over the house's law from each situation, at each decision",
});

named!(StartDistribution "start" {
    Uniform: "Uniformly over all valid starts",
    Layout: "The layout's start (Table 1 for the default house)",
});

/// The learning settings of a new training as a person gives them: one field per
/// command-line flag (`--epsilon-start` is `epsilon_start`) and Python keyword, with
/// the project's defaults in [`Settings::DEFAULT`]. [`Settings::config`] makes the
/// [`TrainConfig`] of a training of so many episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The learner.
    pub learner: LearnerKind,
    /// How the learner explores.
    pub exploration: ExplorationKind,
    /// Epsilon at the first episode (epsilon-greedy).
    pub epsilon_start: f64,
    /// Epsilon once the decay is over.
    pub epsilon_end: f64,
    /// The shape of epsilon's fall.
    pub epsilon_decay: Decay,
    /// Episodes over which epsilon falls; `None`: 80% of the training's episodes
    /// ([`Exploration::default_decay_episodes`]).
    pub epsilon_episodes: Option<u64>,
    /// A random action valued at or below this is not explored; `None`: every one is.
    pub explore_floor: Option<f32>,
    /// Learning rate alpha, in `(0, 1]`.
    pub alpha: f32,
    /// Discount gamma, in `[0, 1]`.
    pub gamma: f32,
    /// Where episodes start.
    pub start: StartDistribution,
    /// Steps before an episode is truncated.
    pub max_steps: u32,
    /// Episodes per block of statistics.
    pub block: u32,
    /// The rewards.
    pub rewards: Rewards,
    /// The model learner plans on demand ([`TrainConfig::on_demand`]); a house whose
    /// whole table does not fit is planned so whatever this says.
    pub on_demand: bool,
}

impl Settings {
    /// The settings' names: Python's keywords and the command line's flags
    /// (`--reward-step` is `reward_step`).
    pub const NAMES: [&'static str; 17] = [
        "learner",
        "alpha",
        "gamma",
        "exploration",
        "epsilon_start",
        "epsilon_end",
        "epsilon_decay",
        "epsilon_episodes",
        "explore_floor",
        "start",
        "max_steps",
        "block",
        "reward_success",
        "reward_collision",
        "reward_empty_handed",
        "reward_step",
        "on_demand",
    ];

    /// The project's defaults, measured to learn best on the default house
    /// (`docs/tuning.md`).
    pub const DEFAULT: Settings = Settings {
        learner: LearnerKind::Q,
        exploration: ExplorationKind::Epsilon,
        epsilon_start: 1.0,
        epsilon_end: 0.0,
        epsilon_decay: Decay::Linear,
        epsilon_episodes: None,
        explore_floor: Some(-0.25),
        alpha: 0.6,
        gamma: 0.99,
        start: StartDistribution::Uniform,
        max_steps: 100,
        block: 10_000,
        rewards: Rewards::SPEC,
        on_demand: false,
    };

    /// The configuration of a training of `episodes` episodes with these settings.
    pub fn config(&self, episodes: u64) -> TrainConfig {
        let exploration = match self.exploration {
            ExplorationKind::Paper => Exploration::Paper,
            ExplorationKind::Epsilon => Exploration::Epsilon {
                start: self.epsilon_start,
                end: self.epsilon_end,
                decay: self.epsilon_decay,
                episodes: self.epsilon_episodes.unwrap_or_else(|| Exploration::default_decay_episodes(episodes)),
                floor: self.explore_floor,
            },
        };
        TrainConfig {
            learner: self.learner,
            alpha: self.alpha,
            gamma: self.gamma,
            exploration,
            start: self.start,
            rewards: self.rewards,
            max_steps: self.max_steps,
            block: self.block,
            on_demand: self.on_demand && self.learner == LearnerKind::Model,
            cache_memory: None,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings::DEFAULT
    }
}

/// A new training: its settings, how many runs of how many episodes, seeded how, on
/// how many threads, evaluated on how many episodes. The command line and Python
/// translate their arguments into one; [`TrainSpec::check`] is the one check of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainSpec {
    /// The learning settings.
    pub settings: Settings,
    /// Episodes per run.
    pub episodes: u64,
    /// Independent runs, trained in parallel.
    pub seeds: u32,
    /// The master seed: run `i` is seeded from `(seed, i)`.
    pub seed: u64,
    /// Worker threads; `None`: one per core. Results do not depend on it.
    pub threads: Option<u32>,
    /// Greedy evaluation episodes per run at the end.
    pub eval_episodes: u64,
    /// The memory the runs' tables may take, in bytes; `None`: half of this machine's
    /// ([`crate::default_max_memory`]).
    pub max_memory: Option<u64>,
}

impl TrainSpec {
    /// The defaults: one run of 5e6 episodes, master seed 1, one thread per core,
    /// 100,000 evaluation episodes.
    pub const DEFAULT: TrainSpec = TrainSpec {
        settings: Settings::DEFAULT,
        episodes: 5_000_000,
        seeds: 1,
        seed: 1,
        threads: None,
        eval_episodes: 100_000,
        max_memory: None,
    };

    /// Checks every value against [`limits`], the configuration against the house and
    /// the runs' tables against the memory limit, naming the first problem; returns
    /// the configuration the runs learn with. Runs that learn the parts of `humans`
    /// only (all with `None`) are held to the memory limit for those parts.
    pub fn check(&self, house: &House, humans: Option<&crate::Humans>) -> Result<TrainConfig> {
        limits::EPISODES.check(self.episodes)?;
        limits::SEEDS.check(u64::from(self.seeds))?;
        check_threads(self.threads)?;
        limits::EVAL_EPISODES.check(self.eval_episodes)?;
        if self.settings.on_demand && self.settings.learner != LearnerKind::Model {
            return Err(Error::Config(
                "a policy planned on demand (--on-demand, on_demand=True) is the model learner's: Q-learning learns a \
                 whole table; add --learner model (learner=\"model\"), or drop --on-demand"
                    .to_owned(),
            ));
        }
        let mut config = self.settings.config(self.episodes);
        config.check(house)?;
        let limit = self.max_memory.unwrap_or_else(crate::default_max_memory);
        let whole = crate::check_training_memory(house, self.seeds, config.learner, humans, limit);
        // The model learner plans a house whose whole table does not fit on demand.
        if config.learner == LearnerKind::Model && whole.is_err() && humans.is_none() {
            config.on_demand = true;
        }
        if !config.on_demand {
            whole?;
            return Ok(config);
        }
        if humans.is_some_and(|h| !h.is_all()) {
            return Err(Error::Config(
                "a policy planned on demand is planned by (human, ball) slices, not by parts of humans: do not \
                 give humans"
                    .to_owned(),
            ));
        }
        // Each run's cache, the rest of the process's memory set aside.
        let seeds = u64::from(self.seeds.max(1));
        let slice = crate::SlicePolicy::slice_bytes(house);
        let per_run = crate::check_cache_room(limit / seeds, slice).map_err(|e| match e {
            Error::CacheRoom { least, .. } if seeds > 1 => Error::Config(format!(
                "{seeds} runs planned on demand share the memory limit of {}, {} each, which leaves no room for a \
                 slice cache of one slice ({}) beside what the process keeps: give a limit of at least {} or train \
                 fewer seeds",
                crate::bytes_text(limit),
                crate::bytes_text(limit / seeds),
                crate::bytes_text(slice),
                crate::bytes_text(least.saturating_mul(seeds))
            )),
            e => e,
        })?;
        config.cache_memory = Some(per_run);
        Ok(config)
    }
}

impl Default for TrainSpec {
    fn default() -> Self {
        TrainSpec::DEFAULT
    }
}

/// Refuses a thread count outside `1..=`[`limits::MAX_THREADS`].
pub fn check_threads(threads: Option<u32>) -> Result<()> {
    threads.map_or(Ok(()), |t| limits::THREADS.check(u64::from(t)).map(drop))
}

/// The worker threads of a training: `threads`, or one per core.
pub fn thread_count(threads: Option<u32>) -> usize {
    threads.map_or_else(|| std::thread::available_parallelism().map_or(1, usize::from), |t| t as usize)
}

impl Exploration {
    /// The episodes over which epsilon falls unless set: the first 80% of a run of
    /// `episodes` episodes (the measured default, see `docs/tuning.md`).
    pub fn default_decay_episodes(episodes: u64) -> u64 {
        (episodes * 4 / 5).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_schedules() {
        let lin = Exploration::Epsilon { start: 1.0, end: 0.1, decay: Decay::Linear, episodes: 100, floor: None };
        assert_eq!(lin.epsilon(0), 1.0);
        assert!((lin.epsilon(50) - 0.55).abs() < 1e-12);
        assert_eq!(lin.epsilon(100), 0.1);
        assert_eq!(lin.epsilon(10_000), 0.1);
        let exp = Exploration::Epsilon { start: 1.0, end: 0.01, decay: Decay::Exponential, episodes: 100, floor: None };
        assert!((exp.epsilon(50) - 0.1).abs() < 1e-12);
        assert_eq!(Exploration::Paper.epsilon(7), 0.0);
    }

    #[test]
    fn epsilon_falls_over_80_percent_by_default() {
        assert_eq!(Exploration::default_decay_episodes(5_000_000), 4_000_000);
        assert_eq!(Exploration::default_decay_episodes(1), 1);
        let Exploration::Epsilon { episodes, floor, .. } = TrainConfig::default().exploration else {
            panic!("the default explores epsilon-greedily")
        };
        assert_eq!((episodes, floor), (4_000_000, Some(-0.25)));
    }

    #[test]
    fn bad_configs_are_named() {
        let house = House::from_toml("width = 4\nheight = 2\n").unwrap();
        let check = |c: TrainConfig| c.check(&house).unwrap_err().to_string();
        let base = TrainConfig::default();
        assert!(check(TrainConfig { alpha: 0.0, ..base }).contains("alpha `0`"));
        assert!(check(TrainConfig { alpha: f32::NAN, ..base }).contains("alpha `NaN`"));
        assert!(check(TrainConfig { gamma: 1.5, ..base }).contains("gamma `1.5`"));
        assert!(check(TrainConfig { block: 0, ..base }).contains("block"));
        assert!(check(TrainConfig { max_steps: limits::MAX_STEPS + 1, ..base }).contains("max steps `100001`"));
        assert!(check(TrainConfig { start: StartDistribution::Layout, ..base }).contains("[start]"));
        let rewards = Rewards { step: f32::INFINITY, ..Rewards::default() };
        assert!(check(TrainConfig { rewards, ..base }).contains("step reward"));
        let e = Exploration::Epsilon { start: 1.2, end: 0.0, decay: Decay::Linear, episodes: 5, floor: None };
        assert!(check(TrainConfig { exploration: e, ..base }).contains("epsilon start `1.2`"));
        let e = Exploration::Epsilon { start: 1.0, end: 0.0, decay: Decay::Linear, episodes: 5, floor: Some(f32::NAN) };
        assert!(check(TrainConfig { exploration: e, ..base }).contains("explore floor `NaN`"));
    }

    #[test]
    fn a_count_is_refused_with_its_rules_one_message() {
        let rule = limits::SEEDS;
        assert_eq!(rule.check(4).unwrap(), 4);
        assert_eq!(rule.check_int(1024).unwrap(), 1024);
        assert_eq!(rule.check_float(5.0, "5e0").unwrap(), 5);
        let says = |r: Result<u64>| r.unwrap_err().to_string();
        let range = "must be between 1 and 1024";
        assert!(says(rule.check(0)).ends_with(&format!("seeds `0` {range}")));
        assert!(says(rule.check_int(-5)).ends_with(&format!("seeds `-5` {range}")));
        assert!(says(rule.check_float(1e30, "1e30")).ends_with(&format!("seeds `1e30` {range}")));
        assert!(says(rule.check_float(f64::INFINITY, "inf")).ends_with(&format!("seeds `inf` {range}")));
        assert!(says(rule.check_float(2.5, 2.5)).ends_with("seeds `2.5` must be a whole number between 1 and 1024"));
        assert!(
            says(rule.check_float(f64::NAN, "NaN")).ends_with("seeds `NaN` must be a whole number between 1 and 1024")
        );
        // The rules and `check_count` of the same name and range say the same.
        assert_eq!(says(check_count("seeds", 0, 1024).map(|()| 0)), says(rule.check(0)));
        assert!(says(limits::parts(33).check(1)).ends_with("parts `1` must be between 2 and 33"));
        assert_eq!(limits::SEED.check(0).unwrap(), 0);
    }

    #[test]
    fn a_name_not_in_its_table_is_refused_naming_the_choices() {
        assert_eq!(Decay::parse("exponential").unwrap(), Decay::Exponential);
        let says = |e: Error| e.to_string();
        assert!(says(LearnerKind::parse("deep").unwrap_err()).ends_with("learner `deep` must be one of q, model"));
        assert!(
            says(StartDistribution::parse("corner").unwrap_err())
                .ends_with("start `corner` must be one of uniform, layout")
        );
        assert!(
            says(Decay::parse("fast").unwrap_err())
                .ends_with("epsilon decay `fast` must be one of linear, exponential")
        );
    }

    #[test]
    fn a_spec_is_checked_against_the_limits() {
        let house = House::default();
        assert_eq!(TrainSpec::DEFAULT.check(&house, None).unwrap(), TrainConfig::default());
        let check = |s: TrainSpec| s.check(&house, None).unwrap_err().to_string();
        let base = TrainSpec::DEFAULT;
        assert!(check(TrainSpec { episodes: 0, ..base }).contains("episodes `0` must be between 1 and"));
        assert!(check(TrainSpec { episodes: limits::MAX_EPISODES + 1, ..base }).contains("episodes `1000000000001`"));
        assert!(check(TrainSpec { seeds: limits::MAX_SEEDS + 1, ..base }).contains("seeds `1025`"));
        assert!(check(TrainSpec { threads: Some(0), ..base }).contains("threads `0`"));
        assert!(check(TrainSpec { eval_episodes: 0, ..base }).contains("evaluation episodes `0`"));
        let settings = Settings { epsilon_episodes: Some(0), ..Settings::DEFAULT };
        assert!(check(TrainSpec { settings, ..base }).contains("epsilon decay episodes `0`"));
        // Within the limits but too much memory: the table check speaks.
        let small = TrainSpec { max_memory: Some(100 << 20), ..base };
        assert!(check(TrainSpec { seeds: 4, ..small }).contains("use fewer seeds"));
    }

    #[test]
    fn the_walks_with_headings_are_planned_on_demand_when_asked_and_when_they_do_not_fit() {
        let walk = |keys: &str| House::from_toml(&format!("width = 8\nheight = 6\n[obstacles]\n{keys}\n")).unwrap();
        let heading = walk("walk = \"heading\"\nkeep = 0.6");
        let goal = walk("walk = \"goal\"\ndestinations = [[0, 0], [3, 2]]\nrationality = 1.0");
        let model = Settings { learner: LearnerKind::Model, ..Settings::DEFAULT };
        let asked = TrainSpec { settings: Settings { on_demand: true, ..model }, ..TrainSpec::DEFAULT };
        // A table above the memory limit (27 M states or more, hundreds of MiB, against 32 MiB):
        // the model learner plans on demand untold.
        let tight = TrainSpec { settings: model, max_memory: Some(32 << 20), ..TrainSpec::DEFAULT };
        for house in [&heading, &goal] {
            assert!(asked.check(house, None).unwrap().on_demand, "{}", house.walk());
            assert!(tight.check(house, None).unwrap().on_demand, "{}", house.walk());
        }
        // Runs that share a limit too small for a slice cache each: the least limit
        // that holds them, said for all of them.
        let three = TrainSpec { seeds: 3, max_memory: Some(10 << 20), ..asked };
        let err = three.check(&heading, None).unwrap_err().to_string();
        assert!(err.contains("3 runs planned on demand share the memory limit of 10.00 MiB"), "{err}");
        let least = err.split("give a limit of at least ").nth(1).unwrap().split(" bytes)").next().unwrap();
        let least: u64 = least.rsplit('(').next().unwrap().replace(',', "").parse().unwrap();
        let enough = TrainSpec { max_memory: Some(least), ..three };
        assert!(enough.check(&heading, None).unwrap().on_demand, "{least} bytes hold them");
        assert!(TrainSpec { max_memory: Some(least - 3), ..three }.check(&heading, None).is_err(), "{least}");
    }
}
