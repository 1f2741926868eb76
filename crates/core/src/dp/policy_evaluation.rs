//! Exact evaluation: a policy's outcome probabilities within `max_steps` steps, by
//! dynamic programming on the Markov chain it makes of the exact model, with no
//! sampling noise.

use rand::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;

use crate::dp::backup::{HumanLaws, Layers, obstacles_half, prepare};
use crate::play::controller::Choice;
use crate::{Action, House, Outcome, Parts, State};
use crate::{Baseline, Controller};
use crate::{Ends, RunRng};

/// Probabilities of the four ends of an episode; they sum to 1.
pub type Rates = Ends<f64>;

/// A policy's exact outcome probabilities from both start distributions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExactEvaluation {
    /// From the uniform start distribution (the mean over all valid starts).
    pub uniform: Rates,
    /// From the layout's start, if the layout has one.
    pub layout: Option<Rates>,
}

/// The exact outcome probabilities of `controller` in episodes of at most `max_steps`
/// steps. Parallel over humans (rayon's current pool); the result is the same bits
/// whatever the thread count.
///
/// Every controller but `astar` chooses from the state and the steps left, so its
/// chain is solved backwards one (human, ball) slice at a time (one backup per step;
/// a human's held phase kept at every step to go, [`exact_bytes`] a thread). `astar`
/// follows a plan fixed at the start, so for each (robot, human, ball) start the
/// obstacles' distribution is carried forward along the plan instead.
pub fn exact_evaluate(house: &House, controller: &Controller<'_>, max_steps: u32) -> ExactEvaluation {
    exact_evaluate_kept(house, controller, max_steps, &NoLedger)
}

/// [`exact_evaluate`], a human at a time through `ledger`: a human whose share it holds
/// is taken from it, every other one is evaluated and handed to it as it ends, so that
/// an evaluation stopped part way is resumed where it stopped. The figures are the same
/// bits either way (the shares are summed in human order). `astar`, which carries the
/// obstacles' distribution along its plan rather than by slices, keeps nothing.
pub fn exact_evaluate_kept(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    ledger: &dyn ExactLedger,
) -> ExactEvaluation {
    match controller {
        Controller::Baseline(Baseline::Astar) => open_loop(house, controller, max_steps),
        _ => markov_chain(house, controller, max_steps, ledger),
    }
}

/// One human's share of an exact evaluation: for each of its balls' slices, in
/// [`Situations::slice_balls`](crate::Situations::slice_balls) order, the valid starts' summed success, collision and
/// empty-handed probabilities and their weight; and the ends at each layout start in
/// these slices (by its index in [`Starts::layout_starts`](crate::Starts::layout_starts)).
#[derive(Debug, Clone, PartialEq)]
pub struct HumanEnds {
    /// `[success, collision, empty-handed, weight]` summed over each slice's valid starts.
    pub sums: Vec<[f64; 4]>,
    /// A layout start's index and its three ends.
    pub layout: Vec<(u32, [f64; 3])>,
}

impl HumanEnds {
    /// The share as bytes: the counts of `sums` and `layout` (u32, little-endian), then
    /// every number as an f64, little-endian (a layout index as one too), then the
    /// FNV-1a hash (64 bits, little-endian) of all that.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(16 + 8 * (4 * self.sums.len() + 4 * self.layout.len()));
        out.extend((self.sums.len() as u32).to_le_bytes());
        out.extend((self.layout.len() as u32).to_le_bytes());
        for v in self.sums.iter().flatten() {
            out.extend(v.to_le_bytes());
        }
        for (i, ends) in &self.layout {
            out.extend(f64::from(*i).to_le_bytes());
            for v in ends {
                out.extend(v.to_le_bytes());
            }
        }
        let hash = fnv1a(&out);
        out.extend(hash.to_le_bytes());
        out
    }

    /// A share read back from [`HumanEnds::to_bytes`] for `human` of `house`, or `None`
    /// when it is not one: a hash that is not the bytes', a length or a count that does
    /// not fit, a probability or a weight out of range, a layout start that is not this
    /// human's.
    pub fn from_bytes(bytes: &[u8], house: &House, human: u32) -> Option<HumanEnds> {
        let (bytes, hash) = bytes.split_at_checked(bytes.len().checked_sub(8)?)?;
        if fnv1a(bytes).to_le_bytes() != hash {
            return None;
        }
        let count = |at: usize| Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize);
        let (balls, starts) = (count(0)?, count(4)?);
        if balls != house.situations().slice_balls(human).count() || bytes.len() != 8 + 32 * (balls + starts) {
            return None;
        }
        let number = |k: usize| f64::from_le_bytes(bytes[8 + 8 * k..16 + 8 * k].try_into().expect("8 bytes"));
        let sums: Vec<[f64; 4]> = (0..balls).map(|b| std::array::from_fn(|j| number(4 * b + j))).collect();
        let fine = |x: f64| x.is_finite() && x >= 0.0;
        if !sums.iter().all(|s| s.iter().all(|&x| fine(x)) && s[0] + s[1] + s[2] <= s[3] * (1.0 + 1e-9)) {
            return None;
        }
        let layout_starts = house.starts().layout_starts();
        let mut layout = Vec::with_capacity(starts);
        for n in 0..starts {
            let k = 4 * balls + 4 * n;
            let (index, ends) = (number(k), [number(k + 1), number(k + 2), number(k + 3)]);
            let start = layout_starts.get(index as usize).filter(|_| index.fract() == 0.0 && index >= 0.0)?;
            if start.human != human || !ends.iter().all(|&x| fine(x) && x <= 1.0) {
                return None;
            }
            layout.push((index as u32, ends));
        }
        Some(HumanEnds { sums, layout })
    }
}

/// Which house an exact evaluation played in, for its ledger: the FNV-1a hash of the
/// house's layout TOML ([`House::to_toml`]), as 16 hex digits.
pub fn house_key(house: &House) -> String {
    format!("{:016x}", fnv1a(house.to_toml().as_bytes()))
}

/// The 64-bit FNV-1a hash of `bytes`.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// Where an exact evaluation keeps the humans it has done ([`exact_evaluate_kept`]).
pub trait ExactLedger: Sync {
    /// The share of `human` kept by an earlier evaluation, if any.
    fn done(&self, human: u32) -> Option<HumanEnds>;
    /// Keeps the share of `human`, just evaluated.
    fn keep(&self, human: u32, ends: &HumanEnds);
}

/// A ledger that keeps nothing.
pub struct NoLedger;

impl ExactLedger for NoLedger {
    fn done(&self, _: u32) -> Option<HumanEnds> {
        None
    }
    fn keep(&self, _: u32, _: &HumanEnds) {}
}

/// Seconds an exact evaluation of `humans` humans of `house` takes within `max_steps`
/// steps on `threads` threads, by the cost of its backups (measured on this project's
/// 2-core machine, release build; [`EXACT_SECONDS_PER_STATE_STEP`]): each human's held
/// phase and each of its balls' fetch phases, `max_steps` backups of a slice's states.
/// The phases a policy planned on demand lacks are planned on top of this.
pub fn exact_seconds(house: &House, max_steps: u32, humans: u64, threads: usize) -> f64 {
    let free = house.grid().free_cells().len() as f64;
    let phases_per_human = house.states().slice_count() as f64 / free.max(1.0) + 1.0;
    let work = humans as f64 * phases_per_human * house.states().slice_states() as f64 * f64::from(max_steps);
    // A state's backup takes about twice as long with each obstacle more.
    let per = EXACT_SECONDS_PER_STATE_STEP * 2f64.powi(house.obstacle_count().max(1) as i32 - 1);
    work * per / threads.clamp(1, humans.max(1) as usize) as f64
}

/// The seconds of one core one backup of one state of one obstacle takes in
/// [`exact_evaluate`], measured on this project's machine (the default house: 1.6e-8;
/// two obstacles, 3.1e-8; docs/benchmarks.md, "Exact evaluation, kept and estimated").
pub const EXACT_SECONDS_PER_STATE_STEP: f64 = 1.6e-8;

/// Action code for "each action with probability 1/4" in a fixed action table.
const UNIFORM: u8 = 4;

/// The chain of a controller that chooses from the state and the steps left, solved
/// backwards one (human, ball) slice at a time, the humans in parallel: a human's held
/// phase with its ends at every number of steps to go, then each ball's fetch phase
/// against it in two layers. Memory for one slice a thread ([`exact_bytes`]), never
/// the whole table. The valid starts' ends are summed a slice at a time and the slices'
/// sums added in (human, ball) order.
fn markov_chain(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    ledger: &dyn ExactLedger,
) -> ExactEvaluation {
    let humans = house.grid().free_cells().len() as u32;
    let layout_starts = house.starts().layout_starts();
    let per_human: Vec<HumanEnds> = (0..humans)
        .into_par_iter()
        .with_max_len(1)
        .map(|human| {
            ledger.done(human).unwrap_or_else(|| {
                let ends = human_chain(house, controller, max_steps, human, &layout_starts);
                ledger.keep(human, &ends);
                ends
            })
        })
        .collect();
    let mut total = StartSum::default();
    let mut at_layout = vec![[0.0; 3]; layout_starts.len()];
    let mut found = 0;
    for HumanEnds { sums, layout } in per_human {
        for sum in sums {
            for (total, x) in total.sum.iter_mut().zip(&sum[..3]) {
                *total += x;
            }
            total.count += sum[3];
        }
        for (i, ends) in layout {
            at_layout[i as usize] = ends;
            found += 1;
        }
    }
    // A layout start is a valid start: its slice is one of its human's balls'.
    assert_eq!(found, layout_starts.len(), "every layout start in a slice evaluated");
    let uniform = Ends::from_terminal(total.sum.map(|x| x / total.count));
    let layout = layout_mean(&at_layout);
    ExactEvaluation { uniform, layout }
}

/// The valid starts' ends summed over one slice (each start of cells weighing 1, its
/// choices of destinations sharing it: SPEC §10), and their weight.
#[derive(Debug, Clone, Copy, Default)]
struct StartSum {
    sum: [f64; 3],
    count: f64,
}

/// Bytes an exact evaluation holds ([`exact_evaluate`]): per thread at work (at most one
/// a human), one human's held phase at every number of steps to go and two layers of a
/// fetch phase (24 bytes a state each), the values its backups read, the policy's
/// actions of two phases, the human's obstacle laws (at most 5^K outcomes a set) and a
/// row; for `astar`, which carries the obstacles' distribution along its plan, less.
pub fn exact_bytes(house: &House, max_steps: u32) -> u64 {
    let slice = house.states().slice_states() as u64;
    let free = house.grid().free_cells().len() as u64;
    let layers = slice * 24 * (u64::from(max_steps) + 1 + 2 + 1);
    let per_thread = layers + slice * 2 + HumanLaws::bytes_bound(house) + free * 24;
    let threads = (rayon::current_num_threads() as u64).clamp(1, free);
    per_thread * threads
}

/// The exact chain of one human's slices ([`HumanEnds`]).
fn human_chain(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    human: u32,
    layout_starts: &[Parts],
) -> HumanEnds {
    let slice = house.states().slice_states();
    let free = house.grid().free_cells().len();
    let held_ball = house.grid().held();
    let laws = HumanLaws::new(house, house.walk(), human);
    let code = |c: Choice| match c {
        Choice::Act(a) => a as u8,
        Choice::Uniform => UNIFORM,
    };
    // Controllers that ignore the steps left choose once per state, not once per step
    // (the optimum and the planner read them).
    let by_step = matches!(controller, Controller::Optimal(_) | Controller::Planner(_));
    let actions_of = |ball: u32| -> Vec<u8> {
        if by_step {
            return Vec::new();
        }
        let first = house.states().slice_start(human, ball);
        (0..slice)
            .map(|i| {
                let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
                if house.situations().is_live(p) {
                    code(controller.markov(house, first + i as State, p, max_steps))
                } else {
                    0
                }
            })
            .collect()
    };
    // The action of the slice-local state `i` (parts `p`) of the slice of `ball` with
    // `k` steps to go.
    let choose = |actions: &[u8], ball: u32, k: u32, i: usize, p: Parts| {
        if by_step {
            code(controller.markov(house, house.states().slice_start(human, ball) + i as State, p, k))
        } else {
            actions[i]
        }
    };
    let mut prepared = vec![[0.0f64; 3]; slice];
    let mut after = vec![[0.0f64; 3]; free];
    let mut scratch = Scratch { prepared: &mut prepared, after: &mut after };
    let held_actions = actions_of(held_ball);
    let mut held = vec![[0.0f64; 3]; slice * (max_steps as usize + 1)];
    for k in 1..=max_steps as usize {
        let (before, rest) = held.split_at_mut(k * slice);
        let old = &before[(k - 1) * slice..];
        let layers = Layers { same: old, held: old };
        let pick = |i, p| choose(&held_actions, held_ball, k as u32, i, p);
        chain_slice(house, &laws, layers, human, held_ball, &mut rest[..slice], &mut scratch, pick);
    }
    let (mut sums, mut at_layout) = (Vec::new(), Vec::new());
    let mut old = vec![[0.0f64; 3]; slice];
    let mut next = vec![[0.0f64; 3]; slice];
    for ball in house.situations().slice_balls(human) {
        let actions = actions_of(ball);
        old.fill([0.0; 3]);
        for k in 1..=max_steps as usize {
            let layers = Layers { same: &old, held: &held[(k - 1) * slice..][..slice] };
            let pick = |i, p| choose(&actions, ball, k as u32, i, p);
            chain_slice(house, &laws, layers, human, ball, &mut next, &mut scratch, pick);
            std::mem::swap(&mut old, &mut next);
        }
        let weight = 1.0 / house.starts().start_choices(human) as f64;
        let mut sum = StartSum::default();
        for (i, v) in old.iter().enumerate() {
            let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
            if house.starts().is_valid_start(p) {
                for (total, x) in sum.sum.iter_mut().zip(v) {
                    *total += x * weight;
                }
                sum.count += weight;
            }
        }
        sums.push([sum.sum[0], sum.sum[1], sum.sum[2], sum.count]);
        for (n, start) in layout_starts.iter().enumerate() {
            if start.human == human && start.ball == ball {
                at_layout.push((n as u32, old[start.obstacle as usize * free + start.robot as usize]));
            }
        }
    }
    HumanEnds { sums, layout: at_layout }
}

/// The mean of `ends`, the ends from each of the layout's equally likely starts
/// ([`Starts::layout_starts`]), if it has a start.
fn layout_mean(ends: &[[f64; 3]]) -> Option<Rates> {
    if ends.is_empty() {
        return None;
    }
    let mut sum = [0.0; 3];
    for e in ends {
        for j in 0..3 {
            sum[j] += e[j];
        }
    }
    // (One start: divided by 1, its own ends, the same bits.)
    let n = ends.len() as f64;
    Some(Ends::from_terminal(sum.map(|x| x / n)))
}

/// A slice's scratch for [`chain_slice`]: the values its obstacles' half reads, and
/// one row of means.
struct Scratch<'a> {
    prepared: &'a mut [[f64; 3]],
    after: &'a mut [[f64; 3]],
}

/// One backup of the chain over the slice of this human and ball into `out`
/// (slice-local): for each live state, the terminal probabilities of its action
/// (`choose`, from its slice-local index and parts) plus the old values of where it
/// leads: the robot's half ([`House::robot_half`]), then the mean over the obstacles'
/// next sets (the human's `laws`; [`obstacles_half`], once per set and cell the robot
/// moved to), as the optimum's backup; `the_optimal_policy_reaches_the_solvers_value`
/// and the sampling test hold it to the model.
#[allow(clippy::too_many_arguments)]
fn chain_slice(
    house: &House,
    laws: &HumanLaws,
    old: Layers<'_, [f64; 3]>,
    human: u32,
    ball: u32,
    out: &mut [[f64; 3]],
    scratch: &mut Scratch<'_>,
    choose: impl Fn(usize, Parts) -> u8,
) {
    let free = house.grid().free_cells().len();
    let Scratch { prepared, after } = scratch;
    prepare(house, ball, [0.0, 1.0, 0.0], |holding, at| old.at(holding, at), prepared);
    for obstacle in 0..house.sets().set_count() {
        let set = obstacle as u64;
        obstacles_half(house, human, set, laws, prepared, [0.0, 1.0, 0.0], after);
        let backup = |p: Parts, action: usize| -> [f64; 3] {
            match house.robot_half(p, Action::ALL[action]) {
                Ok(moved) => after[moved.robot as usize],
                Err(Outcome::Success) => [1.0, 0.0, 0.0],
                Err(Outcome::Collision) => [0.0, 1.0, 0.0],
                Err(Outcome::EmptyHanded) => [0.0, 0.0, 1.0],
            }
        };
        for robot in 0..free {
            let i = obstacle * free + robot;
            let p = Parts { robot: robot as u32, obstacle: set, human, ball };
            if !house.situations().is_live(p) {
                out[i] = [0.0; 3];
                continue;
            }
            let choice = choose(i, p);
            out[i] = if choice == UNIFORM {
                let mut sum = [0.0; 3];
                for a in 0..4 {
                    let b = backup(p, a);
                    for j in 0..3 {
                        sum[j] += 0.25 * b[j];
                    }
                }
                sum
            } else {
                backup(p, usize::from(choice))
            };
        }
    }
}

fn open_loop(house: &House, controller: &Controller<'_>, max_steps: u32) -> ExactEvaluation {
    let free = house.grid().free_cells().len() as u32;
    let groups: Vec<(u32, u32)> = (0..free).flat_map(|h| (0..house.grid().held()).map(move |b| (h, b))).collect();
    let per_group: Vec<([f64; 3], u64)> = groups
        .par_iter()
        .map(|&(human, ball)| {
            let mut sum = [0.0; 3];
            let mut count = 0;
            let mut mass = vec![0.0; house.sets().set_count()];
            // A start's choices of destinations (SPEC §10) share its weight; 1 without
            // the goal walk.
            let choices = house.starts().start_choices(human);
            let weight = 1.0 / choices as f64;
            for robot in 0..free {
                let mut n = 0u64;
                for obstacle in 0..house.sets().set_count() as u64 {
                    let valid = house.starts().is_valid_start(Parts { robot, obstacle, human, ball });
                    mass[obstacle as usize] = if valid { weight } else { 0.0 };
                    n += u64::from(valid);
                }
                if n == 0 {
                    continue;
                }
                let n = n / choices;
                let ends = carry(house, controller, Parts { robot, obstacle: 0, human, ball }, &mut mass, max_steps);
                for j in 0..3 {
                    sum[j] += ends[j];
                }
                count += n;
            }
            (sum, count)
        })
        .collect();
    let mut sum = [0.0; 3];
    let mut count = 0;
    for (s, c) in per_group {
        for j in 0..3 {
            sum[j] += s[j];
        }
        count += c;
    }
    let uniform = Ends::from_terminal(sum.map(|x| x / count as f64));
    let ends: Vec<[f64; 3]> = (house.starts().layout_starts().iter())
        .map(|&p| {
            let mut mass = vec![0.0; house.sets().set_count()];
            mass[p.obstacle as usize] = 1.0;
            carry(house, controller, p, &mut mass, max_steps)
        })
        .collect();
    let layout = layout_mean(&ends);
    ExactEvaluation { uniform, layout }
}

/// Plays the open-loop plan from `start` (its obstacle ignored) with the obstacle
/// distributed as `mass` (unnormalised), following SPEC §3's order: the robot moves
/// (entering the obstacle collides), grasps, meets the human, then the obstacle moves
/// (entering the robot collides). Returns the mass of success, collision, empty-handed.
fn carry(house: &House, controller: &Controller<'_>, start: Parts, mass: &mut [f64], max_steps: u32) -> [f64; 3] {
    let mut memory = controller.begin(house, start);
    // `astar` never draws; the generator is only the signature's.
    let mut rng = RunRng::seed_from_u64(0);
    let (mut robot, mut ball) = (start.robot as usize, start.ball);
    let mut ends = [0.0; 3];
    let mut moved = vec![0.0; mass.len()];
    let (mut law, mut passes) = (Vec::new(), Vec::new());
    // The mass of the sets holding the robot's cell collides.
    let collide = |mass: &mut [f64], robot: usize, ends: &mut [f64; 3]| {
        for (set, m) in mass.iter_mut().enumerate() {
            if *m != 0.0 && house.bodies().set_has(set as u64, robot as u32) {
                ends[1] += *m;
                *m = 0.0;
            }
        }
    };
    for step in 0..max_steps {
        let p = Parts { robot: robot as u32, obstacle: 0, human: start.human, ball };
        let action = controller.choose(house, &mut memory, 0, p, max_steps - step, &mut rng);
        robot = house.grid().robot_target(robot as u32, action) as usize;
        collide(mass, robot, &mut ends);
        match house.robot_arrives(Parts { robot: robot as u32, ..p }) {
            Ok(arrived) => ball = arrived.ball,
            Err(end) => {
                ends[if end == Outcome::Success { 0 } else { 2 }] += mass.iter().sum::<f64>();
                return ends;
            }
        }
        moved.fill(0.0);
        for (set, &m) in mass.iter().enumerate() {
            if m == 0.0 {
                continue;
            }
            house.turns().obstacle_law_passing(start.human, set as u64, &mut law, &mut passes);
            for &(to, share) in &law {
                moved[to as usize] += m * share;
            }
            // SPEC §11: a body that passed over the robot on the way collided.
            for pass in passes.iter().filter(|pass| usize::from(pass.cell) == robot) {
                ends[1] += m * pass.share;
                moved[pass.next as usize] -= m * pass.share;
            }
        }
        collide(&mut moved, robot, &mut ends);
        mass.copy_from_slice(&moved);
    }
    ends
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::EvalQuery;
    use crate::StartDistribution;

    /// A 5x3 house with two pieces of furniture and a start: small enough to evaluate
    /// any policy exactly in a second (the planner's tests use it too).
    pub(crate) fn small() -> House {
        House::from_toml(
            "width = 5\nheight = 3\n[[furniture]]\nname='t'\ncells=[[4,2],[2,1]]\n[[furniture]]\nname='b'\ncells=[[0,0]]\n[start]\nrobot=[1,0]\nobstacle=[3,1]\nhuman=[0,2]\nball=[4,0]\n",
        )
        .unwrap()
    }

    #[test]
    fn the_optimal_policy_reaches_the_solvers_value() {
        let house = small();
        let solution = Solver::new(&house).solve(12);
        let optimal = Controller::baseline(&house, Baseline::Optimal, 12).unwrap();
        let exact = exact_evaluate(&house, &optimal, 12);
        assert!((exact.uniform.success - solution.success_uniform()).abs() < 1e-12);
        assert!((exact.layout.unwrap().success - solution.success_start().unwrap()).abs() < 1e-12);
    }

    #[test]
    fn rates_sum_to_one_and_match_sampling() {
        let house = small();
        // The planner's own test is in `play/planner.rs` (its searches take longer).
        for b in Baseline::ALL.into_iter().filter(|&b| b != Baseline::Planner) {
            let c = Controller::baseline(&house, b, 30).unwrap();
            let exact = exact_evaluate(&house, &c, 30);
            for r in [exact.uniform, exact.layout.unwrap()] {
                let total = r.success + r.collision + r.empty_handed + r.timeout;
                assert!((total - 1.0).abs() < 1e-9, "{}: {r:?}", b.name());
            }
            let e =
                EvalQuery { episodes: 40_000, seed: 7, start: StartDistribution::Uniform, max_steps: 30, humans: None }
                    .run(&house, &c);
            for (name, sampled, p) in [
                ("success", e.ends.success, exact.uniform.success),
                ("collision", e.ends.collision, exact.uniform.collision),
                ("empty", e.ends.empty_handed, exact.uniform.empty_handed),
                ("timeout", e.ends.timeout, exact.uniform.timeout),
            ] {
                let n = e.episodes as f64;
                let sd = (p * (1.0 - p) / n).sqrt().max(1.0 / n);
                let rate = sampled as f64 / n;
                assert!((rate - p).abs() < 5.0 * sd, "{} {name}: sampled {rate} vs exact {p}", b.name());
            }
        }
    }

    /// A ledger in memory: what it was given, and what it gives back.
    #[derive(Default)]
    struct Kept {
        given: std::sync::Mutex<Vec<(u32, Vec<u8>)>>,
        held: Vec<(u32, Vec<u8>)>,
    }

    impl ExactLedger for Kept {
        fn done(&self, human: u32) -> Option<HumanEnds> {
            let bytes = &self.held.iter().find(|(h, _)| *h == human)?.1;
            HumanEnds::from_bytes(bytes, &small(), human)
        }
        fn keep(&self, human: u32, ends: &HumanEnds) {
            self.given.lock().unwrap().push((human, ends.to_bytes()));
        }
    }

    #[test]
    fn an_evaluation_resumed_from_its_kept_humans_gives_the_same_bits() {
        let house = small();
        let c = Controller::baseline(&house, Baseline::AstarReplan, 20).unwrap();
        let whole = exact_evaluate(&house, &c, 20);
        let first = Kept::default();
        assert_eq!(exact_evaluate_kept(&house, &c, 20, &first), whole);
        let mut given = first.given.into_inner().unwrap();
        given.sort();
        assert_eq!(given.len(), house.grid().free_cells().len(), "every human kept once");
        // Half the humans held (one of them damaged: evaluated again), the rest evaluated.
        let mut held: Vec<(u32, Vec<u8>)> = given.iter().step_by(2).cloned().collect();
        held[1].1[20] ^= 0x40;
        let again = Kept { held, ..Kept::default() };
        assert_eq!(exact_evaluate_kept(&house, &c, 20, &again), whole);
        let evaluated = again.given.into_inner().unwrap().len();
        assert_eq!(evaluated, given.len() - given.len().div_ceil(2) + 1);
        // A share read back is the share; bytes of another human or cut short are none.
        let (human, bytes) = &given[3];
        let ends = HumanEnds::from_bytes(bytes, &house, *human).unwrap();
        assert_eq!(ends.to_bytes(), *bytes);
        assert!(HumanEnds::from_bytes(&bytes[..bytes.len() - 8], &house, *human).is_none());
        let layout_human = house.starts().layout_starts()[0].human;
        let with_start = &given.iter().find(|(h, _)| *h == layout_human).unwrap().1;
        assert!(HumanEnds::from_bytes(with_start, &house, (layout_human + 1) % 10).is_none());
    }

    use crate::Solver;
}
