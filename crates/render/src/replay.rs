//! One episode, recorded situation by situation while `House::play` plays it, and its
//! pictures: an animated GIF a frame a step, or the last frame with the whole paths.

use std::path::Path;

use househelper_core::{Action, Agent, End, House, Next, Outcome, Parts, Situation, Step};
use rand::Rng;

use crate::encode::{Format, gif_bytes, write_file};
use crate::plan::{Paths, Scene, scene_rgb, scene_svg};
use crate::{Error, Result};

/// One situation of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// Steps taken so far (0 for the start).
    pub step: u32,
    /// The action of the step that led here (`None` at the start).
    pub action: Option<Action>,
    /// Where everything is after that step. After a terminal step the objects are
    /// where the step left them: on a success or an empty-handed end the robot is on
    /// the human's cell; on a collision the robot and the obstacle share a cell.
    pub situation: Situation,
}

/// A recorded episode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Replay {
    /// The start, then one frame per step.
    pub frames: Vec<Frame>,
    /// How it ended.
    pub end: End,
    /// The step limit it was played with.
    pub max_steps: u32,
    /// What played it (e.g. `run 0`, `baseline astar`), shown in captions; may be empty.
    pub name: String,
}

impl Replay {
    /// Plays one episode from `start` with `agent` (at most `max_steps` steps, the
    /// obstacles' moves drawn from `rng`), recording every situation, the last one
    /// where the final step left the objects ([`House::step_to`], which draws what
    /// `House::step` draws: the episode is the one `House::play` plays, and the agent
    /// sees and learns exactly what it would there).
    pub fn play<R, A>(house: &House, start: Parts, max_steps: u32, rng: &mut R, agent: &mut A) -> Replay
    where
        R: Rng + ?Sized,
        A: Agent<R> + ?Sized,
    {
        let mut frames = vec![Frame { step: 0, action: None, situation: house.situations().situation(start) }];
        let mut p = start;
        let mut end = End::Timeout;
        for step in 1..=max_steps {
            let state = house.states().play_state(p);
            let action = agent.choose(rng, state, p);
            let (next, at) = house.step_to(p, action, rng);
            frames.push(Frame { step, action: Some(action), situation: house.situations().situation(at) });
            match next {
                Step::End(outcome) => {
                    agent.learn(state, action, Next::End(outcome));
                    end = End::Outcome(outcome);
                    break;
                }
                Step::Continue(n) => {
                    agent.learn(state, action, Next::State(house.states().play_state(n)));
                    p = n;
                }
            }
        }
        Replay { frames, end, max_steps, name: String::new() }
    }

    /// The replay with this name in its captions.
    #[must_use]
    pub fn with_name(self, name: impl Into<String>) -> Replay {
        Replay { name: name.into(), ..self }
    }

    /// Steps taken.
    pub fn steps(&self) -> u32 {
        self.frames.len() as u32 - 1
    }

    /// The robot's and the obstacle's cells from the start to frame `frame`.
    pub fn paths_until(&self, frame: usize) -> Paths {
        let upto = &self.frames[..=frame.min(self.frames.len() - 1)];
        Paths {
            robot: upto.iter().map(|f| f.situation.robot).collect(),
            // One obstacle's path: several obstacles are a set, without identities.
            obstacle: upto
                .iter()
                .filter(|f| f.situation.obstacles.len() == 1)
                .map(|f| f.situation.obstacles.first())
                .collect(),
            ball_start: self.frames[0].situation.ball,
        }
    }

    /// How the episode ended, in words: `success after 12 steps`.
    pub fn outcome_text(&self) -> String {
        let n = self.steps();
        let steps = if n == 1 { "1 step".to_owned() } else { format!("{n} steps") };
        match self.end {
            End::Outcome(Outcome::Success) => format!("success: the ball delivered after {steps}"),
            End::Outcome(Outcome::Collision) => format!("collision with an obstacle after {steps}"),
            End::Outcome(Outcome::EmptyHanded) => format!("empty-handed: met the human without the ball after {steps}"),
            End::Timeout => format!("timeout: no outcome within {steps}"),
        }
    }

    /// What frame `frame` shows: `start (at most 100 steps)` or `step 3: left`, and
    /// with `outcome` on the last frame, how the episode ended.
    pub fn step_text(&self, frame: usize, outcome: bool) -> String {
        let f = &self.frames[frame];
        match f.action {
            None => format!("start (at most {} steps)", self.max_steps),
            Some(a) if outcome && frame + 1 == self.frames.len() => {
                format!("step {}: {a}  \u{2014}  {}", f.step, self.outcome_text())
            }
            Some(a) => format!("step {}: {a}", f.step),
        }
    }

    /// The caption of frame `frame` in pictures: the name, the step and its action,
    /// and the outcome on the last frame.
    pub fn caption(&self, frame: usize) -> String {
        let text = self.step_text(frame, true);
        if self.name.is_empty() { text } else { format!("{}, {text}", self.name) }
    }

    /// The scene of frame `frame`, with the paths up to it.
    pub fn scene(&self, frame: usize) -> Scene {
        Scene {
            situation: self.frames[frame].situation,
            paths: self.paths_until(frame),
            caption: Some(self.caption(frame)),
        }
    }
}

/// Writes a replay to `path`: `.gif` is an animation a frame a step (the last frame
/// held 3 s); `.png` and `.svg` are the last frame with the whole paths.
pub fn write_replay(path: &Path, house: &House, replay: &Replay, cell_px: u32) -> Result<()> {
    let format = Format::of_path(path, &[Format::Gif, Format::Png, Format::Svg])?;
    let last = replay.frames.len().checked_sub(1).ok_or_else(|| Error::Empty("the replay has no frames".to_owned()))?;
    match format {
        Format::Gif => {
            let frames = (0..=last).map(|i| scene_rgb(house, &replay.scene(i), cell_px)).collect::<Result<Vec<_>>>()?;
            write_file(path, &gif_bytes(&frames, 50, 300)?)
        }
        Format::Svg => write_file(path, scene_svg(house, &replay.scene(last), cell_px)?.as_bytes()),
        _ => write_file(path, &scene_rgb(house, &replay.scene(last), cell_px)?.to_png()?),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use househelper_core::{Cell, Policy, RunRng};
    use rand::SeedableRng;

    /// The replay of an episode from the start of `layout` whose robot always moves
    /// `action` (seed 1, at most 100 steps).
    fn always(layout: &str, action: Action) -> Replay {
        let house = House::from_toml(layout).unwrap();
        let mut rng = RunRng::seed_from_u64(1);
        let mut agent = Policy(|_: &mut RunRng, _, _| action);
        Replay::play(&house, house.start_parts().unwrap(), 100, &mut rng, &mut agent)
    }

    #[test]
    fn a_replay_records_each_step_and_the_terminal_one() {
        let replay = always(include_str!("../../core/tests/data/corridor.toml"), Action::Left);
        assert_eq!(replay.end, End::Outcome(Outcome::Success));
        assert_eq!(replay.steps(), 3);
        let robots: Vec<u32> = replay.frames.iter().map(|f| f.situation.robot.x).collect();
        assert_eq!(robots, vec![4, 3, 2, 1], "the last frame has the robot on the human");
        assert_eq!(replay.frames[1].situation.ball, None, "grasped on the first step");
        assert_eq!(replay.paths_until(1).robot, vec![Cell::new(4, 0), Cell::new(3, 0)]);
        assert_eq!(replay.paths_until(1).ball_start, Some(Cell::new(3, 0)));
        assert_eq!(replay.outcome_text(), "success: the ball delivered after 3 steps");
    }

    #[test]
    fn a_collision_puts_both_on_one_cell() {
        // The robot at (2,0) moves right onto the obstacle at (3,0).
        let layout =
            "width = 5\nheight = 1\n[start]\nrobot = [2, 0]\nobstacle = [3, 0]\nhuman = [0, 0]\nball = [4, 0]\n";
        let replay = always(layout, Action::Right);
        assert_eq!(replay.end, End::Outcome(Outcome::Collision));
        let last = replay.frames.last().unwrap().situation;
        assert_eq!(last.robot, last.obstacles.first());
    }
}
