//! The exact transition model: for a state and an action, every outcome of SPEC §3
//! with its probability. The solver, the tests and the Python environment use it; the
//! sampled [`House::step`] must agree with it.

use crate::geometry::Action;
use crate::house::{House, Parts, State};
use crate::step::Outcome;

/// Every outcome of one (state, action): terminal probabilities and up to four next
/// states (one per obstacle move that does not hit the robot). Probabilities sum to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transitions {
    /// Probability of success.
    pub success: f64,
    /// Probability of a collision (the robot's move, or the obstacle's).
    pub collision: f64,
    /// Probability of meeting the human without the ball.
    pub empty_handed: f64,
    next: [(State, f64); 4],
    len: u8,
}

impl Transitions {
    /// The non-terminal next states, each with its probability; all distinct.
    pub fn next(&self) -> &[(State, f64)] {
        &self.next[..self.len as usize]
    }

    /// The probability of `outcome`.
    pub fn terminal(&self, outcome: Outcome) -> f64 {
        match outcome {
            Outcome::Success => self.success,
            Outcome::Collision => self.collision,
            Outcome::EmptyHanded => self.empty_handed,
        }
    }

    fn end(outcome: Outcome) -> Transitions {
        let mut t = Transitions { success: 0.0, collision: 0.0, empty_handed: 0.0, next: [(0, 0.0); 4], len: 0 };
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
        let p = match self.robot_phase(p, action) {
            Ok(p) => p,
            Err(outcome) => return Transitions::end(outcome),
        };
        let free = self.free_cells().len();
        let moves = &self.obstacle_moves[p.human as usize * free + p.obstacle as usize];
        let mut t = Transitions { success: 0.0, collision: 0.0, empty_handed: 0.0, next: [(0, 0.0); 4], len: 0 };
        if moves.len == 0 {
            t.next[0] = (self.index(p), 1.0);
            t.len = 1;
            return t;
        }
        let share = 1.0 / f64::from(moves.len);
        for &to in &moves.to[..moves.len as usize] {
            let obstacle = u32::from(to);
            if obstacle == p.robot {
                t.collision += share;
            } else {
                t.next[t.len as usize] = (self.index(Parts { obstacle, ..p }), share);
                t.len += 1;
            }
        }
        t
    }

    /// The exact outcomes of `action` from dense state `state`.
    pub fn transitions(&self, state: State, action: Action) -> Transitions {
        self.transitions_of(self.parts_of(state), action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::Step;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn probabilities_sum_to_one_and_next_states_are_distinct() {
        let house = House::default();
        for state in (0..house.state_count() as State).step_by(97) {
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
        let house = House::default();
        let mut rng = Pcg64Mcg::seed_from_u64(2024);
        let draws = 3000u32;
        let mut checked = 0;
        while checked < 600 {
            let state = rng.random_range(0..house.state_count() as State);
            let p = house.parts_of(state);
            if !house.is_live(p) {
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
                        let i = t.next().iter().position(|x| x.0 == house.index(n));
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
