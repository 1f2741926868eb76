//! The exact transition model: for a state and an action, every outcome of SPEC §3
//! with its probability. The solver, the tests and the Python environment use it; the
//! sampled [`House::step`] must agree with it.

use crate::Action;
use crate::Outcome;
use crate::{House, Parts, State};

/// Every outcome of one (state, action): terminal probabilities and the next states
/// (one per set the obstacles can move to without hitting the robot). Probabilities
/// sum to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Transitions<T = State> {
    /// Probability of success.
    pub success: f64,
    /// Probability of a collision (the robot's move, or the obstacle's).
    pub collision: f64,
    /// Probability of meeting the human without the ball.
    pub empty_handed: f64,
    next: Vec<(T, f64)>,
}

impl Transitions {
    /// The non-terminal next states, each with its probability; all distinct.
    pub fn next(&self) -> &[(State, f64)] {
        &self.next
    }

    /// The probability of `outcome`.
    pub fn terminal(&self, outcome: Outcome) -> f64 {
        match outcome {
            Outcome::Success => self.success,
            Outcome::Collision => self.collision,
            Outcome::EmptyHanded => self.empty_handed,
        }
    }
}

impl<T> Transitions<T> {
    fn end(outcome: Outcome) -> Transitions<T> {
        let mut t = Transitions { success: 0.0, collision: 0.0, empty_handed: 0.0, next: Vec::new() };
        match outcome {
            Outcome::Success => t.success = 1.0,
            Outcome::Collision => t.collision = 1.0,
            Outcome::EmptyHanded => t.empty_handed = 1.0,
        }
        t
    }
}

impl House {
    /// The exact outcomes of `action` from the situation `p`.
    #[inline]
    pub fn transitions_of(&self, p: Parts, action: Action) -> Transitions {
        self.outcomes_of(p, action, |next| self.states().index(next))
    }

    /// The exact outcomes of `action` from the situation `p`, the next states as
    /// indices: [`House::transitions_of`] for a house of any size, past the dense
    /// index too. `(terminal, next)`: the probabilities of success, collision and
    /// meeting the human empty-handed, then each next state with its probability.
    pub fn next_parts_of(&self, p: Parts, action: Action) -> ([f64; 3], Vec<(Parts, f64)>) {
        let t = self.outcomes_of(p, action, |next| next);
        ([t.success, t.collision, t.empty_handed], t.next)
    }

    /// The exact outcomes of `action` from `p`, each next state named by `name`.
    #[inline]
    fn outcomes_of<T>(&self, p: Parts, action: Action, name: impl Fn(Parts) -> T) -> Transitions<T> {
        let p = match self.robot_half(p, action) {
            Ok(p) => p,
            Err(outcome) => return Transitions::end(outcome),
        };
        let (mut law, mut passes) = (Vec::new(), Vec::new());
        self.turns().obstacle_law_passing(p.human, p.obstacle, &mut law, &mut passes);
        let mut t =
            Transitions { success: 0.0, collision: 0.0, empty_handed: 0.0, next: Vec::with_capacity(law.len()) };
        for (obstacle, share) in law {
            if self.bodies().set_has(obstacle, p.robot) {
                t.collision += share;
                continue;
            }
            // SPEC §11: the paths to this configuration on which a body passed over
            // the robot collide.
            let passed: f64 =
                passes.iter().filter(|q| q.next == obstacle && u32::from(q.cell) == p.robot).map(|q| q.share).sum();
            t.collision += passed;
            if share - passed > share * 1e-12 {
                t.next.push((name(Parts { obstacle, ..p }), share - passed));
            }
        }
        t
    }

    /// The exact outcomes of `action` from dense state `state`.
    pub fn transitions(&self, state: State, action: Action) -> Transitions {
        self.transitions_of(self.states().parts_of(state), action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Step;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn probabilities_sum_to_one_and_next_states_are_distinct() {
        let house = House::default();
        for state in (0..house.states().count() as State).step_by(97) {
            for a in Action::ALL {
                let t = house.transitions(state, a);
                let total = t.success + t.collision + t.empty_handed + t.next().iter().map(|n| n.1).sum::<f64>();
                assert!((total - 1.0).abs() < 1e-12);
                for (i, x) in t.next().iter().enumerate() {
                    assert!(t.next()[..i].iter().all(|y| y.0 != x.0));
                }
            }
        }
    }

    /// The sampled step and the exact model agree: over 600 random live (state,
    /// action) pairs, 3,000 draws each, every outcome's count is within 5 standard
    /// deviations of its exact expectation, and no outcome outside the model occurs.
    #[test]
    fn sampled_step_agrees_with_the_exact_model() {
        sampled_step_agrees(&House::default(), 2024);
    }

    #[test]
    fn a_lazy_obstacles_sampled_step_agrees_with_the_exact_model() {
        let house = House::from_toml(include_str!("../../layouts/lazy-obstacle.toml")).unwrap();
        assert_eq!(house.stay(), 0.25);
        sampled_step_agrees(&house, 7);
        // Where the obstacle can move, it stays with probability p and moves to each of
        // its n cells with (1 - p) / n; boxed in, it stays.
        let p = house.start_parts().unwrap();
        let t = house.transitions_of(p, Action::Right);
        let mut shares: Vec<f64> = t.next().iter().map(|n| n.1).collect();
        shares.sort_by(f64::total_cmp);
        assert_eq!(shares, [0.1875, 0.1875, 0.1875, 0.1875, 0.25]);
    }

    #[test]
    fn a_house_that_never_stays_draws_as_spec_3() {
        // `stay = 0` written out is the default house, draw for draw.
        let text = include_str!("../../layouts/default.toml").replace("[start]", "[obstacles]\nstay = 0.0\n\n[start]");
        let zero = House::from_toml(&text).unwrap();
        let default = House::default();
        let (mut a, mut b) = (Pcg64Mcg::seed_from_u64(3), Pcg64Mcg::seed_from_u64(3));
        let p = default.start_parts().unwrap();
        for action in Action::ALL.iter().cycle().take(400) {
            assert_eq!(zero.step(p, *action, &mut a), default.step(p, *action, &mut b));
        }
        assert_eq!(a.random::<u64>(), b.random::<u64>());
    }

    #[test]
    fn several_obstacles_sampled_step_agrees_with_the_exact_model() {
        let text = include_str!("../../layouts/two-obstacles.toml");
        sampled_step_agrees(&House::from_toml(text).unwrap(), 11);
        let lazy = text.replace("[obstacles]\n", "[obstacles]\nstay = 0.25\n");
        sampled_step_agrees(&House::from_toml(&lazy).unwrap(), 12);
        let three = include_str!("../../layouts/default.toml").split("[start]").next().unwrap().to_owned();
        sampled_step_agrees(&House::from_toml(&format!("{three}[obstacles]\ncount = 3\n")).unwrap(), 13);
    }

    #[test]
    fn the_walks_that_remember_sample_the_exact_model() {
        // SPEC §10: the sampled step's next configurations (cells, headings and
        // destinations) follow the exact model's.
        for (text, seed) in [
            (include_str!("../../layouts/people-heading.toml"), 21),
            (include_str!("../../layouts/people-goal.toml"), 22),
            // SPEC §11: a 3 x 3 body that makes two moves a step (bodies that pass over
            // the robot collide).
            (include_str!("../../layouts/body-studio.toml"), 23),
        ] {
            sampled_step_agrees(&House::from_toml(text).unwrap(), seed);
        }
    }

    /// Over 600 random live (state, action) pairs of `house`, 3,000 draws each.
    fn sampled_step_agrees(house: &House, seed: u64) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let draws = 3000u32;
        let mut checked = 0;
        while checked < 600 {
            let state = rng.random_range(0..house.states().count() as State);
            let p = house.states().parts_of(state);
            if !house.situations().is_live(p) {
                continue;
            }
            checked += 1;
            let a = Action::ALL[checked % 4];
            let t = house.transitions_of(p, a);
            let mut ends = [0u32; 3];
            let mut next = vec![0u32; t.next().len()];
            for _ in 0..draws {
                match house.step(p, a, &mut rng) {
                    Step::End(o) => ends[o as usize] += 1,
                    Step::Continue(n) => {
                        let i = t.next().iter().position(|x| x.0 == house.states().index(n));
                        next[i.expect("a next state outside the exact model")] += 1;
                    }
                }
            }
            let probs = [t.success, t.collision, t.empty_handed];
            let observed = ends.iter().zip(probs).chain(next.iter().zip(t.next().iter().map(|x| x.1)));
            for (&count, prob) in observed {
                let n = f64::from(draws);
                let sd = (n * prob * (1.0 - prob)).sqrt();
                assert!(
                    (f64::from(count) - n * prob).abs() <= 5.0 * sd + 1e-9,
                    "state {state} {a}: {count} vs p={prob}"
                );
            }
        }
    }
}
