//! Tabular Q-learning (SPEC §5): the configuration, one run's learning loop with its
//! per-block statistics (SPEC §6), and many seeded runs in parallel.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use prefetch_index::prefetch_index;

use crate::episode::End;
use crate::geometry::Action;
use crate::house::{House, Parts, State};
use crate::qtable::{QTable, best_random_tie, max4};
use crate::start::StartDistribution;
use crate::step::{Outcome, Step};
use crate::{Error, Result};

/// The generator every run owns; seeded from (master seed, run index).
pub type RunRng = Pcg64Mcg;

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
        Self { success: 1.0, collision: -1.0, empty_handed: -1.0, step: 0.0 }
    }
}

impl Rewards {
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

    /// Epsilon for the run's episode number `episode` (0 for `paper`).
    pub fn epsilon(&self, episode: u64) -> f64 {
        match *self {
            Exploration::Paper => 0.0,
            Exploration::Epsilon { start, end, decay, episodes } => {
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
}

impl Default for TrainConfig {
    /// The project's defaults for 5e6 episodes of the default house, the ones measured
    /// to learn best (see the README's "Choosing the defaults"): epsilon-greedy falling
    /// linearly from 1 to 0 over the first 4e6 episodes, alpha 0.3, gamma 0.99.
    fn default() -> Self {
        Self {
            alpha: 0.3,
            gamma: 0.99,
            exploration: Exploration::Epsilon { start: 1.0, end: 0.0, decay: Decay::Linear, episodes: 4_000_000 },
            start: StartDistribution::Uniform,
            rewards: Rewards::default(),
            max_steps: 100,
            block: 10_000,
        }
    }
}

impl TrainConfig {
    /// Checks every value, naming the first one out of range.
    pub fn check(&self, house: &House) -> Result<()> {
        let bad = |what: String| Err(Error::Config(what));
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return bad(format!("alpha `{}` must be in (0, 1]", self.alpha));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return bad(format!("gamma `{}` must be in [0, 1]", self.gamma));
        }
        let r = &self.rewards;
        for (name, v) in
            [("success", r.success), ("collision", r.collision), ("empty-handed", r.empty_handed), ("step", r.step)]
        {
            if !v.is_finite() || v.abs() > 1e6 {
                return bad(format!("{name} reward `{v}` must be a finite number of at most 1e6 in size"));
            }
        }
        if self.max_steps == 0 {
            return bad("max steps must be at least 1".to_owned());
        }
        if self.block == 0 {
            return bad("block must be at least 1 episode".to_owned());
        }
        if let Exploration::Epsilon { start, end, decay, episodes } = self.exploration {
            for (name, v) in [("start", start), ("end", end)] {
                if !(0.0..=1.0).contains(&v) {
                    return bad(format!("epsilon {name} `{v}` must be in [0, 1]"));
                }
            }
            if episodes == 0 {
                return bad("epsilon decay episodes must be at least 1".to_owned());
            }
            if decay == Decay::Exponential && (start <= 0.0 || end <= 0.0) {
                return bad(format!(
                    "exponential decay needs epsilon start and end above 0, not `{start}` and `{end}`"
                ));
            }
        }
        if self.start == StartDistribution::Layout && house.start().is_none() {
            return bad("`--start layout` needs a layout with a [start] table".to_owned());
        }
        Ok(())
    }
}

/// The statistics of one block of episodes (SPEC §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Block {
    /// Episodes in the block (the configured block size, or fewer for the last one).
    pub episodes: u32,
    /// Episodes ended in success.
    pub success: u32,
    /// Episodes ended in a collision.
    pub collision: u32,
    /// Episodes ended empty-handed.
    pub empty_handed: u32,
    /// Episodes truncated at `max_steps`.
    pub timeout: u32,
    /// Steps of all its episodes.
    pub steps: u64,
}

impl Block {
    /// Counts one episode.
    #[inline]
    pub fn record(&mut self, end: End, steps: u32) {
        self.episodes += 1;
        self.steps += u64::from(steps);
        match end {
            End::Outcome(Outcome::Success) => self.success += 1,
            End::Outcome(Outcome::Collision) => self.collision += 1,
            End::Outcome(Outcome::EmptyHanded) => self.empty_handed += 1,
            End::Timeout => self.timeout += 1,
        }
    }

    /// Mean episode length.
    pub fn mean_length(&self) -> f64 {
        if self.episodes == 0 { 0.0 } else { self.steps as f64 / f64::from(self.episodes) }
    }

    /// Fraction of episodes that succeeded.
    pub fn success_rate(&self) -> f64 {
        rate(self.success, self.episodes)
    }

    /// Fraction of episodes that collided.
    pub fn collision_rate(&self) -> f64 {
        rate(self.collision, self.episodes)
    }
}

fn rate(n: u32, of: u32) -> f64 {
    if of == 0 { 0.0 } else { f64::from(n) / f64::from(of) }
}

/// One learning run: its seed, Q table, curves and generator.
#[derive(Debug, Clone)]
pub struct Run {
    /// Its index among the runs of one training (0-based).
    pub index: u32,
    /// The seed of its generator, derived from the master seed and the index.
    pub seed: u64,
    /// What it learned.
    pub q: QTable,
    /// One entry per block of episodes, in order.
    pub blocks: Vec<Block>,
    /// Episodes played.
    pub episodes: u64,
    /// Steps taken.
    pub steps: u64,
    /// Seconds spent learning.
    pub seconds: f64,
    /// Whether learning was stopped before the requested episodes.
    pub interrupted: bool,
    /// The generator as it is after the last episode (saved, so that a run can resume).
    pub rng: RunRng,
    /// Starts drawn for the current batch but not played yet, next first (saved, so
    /// that a resumed run plays exactly the episodes it would have played in one go).
    pub pending: Vec<Parts>,
    /// The episodes being played when the last call returned, next to step first
    /// (saved with the run: see [`InFlight`]).
    pub in_flight: Vec<InFlight>,
}

/// Episodes played at once by one run, a step of each in turn (see [`Run::train`]).
pub const LANES: usize = 8;

/// An episode in progress, as a run keeps (and saves) it between calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InFlight {
    /// Its number among the run's episodes, in the order they began (what epsilon
    /// follows).
    pub episode: u64,
    /// The dense state it is in.
    pub state: State,
    /// Steps it has taken.
    pub steps: u32,
    /// Its last non-terminal transition `(state, action id, next state)`, whose Q
    /// update is applied at the episode's next turn, before it chooses again.
    pub update: Option<(State, u8, State)>,
}

/// What a progress callback is told after each chunk of episodes.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// The run.
    pub run: u32,
    /// Episodes of this run played in this call, so far.
    pub episodes: u64,
    /// Steps of this run taken in this call, so far.
    pub steps: u64,
    /// The latest block so far (possibly partial).
    pub block: Block,
}

/// The seed of run `index` under master seed `master` (SplitMix64 of both, so that
/// nearby master seeds and indices give unrelated generators).
pub fn run_seed(master: u64, index: u32) -> u64 {
    splitmix64(splitmix64(master) ^ u64::from(index).wrapping_mul(0xD1B5_4A32_D192_ED03))
}

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

impl Run {
    /// A fresh run: all Q values 0, its generator seeded from `(master, index)`.
    pub fn new(house: &House, master: u64, index: u32) -> Run {
        let seed = run_seed(master, index);
        Run {
            index,
            seed,
            q: QTable::new(house.state_count()),
            blocks: Vec::new(),
            episodes: 0,
            steps: 0,
            seconds: 0.0,
            interrupted: false,
            rng: RunRng::seed_from_u64(seed),
            pending: Vec::new(),
            in_flight: Vec::new(),
        }
    }

    /// Plays until `episodes` more episodes have ended, learning. Stops early (and
    /// marks the run interrupted; otherwise it is marked not interrupted) when `stop`
    /// becomes true, checked at the end of each block and at least every
    /// [`STOP_CHECK`] episodes. `progress` is
    /// called at least once a block and at the end.
    ///
    /// The run plays [`LANES`] episodes at once, one step of each in turn, so that
    /// the memory reads of one episode's next Q row (the table is larger than the
    /// cache) overlap with the work of the others; each step prefetches the row its
    /// episode reads next. Every episode is still SPEC §5 Q-learning on the one table:
    /// an episode's update of `(s, a)` lands at its next turn, before it chooses in
    /// `s'`, and different episodes' updates follow a fixed order. Episodes begin in
    /// draw order; they end in any order, and `episodes`, `steps` and the blocks count
    /// ended episodes. When a call returns, the episodes still going stay in
    /// [`Run::in_flight`] (their updates so far are in the Q table).
    ///
    /// Everything the next step depends on stays in the run (Q table, partial block,
    /// generator, pending starts, episodes in flight and whose turn is next), so
    /// `train(a)` then `train(b)` is the same bits as `train(a + b)`, also when the
    /// first call was stopped.
    pub fn train(
        &mut self,
        house: &House,
        config: &TrainConfig,
        episodes: u64,
        stop: &AtomicBool,
        progress: &(dyn Fn(&Progress) + Sync),
    ) {
        let clock = Instant::now();
        self.interrupted = false;
        let (done_before, steps_before) = (self.episodes, self.steps);
        let block_size = u64::from(config.block);
        let target = self.episodes + episodes;
        // Continue a partial last block (after a resume) before opening new ones.
        let block = match self.blocks.last() {
            Some(b) if u64::from(b.episodes) < block_size => self.blocks.pop().unwrap_or_default(),
            _ => Block::default(),
        };
        let mut play = Play {
            house,
            config,
            q: &mut self.q,
            rng: self.rng.clone(),
            // Kept next-last, so that popping takes them in order.
            pending: std::mem::take(&mut self.pending).into_iter().rev().collect(),
            launched: self.episodes + self.in_flight.len() as u64,
            block,
            block_size,
        };
        let mut saved = std::mem::take(&mut self.in_flight).into_iter();
        let mut lanes: [Lane; LANES] = std::array::from_fn(|_| match saved.next() {
            Some(f) => play.resume(f),
            None => play.launch(),
        });
        let mut turn = 0;
        let mut next_check = self.episodes;
        while self.episodes < target {
            if self.episodes >= next_check {
                next_check = self.episodes + STOP_CHECK;
                if stop.load(Ordering::Relaxed) {
                    self.interrupted = true;
                    break;
                }
            }
            let ended = play.step(&mut lanes[turn]);
            turn = (turn + 1) % LANES;
            let Some(length) = ended else { continue };
            self.episodes += 1;
            self.steps += u64::from(length);
            let full = u64::from(play.block.episodes) == block_size;
            if full || self.episodes == target {
                progress(&Progress {
                    run: self.index,
                    episodes: self.episodes - done_before,
                    steps: self.steps - steps_before,
                    block: play.block,
                });
            }
            if full {
                self.blocks.push(std::mem::take(&mut play.block));
                next_check = self.episodes;
            }
        }
        if play.block.episodes > 0 {
            self.blocks.push(play.block);
        }
        // The lane whose turn is next goes first.
        lanes.rotate_left(turn);
        self.in_flight = lanes.iter().map(Lane::in_flight).collect();
        self.rng = play.rng;
        self.pending = play.pending.into_iter().rev().collect();
        self.seconds += clock.elapsed().as_secs_f64();
    }
}

/// One run's training in progress: the table, the generator and the starts.
struct Play<'a> {
    house: &'a House,
    config: &'a TrainConfig,
    q: &'a mut QTable,
    rng: RunRng,
    /// Drawn starts, next last.
    pending: Vec<Parts>,
    /// Episodes begun so far (ended or in flight).
    launched: u64,
    /// The block being counted.
    block: Block,
    block_size: u64,
}

/// An episode in progress as the loop plays it: [`InFlight`] with what it derives.
#[derive(Debug, Clone, Copy)]
struct Lane {
    episode: u64,
    state: State,
    parts: Parts,
    steps: u32,
    /// Explore when the high 32 bits of a draw are below this (`epsilon * 2^32`).
    explore: u64,
    update: Option<(State, u8, State)>,
}

impl Lane {
    fn in_flight(&self) -> InFlight {
        InFlight { episode: self.episode, state: self.state, steps: self.steps, update: self.update }
    }
}

impl Play<'_> {
    /// The lane of a saved episode.
    fn resume(&self, f: InFlight) -> Lane {
        Lane {
            episode: f.episode,
            state: f.state,
            parts: self.house.parts_of(f.state),
            steps: f.steps,
            explore: self.explore(f.episode),
            update: f.update,
        }
    }

    /// Begins the next episode, drawing a new batch of starts when none is left.
    #[inline]
    fn launch(&mut self) -> Lane {
        if self.pending.is_empty() {
            // Batches depend on the position in the block grid only, never on a call's
            // target, so that stopping and resuming anywhere plays the same episodes.
            let size = MAX_BATCH.min(self.block_size - self.launched % self.block_size);
            draw_batch(self.house, self.config.start, size as usize, &mut self.rng, &mut self.pending);
            self.pending.reverse();
        }
        let start = self.pending.pop().expect("a batch has at least one start");
        let state = self.house.index(start);
        prefetch_index(self.q.rows(), state as usize);
        let episode = self.launched;
        self.launched += 1;
        let explore = self.explore(episode);
        Lane { episode, state, parts: start, steps: 0, explore, update: None }
    }

    /// The exploration threshold of episode `episode`: epsilon in units of 2^-32.
    fn explore(&self, episode: u64) -> u64 {
        (self.config.exploration.epsilon(episode) * 4_294_967_296.0) as u64
    }

    /// `Q[s,a] += alpha * (target - Q[s,a])` (SPEC §5), marking `s` visited.
    #[inline]
    fn update(&mut self, state: State, action: usize, target: f32) {
        self.q.visit(state);
        let v = &mut self.q.row_mut(state)[action];
        *v += self.config.alpha * (target - *v);
    }

    /// The update of a non-terminal transition: it bootstraps from `max Q[next, .]`,
    /// also after the last step of a truncated episode.
    #[inline]
    fn bootstrap(&mut self, state: State, action: usize, next: State) {
        let c = self.config;
        self.update(state, action, c.rewards.step + c.gamma * max4(self.q.row(next)));
    }

    /// The update of a terminal transition: the next state counts 0.
    #[inline]
    fn terminal(&mut self, state: State, action: usize, outcome: Outcome) {
        self.update(state, action, self.config.rewards.of(outcome));
    }

    /// One step of the episode in `lane`: its pending update, its action choice, the
    /// step and what it learns. Returns the length of the episode if it ended (the
    /// lane then holds the next episode).
    #[inline]
    fn step(&mut self, lane: &mut Lane) -> Option<u32> {
        if let Some((s, a, next)) = lane.update.take() {
            self.bootstrap(s, a as usize, next);
        }
        let state = lane.state;
        // One draw decides whether to explore (its high 32 bits) and, if so, the
        // action (its low 2 bits): both exactly uniform.
        let draw = if lane.explore > 0 { self.rng.next_u64() } else { u64::MAX };
        let action = if draw >> 32 < lane.explore {
            Action::ALL[(draw & 3) as usize]
        } else {
            best_random_tie(self.q.row(state), &mut self.rng)
        };
        let steps = lane.steps + 1;
        let end = match self.house.step(lane.parts, action, &mut self.rng) {
            Step::End(outcome) => {
                self.terminal(state, action as usize, outcome);
                End::Outcome(outcome)
            }
            Step::Continue(parts) => {
                let next = self.house.index(parts);
                prefetch_index(self.q.rows(), next as usize);
                lane.update = Some((state, action as u8, next));
                lane.state = next;
                lane.parts = parts;
                lane.steps = steps;
                if steps < self.config.max_steps {
                    return None;
                }
                End::Timeout
            }
        };
        self.block.record(end, steps);
        // A truncated episode keeps its last update for the lane's next turn.
        let update = lane.update.take();
        *lane = self.launch();
        lane.update = update;
        Some(steps)
    }
}

/// Most episodes played between two looks at the stop flag (a few milliseconds).
pub const STOP_CHECK: u64 = 10_000;

/// Most episodes drawn and ordered at once (a block is played in batches of at most
/// this many).
const MAX_BATCH: u64 = 100_000;

/// Draws the starts of `n` episodes, all from `start`, and puts them in the order of
/// their Q-table slice (human, then ball), keeping draw order within a slice.
///
/// Why: a step reads one Q row at random within its episode's 17 KB slice, but the
/// next episode is usually in another of the 1,452 slices of the default house, so
/// the whole 25 MB table cycles through a cache that holds a fraction of it, and
/// nearly every step paid a cache miss (perf: 46% of the loop on one load). Played in
/// slice order, the episodes of one slice follow each other and find its rows in
/// cache. Every start is still an independent draw from the start distribution and
/// a block counts the same episodes; only the order within a batch changes, and
/// episodes in different slices touch different Q rows (apart from the held-ball
/// slice of a human), so what a slice learns is what it would learn in draw order.
fn draw_batch<R: Rng + ?Sized>(house: &House, start: StartDistribution, n: usize, rng: &mut R, out: &mut Vec<Parts>) {
    // A counting sort on the slice number `human * (balls + 1) + ball`: stable, O(n).
    let balls = house.held() as usize + 1;
    let slice = |p: &Parts| p.human as usize * balls + p.ball as usize;
    let drawn: Vec<Parts> = (0..n).map(|_| start.sample(house, rng)).collect();
    let mut first = vec![0usize; house.free_cells().len() * balls + 1];
    for p in &drawn {
        first[slice(p) + 1] += 1;
    }
    for i in 1..first.len() {
        first[i] += first[i - 1];
    }
    out.clear();
    out.resize(n, Parts { robot: 0, obstacle: 0, human: 0, ball: 0 });
    for p in drawn {
        let at = &mut first[slice(&p)];
        out[*at] = p;
        *at += 1;
    }
}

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
    let mut runs: Vec<(Run, TrainConfig)> = (0..seeds).map(|i| (Run::new(house, master, i), *config)).collect();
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
    runs.par_iter_mut().with_max_len(1).for_each(|(run, config)| run.train(house, config, episodes, stop, progress));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet(_: &Progress) {}

    #[test]
    fn epsilon_schedules() {
        let lin = Exploration::Epsilon { start: 1.0, end: 0.1, decay: Decay::Linear, episodes: 100 };
        assert_eq!(lin.epsilon(0), 1.0);
        assert!((lin.epsilon(50) - 0.55).abs() < 1e-12);
        assert_eq!(lin.epsilon(100), 0.1);
        assert_eq!(lin.epsilon(10_000), 0.1);
        let exp = Exploration::Epsilon { start: 1.0, end: 0.01, decay: Decay::Exponential, episodes: 100 };
        assert!((exp.epsilon(50) - 0.1).abs() < 1e-12);
        assert_eq!(Exploration::Paper.epsilon(7), 0.0);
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
        assert!(check(TrainConfig { start: StartDistribution::Layout, ..base }).contains("[start]"));
        let rewards = Rewards { step: f32::INFINITY, ..Rewards::default() };
        assert!(check(TrainConfig { rewards, ..base }).contains("step reward"));
        let e = Exploration::Epsilon { start: 1.2, end: 0.0, decay: Decay::Linear, episodes: 5 };
        assert!(check(TrainConfig { exploration: e, ..base }).contains("epsilon start `1.2`"));
    }

    #[test]
    fn the_update_is_spec_q_learning() {
        // One bootstrapped and one terminal update by hand.
        let house = House::default();
        let config = TrainConfig { alpha: 0.5, gamma: 0.9, ..TrainConfig::default() };
        let mut q = QTable::new(house.state_count());
        q.row_mut(7)[2] = 0.4;
        q.row_mut(9)[1] = 0.8;
        let mut play = Play {
            house: &house,
            config: &config,
            q: &mut q,
            rng: RunRng::seed_from_u64(1),
            pending: Vec::new(),
            launched: 0,
            block: Block::default(),
            block_size: 10,
        };
        play.bootstrap(3, Action::Right as usize, 7);
        play.terminal(9, Action::Down as usize, Outcome::Collision);
        assert_eq!(q.row(3)[3], 0.5 * (0.9 * 0.4));
        assert_eq!(q.row(9)[1], 0.8 + 0.5 * (-1.0 - 0.8));
        assert!(q.is_visited(3) && !q.is_visited(7));
        assert_eq!(q.visited(), 2);
    }

    #[test]
    fn blocks_count_every_episode() {
        let house = House::default();
        let config = TrainConfig { block: 300, ..TrainConfig::default() };
        let runs = train(&house, &config, 5, 1, 1000, &AtomicBool::new(false), &quiet).unwrap();
        let run = &runs[0];
        assert_eq!(run.blocks.iter().map(|b| b.episodes).collect::<Vec<_>>(), vec![300, 300, 300, 100]);
        for b in &run.blocks {
            assert_eq!(b.success + b.collision + b.empty_handed + b.timeout, b.episodes);
        }
        assert_eq!(run.blocks.iter().map(|b| b.steps).sum::<u64>(), run.steps);
        assert!(!run.interrupted);
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let house = House::default();
        let config = TrainConfig::default();
        let with = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| train(&house, &config, 11, 3, 3000, &AtomicBool::new(false), &quiet).unwrap())
        };
        let (one, two) = (with(1), with(2));
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.seed, b.seed);
            assert_eq!(a.blocks, b.blocks);
            assert!(a.q.rows().iter().zip(b.q.rows()).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)));
        }
        assert_ne!(one[0].blocks, one[1].blocks, "runs differ from each other");
    }

    #[test]
    fn resuming_equals_one_go() {
        let house = House::default();
        let e = Exploration::Epsilon { start: 0.5, end: 0.0, decay: Decay::Linear, episodes: 2000 };
        let config = TrainConfig { exploration: e, block: 700, ..TrainConfig::default() };
        let stop = AtomicBool::new(false);
        let mut once = Run::new(&house, 1, 0);
        once.train(&house, &config, 3000, &stop, &quiet);
        let mut twice = Run::new(&house, 1, 0);
        twice.train(&house, &config, 1500, &stop, &quiet);
        assert!(!twice.pending.is_empty(), "the cut falls inside a batch");
        assert_eq!(twice.in_flight.len(), LANES, "and episodes are in flight");
        twice.train(&house, &config, 1500, &stop, &quiet);
        let same = |a: &Run, b: &Run| {
            assert_eq!(a.blocks, b.blocks);
            assert_eq!(a.q, b.q);
            assert_eq!(a.rng, b.rng);
            assert_eq!(a.pending, b.pending);
            assert_eq!(a.in_flight, b.in_flight);
            assert_eq!((a.episodes, a.steps), (b.episodes, b.steps));
        };
        same(&once, &twice);

        // Stopped by the flag after its first block, then resumed for the rest.
        let mut stopped = Run::new(&house, 1, 0);
        let flag = AtomicBool::new(false);
        stopped.train(&house, &config, 3000, &flag, &|_| flag.store(true, Ordering::Relaxed));
        assert!(stopped.interrupted);
        assert!(stopped.episodes > 0 && stopped.episodes < 3000, "{}", stopped.episodes);
        stopped.train(&house, &config, 3000 - stopped.episodes, &stop, &quiet);
        assert!(!stopped.interrupted);
        same(&once, &stopped);
    }

    #[test]
    fn every_episode_is_counted_once_and_begins_in_draw_order() {
        let house = House::default();
        let config = TrainConfig { block: 500, ..TrainConfig::default() };
        let mut run = Run::new(&house, 3, 0);
        run.train(&house, &config, 2000, &AtomicBool::new(false), &quiet);
        let launched = run.episodes + run.in_flight.len() as u64;
        let mut numbers: Vec<u64> = run.in_flight.iter().map(|f| f.episode).collect();
        numbers.sort_unstable();
        numbers.dedup();
        // The episodes in flight began last among those begun, none twice.
        assert_eq!(numbers.len(), LANES);
        let oldest = launched.saturating_sub(LANES as u64 * u64::from(config.max_steps));
        assert!(numbers.iter().all(|&e| (oldest..launched).contains(&e)), "{numbers:?}");
        for f in &run.in_flight {
            assert!(f.steps < config.max_steps && house.is_live(house.parts_of(f.state)));
        }
        assert_eq!(run.blocks.iter().map(|b| u64::from(b.episodes)).sum::<u64>(), 2000);
    }

    #[test]
    fn a_stop_request_interrupts() {
        let house = House::default();
        let runs = train(&house, &TrainConfig::default(), 1, 1, 100_000, &AtomicBool::new(true), &quiet).unwrap();
        assert!(runs[0].interrupted);
        assert_eq!(runs[0].episodes, 0);
    }
}
