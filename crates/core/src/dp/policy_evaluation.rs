//! Exact evaluation: a policy's outcome probabilities within `max_steps` steps, by
//! dynamic programming on the Markov chain it makes of the exact model, with no
//! sampling noise.

use rand::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;

use crate::dp::backup::{obstacles_half, prepare};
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
/// steps. Parallel over slices (rayon's current pool); the result is the same bits
/// whatever the thread count.
///
/// Every controller but `astar` chooses from the state and the steps left, so its
/// chain is solved backwards over the whole state space (one sweep per step, about
/// 1.6 M states for the default house). `astar` follows a plan fixed at the start, so
/// for each (robot, human, ball) start the obstacle's distribution is carried forward
/// along the plan instead.
pub fn exact_evaluate(house: &House, controller: &Controller<'_>, max_steps: u32) -> ExactEvaluation {
    match controller {
        Controller::Baseline(Baseline::Astar) => open_loop(house, controller, max_steps),
        _ => markov_chain(house, controller, max_steps),
    }
}

/// Action code for "each action with probability 1/4" in a fixed action table.
const UNIFORM: u8 = 4;

fn markov_chain(house: &House, controller: &Controller<'_>, max_steps: u32) -> ExactEvaluation {
    let slice = house.set_count() * house.free_cells().len();
    let n = house.state_count();
    let code = |c: Choice| match c {
        Choice::Act(a) => a as u8,
        Choice::Uniform => UNIFORM,
    };
    // Controllers that ignore the steps left choose once per state, not once per sweep.
    let fixed: Option<Vec<u8>> = (!matches!(controller, Controller::Optimal(_))).then(|| {
        (0..n as State)
            .into_par_iter()
            .map(|s| {
                let p = house.parts_of(s);
                if house.is_live(p) { code(controller.markov(house, s, p, max_steps)) } else { 0 }
            })
            .collect()
    });
    // The obstacles' law from each (human, configuration), the same in every sweep and
    // for every ball: computed once (a few entries a configuration, small beside the
    // layers: `free * sets` laws against `free^2 * sets * balls` states).
    let sets = house.set_count();
    let laws: Vec<Vec<(u32, f64)>> = (0..house.free_cells().len() * sets)
        .into_par_iter()
        .map(|i| {
            let mut law = Vec::new();
            house.obstacle_law((i / sets) as u32, (i % sets) as u32, &mut law);
            law
        })
        .collect();
    let mut values = vec![[0.0f64; 3]; n];
    let mut next = vec![[0.0f64; 3]; n];
    let balls = house.held() as usize + 1;
    for k in 1..=max_steps {
        let old = &values;
        next.par_chunks_mut(slice).enumerate().for_each(|(chunk, out)| {
            let (human, ball) = ((chunk / balls) as u32, (chunk % balls) as u32);
            let choose = |state: State, p: Parts| match &fixed {
                Some(actions) => actions[state as usize],
                None => code(controller.markov(house, state, p, k)),
            };
            chain_slice(house, old, human, ball, &laws[human as usize * sets..][..sets], out, choose);
        });
        std::mem::swap(&mut values, &mut next);
    }
    let mut sum = [0.0; 3];
    let mut count = 0.0f64;
    for (state, v) in values.iter().enumerate() {
        let p = house.parts_of(state as State);
        if house.is_valid_start(p) {
            // A start's choices of destinations (SPEC §10) share its weight; 1 without
            // the goal walk.
            let weight = 1.0 / house.start_choices(p.human) as f64;
            for j in 0..3 {
                sum[j] += v[j] * weight;
            }
            count += weight;
        }
    }
    let uniform = Ends::from_terminal(sum.map(|x| x / count));
    let layout = layout_mean(house, |p| values[house.index(p) as usize]);
    ExactEvaluation { uniform, layout }
}

/// The mean of `ends` over the layout's equally likely starts ([`House::layout_starts`]),
/// if it has a start.
fn layout_mean(house: &House, mut ends: impl FnMut(Parts) -> [f64; 3]) -> Option<Rates> {
    let starts = house.layout_starts();
    if starts.is_empty() {
        return None;
    }
    let mut sum = [0.0; 3];
    for &p in &starts {
        let e = ends(p);
        for j in 0..3 {
            sum[j] += e[j];
        }
    }
    // (One start: divided by 1, its own ends, the same bits.)
    let n = starts.len() as f64;
    Some(Ends::from_terminal(sum.map(|x| x / n)))
}

/// One sweep of the chain over the slice with this human and ball: for each live
/// state, the terminal probabilities of its action plus the old values of where it
/// leads: the robot's half ([`House::robot_half`]), then the mean over the obstacles'
/// next sets (`laws`, the human's law from each set; [`obstacles_half`], once per set
/// and cell the robot moved to), as the
/// optimum's backup; `the_optimal_policy_reaches_the_solvers_value` and the sampling
/// test hold it to the model.
fn chain_slice(
    house: &House,
    old: &[[f64; 3]],
    human: u32,
    ball: u32,
    laws: &[Vec<(u32, f64)>],
    out: &mut [[f64; 3]],
    choose: impl Fn(State, Parts) -> u8,
) {
    let free = house.free_cells().len();
    let held = house.held();
    let slice = house.set_count() * free;
    let old_same = &old[house.slice_start(human, ball) as usize..][..slice];
    let old_held = &old[house.slice_start(human, held) as usize..][..slice];
    let first = house.slice_start(human, ball);
    let next = |holding: bool, at: usize| if holding { old_held[at] } else { old_same[at] };
    let mut after = vec![[0.0f64; 3]; free];
    let mut prepared = vec![[0.0f64; 3]; slice];
    prepare(house, ball, [0.0, 1.0, 0.0], next, &mut prepared);
    for (obstacle, law) in laws.iter().enumerate() {
        let set = obstacle as u32;
        obstacles_half(house, human, set, law, &prepared, &mut after);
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
            let choice = choose(first + i as State, p);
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
                for obstacle in 0..house.set_count() as u32 {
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
    let layout = layout_mean(house, |p| {
        let mut mass = vec![0.0; house.set_count()];
        mass[p.obstacle as usize] = 1.0;
        carry(house, controller, p, &mut mass, max_steps)
    });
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
    let mut law = Vec::new();
    // The mass of the sets holding the robot's cell collides.
    let collide = |mass: &mut [f64], robot: usize, ends: &mut [f64; 3]| {
        for (set, m) in mass.iter_mut().enumerate() {
            if *m != 0.0 && house.set_has(set as u32, robot as u32) {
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
            house.obstacle_law(start.human, set as u32, &mut law);
            for &(to, share) in &law {
                moved[to as usize] += m * share;
            }
        }
        collide(&mut moved, robot, &mut ends);
        mass.copy_from_slice(&moved);
    }
    ends
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EvalQuery;
    use crate::StartDistribution;

    fn small() -> House {
        House::from_toml(
            "width = 5\nheight = 3\n[[furniture]]\nname='t'\ncells=[[4,2],[2,1]]\n[[furniture]]\nname='b'\ncells=[[0,0]]\n[start]\nrobot=[1,0]\nobstacle=[3,1]\nhuman=[0,2]\nball=[4,0]\n",
        )
        .unwrap()
    }

    #[test]
    fn the_optimal_policy_reaches_the_solvers_value() {
        let house = small();
        let solution = Solver::new(&house).solve(12);
        let optimal = Controller::baseline(&house, Baseline::Optimal, 12);
        let exact = exact_evaluate(&house, &optimal, 12);
        assert!((exact.uniform.success - solution.success_uniform()).abs() < 1e-12);
        assert!((exact.layout.unwrap().success - solution.success_start().unwrap()).abs() < 1e-12);
    }

    #[test]
    fn rates_sum_to_one_and_match_sampling() {
        let house = small();
        for b in Baseline::ALL {
            let c = Controller::baseline(&house, b, 30);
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
