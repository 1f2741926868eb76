//! The model learner's estimate of how the obstacles move: counts of every observed
//! obstacle move by local picture, read from consecutive situations alone, and the law
//! they give ([`EstimatedLaw`], with its prior for pictures seen rarely or never). On a
//! house whose situations hold headings (SPEC §10), every move whose obstacle's heading
//! was seen is counted by (picture, heading) too, for the heading test and law of
//! `heading.rs`.

use serde::{Deserialize, Serialize};

use rand::Rng;

use crate::dynamics::walk::Follow;
use crate::learn::heading::{CellLaw, HEADINGS, HeadedCounts, HeadingLaw, HeadingTest, PlanLaw};
use crate::{House, Parts, Walk};

/// The number of local pictures: every set of open directions (`1 << d` per open
/// direction `d`, the [`crate::Action`] ids up, down, left, right).
pub const PICTURES: usize = 16;

/// The outcomes of one obstacle's turn, in this order: stay, then a move up, down, left
/// or right.
pub const MOVE_NAMES: [&str; 5] = ["stay", "up", "down", "left", "right"];

/// How strongly the prior counts, in observations: a picture observed `n` times gets
/// `n / (n + PRIOR_WEIGHT)` of its own frequencies and the rest from the prior.
pub const PRIOR_WEIGHT: f64 = 1.0;

/// Counts of observed obstacle moves: `counts[picture][outcome]` (outcomes as
/// [`MOVE_NAMES`]). A move that two readings of the same pair of situations explain
/// equally (alike obstacles trading places across a square) counts for each reading in
/// equal parts, so counts may be fractional. On a house whose situations hold headings
/// (SPEC §10), the moves whose obstacle's heading was seen are counted by heading as
/// well (`headed[picture][heading][outcome]`); on a random-walk house there are none,
/// and the estimate is written as it always was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    counts: [[f64; 5]; PICTURES],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    headed: Option<Box<HeadedCounts>>,
    /// The same moves by the obstacle's free cell too:
    /// `celled[(cell * PICTURES + picture) * HEADINGS + heading][outcome]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    celled: Option<Vec<[f64; 5]>>,
}

impl Default for Estimate {
    fn default() -> Self {
        Estimate::new()
    }
}

/// A pair of situations that no move of the obstacles explains: one jumped, or an
/// object that cannot move did.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Unexplained(pub String);

/// Whether `row`, the counts of the outcomes of one turn in `picture`, is a row of
/// counts: each finite and at least 0, none for a move to a closed side.
fn counts_ok(picture: usize, row: &[f64; 5]) -> bool {
    row.iter().enumerate().all(|(o, &c)| {
        let closed = o > 0 && picture & (1 << (o - 1)) == 0;
        c.is_finite() && c >= 0.0 && !(closed && c != 0.0)
    })
}

impl Estimate {
    /// No observation yet.
    pub fn new() -> Estimate {
        Estimate { counts: [[0.0; 5]; PICTURES], headed: None, celled: None }
    }

    /// The estimate of these counts (`counts[picture][outcome]`); `None` when a count is
    /// negative or not finite, or an outcome's direction is not open in its picture.
    pub fn from_counts(counts: [[f64; 5]; PICTURES]) -> Option<Estimate> {
        if !counts.iter().enumerate().all(|(picture, row)| counts_ok(picture, row)) {
            return None;
        }
        Some(Estimate { counts, headed: None, celled: None })
    }

    /// This estimate with the counts by (picture, heading) `headed` (a house with
    /// headings' estimate); `None` when a count is negative or not finite, or an
    /// outcome's direction is not open in its picture.
    pub fn with_headed_counts(mut self, headed: HeadedCounts) -> Option<Estimate> {
        if !headed.iter().enumerate().all(|(picture, table)| table.iter().all(|row| counts_ok(picture, row))) {
            return None;
        }
        self.headed = Some(Box::new(headed));
        Some(self)
    }

    /// This estimate with the counts by (cell, picture, heading) `celled`
    /// (`celled[(cell * PICTURES + picture) * HEADINGS + heading]`, `free` cells);
    /// `None` when there are not `free * 80` of them, or a count is negative or not
    /// finite, or an outcome's direction is not open in its picture.
    pub fn with_cell_counts(mut self, free: usize, celled: Vec<[f64; 5]>) -> Option<Estimate> {
        if celled.len() != free * PICTURES * HEADINGS {
            return None;
        }
        if !celled.iter().enumerate().all(|(i, row)| counts_ok((i / HEADINGS) % PICTURES, row)) {
            return None;
        }
        self.celled = Some(celled);
        Some(self)
    }

    /// The counts by (cell, picture, heading) (`None` on a random-walk house).
    pub fn cell_counts(&self) -> Option<&[[f64; 5]]> {
        self.celled.as_deref()
    }

    /// The counts, `counts[picture][outcome]`.
    pub fn counts(&self) -> &[[f64; 5]; PICTURES] {
        &self.counts
    }

    /// Obstacle turns observed in all.
    pub fn observations(&self) -> f64 {
        self.counts.iter().flatten().sum()
    }

    /// The counts by (picture, heading): `headed[picture][heading][outcome]`, on a house
    /// whose situations hold headings (`None` on a random-walk house).
    pub fn headed_counts(&self) -> Option<&HeadedCounts> {
        self.headed.as_deref()
    }

    /// Adds the counts of `other`.
    pub fn add(&mut self, other: &Estimate) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
        if let Some(theirs) = &other.headed {
            let ours = self.headed.get_or_insert_with(|| Box::new([[[0.0; 5]; 5]; PICTURES]));
            for (a, b) in ours.iter_mut().flatten().zip(theirs.iter().flatten()) {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
            }
        }
        if let Some(theirs) = &other.celled {
            let ours = self.celled.get_or_insert_with(|| vec![[0.0; 5]; theirs.len()]);
            for (a, b) in ours.iter_mut().zip(theirs) {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
            }
        }
    }

    /// Counts the obstacles' moves of one step, from the situation `before` the step
    /// and the one it ended in, `after` (what a camera sees at consecutive steps).
    /// Returns the obstacle turns counted: none when the step ended before the
    /// obstacles moved (the robot reached the human, or stepped onto an obstacle's
    /// cell), else `K`. Everything read is in the two situations: the house's map and
    /// the rules of SPEC §3 steps 1-4 and 6, never the obstacles' law.
    ///
    /// On a house whose situations hold headings (SPEC §10), `before`'s headings are
    /// what the camera saw (each obstacle's last move, none at a start), and each move
    /// is counted by its obstacle's heading too.
    pub fn observe(&mut self, house: &House, before: Parts, after: Parts) -> Result<u32, Unexplained> {
        self.observe_seen(house, before, after, true)
    }

    /// [`Estimate::observe`], where `headings_seen` says whether `before`'s headings are
    /// what the camera saw; when they are not (a log's first frame, whose previous move
    /// no frame shows), the moves are counted by picture only.
    pub fn observe_seen(
        &mut self,
        house: &House,
        before: Parts,
        after: Parts,
        headings_seen: bool,
    ) -> Result<u32, Unexplained> {
        let turns = turns_of(house, before, after)?;
        if house.walk().has_headings() && self.headed.is_none() {
            self.headed = Some(Box::new([[[0.0; 5]; 5]; PICTURES]));
            self.celled = Some(vec![[0.0; 5]; house.free_cells().len() * PICTURES * HEADINGS]);
        }
        if turns == 0 {
            return Ok(0);
        }
        // Count the readings, then give each an equal part.
        let mut n = 0u32;
        readings_each(house, before, after, &mut |_| n += 1);
        let part = 1.0 / f64::from(n);
        let mut headed = if headings_seen { self.headed.as_deref_mut() } else { None };
        let mut celled = if headings_seen { self.celled.as_deref_mut() } else { None };
        readings_each(house, before, after, &mut |reading| {
            for &(picture, outcome, heading, from) in reading {
                self.counts[usize::from(picture)][usize::from(outcome)] += part;
                if let Some(h) = headed.as_deref_mut() {
                    h[usize::from(picture)][usize::from(heading)][usize::from(outcome)] += part;
                }
                if let Some(c) = celled.as_deref_mut() {
                    let i = (from as usize * PICTURES + usize::from(picture)) * HEADINGS + usize::from(heading);
                    c[i][usize::from(outcome)] += part;
                }
            }
        });
        Ok(turns)
    }

    /// What makes the counts by heading and by cell disagree with the counts by picture,
    /// if anything: each move counted by (picture, heading) is counted by picture too
    /// (so by heading at most as often: a camera log's first frames count by picture
    /// only), and by (cell, picture, heading) once (so those add up to it). Sums are
    /// compared to `1e-9` of their size, the rounding of fractional parts added in
    /// other orders.
    pub fn inconsistency(&self) -> Option<String> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
        let headed = self.headed.as_deref()?;
        for (picture, (table, by_picture)) in headed.iter().zip(&self.counts).enumerate() {
            for (o, &all) in by_picture.iter().enumerate() {
                let by_heading: f64 = table.iter().map(|row| row[o]).sum();
                if by_heading > all && !close(by_heading, all) {
                    return Some(format!(
                        "picture {picture} counts {by_heading} `{}` moves by heading but {all} in all",
                        MOVE_NAMES[o]
                    ));
                }
            }
        }
        let celled = self.celled.as_deref()?;
        for (picture, table) in headed.iter().enumerate() {
            for (heading, row) in table.iter().enumerate() {
                let i = picture * HEADINGS + heading;
                for (o, &want) in row.iter().enumerate() {
                    let by_cell: f64 = celled.iter().skip(i).step_by(PICTURES * HEADINGS).map(|row| row[o]).sum();
                    if !close(by_cell, want) {
                        return Some(format!(
                            "picture {picture} heading `{}` counts {want} `{}` moves but its cells {by_cell}",
                            crate::HEADING_NAMES[heading],
                            MOVE_NAMES[o]
                        ));
                    }
                }
            }
        }
        None
    }

    /// The heading test of the moves counted by heading (`None` on a random-walk house).
    pub fn heading_test(&self) -> Option<HeadingTest> {
        self.headed.as_deref().map(HeadingTest::of)
    }

    /// The law by (picture, heading) of this estimate, each (picture, heading) pooled
    /// toward the picture's law ([`Estimate::law`]); `None` on a random-walk house.
    pub fn heading_law(&self) -> Option<HeadingLaw> {
        self.headed.as_deref().map(|counts| HeadingLaw::pooled(counts, &self.law()))
    }

    /// The cell test of the moves counted by (cell, picture, heading): whether the
    /// obstacle's cell changes its move beyond its picture and heading (`None` on a
    /// random-walk house).
    pub fn cell_test(&self) -> Option<HeadingTest> {
        self.celled.as_deref().map(HeadingTest::of_cells)
    }

    /// What the model learner plans with: the law by (picture, heading) when the heading
    /// test finds that headings change the moves, by (cell, picture, heading) when the
    /// cell test then finds that cells do too, else the law by picture.
    pub fn plan_law(&self) -> PlanLaw {
        match (self.heading_test(), self.heading_law()) {
            (Some(test), Some(law)) if test.headings_matter() => match (self.cell_test(), &self.celled) {
                (Some(cells), Some(counts)) if cells.headings_matter() => PlanLaw::Cell(CellLaw::pooled(counts, &law)),
                _ => PlanLaw::Heading(law),
            },
            _ => PlanLaw::Picture(self.law()),
        }
    }

    /// The pooled rate of staying among turns with at least one open neighbour, and its
    /// standard error `sqrt(q (1 - q) / n)` with `q = (stays + 0.5) / (n + 1)`, so that
    /// a rate of 0 or 1 seen in `n` turns still has an error (about `sqrt(1 / 2) / n`):
    /// the estimate of a lazy house's `p`.
    pub fn stay_rate(&self) -> (f64, f64) {
        let (stays, turns) = self.pooled_stays();
        if turns == 0.0 {
            return (0.0, f64::INFINITY);
        }
        let q = (stays + 0.5) / (turns + 1.0);
        (stays / turns, (q * (1.0 - q) / turns).sqrt())
    }

    fn pooled_stays(&self) -> (f64, f64) {
        let rows = self.counts.iter().skip(1);
        rows.fold((0.0, 0.0), |(s, n), row| (s + row[0], n + row.iter().sum::<f64>()))
    }

    /// The law this estimate gives: for each picture, the posterior mean of a
    /// Dirichlet prior of weight [`PRIOR_WEIGHT`] whose mean stays with the pooled
    /// stay rate `(stays + 1) / (turns + 2)` of all pictures with an open neighbour and
    /// moves to each open neighbour alike with the rest (staying for sure with none
    /// open). So a picture never seen moves as an average obstacle of this house, and
    /// one seen often moves as observed.
    pub fn law(&self) -> EstimatedLaw {
        let (stays, turns) = self.pooled_stays();
        let pooled = (stays + 1.0) / (turns + 2.0);
        let mut shares = [[0.0; 5]; PICTURES];
        for (picture, (row, out)) in self.counts.iter().zip(shares.iter_mut()).enumerate() {
            let mut prior = [0.0; 5];
            crate::RandomWalk::new(pooled).split(picture as u8, 1.0, &mut prior);
            let n: f64 = row.iter().sum();
            for o in 0..5 {
                out[o] = (row[o] + PRIOR_WEIGHT * prior[o]) / (n + PRIOR_WEIGHT);
            }
        }
        EstimatedLaw { shares }
    }
}

/// A law of one obstacle's move by local picture: `shares[picture][outcome]`, each row
/// summing to 1 over the open directions and staying.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatedLaw {
    shares: [[f64; 5]; PICTURES],
}

impl EstimatedLaw {
    /// The law `law` as a table of pictures (the house's own law, for example).
    pub fn of(law: &impl Walk) -> EstimatedLaw {
        let mut shares = [[0.0; 5]; PICTURES];
        for (picture, row) in shares.iter_mut().enumerate() {
            law.split(picture as u8, 1.0, row);
        }
        EstimatedLaw { shares }
    }

    /// The probabilities of the outcomes ([`MOVE_NAMES`]) in `picture`.
    pub fn shares(&self, picture: u8) -> &[f64; 5] {
        &self.shares[usize::from(picture) % PICTURES]
    }
}

impl Walk for EstimatedLaw {
    #[inline]
    fn split(&self, open: u8, mass: f64, out: &mut [f64; 5]) {
        let row = &self.shares[usize::from(open)];
        for o in 0..5 {
            out[o] = mass * row[o];
        }
    }

    /// One draw `u` uniform in `[0, 1)`, the outcome whose cumulative share first
    /// exceeds it (staying, then the open sides in direction order).
    fn sample<R: Rng + ?Sized>(&self, open: u8, _n: u32, rng: &mut R) -> Option<usize> {
        let row = &self.shares[usize::from(open)];
        let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        if open == 0 {
            // No open side: the obstacle stays where it is (the trait's `Some(0)`).
            return Some(0);
        }
        let mut sum = row[0];
        if u < sum {
            return None;
        }
        let mut j = 0;
        for d in 0..4 {
            if open & (1 << d) != 0 {
                sum += row[1 + d];
                if u < sum {
                    return Some(j);
                }
                j += 1;
            }
        }
        // Rounding left `u` above the last cumulative share: the last open side.
        Some(j - 1)
    }
}

/// Whether the step from `before` to `after` (consecutive situations of one episode)
/// is one the rules allow, and the obstacle turns it holds: `K`, or 0 when the step
/// ended before the obstacles move (SPEC §3 steps 2 and 4). The error says what no
/// step can do: the human or a put-down ball moving, the robot or an obstacle jumping.
pub fn explain_step(house: &House, before: Parts, after: Parts) -> Result<u32, Unexplained> {
    turns_of(house, before, after)
}

fn turns_of(house: &House, before: Parts, after: Parts) -> Result<u32, Unexplained> {
    if before.human != after.human {
        return Err(Unexplained("the human moved".into()));
    }
    let robot = house.free_cells()[before.robot as usize];
    let robot_after = house.free_cells()[after.robot as usize];
    if robot.manhattan(robot_after) > 1 {
        return Err(Unexplained(format!("the robot jumped from {robot} to {robot_after}")));
    }
    let held_before = before.ball == house.held();
    if held_before && after.ball != house.held() {
        return Err(Unexplained("the held ball was put down".into()));
    }
    if !held_before && after.ball != before.ball && after.ball != house.held() {
        return Err(Unexplained("the ball moved without being held".into()));
    }
    // The step ended at SPEC §3 step 4 (the human reached) or step 2 (the robot
    // stepped onto an obstacle): the obstacles did not move.
    if after.robot == after.human || house.set_has(before.obstacle, after.robot) {
        if after.obstacle != before.obstacle {
            return Err(Unexplained("the obstacles moved in a step that ended before they move".into()));
        }
        return Ok(0);
    }
    let mut found = false;
    readings_each(house, before, after, &mut |_| found = true);
    if !found {
        let show = |set: u32| {
            let cells: Vec<String> =
                house.set_cells(set).iter().map(|&c| house.free_cells()[usize::from(c)].to_string()).collect();
            cells.join(" ")
        };
        return Err(Unexplained(format!(
            "no move of the obstacles leads from {} to {} (each moves at most one cell, to a free cell that is not \
             the human's nor another obstacle's)",
            show(before.obstacle),
            show(after.obstacle)
        )));
    }
    Ok(house.obstacle_count())
}

/// The situation `after` with each obstacle's heading as the step from `before` shows
/// it (SPEC §10: the direction of its move, none after a stay), read from the two
/// situations alone as a camera's consecutive frames give them; `None` when no move of
/// the obstacles explains the step, none was made (the step ended before they move), or
/// two readings of it give different headings (alike obstacles trading places).
pub fn seen_headings(house: &House, before: Parts, after: Parts) -> Option<Parts> {
    if turns_of(house, before, after).ok()? == 0 {
        return None;
    }
    let k = house.obstacle_count() as usize;
    let mut cells = house.cells_of_set(before.obstacle);
    let mut courses = house.courses_of(before.obstacle);
    let target = house.cells_of_set(after.obstacle);
    let target = &target[..k];
    let mut seen: Option<u32> = None;
    let mut ambiguous = false;
    house.course_turns(
        before.human,
        &mut cells,
        &mut courses,
        (),
        &mut |_, from, turn, _, ()| {
            let mut follow = [None; 5];
            if target.contains(&from) {
                follow[0] = Some(());
            }
            for d in 0..4 {
                if turn.open & (1 << d) != 0 && target.contains(&turn.to[d]) {
                    follow[1 + d] = Some(());
                }
            }
            Follow::Each(follow)
        },
        &mut |cells, courses, ()| {
            // Each obstacle ends on a cell of `after`, no two on one: `after`'s set.
            let rank = house.config_rank(cells, courses);
            match seen {
                None => seen = Some(rank),
                Some(r) if r != rank => ambiguous = true,
                Some(_) => {}
            }
        },
    );
    if ambiguous {
        return None;
    }
    seen.map(|obstacle| Parts { obstacle, ..after })
}

/// What sees each reading: one `(picture, outcome, heading, free cell)` per obstacle.
type EachReading<'a> = dyn FnMut(&[(u8, u8, u8, u32)]) + 'a;

/// Calls `each` with every reading of the obstacles' move from `before` to `after`: one
/// `(picture, outcome, heading before)` per obstacle, in their order of moving ([`House::obstacle_turns`]:
/// SPEC §9's reading order of their cells before the step, each seeing the others where
/// they are then).
fn readings_each(house: &House, before: Parts, after: Parts, each: &mut EachReading<'_>) {
    let k = house.obstacle_count() as usize;
    let mut cells = house.cells_of_set(before.obstacle);
    let target = house.cells_of_set(after.obstacle);
    let target = &target[..k];
    let courses = house.courses_of(before.obstacle);
    house.obstacle_turns(
        before.human,
        &mut cells,
        [(0u8, 0u8, 0u8, 0u32); 4],
        // An obstacle moves once, so where it ends is where it went: one of the cells
        // after.
        &mut |i, from, turn, reading| {
            let mut follow = [None; 5];
            let with = |o: u8| {
                let mut r = reading;
                r[i] = (turn.open, o, courses[i].heading, from);
                Some(r)
            };
            if target.contains(&from) {
                follow[0] = with(0);
            }
            for d in 0..4 {
                if turn.open & (1 << d) != 0 && target.contains(&turn.to[d]) {
                    follow[1 + d] = with(1 + d as u8);
                }
            }
            Follow::Each(follow)
        },
        &mut |_, reading| each(&reading[..k]),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Action;
    use crate::Step;
    use crate::episode_rng;
    use rand::RngExt;

    /// Random-policy episodes of `house`, every step observed.
    fn observed(house: &House, episodes: u64) -> Estimate {
        let mut estimate = Estimate::new();
        for e in 0..episodes {
            let mut rng = episode_rng(7, e);
            let mut p = crate::StartDistribution::Uniform.sample(house, &mut rng);
            for _ in 0..100 {
                let action = Action::ALL[rng.random_range(0..4)];
                let (step, after) = house.step_to(p, action, &mut rng);
                estimate.observe(house, p, after).unwrap();
                match step {
                    Step::Continue(next) => p = next,
                    Step::End(_) => break,
                }
            }
        }
        estimate
    }

    #[test]
    fn the_lazy_house_stays_a_quarter_of_its_turns() {
        let text = include_str!("../../layouts/lazy-obstacle.toml");
        let house = House::from_toml(text).unwrap();
        let estimate = observed(&house, 3000);
        let (p, se) = estimate.stay_rate();
        assert!(estimate.observations() > 50_000.0, "{}", estimate.observations());
        assert!((p - 0.25).abs() < 4.0 * se, "p {p} ± {se}");
        assert!(se < 0.003, "{se}");
    }

    #[test]
    fn the_moves_of_two_obstacles_are_read_as_the_law_says() {
        let house = House::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap();
        let estimate = observed(&house, 2000);
        let law = estimate.law();
        let (p, se) = estimate.stay_rate();
        assert!(p < 3.0 * se + 1e-9, "the obstacles never stay: {p} ± {se}");
        // Every open direction of a picture seen often is drawn alike; most pictures
        // are seen often in 2000 episodes (7 of the 15 with an open side).
        let mut checked = 0;
        for picture in 1..PICTURES as u8 {
            let n = f64::from(picture.count_ones());
            let seen: f64 = estimate.counts()[usize::from(picture)].iter().sum();
            if seen < 2000.0 {
                continue;
            }
            checked += 1;
            for d in 0..4 {
                if picture & (1 << d) != 0 {
                    let share = law.shares(picture)[1 + d];
                    let se = (share * (1.0 - share) / seen).sqrt();
                    assert!((share - 1.0 / n).abs() < 5.0 * se + 1e-3, "picture {picture:04b} dir {d}: {share}");
                }
            }
        }
        assert!(checked >= 5, "only {checked} pictures seen 2000 times");
    }

    #[test]
    fn steps_that_end_before_the_obstacles_move_count_nothing() {
        let house = House::default();
        let p = |robot: (u32, u32), obstacle: (u32, u32), ball: Option<(u32, u32)>| {
            let s = crate::Situation {
                robot: robot.into(),
                obstacles: crate::Obstacles::one(obstacle.into()),
                human: (4, 4).into(),
                ball: ball.map(Into::into),
            };
            house.parts(&s).unwrap()
        };
        let mut e = Estimate::new();
        // Onto the obstacle (step 2), onto the human (step 4): no turn.
        assert_eq!(e.observe(&house, p((0, 0), (1, 0), Some((8, 4))), p((1, 0), (1, 0), Some((8, 4)))), Ok(0));
        assert_eq!(e.observe(&house, p((4, 3), (0, 0), None), p((4, 4), (0, 0), None)), Ok(0));
        assert_eq!(e.observations(), 0.0);
        // The obstacle moving onto the robot (step 6) is a turn.
        assert_eq!(e.observe(&house, p((0, 0), (2, 0), Some((8, 4))), p((1, 0), (1, 0), Some((8, 4)))), Ok(1));
        assert_eq!(e.observations(), 1.0);
        // From (2, 0) the obstacle can go left, right or down: picture 0b1110.
        assert_eq!(e.counts()[0b1110][1 + Action::Left as usize], 1.0);
        let jump = e.observe(&house, p((0, 0), (2, 0), Some((8, 4))), p((0, 0), (4, 0), Some((8, 4))));
        assert!(jump.unwrap_err().0.contains("no move of the obstacles leads from `(2,0)` to `(4,0)`"));
        let robot = e.observe(&house, p((0, 0), (2, 0), Some((8, 4))), p((2, 1), (3, 0), Some((8, 4))));
        assert!(robot.unwrap_err().0.contains("the robot jumped"));
    }

    #[test]
    fn the_law_of_the_true_counts_is_the_true_law_and_unseen_pictures_follow_the_prior() {
        let house = House::from_toml(include_str!("../../layouts/lazy-obstacle.toml")).unwrap();
        let exact = EstimatedLaw::of(house.walk().random().unwrap());
        let mut counts = [[0.0; 5]; PICTURES];
        for (picture, row) in counts.iter_mut().enumerate() {
            house.walk().random().unwrap().split(picture as u8, 4e12, row);
        }
        let law = Estimate::from_counts(counts).unwrap().law();
        for picture in 0..PICTURES as u8 {
            for o in 0..5 {
                assert!((law.shares(picture)[o] - exact.shares(picture)[o]).abs() < 1e-9);
            }
        }
        let none = Estimate::new().law();
        assert_eq!(none.shares(0), &[1.0, 0.0, 0.0, 0.0, 0.0]);
        // No data: stay 1/2 (Laplace), the rest alike.
        assert_eq!(none.shares(0b0011), &[0.5, 0.25, 0.25, 0.0, 0.0]);
        let mut bad = [[0.0; 5]; PICTURES];
        bad[0][1] = 1.0;
        assert!(Estimate::from_counts(bad).is_none(), "a move up from a picture with nothing open");
    }
}
