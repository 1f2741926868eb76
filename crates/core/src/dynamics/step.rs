//! One step of the house task, sampled, exactly in the order of SPEC §3.
//!
//! The robot's half of a step ([`House::robot_half`]) is deterministic and shared with
//! the exact model and the dynamic programs; only the obstacles' moves are drawn.

use rand::Rng;

use crate::Action;
use crate::{House, Parts};

/// How an episode ends, other than by timeout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// The robot reached the human holding the ball.
    Success,
    /// The robot and the obstacle shared a cell.
    Collision,
    /// The robot reached the human without the ball.
    EmptyHanded,
}

impl Outcome {
    /// The lowercase name used in files and JSON: `success`, `collision`, `empty_handed`.
    pub const fn name(self) -> &'static str {
        match self {
            Outcome::Success => "success",
            Outcome::Collision => "collision",
            Outcome::EmptyHanded => "empty_handed",
        }
    }
}

/// The result of one sampled step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Not terminal: the next situation.
    Continue(Parts),
    /// Terminal.
    End(Outcome),
}

impl House {
    /// SPEC §3 step 5 (§9 with several or lazy obstacles): the obstacles move by the
    /// house's walk, drawn from `rng`. The result may put one on the robot's cell (a
    /// collision).
    ///
    /// SPEC §11: a collision as well when a body passed over the robot during the step
    /// (`true` beside the situation the step ends in).
    #[inline]
    fn obstacles_move<R: Rng + ?Sized>(&self, p: Parts, rng: &mut R) -> (Parts, bool) {
        let (obstacle, passed) = self.turns().sample_obstacles(p.human, p.obstacle, p.robot, rng);
        let next = Parts { obstacle, ..p };
        (next, passed || self.bodies().set_has(obstacle, p.robot))
    }

    /// One step of SPEC §3 (§9) from `p` with `action`, the obstacles' moves drawn from
    /// `rng`. `max_steps` truncation is the caller's: this is one step.
    #[inline]
    pub fn step<R: Rng + ?Sized>(&self, p: Parts, action: Action, rng: &mut R) -> Step {
        let p = match self.robot_half(p, action) {
            Ok(p) => p,
            Err(outcome) => return Step::End(outcome),
        };
        let (next, hit) = self.obstacles_move(p, rng);
        if hit {
            return Step::End(Outcome::Collision);
        }
        Step::Continue(next)
    }

    /// [`House::step`], and the situation the step ended in: the next situation when
    /// it continues, else where the step left the objects. It draws exactly what `step`
    /// draws, so the same seed plays the same episodes.
    ///
    /// The end situations (none of them [`Situations::is_live`](crate::Situations::is_live), none a state a step starts
    /// from), in the order of SPEC §3:
    /// - a collision by the robot's move (step 2): the robot on an obstacle's cell, the
    ///   ball as before (collision comes before grasping);
    /// - success (step 4): the robot on the human's cell, holding the ball;
    /// - empty-handed (step 4): the robot on the human's cell, the ball where it lies;
    /// - a collision by the obstacles' moves (step 6): an obstacle on the robot's cell
    ///   (a body over it, SPEC §11; with a pace above 1 the obstacles where the step's
    ///   last round left them, a body that passed over the robot perhaps moved on), the
    ///   ball held if the robot had it or grasped it this step (step 3).
    pub fn step_to<R: Rng + ?Sized>(&self, p: Parts, action: Action, rng: &mut R) -> (Step, Parts) {
        let robot = self.grid().robot_target(p.robot, action);
        match self.robot_half(p, action) {
            Ok(moved) => {
                let (next, hit) = self.obstacles_move(moved, rng);
                let step = if hit { Step::End(Outcome::Collision) } else { Step::Continue(next) };
                (step, next)
            }
            Err(Outcome::Success) => (Step::End(Outcome::Success), Parts { robot, ball: self.grid().held(), ..p }),
            Err(outcome) => (Step::End(outcome), Parts { robot, ..p }),
        }
    }
}

#[cfg(test)]
mod tests {
    //! One test per rule of SPEC §3, on hand-made situations in the default house.
    use super::*;
    use crate::Cell;
    use crate::Situation;
    use crate::State;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    /// Every outcome of a step over many draws, as situations.
    fn outcomes(house: &House, s: Situation, a: Action) -> Vec<Result<Situation, Outcome>> {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let p = house.situations().parts(&s).unwrap();
        let mut seen = Vec::new();
        for _ in 0..400 {
            let o = match house.step(p, a, &mut rng) {
                Step::Continue(n) => Ok(house.situations().situation(n)),
                Step::End(o) => Err(o),
            };
            if !seen.contains(&o) {
                seen.push(o);
            }
        }
        seen
    }

    /// The robot's cells after the steps that continued; at least one did.
    fn robots(v: &[Result<Situation, Outcome>]) -> Vec<Cell> {
        let cells: Vec<Cell> = v.iter().filter_map(|o| o.as_ref().ok().map(|s| s.robot)).collect();
        assert!(!cells.is_empty(), "no step continued: {v:?}");
        cells
    }

    #[test]
    fn bump_on_the_grid_edge() {
        let h = House::default();
        let o = outcomes(&h, Situation::at((0, 0), (5, 1), (4, 4), Some((8, 4))), Action::Up);
        assert!(robots(&o).iter().all(|&r| r == Cell::new(0, 0)));
        let o = outcomes(&h, Situation::at((0, 0), (5, 1), (4, 4), Some((8, 4))), Action::Left);
        assert!(robots(&o).iter().all(|&r| r == Cell::new(0, 0)));
        assert_eq!(o.len(), 4, "the obstacle still moves: {o:?}");
    }

    #[test]
    fn bump_on_furniture() {
        let h = House::default();
        // (1,2) with the sofa at (2,2) to the right and the bed at (1,3) below.
        for a in [Action::Right, Action::Down] {
            let o = outcomes(&h, Situation::at((1, 2), (5, 1), (4, 4), Some((8, 4))), a);
            assert!(robots(&o).iter().all(|&r| r == Cell::new(1, 2)), "{a}: {o:?}");
        }
    }

    #[test]
    fn entering_the_obstacle_cell_collides() {
        let h = House::default();
        let o = outcomes(&h, Situation::at((4, 1), (5, 1), (4, 4), Some((8, 4))), Action::Right);
        assert_eq!(o, vec![Err(Outcome::Collision)]);
    }

    #[test]
    fn obstacle_entering_the_robot_cell_collides() {
        let h = House::default();
        // Robot moves (3,1) -> (4,1), next to the obstacle at (5,1): one of its 4
        // moves lands on the robot.
        let o = outcomes(&h, Situation::at((3, 1), (5, 1), (4, 4), Some((8, 4))), Action::Right);
        assert!(o.contains(&Err(Outcome::Collision)));
        assert_eq!(o.len(), 4, "{o:?}");
        // A bump keeps the robot where the obstacle can still reach it.
        let o = outcomes(&h, Situation::at((0, 0), (1, 0), (4, 4), Some((8, 4))), Action::Up);
        assert!(o.contains(&Err(Outcome::Collision)));
    }

    #[test]
    fn grasp_at_distance_0_and_1_and_on_furniture() {
        let h = House::default();
        // Distance 0: the robot steps onto the ball.
        let o = outcomes(&h, Situation::at((3, 0), (5, 3), (4, 4), Some((4, 0))), Action::Right);
        assert!(o.iter().all(|s| s.as_ref().unwrap().ball.is_none()), "{o:?}");
        // Distance 1 after the move: (3,0) -> (3,1), ball at (3,2).
        let o = outcomes(&h, Situation::at((3, 0), (5, 3), (4, 4), Some((3, 2))), Action::Down);
        assert!(o.iter().all(|s| s.as_ref().unwrap().ball.is_none()), "{o:?}");
        // Distance 2 after the move: no grasp.
        let o = outcomes(&h, Situation::at((3, 0), (5, 3), (4, 4), Some((3, 3))), Action::Down);
        assert!(o.iter().all(|s| s.as_ref().unwrap().ball == Some(Cell::new(3, 3))), "{o:?}");
        // On the table (8,4), from (7,4).
        let o = outcomes(&h, Situation::at((7, 3), (5, 0), (4, 4), Some((8, 4))), Action::Down);
        assert!(o.iter().all(|s| s.as_ref().unwrap().ball.is_none()), "{o:?}");
        // Bumping while next to the ball grasps it too (the check is after the move).
        let o = outcomes(&h, Situation::at((7, 4), (5, 0), (4, 4), Some((8, 4))), Action::Right);
        assert!(o.iter().all(|s| s.as_ref().unwrap().ball.is_none()), "{o:?}");
    }

    #[test]
    fn grasp_and_delivery_in_the_same_step() {
        let h = House::default();
        // Ball at (5,3), human at (4,3): moving onto the human grasps first.
        let o = outcomes(&h, Situation::at((4, 2), (0, 0), (4, 3), Some((5, 3))), Action::Down);
        assert_eq!(o, vec![Err(Outcome::Success)]);
    }

    #[test]
    fn meeting_without_the_ball_is_empty_handed() {
        let h = House::default();
        let o = outcomes(&h, Situation::at((4, 2), (0, 0), (4, 3), Some((8, 4))), Action::Down);
        assert_eq!(o, vec![Err(Outcome::EmptyHanded)]);
        let o = outcomes(&h, Situation::at((4, 2), (0, 0), (4, 3), None), Action::Down);
        assert_eq!(o, vec![Err(Outcome::Success)]);
    }

    #[test]
    fn collision_comes_before_grasp_and_delivery() {
        let h = House::default();
        // The robot enters the obstacle's cell next to the ball: collision, no grasp.
        let o = outcomes(&h, Situation::at((6, 3), (7, 3), (4, 4), Some((8, 3))), Action::Right);
        assert_eq!(o, vec![Err(Outcome::Collision)]);
    }

    #[test]
    fn the_obstacle_never_enters_the_human_cell() {
        let h = House::default();
        // Obstacle at (4,3) above the human at (4,4): moves to (4,2), (3,3), (5,3) only.
        let o = outcomes(&h, Situation::at((0, 0), (4, 3), (4, 4), Some((8, 4))), Action::Down);
        let obstacles: Vec<Cell> = o.iter().map(|s| s.as_ref().unwrap().obstacles.first()).collect();
        assert_eq!(obstacles.len(), 3, "{o:?}");
        assert!(!obstacles.contains(&Cell::new(4, 4)));
    }

    #[test]
    fn the_obstacle_moves_onto_the_ball() {
        let h = House::default();
        let o = outcomes(&h, Situation::at((0, 0), (4, 1), (4, 4), Some((4, 2))), Action::Up);
        assert!(o.iter().any(|s| s.as_ref().unwrap().obstacles.first() == Cell::new(4, 2)), "{o:?}");
    }

    /// `step_to` of a hand-made situation with a generator seeded `seed`.
    fn end_of(house: &House, s: Situation, a: Action, seed: u64) -> (Step, Situation) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let (step, end) = house.step_to(house.situations().parts(&s).unwrap(), a, &mut rng);
        (step, house.situations().situation(end))
    }

    #[test]
    fn step_to_is_step_with_the_same_draws() {
        let house = House::default();
        let mut pick = Pcg64Mcg::seed_from_u64(99);
        let mut ends = [0u32; 3];
        let mut checked = 0;
        while checked < 100_000 {
            let p = house.states().parts_of(pick.random_range(0..house.states().count() as State));
            if !house.situations().is_live(p) {
                continue;
            }
            checked += 1;
            let a = Action::ALL[checked % 4];
            let seed = pick.next_u64();
            let (mut by_step, mut by_step_to) = (Pcg64Mcg::seed_from_u64(seed), Pcg64Mcg::seed_from_u64(seed));
            let step = house.step(p, a, &mut by_step);
            let (same, end) = house.step_to(p, a, &mut by_step_to);
            assert_eq!(same, step, "{p:?} {a}");
            assert!(by_step == by_step_to, "the generators differ after {p:?} {a}");
            let moved = house.grid.robot_target(p.robot, a);
            match step {
                Step::Continue(next) => assert_eq!(end, next),
                Step::End(outcome) => {
                    ends[outcome as usize] += 1;
                    assert!(!house.situations().is_live(end), "an end is not a state a step starts from: {end:?}");
                    assert_eq!(
                        house.states().parts_of(house.states().index(end)),
                        end,
                        "every end situation is encodable"
                    );
                    assert_eq!((end.robot, end.human), (moved, p.human));
                    match outcome {
                        Outcome::Success => assert_eq!((end.obstacle, end.ball), (p.obstacle, house.grid().held())),
                        Outcome::EmptyHanded => assert_eq!((end.obstacle, end.ball), (p.obstacle, p.ball)),
                        Outcome::Collision => assert_eq!(end.obstacle, u64::from(end.robot)),
                    }
                }
            }
        }
        assert!(ends.iter().all(|&n| n > 50), "every outcome drawn often: {ends:?}");
    }

    #[test]
    fn step_to_ends_where_spec_3_puts_the_objects() {
        let h = House::default();
        // §3.2: the robot walks into the obstacle next to the ball: no grasp.
        let (step, end) = end_of(&h, Situation::at((6, 3), (7, 3), (4, 4), Some((8, 3))), Action::Right, 0);
        assert_eq!((step, end), (Step::End(Outcome::Collision), Situation::at((7, 3), (7, 3), (4, 4), Some((8, 3)))));
        // §3.3-4: grasped on the way onto the human's cell.
        let (step, end) = end_of(&h, Situation::at((4, 2), (0, 0), (4, 3), Some((5, 3))), Action::Down, 0);
        assert_eq!((step, end), (Step::End(Outcome::Success), Situation::at((4, 3), (0, 0), (4, 3), None)));
        // §3.4: empty-handed, the ball stays where it lies.
        let (step, end) = end_of(&h, Situation::at((4, 2), (0, 0), (4, 3), Some((8, 4))), Action::Down, 0);
        assert_eq!((step, end), (Step::End(Outcome::EmptyHanded), Situation::at((4, 3), (0, 0), (4, 3), Some((8, 4)))));
        // §3.6: the robot grasps the ball at (3,2) from (3,1), then the obstacle at
        // (4,1) may move onto it: the end has the ball held and the obstacle at (3,1).
        let s = Situation::at((3, 0), (4, 1), (4, 4), Some((3, 2)));
        let collided =
            (0..200).map(|seed| end_of(&h, s, Action::Down, seed)).find(|(st, _)| st == &Step::End(Outcome::Collision));
        assert_eq!(collided.map(|c| c.1), Some(Situation::at((3, 1), (3, 1), (4, 4), None)));
    }

    #[test]
    fn a_boxed_in_obstacle_stays() {
        // A corridor: the obstacle at (0,0) with the human at (1,0) has no move.
        let h = House::from_toml("width = 5\nheight = 1\n").unwrap();
        let o = outcomes(&h, Situation::at((3, 0), (0, 0), (1, 0), Some((4, 0))), Action::Left);
        assert_eq!(o.len(), 1);
        let s = o[0].unwrap();
        assert_eq!((s.robot, s.obstacles.first()), (Cell::new(2, 0), Cell::new(0, 0)));
    }
}
