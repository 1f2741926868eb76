//! Playing one episode: steps from a start until a terminal outcome or `max_steps`
//! (SPEC §3 step 7), with the action choice and the learning left to the caller.

use rand::Rng;

use crate::Action;
use crate::{House, Parts, State};
use crate::{Outcome, Step};

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum End {
    /// A terminal outcome.
    Outcome(Outcome),
    /// `max_steps` steps without a terminal outcome (truncation).
    Timeout,
}

/// One played episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Episode {
    /// How it ended.
    pub end: End,
    /// Steps taken (1..=max_steps).
    pub steps: u32,
}

/// Where a step led, as the learner sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// A terminal outcome: no bootstrap.
    End(Outcome),
    /// A non-terminal state, also after the last step of a truncated episode (the
    /// learner still bootstraps from it).
    State(State),
}

/// What acts in an episode: picks each action and sees each transition.
pub trait Agent<R: ?Sized> {
    /// The action to take in `state` (also given as `parts`).
    fn choose(&mut self, rng: &mut R, state: State, parts: Parts) -> Action;
    /// Sees one transition, including the last one of a truncated episode.
    fn learn(&mut self, state: State, action: Action, next: Next) {
        let _ = (state, action, next);
    }
}

/// A fixed policy as an [`Agent`] that learns nothing.
pub struct Policy<F>(pub F);

impl<R: ?Sized, F: FnMut(&mut R, State, Parts) -> Action> Agent<R> for Policy<F> {
    #[inline]
    fn choose(&mut self, rng: &mut R, state: State, parts: Parts) -> Action {
        (self.0)(rng, state, parts)
    }
}

impl House {
    /// Plays one episode from `start` with `agent`, at most `max_steps` steps.
    #[inline]
    pub fn play<R, A>(&self, start: Parts, max_steps: u32, rng: &mut R, agent: &mut A) -> Episode
    where
        R: Rng + ?Sized,
        A: Agent<R> + ?Sized,
    {
        self.play_frames(start, max_steps, rng, agent, &mut |_, _| {})
    }

    /// As [`House::play`], and shows every situation of the episode as a camera sees
    /// it: `frame(0, start)`, then `frame(t, p)` with the situation step `t` ended in
    /// ([`House::step_to`]: a terminal step's too). The draws are [`House::play`]'s, so
    /// the episode is the same.
    #[inline]
    pub fn play_frames<R, A, F>(
        &self,
        start: Parts,
        max_steps: u32,
        rng: &mut R,
        agent: &mut A,
        frame: &mut F,
    ) -> Episode
    where
        R: Rng + ?Sized,
        A: Agent<R> + ?Sized,
        F: FnMut(u32, Parts) + ?Sized,
    {
        let mut p = start;
        let mut state = self.states().play_state(p);
        frame(0, p);
        for steps in 1..=max_steps {
            let action = agent.choose(rng, state, p);
            let (step, after) = self.step_to(p, action, rng);
            frame(steps, after);
            match step {
                Step::End(outcome) => {
                    agent.learn(state, action, Next::End(outcome));
                    return Episode { end: End::Outcome(outcome), steps };
                }
                Step::Continue(next) => {
                    let next_state = self.states().play_state(next);
                    agent.learn(state, action, Next::State(next_state));
                    p = next;
                    state = next_state;
                }
            }
        }
        Episode { end: End::Timeout, steps: max_steps }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Situation;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn truncation_at_max_steps_still_reports_the_last_transition() {
        // A corridor where the obstacle is boxed in by the human: the robot grasps
        // the ball and then bumps against the wall forever.
        let house = House::from_toml("width = 5\nheight = 1\n").unwrap();
        let s = Situation::at((4, 0), (0, 0), (1, 0), Some((3, 0)));
        let start = house.situations().parts(&s).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        struct Recorder(Vec<(State, Action, Next)>);
        impl Agent<Pcg64Mcg> for Recorder {
            fn choose(&mut self, _: &mut Pcg64Mcg, _: State, _: Parts) -> Action {
                Action::Right
            }
            fn learn(&mut self, s: State, a: Action, n: Next) {
                self.0.push((s, a, n));
            }
        }
        let mut recorder = Recorder(Vec::new());
        let episode = house.play(start, 7, &mut rng, &mut recorder);
        let seen = recorder.0;
        assert_eq!(episode, Episode { end: End::Timeout, steps: 7 });
        assert_eq!(seen.len(), 7);
        let held = Situation { ball: None, ..s };
        assert_eq!(seen[6].2, Next::State(house.situations().encode(&held).unwrap()));
        let episode = house.play(start, 1, &mut rng, &mut Policy(|_: &mut Pcg64Mcg, _, _| Action::Right));
        assert_eq!(episode, Episode { end: End::Timeout, steps: 1 });
    }

    #[test]
    fn a_terminal_step_ends_before_max_steps() {
        let house = House::from_toml("width = 5\nheight = 1\n").unwrap();
        let s = Situation::at((3, 0), (0, 0), (1, 0), Some((4, 0)));
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        // Right grasps the ball at (4,0); three lefts reach the human at (1,0).
        let plan = [Action::Right, Action::Left, Action::Left, Action::Left];
        let mut i = 0;
        let mut agent = Policy(|_: &mut Pcg64Mcg, _, _| {
            i += 1;
            plan[i - 1]
        });
        let episode = house.play(house.situations().parts(&s).unwrap(), 100, &mut rng, &mut agent);
        assert_eq!(episode, Episode { end: End::Outcome(Outcome::Success), steps: 4 });
    }
}
