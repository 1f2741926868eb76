//! Greedy evaluation of a policy on fresh episodes with a fixed seed.

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::episode::{End, Policy};
use crate::geometry::Action;
use crate::house::{House, Parts, State};
use crate::start::StartDistribution;
use crate::step::Outcome;
use crate::train::RunRng;

/// The default evaluation seed: every evaluation of the same policy with the same
/// settings plays the same episodes.
pub const EVAL_SEED: u64 = 0x4845_5641_4C00_0001;

/// Counts from evaluating a policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Evaluation {
    /// Episodes played.
    pub episodes: u64,
    /// Episodes that succeeded.
    pub success: u64,
    /// Episodes that collided.
    pub collision: u64,
    /// Episodes that met the human empty-handed.
    pub empty_handed: u64,
    /// Episodes truncated at `max_steps`.
    pub timeout: u64,
    /// Steps of all episodes.
    pub steps: u64,
    /// Steps of the successful episodes.
    pub success_steps: u64,
}

impl Evaluation {
    /// Fraction of episodes that succeeded.
    pub fn success_rate(&self) -> f64 {
        self.share(self.success)
    }
    /// Fraction of episodes that collided.
    pub fn collision_rate(&self) -> f64 {
        self.share(self.collision)
    }
    /// Fraction of episodes that ended empty-handed.
    pub fn empty_handed_rate(&self) -> f64 {
        self.share(self.empty_handed)
    }
    /// Fraction of episodes that timed out.
    pub fn timeout_rate(&self) -> f64 {
        self.share(self.timeout)
    }
    /// Mean steps of the successful episodes (0 without any).
    pub fn mean_success_steps(&self) -> f64 {
        if self.success == 0 { 0.0 } else { self.success_steps as f64 / self.success as f64 }
    }
    fn share(&self, n: u64) -> f64 {
        if self.episodes == 0 { 0.0 } else { n as f64 / self.episodes as f64 }
    }
}

/// Plays `episodes` episodes from `start` with the deterministic `policy`, seeded with
/// `seed`, and counts how they end.
pub fn evaluate<F>(
    house: &House,
    start: StartDistribution,
    max_steps: u32,
    episodes: u64,
    seed: u64,
    mut policy: F,
) -> Evaluation
where
    F: FnMut(State, Parts) -> Action,
{
    let mut rng = RunRng::seed_from_u64(seed);
    let mut agent = Policy(|_: &mut RunRng, s, p| policy(s, p));
    let mut e = Evaluation::default();
    for _ in 0..episodes {
        let p = start.sample(house, &mut rng);
        let episode = house.play(p, max_steps, &mut rng, &mut agent);
        e.episodes += 1;
        e.steps += u64::from(episode.steps);
        match episode.end {
            End::Outcome(Outcome::Success) => {
                e.success += 1;
                e.success_steps += u64::from(episode.steps);
            }
            End::Outcome(Outcome::Collision) => e.collision += 1,
            End::Outcome(Outcome::EmptyHanded) => e.empty_handed += 1,
            End::Timeout => e.timeout += 1,
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::Solver;

    /// A corridor where the obstacle is boxed in by the human: always moving left
    /// grasps the ball and delivers it in 3 steps, every time.
    const CORRIDOR: &str =
        "width = 5\nheight = 1\n[start]\nrobot = [4, 0]\nobstacle = [0, 0]\nhuman = [1, 0]\nball = [3, 0]\n";

    #[test]
    fn a_sure_policy_always_succeeds() {
        let house = House::from_toml(CORRIDOR).unwrap();
        let e = evaluate(&house, StartDistribution::Layout, 100, 50, EVAL_SEED, |_, _| Action::Left);
        assert_eq!((e.episodes, e.success, e.steps, e.success_steps), (50, 50, 150, 150));
        assert_eq!(e.mean_success_steps(), 3.0);
        let short = evaluate(&house, StartDistribution::Layout, 2, 50, EVAL_SEED, |_, _| Action::Left);
        assert_eq!((short.timeout, short.timeout_rate()), (50, 1.0));
        let wrong = evaluate(&house, StartDistribution::Layout, 100, 50, EVAL_SEED, |_, _| Action::Right);
        assert_eq!(wrong.timeout, 50, "bumping on the wall forever times out");
    }

    #[test]
    fn evaluation_is_reproducible_and_counts_every_episode() {
        let house = House::default();
        let solution = Solver::new(&house).solve(20);
        let policy = |s, _| solution.action(s);
        let e = evaluate(&house, StartDistribution::Uniform, 100, 5_000, EVAL_SEED, policy);
        assert_eq!(e.success + e.collision + e.empty_handed + e.timeout, e.episodes);
        assert_eq!(e, evaluate(&house, StartDistribution::Uniform, 100, 5_000, EVAL_SEED, policy));
        assert_ne!(e, evaluate(&house, StartDistribution::Uniform, 100, 5_000, EVAL_SEED + 1, policy));
    }
}
