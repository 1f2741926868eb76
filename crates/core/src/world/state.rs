//! Situations and their dense state index (SPEC §2).
//!
//! The state index puts the human and the ball outermost and the obstacles and the
//! robot innermost: `((human * (balls + 1) + ball) * sets + obstacles) * free + robot`,
//! with `ball == balls` meaning *held* and `obstacles` the rank of the obstacles'
//! configuration: their set of cells among the `C(free, K)` sets of `K` free cells (the
//! combinatorial number system: with one obstacle, its free-cell index) and, with the
//! walks of SPEC §10, every obstacle's heading and destination (`sets` counts them all;
//! the random walk's configuration is its set). The human and the ball are
//! fixed for a whole episode, so an episode only touches two slices of `sets * free`
//! states (about 17 KB of Q values in the default house) instead of the whole table.

use crate::{Cell, Error, House, Obstacles, Result};

/// A dense state index, `0..house.states().count()`.
pub type State = u32;

/// Most states a whole table holds: the dense state index is 32 bits. A house with more
/// is planned by slices; every whole table is refused for it where it would be
/// allocated ([`crate::check_memory`], [`StateIndex::check_dense`]).
pub const MAX_STATES: u64 = u32::MAX as u64;

/// A situation in the task's own words, as a policy sees it: where everything is,
/// `ball == None` when held, and the obstacles' headings (SPEC §10). No destination: a
/// policy never sees one; only the exact chain's state ([`Parts`]) holds them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Situation {
    /// The robot's cell (free).
    pub robot: Cell,
    /// The obstacles' cells (free, distinct) and headings.
    pub obstacles: Obstacles,
    /// The human's cell (free).
    pub human: Cell,
    /// The ball's cell (a ball cell), or `None` when the robot holds it.
    pub ball: Option<Cell>,
}

#[cfg(test)]
impl Situation {
    /// One obstacle's situation from `(x, y)` pairs: the tests' shorthand.
    pub(crate) fn at(
        robot: (u32, u32),
        obstacle: (u32, u32),
        human: (u32, u32),
        ball: Option<(u32, u32)>,
    ) -> Situation {
        Situation {
            robot: robot.into(),
            obstacles: Obstacles::one(obstacle.into()),
            human: human.into(),
            ball: ball.map(Cell::from),
        }
    }
}

/// A state of the exact chain as indices: free-cell indices for the robot and the
/// human, the rank of the obstacles' configuration (their set, with one obstacle of the
/// random walk its free-cell index; with the walks of SPEC §10 also their headings and
/// destinations), and a ball-cell index for the ball (`Grid::held()` when held). This
/// is the form the hot loop works on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Parts {
    /// Free-cell index of the robot.
    pub robot: u32,
    /// Rank of the obstacles' configuration ([`crate::Sets::set_cells`] gives its cells).
    pub obstacle: u64,
    /// Free-cell index of the human.
    pub human: u32,
    /// Ball-cell index of the ball, or [`crate::Grid::held`].
    pub ball: u32,
}

/// The house's situations: their checks, their indices, the (human, ball) slices they
/// fall in; [`House::situations`].
#[derive(Clone, Copy)]
pub struct Situations<'a> {
    house: &'a House,
}

impl House {
    /// The house's situations: their checks, their indices and the (human, ball) slices they fall in.
    pub fn situations(&self) -> Situations<'_> {
        Situations { house: self }
    }
}

impl Situations<'_> {
    /// Checks that a situation can occur before a step: robot, obstacle and human on
    /// distinct free cells, an unheld ball on a ball cell apart from the robot and the
    /// human. Errors name the object and the cell.
    pub fn check_live(&self, s: &Situation) -> Result<()> {
        self.parts_with(s, None)?;
        for &o in s.obstacles.cells() {
            if o == s.robot {
                return Err(Error::Overlap { first: "robot", second: "obstacle", cell: o });
            }
        }
        if s.robot == s.human {
            return Err(Error::Overlap { first: "robot", second: "human", cell: s.robot });
        }
        for &o in s.obstacles.cells() {
            if o == s.human {
                return Err(Error::Overlap { first: "obstacle", second: "human", cell: o });
            }
        }
        if let Some(ball) = s.ball {
            for (other, cell) in [("robot", s.robot), ("human", s.human)] {
                if ball == cell {
                    return Err(Error::Overlap { first: "ball", second: other, cell });
                }
            }
        }
        self.house.body().check(self.house.grid(), s, false)
    }

    /// The indices of a situation that can occur before a step (see
    /// [`Situations::check_live`]): the checked form a policy lookup starts from.
    pub fn live_parts(&self, s: &Situation) -> Result<Parts> {
        self.check_live(s)?;
        self.parts(s)
    }

    /// Whether `p` can occur before a step (the index form of [`Situations::check_live`]):
    /// robot, obstacles and human apart, an unheld ball apart from the robot and the
    /// human. No step leads from a live situation to another kind.
    #[inline]
    pub fn is_live(&self, p: Parts) -> bool {
        let ball_on = |c: u32| p.ball != self.house.grid().held() && self.house.grid().free_to_ball(c) == p.ball;
        !self.house.bodies().set_has(p.obstacle, p.robot)
            && p.robot != p.human
            && !self.house.bodies().set_has(p.obstacle, p.human)
            && !ball_on(p.robot)
            && !ball_on(p.human)
            && self.house.bodies().set_stands(p.obstacle, p.human)
    }

    /// The indices of a situation. Positions must be free cells (a ball cell for the
    /// ball); overlaps are allowed here: see [`Situations::check_live`]. The headings are the
    /// situation's with the walks that have them (the random walk's state holds none:
    /// they are not read). The goal walk's state holds destinations as well, which a
    /// situation does not: [`Situations::chain_parts`], and [`Error::DestinationsNeeded`]
    /// here.
    pub fn parts(&self, s: &Situation) -> Result<Parts> {
        self.chain_parts(s, &[])
    }

    /// The indices of the exact chain's state of a situation with the obstacles bound
    /// for `destinations` (with the goal walk, one index into its list per obstacle, in
    /// the reading order of their cells; with the other walks, none).
    pub fn chain_parts(&self, s: &Situation, destinations: &[u32]) -> Result<Parts> {
        self.parts_with(s, Some(destinations))
    }

    /// [`Situations::chain_parts`]; with `None`, destinations 0 wherever the walk has them
    /// (for checks of the cells alone).
    pub(crate) fn parts_with(&self, s: &Situation, destinations: Option<&[u32]>) -> Result<Parts> {
        let free = |object: &'static str, cell: Cell| {
            if !self.house.grid().contains(cell) {
                return Err(self.house.grid().outside(object, cell));
            }
            match self.house.grid().furniture_at(cell) {
                Some(f) => Err(Error::OnFurniture { object, cell, furniture: f.to_owned() }),
                None => Ok(self.house.grid.free_index(cell).unwrap_or(u32::MAX)),
            }
        };
        let ball = match s.ball {
            None => self.house.grid().held(),
            Some(cell) => {
                if !self.house.grid().contains(cell) {
                    return Err(self.house.grid().outside("ball", cell));
                }
                self.house.grid().ball_index(cell).ok_or_else(|| Error::BallUnreachable {
                    cell,
                    furniture: self.house.grid().furniture_at(cell).unwrap_or_default().to_owned(),
                })?
            }
        };
        if s.obstacles.len() != self.house.sets.count() as usize {
            return Err(Error::ObstacleNumber { given: s.obstacles.len(), house: self.house.sets.count() });
        }
        let wanted = if self.house.walk.has_destinations() { s.obstacles.len() } else { 0 };
        let zeros = [0u32; 4];
        let destinations = destinations.unwrap_or(&zeros[..wanted]);
        if destinations.len() != wanted {
            return Err(Error::DestinationsNeeded { walk: self.house.walk.name(), given: destinations.len(), wanted });
        }
        let count = self.house.walk.destination_count();
        if let Some(&d) = destinations.iter().find(|&&d| d >= count) {
            return Err(Error::DestinationIndex { index: d, count });
        }
        let mut cells = [0u32; 4];
        for (slot, &c) in cells.iter_mut().zip(s.obstacles.cells()) {
            *slot = free("obstacle", c)?;
        }
        let cells = &cells[..s.obstacles.len()];
        for (i, &c) in cells.iter().enumerate() {
            if cells[..i].contains(&c) {
                return Err(Error::Overlap {
                    first: "obstacle",
                    second: "obstacle",
                    cell: self.house.grid.free_cells()[c as usize],
                });
            }
        }
        let mut courses = [crate::dynamics::walk::Course::default(); 4];
        for (i, (course, heading)) in courses.iter_mut().zip(s.obstacles.headings()).enumerate() {
            course.heading = heading.map_or(0, |a| 1 + a.id());
            course.destination = destinations.get(i).map_or(0, |&d| d as u8);
        }
        Ok(Parts {
            robot: free("robot", s.robot)?,
            obstacle: self.house.sets().config_rank(cells, &courses[..cells.len()]),
            human: free("human", s.human)?,
            ball,
        })
    }

    /// The situation of some indices (what a policy sees: no destination). Panics if an
    /// index is out of range.
    pub fn situation(&self, p: Parts) -> Situation {
        let mut cells = [Cell::new(0, 0); 4];
        let mut headings = [None; 4];
        let set = self.house.sets().set_cells(p.obstacle);
        let courses = self.house.sets().courses_of(p.obstacle);
        for (i, &f) in set.iter().enumerate() {
            cells[i] = self.house.grid.free_cells()[usize::from(f)];
            headings[i] = courses[i].heading.checked_sub(1).and_then(crate::Action::from_id);
        }
        Situation {
            robot: self.house.grid.free_cells()[p.robot as usize],
            obstacles: Obstacles::with_headings(&cells[..set.len()], &headings[..set.len()])
                .expect("one to four obstacles"),
            human: self.house.grid.free_cells()[p.human as usize],
            ball: (p.ball != self.house.grid().held()).then(|| self.house.grid.ball_cells()[p.ball as usize]),
        }
    }

    /// The goal walk's destinations of some indices (one index into its list per
    /// obstacle, in the reading order of their cells); none with the other walks.
    pub fn destinations(&self, p: Parts) -> Vec<u32> {
        if !self.house.walk.has_destinations() {
            return Vec::new();
        }
        self.house.sets().courses_of(p.obstacle)[..self.house.sets.count() as usize]
            .iter()
            .map(|c| u32::from(c.destination))
            .collect()
    }

    /// The dense state of a situation.
    pub fn encode(&self, s: &Situation) -> Result<State> {
        let parts = self.parts(s)?;
        self.house.states().check_dense("a dense state")?;
        Ok(self.house.states().index(parts))
    }

    /// The situation of a dense state.
    pub fn decode(&self, state: u64) -> Result<Situation> {
        self.house.states().check_dense("a dense state")?;
        let states = self.house.states().count() as u64;
        if state >= states {
            return Err(Error::StateOutOfRange { state, states });
        }
        Ok(self.situation(self.house.states().parts_of(state as State)))
    }

    /// The balls of the slices of the human at free cell `human`, in order: every ball
    /// cell but the human's own ([`StateIndex::slice_count`](crate::StateIndex::slice_count) counts them over the humans).
    pub fn slice_balls(&self, human: u32) -> impl Iterator<Item = u32> + use<> {
        let own = self.house.grid().free_to_ball(human);
        (0..self.house.grid().held()).filter(move |&ball| ball != own)
    }

    /// The (human, ball) slices (free-cell index of the human, ball-cell index of the
    /// ball) of the humans at the cells `humans` (every human with `None`) with the
    /// balls at the cells `balls` (with `None`, every ball of each human's slices), in
    /// that order. `arguments` names the two lists in messages (`--humans`, `humans=`):
    /// a cell outside the grid, a human on furniture, a ball off the ball cells or on
    /// the human's cell is refused naming it.
    pub fn slices_of(
        &self,
        humans: Option<&[(i64, i64)]>,
        balls: Option<&[(i64, i64)]>,
        arguments: (&str, &str),
    ) -> Result<Vec<(u32, u32)>> {
        let (humans_arg, balls_arg) = arguments;
        let chosen = |message: String| Error::SliceChoice(message);
        let humans: Vec<u32> = match humans {
            None => (0..self.house.grid.free_cells().len() as u32).collect(),
            Some(cells) => cells
                .iter()
                .map(|&(x, y)| {
                    let cell =
                        self.house.grid().cell_at("human", x, y).map_err(|e| chosen(format!("{humans_arg}: {e}")))?;
                    self.house.grid().free_index(cell).ok_or_else(|| {
                        let on = self.house.grid().furniture_at(cell).unwrap_or("?");
                        chosen(format!("{humans_arg}: cell ({x},{y}) is on furniture `{on}`, not a free cell"))
                    })
                })
                .collect::<Result<_>>()?,
        };
        let Some(cells) = balls else {
            return Ok(humans.iter().flat_map(|&h| self.slice_balls(h).map(move |b| (h, b))).collect());
        };
        let balls: Vec<u32> = cells
            .iter()
            .map(|&(x, y)| {
                let cell = self.house.grid().cell_at("ball", x, y).map_err(|e| chosen(format!("{balls_arg}: {e}")))?;
                self.house.grid().ball_index(cell).ok_or_else(|| {
                    let on = self.house.grid().furniture_at(cell).unwrap_or("?");
                    chosen(format!(
                        "{balls_arg}: cell ({x},{y}) is not a ball cell (furniture `{on}` with no free neighbour)"
                    ))
                })
            })
            .collect::<Result<_>>()?;
        let mut slices = Vec::with_capacity(humans.len() * balls.len());
        for &h in &humans {
            for &b in &balls {
                if b == self.house.grid().free_to_ball(h) {
                    let c = self.house.grid.ball_cells()[b as usize];
                    return Err(chosen(format!(
                        "{balls_arg}: the ball at ({},{}) is on the human's cell: no episode has that slice",
                        c.x, c.y
                    )));
                }
                slices.push((h, b));
            }
        }
        Ok(slices)
    }

    /// The states of the phase of the human at free cell `human` and ball `ball` (a
    /// ball cell, or [`crate::Grid::held`]) from which a step starts ([`Situations::is_live`]):
    /// the rows that phase has in a policy file.
    pub fn phase_live_states(&self, human: u32, ball: u32) -> u64 {
        let free = self.house.grid.free_cells().len() as u32;
        let mut n = 0u64;
        for obstacle in 0..self.house.sets().set_count() as u64 {
            n += (0..free).filter(|&robot| self.is_live(Parts { robot, obstacle, human, ball })).count() as u64;
        }
        n
    }
}
