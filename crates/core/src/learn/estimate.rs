//! The model learner's estimate of how the obstacles move: counts of every observed
//! obstacle move by local picture, read from consecutive situations alone, and the law
//! they give ([`EstimatedLaw`], with its prior for pictures seen rarely or never). On a
//! house whose situations hold headings (SPEC §10), every move whose obstacle's heading
//! was seen is counted by (picture, heading) and by cell too, for the tests and laws of
//! `heading.rs`: a step one reading explains in those tables, a step several readings
//! explain beside them ([`Ambiguous`]), each reading weighed by its likelihood when
//! they are read.

use serde::{Deserialize, Serialize};

use rand::Rng;

use crate::dynamics::walk::Follow;
use crate::learn::ambiguous::{Ambiguous, ReadTurn, fit};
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
/// (alike obstacles trading places across a square) counts for each reading in equal
/// parts, so counts may be fractional. On a house whose situations hold headings (SPEC
/// §10), the moves whose obstacle's heading was seen are counted by heading as well
/// (`headed[picture][heading][outcome]`) and by cell: there a step one reading explains
/// is counted in those tables, and a step several readings explain is kept with its
/// readings ([`Estimate::ambiguous`]), to be weighed by their likelihood under the law
/// that reads the tables (a heading walker that keeps going makes one reading of a
/// square far likelier than the other). On a random-walk house there are none, and the
/// estimate is written as it always was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    counts: [[f64; 5]; PICTURES],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    headed: Option<Box<HeadedCounts>>,
    /// The same moves by the obstacle's free cell too:
    /// `celled[(cell * PICTURES + picture) * HEADINGS + heading][outcome]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    celled: Option<Vec<[f64; 5]>>,
    /// The steps whose headings were seen that several readings explain, left out of
    /// `headed` and `celled`.
    #[serde(default, skip_serializing_if = "Ambiguous::is_empty")]
    ambiguous: Ambiguous,
    #[serde(skip)]
    resolved: ResolvedOnce,
}

/// [`Estimate::resolved`] computed once for the counts it was read from (emptied when
/// they change; never serialized, and no part of an estimate's equality).
#[derive(Debug, Clone, Default)]
struct ResolvedOnce(std::sync::OnceLock<Option<Resolved>>);

impl PartialEq for ResolvedOnce {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The counts by heading and by cell with each step several readings explain weighed
/// between them by their likelihood (under the law by heading, and by cell), and the
/// two tests read from them.
#[derive(Debug, Clone)]
struct Resolved {
    headed: HeadedCounts,
    celled: Option<Vec<[f64; 5]>>,
    heading_test: HeadingTest,
    cell_test: Option<HeadingTest>,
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
        Estimate {
            counts: [[0.0; 5]; PICTURES],
            headed: None,
            celled: None,
            ambiguous: Ambiguous::default(),
            resolved: ResolvedOnce::default(),
        }
    }

    /// The estimate of these counts (`counts[picture][outcome]`); `None` when a count is
    /// negative or not finite, or an outcome's direction is not open in its picture.
    pub fn from_counts(counts: [[f64; 5]; PICTURES]) -> Option<Estimate> {
        if !counts.iter().enumerate().all(|(picture, row)| counts_ok(picture, row)) {
            return None;
        }
        Some(Estimate { counts, ..Estimate::new() })
    }

    /// This estimate with the counts by (picture, heading) `headed` (a house with
    /// headings' estimate); `None` when a count is negative or not finite, or an
    /// outcome's direction is not open in its picture.
    pub fn with_headed_counts(mut self, headed: HeadedCounts) -> Option<Estimate> {
        if !headed.iter().enumerate().all(|(picture, table)| table.iter().all(|row| counts_ok(picture, row))) {
            return None;
        }
        self.headed = Some(Box::new(headed));
        self.resolved = ResolvedOnce::default();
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
        self.resolved = ResolvedOnce::default();
        Some(self)
    }

    /// This estimate with the steps `ambiguous` that several readings explain (a house
    /// with headings' estimate, after its counts by heading and by cell); `None` when a
    /// step has fewer than two readings, readings of different lengths, a turn to a
    /// closed side, a heading past [`HEADINGS`] or a cell past the cell counts'.
    pub fn with_ambiguous(mut self, ambiguous: Ambiguous) -> Option<Estimate> {
        let cells = self.celled.as_ref().map_or(0, |c| c.len() / (PICTURES * HEADINGS));
        let turn_ok = |t: &ReadTurn| {
            let (picture, outcome) = (usize::from(t.picture), t.outcome);
            picture < PICTURES
                && usize::from(t.heading) < HEADINGS
                && (t.cell as usize) < cells
                && (outcome == 0 || (outcome <= 4 && picture & (1 << (outcome - 1)) != 0))
        };
        let step_ok = |readings: &crate::learn::ambiguous::Readings, times: u64| {
            times > 0
                && readings.len() >= 2
                && !readings[0].is_empty()
                && readings.iter().all(|r| r.len() == readings[0].len() && r.iter().all(turn_ok))
        };
        if !ambiguous.iter().all(|(readings, times)| step_ok(readings, times)) {
            return None;
        }
        self.ambiguous = ambiguous;
        self.resolved = ResolvedOnce::default();
        Some(self)
    }

    /// The counts by (cell, picture, heading) of the moves one reading explains (`None`
    /// on a random-walk house).
    pub fn cell_counts(&self) -> Option<&[[f64; 5]]> {
        self.celled.as_deref()
    }

    /// The steps whose headings were seen that several readings explain (none on a
    /// random-walk house, nor with one obstacle), each with how often it was seen.
    pub fn ambiguous(&self) -> &Ambiguous {
        &self.ambiguous
    }

    /// The counts, `counts[picture][outcome]`.
    pub fn counts(&self) -> &[[f64; 5]; PICTURES] {
        &self.counts
    }

    /// Obstacle turns observed in all.
    pub fn observations(&self) -> f64 {
        self.counts.iter().flatten().sum()
    }

    /// The counts by (picture, heading) of the moves one reading explains:
    /// `headed[picture][heading][outcome]`, on a house whose situations hold headings
    /// (`None` on a random-walk house); [`Estimate::ambiguous`] holds the others.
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
        self.ambiguous.add(&other.ambiguous);
        self.resolved = ResolvedOnce::default();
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
        self.resolved = ResolvedOnce::default();
        if house.walk().has_headings() && self.headed.is_none() {
            self.headed = Some(Box::new([[[0.0; 5]; 5]; PICTURES]));
            self.celled = Some(vec![[0.0; 5]; house.grid().free_cells().len() * PICTURES * HEADINGS]);
        }
        if turns == 0 {
            return Ok(0);
        }
        // Count the readings, then give each an equal part by picture; by heading and
        // cell, a step of one reading is counted, one of several kept with its readings.
        let mut n = 0u32;
        readings_each(house, before, after, &mut |_| n += 1);
        let part = 1.0 / f64::from(n);
        let by_heading = headings_seen && self.headed.is_some();
        let mut readings = Vec::new();
        let (mut headed, mut celled) =
            if by_heading && n == 1 { (self.headed.as_deref_mut(), self.celled.as_deref_mut()) } else { (None, None) };
        readings_each(house, before, after, &mut |reading| {
            for &(picture, outcome, heading, from) in reading {
                self.counts[usize::from(picture)][usize::from(outcome)] += part;
                if let Some(h) = headed.as_deref_mut() {
                    h[usize::from(picture)][usize::from(heading)][usize::from(outcome)] += 1.0;
                }
                if let Some(c) = celled.as_deref_mut() {
                    let i = (from as usize * PICTURES + usize::from(picture)) * HEADINGS + usize::from(heading);
                    c[i][usize::from(outcome)] += 1.0;
                }
            }
            if by_heading && n > 1 {
                readings.push(
                    reading
                        .iter()
                        .map(|&(picture, outcome, heading, cell)| ReadTurn { cell, picture, heading, outcome })
                        .collect(),
                );
            }
        });
        if !readings.is_empty() {
            self.ambiguous.add_step(readings, 1);
        }
        Ok(turns)
    }

    /// What makes the counts by heading and by cell disagree with the counts by picture,
    /// if anything: each move counted by (picture, heading) or kept in a step of several
    /// readings is counted by picture too, each reading in equal parts (so by heading at
    /// most as often: a camera log's first frames count by picture only), and by (cell,
    /// picture, heading) once (so those add up to it). Sums are compared to `1e-9` of
    /// their size, the rounding of fractional parts added in other orders.
    pub fn inconsistency(&self) -> Option<String> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
        let headed = self.headed.as_deref()?;
        let mut kept = [[0.0f64; 5]; PICTURES];
        for (t, part) in self.ambiguous.equal_parts() {
            kept[usize::from(t.picture)][usize::from(t.outcome)] += part;
        }
        for (picture, (table, by_picture)) in headed.iter().zip(&self.counts).enumerate() {
            for (o, &all) in by_picture.iter().enumerate() {
                let by_heading: f64 = table.iter().map(|row| row[o]).sum::<f64>() + kept[picture][o];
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

    /// The moves seen by heading and by cell with the steps several readings explain
    /// weighed between them: by the law by (picture, heading) fitted to them for the
    /// counts by heading, by the law per (cell, picture, heading) for the counts by
    /// cell ([`fit`], maximum likelihood by EM). The heading test is then the
    /// likelihood ratio of the fitted laws by picture and by (picture, heading), the
    /// cell test of those by (picture, heading) and by cell, on what was seen. With no
    /// such step (one obstacle) the tables are the counts and the tests their G tests.
    fn resolved(&self) -> Option<&Resolved> {
        self.resolved.0.get_or_init(|| self.resolve()).as_ref()
    }

    fn resolve(&self) -> Option<Resolved> {
        let headed = self.headed.as_deref()?;
        if self.ambiguous.is_empty() {
            return Some(Resolved {
                headed: *headed,
                celled: self.celled.clone(),
                heading_test: HeadingTest::of(headed),
                cell_test: self.celled.as_deref().map(HeadingTest::of_cells),
            });
        }
        // The degrees of freedom and turns are those of the moves any reading shows
        // (every reading in equal parts), whatever weight the fit gives it.
        let (mut split_headed, mut split_celled) = (*headed, self.celled.clone());
        for (t, part) in self.ambiguous.equal_parts() {
            let (picture, heading, o) = (usize::from(t.picture), usize::from(t.heading), usize::from(t.outcome));
            split_headed[picture][heading][o] += part;
            if let Some(c) = split_celled.as_mut() {
                c[(t.cell as usize * PICTURES + picture) * HEADINGS + heading][o] += part;
            }
        }
        let by_picture: Vec<[f64; 5]> =
            headed.iter().map(|table| std::array::from_fn(|o| table.iter().map(|row| row[o]).sum())).collect();
        let pictures = fit(&by_picture, &self.ambiguous, |t| usize::from(t.picture));
        let headings =
            fit(headed.as_flattened(), &self.ambiguous, |t| usize::from(t.picture) * HEADINGS + usize::from(t.heading));
        let mut completed = [[[0.0; 5]; HEADINGS]; PICTURES];
        completed.as_flattened_mut().copy_from_slice(&headings.completed);
        let heading_test =
            HeadingTest::of(&split_headed).with_statistic(2.0 * (headings.log_likelihood - pictures.log_likelihood));
        let cells = self.celled.as_deref().map(|celled| {
            fit(celled, &self.ambiguous, |t| {
                (t.cell as usize * PICTURES + usize::from(t.picture)) * HEADINGS + usize::from(t.heading)
            })
        });
        let cell_test = cells.as_ref().zip(split_celled.as_deref()).map(|(cells, split)| {
            HeadingTest::of_cells(split).with_statistic(2.0 * (cells.log_likelihood - headings.log_likelihood))
        });
        Some(Resolved { headed: completed, celled: cells.map(|c| c.completed), heading_test, cell_test })
    }

    /// The heading test of the moves counted by heading (`None` on a random-walk house).
    pub fn heading_test(&self) -> Option<HeadingTest> {
        self.resolved().map(|r| r.heading_test)
    }

    /// The law by (picture, heading) of this estimate, each (picture, heading) pooled
    /// toward the picture's law ([`Estimate::law`]); `None` on a random-walk house.
    pub fn heading_law(&self) -> Option<HeadingLaw> {
        self.resolved().map(|r| HeadingLaw::pooled(&r.headed, &self.law()))
    }

    /// The cell test of the moves counted by (cell, picture, heading): whether the
    /// obstacle's cell changes its move beyond its picture and heading (`None` on a
    /// random-walk house).
    pub fn cell_test(&self) -> Option<HeadingTest> {
        self.resolved().and_then(|r| r.cell_test)
    }

    /// What the model learner plans with: the law by (picture, heading) when the heading
    /// test finds that headings change the moves, by (cell, picture, heading) when the
    /// cell test then finds that cells do too, else the law by picture.
    pub fn plan_law(&self) -> PlanLaw {
        let Some(r) = self.resolved().filter(|r| r.heading_test.headings_matter()) else {
            return PlanLaw::Picture(self.law());
        };
        let law = HeadingLaw::pooled(&r.headed, &self.law());
        match (r.cell_test, &r.celled) {
            (Some(cells), Some(counts)) if cells.headings_matter() => PlanLaw::Cell(CellLaw::pooled(counts, &law)),
            _ => PlanLaw::Heading(law),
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
    let robot = house.grid().free_cells()[before.robot as usize];
    let robot_after = house.grid().free_cells()[after.robot as usize];
    if robot.manhattan(robot_after) > 1 {
        return Err(Unexplained(format!("the robot jumped from {robot} to {robot_after}")));
    }
    let held_before = before.ball == house.grid().held();
    if held_before && after.ball != house.grid().held() {
        return Err(Unexplained("the held ball was put down".into()));
    }
    if !held_before && after.ball != before.ball && after.ball != house.grid().held() {
        return Err(Unexplained("the ball moved without being held".into()));
    }
    // The step ended at SPEC §3 step 4 (the human reached) or step 2 (the robot
    // stepped onto an obstacle): the obstacles did not move.
    if after.robot == after.human || house.bodies().set_has(before.obstacle, after.robot) {
        if after.obstacle != before.obstacle {
            return Err(Unexplained("the obstacles moved in a step that ended before they move".into()));
        }
        return Ok(0);
    }
    let mut found = false;
    readings_each(house, before, after, &mut |_| found = true);
    if !found {
        let show = |set: u64| {
            let cells: Vec<String> = house
                .sets()
                .set_cells(set)
                .iter()
                .map(|&c| house.grid().free_cells()[usize::from(c)].to_string())
                .collect();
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
    let mut cells = house.turns().cells_of_set(before.obstacle);
    let mut courses = house.sets().courses_of(before.obstacle);
    let target = house.turns().cells_of_set(after.obstacle);
    let target = &target[..k];
    let mut seen: Option<u64> = None;
    let mut ambiguous = false;
    house.turns().course_turns(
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
            let rank = house.sets().config_rank(cells, courses);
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
/// `(picture, outcome, heading before)` per obstacle, in their order of moving ([`Turns::obstacle_turns`]:
/// SPEC §9's reading order of their cells before the step, each seeing the others where
/// they are then).
fn readings_each(house: &House, before: Parts, after: Parts, each: &mut EachReading<'_>) {
    let k = house.obstacle_count() as usize;
    let mut cells = house.turns().cells_of_set(before.obstacle);
    let target = house.turns().cells_of_set(after.obstacle);
    let target = &target[..k];
    let courses = house.sets().courses_of(before.obstacle);
    house.turns().obstacle_turns(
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
        observed_episodes(house, 0..episodes)
    }

    /// [`observed`] of the episodes numbered `episodes`.
    fn observed_episodes(house: &House, episodes: std::ops::Range<u64>) -> Estimate {
        let mut estimate = Estimate::new();
        for e in episodes {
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
    fn a_step_two_readings_explain_is_weighed_by_their_likelihood() {
        // Two heading walkers (SPEC §10) in a 4x3 room: diagonal neighbours moving into
        // the square's other corners went right and left or down and up, and an
        // obstacle that keeps going makes one reading far likelier than the other. The
        // walk does not depend on the cell: weighed by the fitted law, the cell test
        // finds nothing; the same steps split in equal parts make a cell effect.
        let house = House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nwalk = \"heading\"\nkeep = 0.6\n")
            .unwrap();
        let estimate = observed_episodes(&house, 0..100_000);
        let kept: u64 = estimate.ambiguous().iter().map(|(_, times)| times).sum();
        assert!(kept > 1000 && estimate.ambiguous().iter().all(|(r, _)| r.len() == 2 && r[0].len() == 2), "{kept}");
        assert_eq!(estimate.inconsistency(), None);
        let cells = estimate.cell_test().unwrap();
        assert!(cells.degrees_of_freedom > 100 && cells.p_value > 0.05, "{}", cells.cells_text());
        let mut split = estimate.cell_counts().unwrap().to_vec();
        for (t, part) in estimate.ambiguous().equal_parts() {
            let i = (t.cell as usize * PICTURES + usize::from(t.picture)) * HEADINGS + usize::from(t.heading);
            split[i][usize::from(t.outcome)] += part;
        }
        let equal = HeadingTest::of_cells(&split);
        assert!(equal.p_value < 1e-4, "an equal split finds a cell effect: {}", equal.cells_text());
        assert!(matches!(estimate.plan_law(), PlanLaw::Heading(_)));
        // The law by heading of the weighed steps is the walk's: from an open-sided
        // picture with the heading open, keep + (1 - keep) / n the heading's way.
        let law = estimate.heading_law().unwrap();
        let (up, right) = (1 + Action::Up as u8, 1 + Action::Right as usize);
        let share = law.shares(0b1111, up)[usize::from(up)];
        assert!((share - (0.6 + 0.4 / 4.0)).abs() < 0.02, "{share} {:?}", law.shares(0b1111, up));
        assert!((law.shares(0b1111, up)[right] - 0.1).abs() < 0.02);
    }

    #[test]
    fn the_steps_of_parts_add_up_to_the_whole_bit_for_bit() {
        let house = House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nwalk = \"heading\"\nkeep = 0.6\n")
            .unwrap();
        let whole = observed_episodes(&house, 0..600);
        let (a, b) = (observed_episodes(&house, 0..250), observed_episodes(&house, 250..600));
        for (first, second) in [(&a, &b), (&b, &a)] {
            let mut sum = first.clone();
            sum.add(second);
            assert!(!sum.ambiguous().is_empty());
            assert_eq!(sum.ambiguous(), whole.ambiguous());
            assert_eq!((sum.headed_counts(), sum.cell_counts()), (whole.headed_counts(), whole.cell_counts()));
            assert_eq!((sum.heading_test(), sum.cell_test()), (whole.heading_test(), whole.cell_test()));
            assert_eq!(sum.plan_law(), whole.plan_law());
        }
        // A row that only a reading weighed 0 reaches has no moves, not 0 / 0: the tests
        // of 300 episodes are numbers.
        let few = observed_episodes(&house, 0..300);
        let by_cell =
            |t: &ReadTurn| (t.cell as usize * PICTURES + usize::from(t.picture)) * HEADINGS + usize::from(t.heading);
        let cells = fit(few.cell_counts().unwrap(), few.ambiguous(), by_cell);
        assert!(cells.log_likelihood.is_finite() && cells.completed.iter().flatten().all(|c| c.is_finite()));
        for test in [few.heading_test().unwrap(), few.cell_test().unwrap()] {
            assert!(test.statistic > 0.0 && test.statistic.is_finite() && test.turns.is_finite(), "{test}");
        }
        // And through serde (a training's state between processes).
        let text = serde_json::to_string(&whole).unwrap();
        assert_eq!(serde_json::from_str::<Estimate>(&text).unwrap(), whole);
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
            house.situations().parts(&s).unwrap()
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
