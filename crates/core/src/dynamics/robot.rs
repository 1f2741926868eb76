//! The robot's half of a step (SPEC §3 steps 1-4): it moves, bumping on the edge and
//! on furniture, collides with an obstacle, grasps a ball within distance 1, meets the
//! human. Deterministic: only the obstacles' half is random.

use crate::{Action, House, Outcome, Parts};

impl House {
    /// SPEC §3 steps 1-4: the robot moves (bumping on the edge and on furniture),
    /// collides with an obstacle, grasps a ball within distance 1, meets the human.
    /// `Ok` is the situation before the obstacles move (the ball held if it was, or
    /// grasped now); `Err` the outcome of a step that ends here (SPEC §3 steps 2 and 4).
    ///
    /// The one statement of these rules: the sampled step, the exact transitions, the
    /// optimum, the exact evaluation and value iteration all call it.
    #[inline]
    pub fn robot_half(&self, p: Parts, action: Action) -> Result<Parts, Outcome> {
        let free = self.free_cells().len();
        let robot = u32::from(self.robot_moves[p.robot as usize][action as usize]);
        if self.set_has(p.obstacle, robot) {
            return Err(Outcome::Collision);
        }
        let held = self.held();
        // Held already, or grasped now: a select rather than a branch, which the
        // processor could not predict.
        let ball = if self.holding[p.ball as usize * free + robot as usize] { held } else { p.ball };
        if robot == p.human {
            return Err(if ball == held { Outcome::Success } else { Outcome::EmptyHanded });
        }
        Ok(Parts { robot, ball, ..p })
    }
}
