//! The optimal solver: finite-horizon dynamic programming over the exact model for
//! the highest probability of success within `max_steps` steps, from every state.

use rayon::prelude::*;

use crate::dp::backup::{HumanLaws, Layers, Leads, Slice, StepEnds, obstacles_half, prepare};
use crate::{Action, House, Parts, State};

/// Finite-horizon value iteration over a house.
#[derive(Debug, Clone, Copy)]
pub struct Solver<'h> {
    house: &'h House,
}

/// The solver's result for one horizon.
#[derive(Debug, Clone)]
pub struct Solution {
    max_steps: u32,
    values: Vec<f64>,
    actions: Vec<u8>,
    /// `policy[k - 1][state]`: the optimal action with `k` steps to go (kept on request).
    policy: Vec<Vec<u8>>,
    success_uniform: f64,
    success_start: Option<f64>,
}

impl<'h> Solver<'h> {
    /// A solver for `house`.
    pub fn new(house: &'h House) -> Self {
        Self { house }
    }

    /// The best success probability within `max_steps` steps from every state, and
    /// the action that reaches it at the first step. Parallel over the slices of fixed
    /// human and ball (rayon's global pool).
    ///
    /// Only *live* states (robot, obstacle and human apart, an unheld ball apart from
    /// the robot and the human) are computed: no step leads from a live state to
    /// another kind, and the others hold 0.
    pub fn solve(&self, max_steps: u32) -> Solution {
        self.solve_inner(max_steps, false)
    }

    /// As [`Solver::solve`], and also keeps the optimal action for every number of
    /// steps to go (one byte per state and step: 158 MB for the default house at 100
    /// steps), so that [`Solution::action_with`] plays the exact optimal policy.
    pub fn solve_with_policy(&self, max_steps: u32) -> Solution {
        self.solve_inner(max_steps, true)
    }

    fn solve_inner(&self, max_steps: u32, keep: bool) -> Solution {
        let house = self.house;
        let slice = house.states().slice_states();
        let balls = house.grid().held() as usize + 1;
        let mut values = vec![0.0f64; house.states().count()];
        let mut next = vec![0.0f64; house.states().count()];
        let mut actions = vec![0u8; house.states().count()];
        let mut policy = Vec::new();
        // The kept policy's cost (see `Cost`) with 0 steps to go: a timeout, 1.
        let states_if_kept = if keep { house.states().count() } else { 0 };
        let mut steps = vec![1.0f32; states_if_kept];
        let mut steps_next = vec![1.0f32; states_if_kept];
        let laws: Vec<HumanLaws> = (0..house.grid().free_cells().len() as u32)
            .into_par_iter()
            .map(|human| HumanLaws::new(house, house.walk(), human))
            .collect();
        for step in 0..max_steps {
            let last = keep || step + 1 == max_steps;
            let old = &values;
            let old_steps = &steps;
            let slice_of = |chunk: usize| ((chunk / balls) as u32, (chunk % balls) as u32);
            let outs = next.par_chunks_mut(slice).zip(actions.par_chunks_mut(slice)).enumerate();
            if keep {
                outs.zip(steps_next.par_chunks_mut(slice)).for_each(|((chunk, (out, acts)), steps_out)| {
                    let (human, ball) = slice_of(chunk);
                    let laws = &laws[human as usize];
                    let cost =
                        Cost { old: dense_layers(house, old_steps, human, ball), out: steps_out, to_go: step + 1 };
                    let old = dense_layers(house, old, human, ball);
                    let leads = Leads::new(house, human, ball);
                    backup_slice(&Slice { house, laws, leads: &leads }, old, out, Some(acts), Some(cost));
                });
            } else {
                outs.for_each(|(chunk, (out, acts))| {
                    let (human, ball) = slice_of(chunk);
                    let laws = &laws[human as usize];
                    let old = dense_layers(house, old, human, ball);
                    let leads = Leads::new(house, human, ball);
                    backup_slice(&Slice { house, laws, leads: &leads }, old, out, last.then_some(acts), None);
                });
            }
            std::mem::swap(&mut values, &mut next);
            std::mem::swap(&mut steps, &mut steps_next);
            if keep {
                policy.push(actions.clone());
            }
        }
        let mut total = UniformSum::default();
        for (chunk, slice_values) in values.chunks(slice).enumerate() {
            let (human, ball) = ((chunk / balls) as u32, (chunk % balls) as u32);
            total.add(valid_start_sum(house, human, ball, slice_values));
        }
        let success_start = house.starts().layout_start_value(|p| values[house.states().index(p) as usize]);
        Solution { max_steps, values, actions, policy, success_uniform: total.mean(), success_start }
    }
}

/// The layers of the slice of `human` and `ball` in a whole table `all`.
fn dense_layers<'a, V>(house: &House, all: &'a [V], human: u32, ball: u32) -> Layers<'a, V> {
    let slice = house.states().slice_states();
    Layers {
        same: &all[house.states().slice_start(human, ball) as usize..][..slice],
        held: &all[house.states().slice_start(human, house.grid().held()) as usize..][..slice],
    }
}

/// The values of the valid starts of some slices, summed: the mean over the uniform
/// start distribution is `sum / count`. The whole-table solver and the slice solver
/// add the same per-slice sums in the same (human, ball) order, so that they give the
/// same bits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct UniformSum {
    pub(crate) sum: f64,
    pub(crate) count: u64,
}

impl UniformSum {
    /// Adds another slice's sum.
    pub(crate) fn add(&mut self, other: UniformSum) {
        self.sum += other.sum;
        self.count += other.count;
    }

    /// The mean (NaN over no start).
    pub(crate) fn mean(&self) -> f64 {
        self.sum / self.count as f64
    }
}

/// The sum of `values` (the slice of `human` and `ball`, slice-local) over its valid
/// starts, in slice order.
pub(crate) fn valid_start_sum(house: &House, human: u32, ball: u32, values: &[f64]) -> UniformSum {
    let mut total = UniformSum::default();
    if ball == house.grid().held() {
        return total;
    }
    let free = house.grid().free_cells().len();
    for (i, &v) in values.iter().enumerate() {
        let p = Parts { robot: (i % free) as u32, obstacle: (i / free) as u64, human, ball };
        if house.starts().is_valid_start(p) {
            total.sum += v;
            total.count += 1;
        }
    }
    // With the goal walk each start of cells is as many equally likely states as it
    // has choices of destinations (SPEC §10): their mean is its value. (1 otherwise:
    // the same bits.)
    let choices = house.starts().start_choices(human);
    total.sum /= choices as f64;
    total.count /= choices;
    total
}

/// Two actions whose success probabilities differ by less than this are equally good
/// to the policy kept by [`Solver::solve_with_policy`], which then takes the cheaper
/// one (see [`Cost`]). Rounding alone makes values near 1 differ by about 1e-16 a step.
const TIE: f64 = 1e-12;

/// The second criterion of a kept policy, among actions of the same success
/// probability: the expected *cost* with `to_go` steps to go, where a success at step
/// `t` costs `t`, a timeout costs `to_go + 1` and a collision or meeting the human
/// empty-handed costs `to_go + 2`. So the policy takes the fastest way to succeed and
/// never fails on purpose, even where success is out of reach. `old` holds the costs
/// with one step fewer to go, `out` receives this step's.
pub(crate) struct Cost<'a> {
    pub(crate) old: Layers<'a, f32>,
    pub(crate) out: &'a mut [f32],
    pub(crate) to_go: u32,
}

/// One Bellman backup of the phase `slice` (its human and ball; its values `out`, local
/// to the slice), from the values `old` of this slice and of its human's held phase.
///
/// This is [`House::transitions_of`] unrolled for a whole slice: the robot's half of
/// SPEC §3 ([`House::robot_half`]) then the mean over the obstacles' next sets
/// ([`obstacles_half`], once per set and cell the robot moved to), reading the old
/// values of this slice or of the human's held phase, by the laws of that human. Building a `Transitions` per
/// (state, action) cost 3x more; the test `matches_the_exact_model` holds the two to
/// the same numbers.
///
/// Without `cost` the action kept is the first with the highest value (lowest id on
/// ties); with it, the cheapest among those within [`TIE`] of the highest.
pub(crate) fn backup_slice(
    slice: &Slice<'_>,
    old: Layers<'_, f64>,
    out: &mut [f64],
    mut acts: Option<&mut [u8]>,
    mut cost: Option<Cost<'_>>,
) {
    let Slice { house, laws, leads } = *slice;
    let (human, ball) = (leads.human, leads.ball);
    let free = house.grid().free_cells().len();
    let mut i = 0;
    let mut after = vec![0.0f64; free];
    let mut prepared = vec![0.0f64; house.states().slice_states()];
    prepare(house, ball, 0.0, |holding, at| old.at(holding, at), &mut prepared);
    let (mut after_cost, mut prepared_cost) = (Vec::new(), Vec::new());
    if let Some(c) = cost.as_ref() {
        after_cost = vec![0.0f32; free];
        prepared_cost = vec![0.0f32; house.states().slice_states()];
        let fail = c.to_go as f32 + 2.0;
        prepare(house, ball, fail, |holding, at| 1.0 + c.old.at(holding, at), &mut prepared_cost);
    }
    for obstacle in 0..house.sets().set_count() {
        let set = obstacle as u64;
        obstacles_half(house, human, set, laws, &prepared, 0.0, &mut after);
        if let Some(c) = cost.as_ref() {
            obstacles_half(house, human, set, laws, &prepared_cost, c.to_go as f32 + 2.0, &mut after_cost);
        }
        for _ in 0..free {
            let values = leads.values(i, &SUCCESS_ENDS, &after);
            let (mut best, mut best_action) = (0.0f64, 0u8);
            let value = values.unwrap_or([0.0; 4]);
            if values.is_some() {
                best = f64::NEG_INFINITY;
                for (a, &v) in value.iter().enumerate() {
                    if v > best {
                        best = v;
                        best_action = a as u8;
                    }
                }
            }
            if let Some(c) = cost.as_mut() {
                let fail = c.to_go as f32 + 2.0;
                let costs = StepEnds { success: 1.0, collision: fail, empty_handed: fail };
                let mut cheapest = f32::INFINITY;
                if values.is_some() {
                    for (a, &to) in leads.to[i].iter().enumerate() {
                        if value[a] < best - TIE {
                            continue;
                        }
                        let e = costs.of(to, &after_cost);
                        if e < cheapest {
                            cheapest = e;
                            best_action = a as u8;
                        }
                    }
                }
                c.out[i] = if values.is_some() { cheapest } else { 1.0 };
            }
            out[i] = best;
            if let Some(acts) = acts.as_deref_mut() {
                acts[i] = best_action;
            }
            i += 1;
        }
    }
}

/// What each end of a step is worth to the success probability.
const SUCCESS_ENDS: StepEnds<f64> = StepEnds { success: 1.0, collision: 0.0, empty_handed: 0.0 };

impl Solution {
    /// The horizon solved for.
    pub fn max_steps(&self) -> u32 {
        self.max_steps
    }

    /// The best success probability within `max_steps` steps from `state`.
    pub fn value(&self, state: State) -> f64 {
        self.values[state as usize]
    }

    /// The values of all states (0 for states that cannot occur).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The optimal first action from `state` with `max_steps` steps to go; ties go to
    /// the lowest action id.
    pub fn action(&self, state: State) -> Action {
        Action::from_id(self.actions[state as usize]).unwrap_or(Action::Up)
    }

    /// The optimal action from `state` with `steps_left` steps to go (1..=max_steps),
    /// if the solution kept its policy ([`Solver::solve_with_policy`]).
    ///
    /// Why this exists: with many steps to go, several actions reach the same value up
    /// to rounding, so the first-step action played at every step can loop until the
    /// time runs out; the optimal policy of a finite horizon depends on the time left.
    pub fn action_with(&self, state: State, steps_left: u32) -> Option<Action> {
        let k = steps_left.checked_sub(1)? as usize;
        self.policy.get(k).and_then(|p| Action::from_id(p[state as usize]))
    }

    /// The best success probability from the uniform start distribution (the mean over
    /// all valid starts).
    pub fn success_uniform(&self) -> f64 {
        self.success_uniform
    }

    /// The best success probability from the layout's start, if it has one.
    pub fn success_start(&self) -> Option<f64> {
        self.success_start
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn horizon_one_is_one_step_success() {
        // With one step, only a robot next to the human while holding the ball (or
        // grasping on the way) succeeds.
        let house = House::default();
        let solution = Solver::new(&house).solve(1);
        let s = crate::Situation::at((4, 2), (0, 0), (4, 3), None);
        let state = house.situations().encode(&s).unwrap();
        assert_eq!(solution.value(state), 1.0);
        assert_eq!(solution.action(state), Action::Down);
        assert_eq!(solution.success_start(), Some(0.0));
    }

    /// The same finite-horizon DP written plainly on [`House::transitions`].
    fn reference(house: &House, max_steps: u32) -> Vec<f64> {
        let n = house.states().count();
        let mut v = vec![0.0; n];
        for _ in 0..max_steps {
            let mut next = vec![0.0; n];
            for s in 0..n as State {
                if !house.situations().is_live(house.states().parts_of(s)) {
                    continue;
                }
                next[s as usize] = Action::ALL
                    .iter()
                    .map(|&a| {
                        let t = house.transitions(s, a);
                        t.success + t.next().iter().map(|&(n, q)| q * v[n as usize]).sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
            }
            v = next;
        }
        v
    }

    #[test]
    fn matches_the_exact_model() {
        let house = House::from_toml(
            "width = 5\nheight = 3\n[[furniture]]\nname='t'\ncells=[[4,2],[2,1]]\n[[furniture]]\nname='b'\ncells=[[0,0]]\n",
        )
        .unwrap();
        let solution = Solver::new(&house).solve(6);
        let expect = reference(&house, 6);
        for (s, (a, b)) in solution.values().iter().zip(&expect).enumerate() {
            assert!((a - b).abs() < 1e-12, "state {s}: {a} vs {b}");
        }
    }

    #[test]
    fn matches_the_exact_model_of_the_walks_that_remember() {
        // SPEC §10: the backups over configurations (cells, headings, destinations) are
        // the plain dynamic program over the exact transitions.
        let small = "width = 4\nheight = 3\n[[furniture]]\nname='t'\ncells=[[1,1]]\n[obstacles]\nstay = 0.2\n";
        for walk in [
            "walk = 'heading'\nkeep = 0.6\n",
            "walk = 'goal'\ndestinations = [[0, 0], [3, 2], [2, 0]]\nrationality = 1.5\n",
        ] {
            let house = House::from_toml(&format!("{small}{walk}")).unwrap();
            let solution = Solver::new(&house).solve(5);
            let expect = reference(&house, 5);
            for (s, (a, b)) in solution.values().iter().zip(&expect).enumerate() {
                assert!((a - b).abs() < 1e-12, "{walk}: state {s}: {a} vs {b}");
            }
            assert!(solution.success_uniform() > 0.0, "{walk}");
        }
    }

    #[test]
    fn values_grow_with_the_horizon() {
        let house = House::from_toml("width = 4\nheight = 3\n[[furniture]]\nname='t'\ncells=[[3,2]]\n").unwrap();
        let short = Solver::new(&house).solve(3);
        let long = Solver::new(&house).solve(12);
        for (a, b) in short.values().iter().zip(long.values()) {
            assert!(b + 1e-12 >= *a);
        }
        assert!(long.success_uniform() > short.success_uniform());
    }
}
