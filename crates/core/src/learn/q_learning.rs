//! Tabular Q-learning (SPEC §5), the [`QLearning`] learner: one run's learning loop
//! ([`Run::train`]), played per human in parallel.

use std::sync::atomic::{AtomicBool, Ordering};

use rand::Rng;
use rayon::prelude::*;

use crate::Action;
use crate::Block;
use crate::End;
use crate::Exploration;
use crate::Step;
use crate::TrainConfig;
use crate::learn::learner::{Curve, Learner, Lesson};
use crate::learn::qtable::QPart;
use crate::learn::run::{Progress, Run};
use crate::{House, Parts};
use crate::{RunRng, episode_rng, start_of};
use crate::{best_random_tie, max4};

/// Episodes drawn and then played at once (per human, in parallel); the stop flag is
/// looked at between batches, a few tens of milliseconds apart.
pub const BATCH: u64 = 500_000;

/// Starts drawn by one task when a batch's starts are drawn in parallel.
const DRAW_CHUNK: usize = 20_000;

impl Run {
    /// Plays episodes `self.episodes..self.episodes + episodes`, learning. Stops early
    /// (and marks the run interrupted; otherwise it is marked not interrupted) when
    /// `stop` becomes true, looked at before each [`BATCH`] of episodes. `progress` is
    /// called after each batch.
    ///
    /// **What is played.** Episode `e` starts from a draw of the start distribution and
    /// plays with its own generator ([`episode_rng`]); epsilon follows `e`. Its Q
    /// updates are SPEC §5's, applied at once, step by step.
    ///
    /// **In which order.** An episode reads and writes only the Q rows of its human
    /// (the human never moves, and the index puts each human's states in one
    /// contiguous part of the table). So the episodes of each human are played in
    /// episode order, one after the other, and the humans in parallel on the current
    /// rayon pool. The result is the same bits as playing every episode one after the
    /// other in episode order on one thread, whatever the thread count and however the
    /// episodes are cut into calls: `train(a)` then `train(b)` equals `train(a + b)`.
    /// (It is also fast: one human's part of the table, 750 KB for the default house,
    /// stays in the core's cache while its episodes of a batch play.)
    pub fn train(
        &mut self,
        house: &House,
        config: &TrainConfig,
        episodes: u64,
        stop: &AtomicBool,
        progress: &(dyn Fn(&Progress) + Sync),
    ) {
        let call = self.begin();
        let target = self.episodes + episodes;
        let humans = house.grid().free_cells().len();
        // The table is over the index of the house's policy (SPEC §10: on a goal house,
        // its states without the destinations), chosen once: each step indexes through
        // the view, or through the house's own index where the view is the identity.
        let view = house.policy_view();
        let part = view.state_count() / humans;
        let block_size = u64::from(config.block);
        // Reused from batch to batch, so that their memory is not allocated (and
        // faulted in) again each time.
        let mut starts: Vec<Parts> = Vec::new();
        let mut by_human: Vec<Vec<Drawn>> = vec![Vec::new(); humans];
        while self.episodes < target {
            if stop.load(Ordering::Relaxed) {
                self.interrupted = true;
                break;
            }
            let first = self.episodes;
            let n = BATCH.min(target - first);
            for list in &mut by_human {
                list.clear();
            }
            // The starts are drawn in parallel, then put in episode order per human.
            let seed = self.seed;
            starts.clear();
            starts.par_extend(
                (0..n as usize)
                    .into_par_iter()
                    .with_min_len(DRAW_CHUNK)
                    .map(|i| start_of(house, config, seed, first + i as u64)),
            );
            for (i, s) in (0u32..).zip(&starts) {
                if !self.learns(s.human) {
                    continue;
                }
                by_human[s.human as usize].push(Drawn {
                    offset: i,
                    robot: s.robot,
                    obstacle: s.obstacle,
                    ball: s.ball,
                });
            }
            let first_block = first / block_size;
            let blocks = ((first + n - 1) / block_size - first_block + 1) as usize;
            let counted: Vec<Vec<Block>> = self
                .q
                .parts_mut(part)
                .into_par_iter()
                .zip(by_human.par_iter())
                .enumerate()
                .with_max_len(1)
                .map(|(human, (q, list))| {
                    let batch = Batch { seed, first, first_block, block_size, human: human as u32 };
                    if view.is_identity() {
                        batch.play(Play::new(house, config, q, blocks, OwnIndex), list)
                    } else {
                        batch.play(Play::new(house, config, q, blocks, view), list)
                    }
                })
                .collect();
            for (i, b) in (first_block as usize..).zip(sum_blocks(&counted, blocks)) {
                if i == self.blocks.len() {
                    self.blocks.push(Block::default());
                }
                self.blocks[i].add(&b);
                self.steps += b.steps;
            }
            self.episodes += n;
            progress(&self.progress(&call));
        }
        self.end(&call);
    }
}

/// A start drawn for one human's episode of a batch: 16 bytes, a third less memory to
/// write and read again than the episode number and all its parts.
#[derive(Debug, Clone, Copy)]
struct Drawn {
    /// The episode, counted from the batch's first.
    offset: u32,
    robot: u32,
    obstacle: u64,
    ball: u32,
}

/// One human's episodes of a batch: the run's seed, the batch's first episode and
/// block, and the human.
#[derive(Clone, Copy)]
struct Batch {
    seed: u64,
    first: u64,
    first_block: u64,
    block_size: u64,
    human: u32,
}

impl Batch {
    /// Plays the episodes `list` drawn for the human with `play`, in episode order, and
    /// returns the counts of the batch's blocks.
    fn play<I: TableIndex>(self, mut play: Play<'_, I>, list: &[Drawn]) -> Vec<Block> {
        // The block of episode `e` is `e / block_size - first_block`, followed along the
        // increasing episodes without a division each.
        let (mut block, mut next_block) = (0, (self.first_block + 1) * self.block_size);
        for d in list {
            let e = self.first + u64::from(d.offset);
            let start = Parts { robot: d.robot, obstacle: d.obstacle, human: self.human, ball: d.ball };
            let (end, steps) = play.episode(self.seed, e, start);
            while e >= next_block {
                block += 1;
                next_block += self.block_size;
            }
            play.blocks[block].record(end, steps);
        }
        play.blocks
    }
}

/// How the table of a run indexes a state of the house it plays, within the state's
/// human: the house's own index ([`OwnIndex`]), or the view onto its policy's
/// ([`crate::PolicyView`], the goal walk's: SPEC §10). [`Play`] is compiled for each,
/// so a step of the identity case is the house's index and nothing more.
trait TableIndex: Copy {
    /// The table's state of `p`, counted from the first state of its human.
    fn within_human(&self, house: &House, p: Parts) -> u32;
}

/// The house's own index: the table's states are the house's (the random and heading
/// walks).
#[derive(Debug, Clone, Copy)]
struct OwnIndex;

impl TableIndex for OwnIndex {
    #[inline]
    fn within_human(&self, house: &House, p: Parts) -> u32 {
        house.states().index_within_human(p)
    }
}

impl TableIndex for crate::PolicyView {
    #[inline]
    fn within_human(&self, _house: &House, p: Parts) -> u32 {
        self.state_within_human(p)
    }
}

/// The blocks of a batch: each human's counts, summed.
fn sum_blocks(counted: &[Vec<Block>], blocks: usize) -> Vec<Block> {
    let mut sum = vec![Block::default(); blocks];
    for per_human in counted {
        for (s, b) in sum.iter_mut().zip(per_human) {
            s.add(b);
        }
    }
    sum
}

/// The episodes of one human being played: its part of the Q table, how it indexes
/// the house's states, and the counts of the blocks of the batch.
struct Play<'a, I> {
    house: &'a House,
    index: I,
    config: &'a TrainConfig,
    /// `config.exploration.floor()`.
    floor: f32,
    q: QPart<'a>,
    blocks: Vec<Block>,
}

impl<'a, I: TableIndex> Play<'a, I> {
    /// The play of the human whose part of the table is `q`, indexed by `index`,
    /// counting `blocks` blocks.
    fn new(house: &'a House, config: &'a TrainConfig, q: QPart<'a>, blocks: usize, index: I) -> Self {
        // The marks cut to the rows' length (they are as long): the compiler then
        // knows that a state in range for its row is in range for its mark.
        let QPart { rows, visited } = q;
        let q = QPart { visited: &mut visited[..rows.len()], rows };
        Play { house, index, config, floor: config.exploration.floor(), q, blocks: vec![Block::default(); blocks] }
    }

    /// The row of `state` (of this part's human), counted from the part's first state.
    #[inline]
    fn row(&self, state: u32) -> &[f32; 4] {
        &self.q.rows[state as usize]
    }

    /// `Q[s,a] += alpha * (target - Q[s,a])` (SPEC §5), marking `s` visited; `state`
    /// counted from the part's first state.
    #[inline]
    fn update(&mut self, state: u32, action: usize, target: f32) {
        self.q.visited[state as usize] = true;
        let v = &mut self.q.rows[state as usize][action];
        *v += self.config.alpha * (target - *v);
    }

    /// Episode `episode` of the run seeded `seed`, at its start `parts`.
    #[inline]
    fn begin(&self, seed: u64, episode: u64, parts: Parts) -> Live {
        Live {
            state: self.index.within_human(self.house, parts),
            parts,
            steps: 0,
            explore: (self.config.exploration.epsilon(episode) * 4_294_967_296.0) as u64,
            rng: episode_rng(seed, episode),
        }
    }

    /// One step of `live`, learning from it (SPEC §5: a terminal next state counts 0,
    /// and the last step of a truncated episode still bootstraps). Returns how the
    /// episode ended, if it did.
    #[inline]
    fn step(&mut self, live: &mut Live) -> Option<End> {
        let c = self.config;
        let action = choose(self.row(live.state), live.explore, self.floor, &mut live.rng);
        live.steps += 1;
        match self.house.step(live.parts, action, &mut live.rng) {
            Step::End(outcome) => {
                self.update(live.state, action as usize, c.rewards.of(outcome));
                Some(End::Outcome(outcome))
            }
            Step::Continue(parts) => {
                let next = self.index.within_human(self.house, parts);
                let target = c.rewards.step + c.gamma * max4(self.row(next));
                self.update(live.state, action as usize, target);
                (live.state, live.parts) = (next, parts);
                (live.steps == c.max_steps).then_some(End::Timeout)
            }
        }
    }

    /// Plays episode `episode` of the run seeded `seed` from `start` to its end,
    /// learning from every step. Returns how it ended and its length.
    #[inline]
    fn episode(&mut self, seed: u64, episode: u64, start: Parts) -> (End, u32) {
        let mut live = self.begin(seed, episode, start);
        loop {
            if let Some(end) = self.step(&mut live) {
                return (end, live.steps);
            }
        }
    }
}

/// An episode being played.
struct Live {
    /// Its state, counted from the first state of its human.
    state: u32,
    parts: Parts,
    steps: u32,
    /// Explore when the high 32 bits of a draw are below this (`epsilon * 2^32`).
    explore: u64,
    rng: RunRng,
}

/// The learner's action in a state valued `row`: with probability `explore / 2^32`
/// a uniformly random action, unless its value is at or below `floor`; otherwise (and
/// then) the greedy action, ties broken uniformly at random (SPEC §5).
#[inline]
fn choose<R: Rng + ?Sized>(row: &[f32; 4], explore: u64, floor: f32, rng: &mut R) -> Action {
    // One draw decides whether to explore (its high 32 bits) and, if so, the action
    // (its low 2 bits): both exactly uniform.
    let draw = if explore > 0 { rng.next_u64() } else { u64::MAX };
    if draw >> 32 < explore && row[(draw & 3) as usize] > floor {
        Action::from_low_bits(draw as usize)
    } else {
        best_random_tie(row, rng)
    }
}

/// The paper's tabular Q-learning (SPEC §5): [`Run::train`].
#[derive(Debug, Clone, Copy)]
pub struct QLearning;

impl Learner for QLearning {
    fn name(&self) -> &'static str {
        "q"
    }

    fn about(&self) -> &'static str {
        "The paper's tabular Q-learning"
    }

    fn memory(&self) -> &'static str {
        "Q tables, visited marks and a batch of starts"
    }

    fn continue_run(&self, run: &mut Run, l: &Lesson<'_>) {
        run.train(l.house, l.config, l.episodes, l.stop, l.progress);
    }

    fn describe(&self, config: &TrainConfig) -> String {
        let exploration = match config.exploration {
            Exploration::Paper => "paper (greedy, random ties)".to_owned(),
            Exploration::Epsilon { start, end, decay, episodes, floor } => {
                let floor = floor.map_or_else(String::new, |f| format!(", not exploring Q <= {f}"));
                format!("epsilon {start} -> {end} ({} over {episodes} episodes{floor})", decay.name())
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

    fn curve(&self) -> Curve {
        Curve::Blocks
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::Outcome;
    use crate::{Decay, Exploration};
    use crate::{LearnerKind, QTable, train};
    use rand::SeedableRng;

    fn quiet(_: &Progress) {}

    #[test]
    fn q_learning_on_a_heading_house_learns_a_table_over_the_headings() {
        // SPEC §10's heading walk: the house's states hold each obstacle's heading, and
        // so does the table Q-learning fills; its greedy policy succeeds as the optimum
        // nearly does (0.9958 within 100 steps).
        let house = House::from_toml("width = 4\nheight = 3\n[obstacles]\nwalk = \"heading\"\nkeep = 0.8\n").unwrap();
        let config = crate::Settings::DEFAULT.config(200_000);
        let runs = crate::train(&house, &config, 5, 1, 200_000, &AtomicBool::new(false), &quiet).unwrap();
        let q = &runs[0].q;
        let mut headings = [0u32; 5];
        for state in q.visited_states() {
            let s = house.situations().situation(house.states().parts_of(state));
            headings[s.obstacles.headings()[0].map_or(0, |a| 1 + usize::from(a.id()))] += 1;
        }
        assert!(headings.iter().all(|&n| n > 1000), "visited states by heading: {headings:?}");
        let e = crate::exact_evaluate(&house, &crate::Controller::Greedy(q), 100).uniform;
        assert!(e.success > 0.9, "{e:?}");
    }

    #[test]
    fn q_learning_on_a_goal_house_learns_a_table_over_its_policys_index() {
        // SPEC §10's goal walk: the table holds cells and headings, never a destination
        // (the policy house's index, a third of the chain's with three destinations);
        // played on the goal house through the view, it learns (success far above the
        // random baseline's), and the same seed gives the same bits on 1 and 2 threads.
        let house = House::from_toml(
            "width = 4\nheight = 3\n[obstacles]\nwalk = \"goal\"\ndestinations = [[0, 0], [3, 0], [3, 2]]\n\
             rationality = 2.0\nstay = 0.1\n",
        )
        .unwrap();
        let index = house.policy_house();
        let config = crate::Settings::DEFAULT.config(100_000);
        let with = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| crate::train(&house, &config, 5, 1, 100_000, &AtomicBool::new(false), &quiet).unwrap())
        };
        let (one, two) = (with(1), with(2));
        let q = &one[0].q;
        assert_eq!((q.len() * 3, q.len()), (house.states().count(), index.states().count()));
        assert_eq!(one[0].blocks, two[0].blocks);
        assert!(q.rows().iter().zip(two[0].q.rows()).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)));
        let sees = crate::Sees::of(&house);
        let learned =
            crate::exact_evaluate_elsewhere(&index, &crate::Controller::Greedy(q), sees, &house, 30).unwrap().uniform;
        let random = crate::exact_evaluate(&house, &crate::Controller::Baseline(crate::Baseline::Random), 30).uniform;
        assert!(learned.success > 0.8 && learned.success > random.success + 0.5, "{learned:?} against {random:?}");
    }

    #[test]
    fn the_update_is_spec_q_learning() {
        // One bootstrapped and one terminal update by hand, on the part of human 0.
        let house = House::default();
        let config = TrainConfig { alpha: 0.5, gamma: 0.9, ..TrainConfig::default() };
        let mut q = QTable::new(house.states().count());
        q.row_mut(7)[2] = 0.4;
        q.row_mut(9)[1] = 0.8;
        let part = house.states().count() / house.grid().free_cells().len();
        {
            let mut play = Play::new(&house, &config, q.parts_mut(part).remove(0), 0, OwnIndex);
            let target = config.gamma * max4(play.row(7));
            play.update(3, Action::Right as usize, target);
            play.update(9, Action::Down as usize, config.rewards.of(Outcome::Collision));
        }
        assert_eq!(q.row(3)[3], 0.5 * (0.9 * 0.4));
        assert_eq!(q.row(9)[1], 0.8 + 0.5 * (-1.0 - 0.8));
        assert!(q.is_visited(3) && !q.is_visited(7));
        assert_eq!(q.visited(), 2);
    }

    /// Episode by episode on one thread, in episode order, with the plain update: what
    /// the parallel per-human play must equal bit for bit.
    fn sequential(house: &House, config: &TrainConfig, seed: u64, episodes: u64) -> QTable {
        let mut q = QTable::new(house.states().count());
        let mut parts = q.parts_mut(house.states().count() / house.grid().free_cells().len());
        for e in 0..episodes {
            let start = start_of(house, config, seed, e);
            let p = &mut parts[start.human as usize];
            let part = QPart { rows: &mut *p.rows, visited: &mut *p.visited };
            Play::new(house, config, part, 0, OwnIndex).episode(seed, e, start);
        }
        drop(parts);
        q
    }

    #[test]
    fn parallel_play_equals_one_episode_after_the_other() {
        let house = House::default();
        let e = Exploration::Epsilon { start: 1.0, end: 0.0, decay: Decay::Linear, episodes: 3000, floor: Some(-0.25) };
        let config = TrainConfig { exploration: e, ..TrainConfig::default() };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let runs = pool.install(|| train(&house, &config, 4, 1, 4000, &AtomicBool::new(false), &quiet).unwrap());
        let one_by_one = sequential(&house, &config, runs[0].seed, 4000);
        assert_eq!(runs[0].q, one_by_one);
        assert!(runs[0].q.visited() > 10_000);
    }

    #[test]
    fn the_floor_keeps_exploration_off_bad_actions() {
        // Exploring always: an action valued -1 is never taken under a floor of -0.25
        // (the others are above it), and a quarter of the time without a floor.
        let row = [-1.0, 0.5, 0.2, 0.1];
        let mut rng = RunRng::seed_from_u64(5);
        let taken = |floor: f32, rng: &mut RunRng| {
            let always = 1u64 << 32;
            (0..8000).filter(|_| choose(&row, always, floor, rng) == Action::Up).count()
        };
        assert_eq!(taken(-0.25, &mut rng), 0);
        assert!((1800..2200).contains(&taken(f32::NEG_INFINITY, &mut rng)));
        // Never exploring: the greedy action.
        assert!((0..100).all(|_| choose(&row, 0, f32::NEG_INFINITY, &mut rng) == Action::Down));
    }

    #[test]
    fn blocks_count_every_episode() {
        let house = House::default();
        let config = TrainConfig { block: 300, ..TrainConfig::default() };
        let runs = train(&house, &config, 5, 1, 1000, &AtomicBool::new(false), &quiet).unwrap();
        let run = &runs[0];
        assert_eq!(run.blocks.iter().map(|b| b.episodes).collect::<Vec<_>>(), vec![300, 300, 300, 100]);
        for b in &run.blocks {
            assert_eq!(b.ends.success + b.ends.collision + b.ends.empty_handed + b.ends.timeout, b.episodes);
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
        let e = Exploration::Epsilon { start: 0.5, end: 0.0, decay: Decay::Linear, episodes: 2000, floor: None };
        let config = TrainConfig { exploration: e, block: 700, ..TrainConfig::default() };
        let stop = AtomicBool::new(false);
        let mut once = Run::new(&house, LearnerKind::Q, 1, 0);
        once.train(&house, &config, 3000, &stop, &quiet);
        let same = |a: &Run, b: &Run| {
            assert_eq!(a.blocks, b.blocks);
            assert_eq!(a.q, b.q);
            assert_eq!((a.episodes, a.steps), (b.episodes, b.steps));
        };
        // Cut inside a block, and twice.
        let mut twice = Run::new(&house, LearnerKind::Q, 1, 0);
        for n in [1234, 1000, 766] {
            twice.train(&house, &config, n, &stop, &quiet);
        }
        same(&once, &twice);

        // Stopped by the flag after its first batch, then resumed for the rest: on a
        // corridor of 3 x 2 cells, whose episodes are a few steps long.
        let small = House::from_toml("width = 3\nheight = 2\n").unwrap();
        let config = TrainConfig { block: 7, ..config };
        let mut once = Run::new(&small, LearnerKind::Q, 1, 0);
        once.train(&small, &config, BATCH + 500, &stop, &quiet);
        let mut stopped = Run::new(&small, LearnerKind::Q, 1, 0);
        let flag = AtomicBool::new(false);
        stopped.train(&small, &config, BATCH + 500, &flag, &|_| flag.store(true, Ordering::Relaxed));
        assert!(stopped.interrupted);
        assert_eq!(stopped.episodes, BATCH);
        stopped.train(&small, &config, 500, &stop, &quiet);
        assert!(!stopped.interrupted);
        same(&once, &stopped);
    }

    #[test]
    fn a_stop_request_interrupts() {
        let house = House::default();
        let runs = train(&house, &TrainConfig::default(), 1, 1, 100_000, &AtomicBool::new(true), &quiet).unwrap();
        assert!(runs[0].interrupted);
        assert_eq!(runs[0].episodes, 0);
    }
}
