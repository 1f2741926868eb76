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
    match controller {
        Controller::Baseline(Baseline::Astar) => open_loop(house, controller, max_steps),
        _ => markov_chain(house, controller, max_steps),
    }
}

/// Action code for "each action with probability 1/4" in a fixed action table.
const UNIFORM: u8 = 4;

/// The chain of a controller that chooses from the state and the steps left, solved
/// backwards one (human, ball) slice at a time, the humans in parallel: a human's held
/// phase with its ends at every number of steps to go, then each ball's fetch phase
/// against it in two layers. Memory for one slice a thread ([`exact_bytes`]), never
/// the whole table. The valid starts' ends are summed a slice at a time and the slices'
/// sums added in (human, ball) order.
fn markov_chain(house: &House, controller: &Controller<'_>, max_steps: u32) -> ExactEvaluation {
    let humans = house.free_cells().len() as u32;
    let layout_starts = house.layout_starts();
    let per_human: Vec<HumanChain> = (0..humans)
        .into_par_iter()
        .with_max_len(1)
        .map(|human| human_chain(house, controller, max_steps, human, &layout_starts))
        .collect();
    let mut total = StartSum::default();
    let mut at_layout = vec![[0.0; 3]; layout_starts.len()];
    let mut found = 0;
    for HumanChain { sums, layout } in per_human {
        for sum in sums {
            for j in 0..3 {
                total.sum[j] += sum.sum[j];
            }
            total.count += sum.count;
        }
        for (i, ends) in layout {
            at_layout[i] = ends;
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
    let slice = house.slice_states() as u64;
    let free = house.free_cells().len() as u64;
    let layers = slice * 24 * (u64::from(max_steps) + 1 + 2 + 1);
    let per_thread = layers + slice * 2 + HumanLaws::bytes_bound(house) + free * 24;
    let threads = (rayon::current_num_threads() as u64).clamp(1, free);
    per_thread * threads
}

/// What the chain of one human's slices gives: the valid starts' sums of each ball's
/// fetch phase in ball order, and the ends at the layout's starts (by their index in
/// the layout's starts) that fall in this human's slices.
struct HumanChain {
    sums: Vec<StartSum>,
    layout: Vec<(usize, [f64; 3])>,
}

/// The exact chain of one human's slices ([`HumanChain`]).
fn human_chain(
    house: &House,
    controller: &Controller<'_>,
    max_steps: u32,
    human: u32,
    layout_starts: &[Parts],
) -> HumanChain {
    let slice = house.slice_states();
    let free = house.free_cells().len();
    let held_ball = house.held();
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
        let first = house.slice_start(human, ball);
        (0..slice)
            .map(|i| {
                let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
                if house.is_live(p) { code(controller.markov(house, first + i as State, p, max_steps)) } else { 0 }
            })
            .collect()
    };
    // The action of the slice-local state `i` (parts `p`) of the slice of `ball` with
    // `k` steps to go.
    let choose = |actions: &[u8], ball: u32, k: u32, i: usize, p: Parts| {
        if by_step {
            code(controller.markov(house, house.slice_start(human, ball) + i as State, p, k))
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
    for ball in house.slice_balls(human) {
        let actions = actions_of(ball);
        old.fill([0.0; 3]);
        for k in 1..=max_steps as usize {
            let layers = Layers { same: &old, held: &held[(k - 1) * slice..][..slice] };
            let pick = |i, p| choose(&actions, ball, k as u32, i, p);
            chain_slice(house, &laws, layers, human, ball, &mut next, &mut scratch, pick);
            std::mem::swap(&mut old, &mut next);
        }
        let weight = 1.0 / house.start_choices(human) as f64;
        let mut sum = StartSum::default();
        for (i, v) in old.iter().enumerate() {
            let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
            if house.is_valid_start(p) {
                for (total, x) in sum.sum.iter_mut().zip(v) {
                    *total += x * weight;
                }
                sum.count += weight;
            }
        }
        sums.push(sum);
        for (n, start) in layout_starts.iter().enumerate() {
            if start.human == human && start.ball == ball {
                at_layout.push((n, old[start.obstacle as usize * free + start.robot as usize]));
            }
        }
    }
    HumanChain { sums, layout: at_layout }
}

/// The mean of `ends`, the ends from each of the layout's equally likely starts
/// ([`House::layout_starts`]), if it has a start.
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
    let free = house.free_cells().len();
    let Scratch { prepared, after } = scratch;
    prepare(house, ball, [0.0, 1.0, 0.0], |holding, at| old.at(holding, at), prepared);
    for obstacle in 0..house.set_count() {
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
            if !house.is_live(p) {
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
    let free = house.free_cells().len() as u32;
    let groups: Vec<(u32, u32)> = (0..free).flat_map(|h| (0..house.held()).map(move |b| (h, b))).collect();
    let per_group: Vec<([f64; 3], u64)> = groups
        .par_iter()
        .map(|&(human, ball)| {
            let mut sum = [0.0; 3];
            let mut count = 0;
            let mut mass = vec![0.0; house.set_count()];
            // A start's choices of destinations (SPEC §10) share its weight; 1 without
            // the goal walk.
            let choices = house.start_choices(human);
            let weight = 1.0 / choices as f64;
            for robot in 0..free {
                let mut n = 0u64;
                for obstacle in 0..house.set_count() as u64 {
                    let valid = house.is_valid_start(Parts { robot, obstacle, human, ball });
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
    let ends: Vec<[f64; 3]> = (house.layout_starts().iter())
        .map(|&p| {
            let mut mass = vec![0.0; house.set_count()];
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
            if *m != 0.0 && house.set_has(set as u64, robot as u32) {
                ends[1] += *m;
                *m = 0.0;
            }
        }
    };
    for step in 0..max_steps {
        let p = Parts { robot: robot as u32, obstacle: 0, human: start.human, ball };
        let action = controller.choose(house, &mut memory, 0, p, max_steps - step, &mut rng);
        robot = house.robot_target(robot as u32, action) as usize;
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
            house.obstacle_law_passing(start.human, set as u64, &mut law, &mut passes);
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

    use crate::Solver;
}
