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
    /// optimum, the exact evaluation and value iteration all call it (or, for a
    /// distribution of obstacle sets, [`crate::Grid::robot_target`] and
    /// [`House::robot_arrives`], its two halves).
    #[inline]
    pub fn robot_half(&self, p: Parts, action: Action) -> Result<Parts, Outcome> {
        let robot = self.grid().robot_target(p.robot, action);
        if self.bodies().set_has(p.obstacle, robot) {
            return Err(Outcome::Collision);
        }
        self.robot_arrives(Parts { robot, ..p })
    }

    /// SPEC §3 steps 3-4 for a robot that moved to `p.robot` and met no obstacle there
    /// (`p.obstacle` is not read): it grasps a ball within distance 1, and meets the
    /// human.
    #[inline]
    pub fn robot_arrives(&self, p: Parts) -> Result<Parts, Outcome> {
        let held = self.grid().held();
        // Held already, or grasped now: a select rather than a branch, which the
        // processor could not predict.
        let ball = if self.grid.holds(p.ball, p.robot) { held } else { p.ball };
        if p.robot == p.human {
            return Err(if ball == held { Outcome::Success } else { Outcome::EmptyHanded });
        }
        Ok(Parts { ball, ..p })
    }
}
