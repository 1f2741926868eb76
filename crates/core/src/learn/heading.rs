//! Whether the obstacles' headings (SPEC §10: the direction of each one's last move)
//! change how they move, as the model learner reads it from what it saw: a
//! likelihood-ratio test of the law by picture against the law by (picture, heading)
//! ([`HeadingTest`]), and the law by (picture, heading) itself ([`HeadingLaw`]), pooled
//! toward the picture's law where a heading was seen rarely; the same test and law one
//! level down, by the obstacle's cell too ([`CellLaw`]).

use serde::{Deserialize, Serialize};

use crate::dynamics::walk::Follow;
use crate::{EstimatedLaw, House, ObstacleLaw, PICTURES};

/// The headings an obstacle may have, in this order: none (at a start, after a stay),
/// then after a move up, down, left or right (the [`crate::Action`] ids plus one).
pub const HEADINGS: usize = 5;

/// The headings' names, as [`HEADINGS`] orders them (`none` is `-1` in a policy file's
/// columns, the action ids of the others).
pub const HEADING_NAMES: [&str; HEADINGS] = ["none", "up", "down", "left", "right"];

/// How strongly a picture's law counts, in observations, as the prior of each of its
/// headings: a (picture, heading) seen `n` times gets `n / (n + HEADING_PRIOR_WEIGHT)`
/// of its own frequencies and the rest from its picture's law (itself pooled toward
/// the house's average by [`crate::PRIOR_WEIGHT`]).
pub const HEADING_PRIOR_WEIGHT: f64 = 4.0;

/// The level of the heading test: headings are planned with when the test's p-value is
/// below it (and, once they are, the obstacles' cells when the cell test's is).
pub const HEADING_TEST_LEVEL: f64 = 0.01;

/// How strongly a (picture, heading)'s law counts, in observations, as the prior of
/// each cell's: a (cell, picture, heading) seen `n` times gets `n / (n +
/// CELL_PRIOR_WEIGHT)` of its own frequencies and the rest from the (picture, heading).
pub const CELL_PRIOR_WEIGHT: f64 = 4.0;

/// Counts of observed moves by picture, heading and outcome:
/// `counts[picture][heading][outcome]`.
pub type HeadedCounts = [[[f64; 5]; HEADINGS]; PICTURES];

/// The likelihood-ratio test (G test) of "an obstacle's move depends on its picture
/// alone" against "on its picture and its heading", on the turns whose heading was
/// seen: `G = 2 sum n ln(n / expected)`, chi-square with the degrees of freedom of the
/// pictures' (heading x outcome) tables as seen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadingTest {
    /// `G`, twice the log-likelihood ratio of the two laws (at their maximum).
    pub statistic: f64,
    /// The degrees of freedom: per picture, (headings seen - 1) x (outcomes seen - 1).
    pub degrees_of_freedom: u32,
    /// The chance of a `G` at least this large if headings changed nothing.
    pub p_value: f64,
    /// The turns the test counts: those whose obstacle's heading was seen.
    pub turns: f64,
}

impl HeadingTest {
    /// Reads the test from counts by (picture, heading, outcome).
    pub fn of(counts: &HeadedCounts) -> HeadingTest {
        HeadingTest::of_tables(counts.iter().map(|table| table.to_vec()))
    }

    /// The cell test: "the move depends on the (picture, heading)" against "on the
    /// obstacle's cell too", from counts by (cell, picture, heading)
    /// (`counts[(cell * PICTURES + picture) * HEADINGS + heading]`).
    pub fn of_cells(counts: &[[f64; 5]]) -> HeadingTest {
        let cells = counts.len() / (PICTURES * HEADINGS);
        HeadingTest::of_tables(
            (0..PICTURES * HEADINGS)
                .map(|ph| (0..cells).map(|c| counts[c * PICTURES * HEADINGS + ph]).collect::<Vec<[f64; 5]>>()),
        )
    }

    /// The G test of independence summed over tables of rows of outcome counts.
    fn of_tables(tables: impl Iterator<Item = Vec<[f64; 5]>>) -> HeadingTest {
        let (mut statistic, mut df, mut turns) = (0.0f64, 0u32, 0.0f64);
        for table in tables {
            let rows: Vec<f64> = table.iter().map(|row| row.iter().sum()).collect();
            let mut columns = [0.0f64; 5];
            for row in &table {
                for (c, &n) in columns.iter_mut().zip(row) {
                    *c += n;
                }
            }
            let total: f64 = rows.iter().sum();
            turns += total;
            let seen_rows = rows.iter().filter(|&&r| r > 0.0).count() as u32;
            let seen_columns = columns.iter().filter(|&&c| c > 0.0).count() as u32;
            if seen_rows < 2 || seen_columns < 2 {
                continue;
            }
            df += (seen_rows - 1) * (seen_columns - 1);
            for (row, &r) in table.iter().zip(&rows) {
                for (&n, &c) in row.iter().zip(&columns) {
                    if n > 0.0 {
                        statistic += 2.0 * n * (n * total / (r * c)).ln();
                    }
                }
            }
        }
        let statistic = statistic.max(0.0);
        HeadingTest { statistic, degrees_of_freedom: df, p_value: chi_square_survival(statistic, df), turns }
    }

    /// This test with the statistic `statistic` (a likelihood ratio read otherwise than
    /// from its tables, clamped at 0; the tables' own if it is not a number) and its
    /// p-value on the same degrees of freedom.
    pub(crate) fn with_statistic(self, statistic: f64) -> HeadingTest {
        if !statistic.is_finite() {
            return self;
        }
        let statistic = statistic.max(0.0);
        HeadingTest { statistic, p_value: chi_square_survival(statistic, self.degrees_of_freedom), ..self }
    }

    /// Whether the test finds that headings change the moves (its p-value below
    /// [`HEADING_TEST_LEVEL`]).
    pub fn headings_matter(&self) -> bool {
        self.degrees_of_freedom > 0 && self.p_value < HEADING_TEST_LEVEL
    }
}

impl HeadingTest {
    /// The test as [`std::fmt::Display`] shows it, for the cell test.
    pub fn cells_text(&self) -> String {
        format!(
            "G = {:.1} on {} degrees of freedom, p = {:.2e}: {}",
            self.statistic,
            self.degrees_of_freedom,
            self.p_value,
            if self.headings_matter() {
                "the obstacles' cells change the moves too (planned with a law per cell)"
            } else {
                "no evidence that the obstacles' cells change the moves"
            }
        )
    }
}

impl std::fmt::Display for HeadingTest {
    /// `G = 1234.5 on 30 degrees of freedom, p = 1.2e-20, 5e4 turns: headings change the moves`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "G = {:.1} on {} degrees of freedom, p = {:.2e}, {:.0} turns with a seen heading: {}",
            self.statistic,
            self.degrees_of_freedom,
            self.p_value,
            self.turns,
            if self.headings_matter() {
                "headings change the moves (planned with headings)"
            } else {
                "no evidence that headings change the moves (planned on cells alone)"
            }
        )
    }
}

/// `P(X >= x)` for `X` chi-square with `df` degrees of freedom (1 for `df = 0`): the
/// regularized upper incomplete gamma function `Q(df / 2, x / 2)`.
pub fn chi_square_survival(x: f64, df: u32) -> f64 {
    if df == 0 || x <= 0.0 || x.is_nan() {
        return 1.0;
    }
    gamma_q(f64::from(df) / 2.0, x / 2.0)
}

/// `ln Γ(a)` for `a > 0` (Lanczos, g = 7, 9 terms: about 15 digits).
fn ln_gamma(a: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if a < 0.5 {
        // Reflection: Γ(a) Γ(1 - a) = π / sin(π a).
        return (std::f64::consts::PI / (std::f64::consts::PI * a).sin()).ln() - ln_gamma(1.0 - a);
    }
    let a = a - 1.0;
    let t = a + 7.5;
    let sum = G[1..].iter().enumerate().fold(G[0], |s, (i, &g)| s + g / (a + 1.0 + i as f64));
    0.5 * (2.0 * std::f64::consts::PI).ln() + (a + 0.5) * t.ln() - t + sum.ln()
}

/// The regularized upper incomplete gamma function `Q(a, x)`, `a > 0`, `x > 0`: the
/// series of `P` below `x = a + 1`, Lentz's continued fraction of `Q` above.
fn gamma_q(a: f64, x: f64) -> f64 {
    let front = (a * x.ln() - x - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        return (1.0 - sum * front).clamp(0.0, 1.0);
    }
    let tiny = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..1000 {
        let an = -f64::from(i) * (f64::from(i) - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < tiny {
            d = tiny;
        }
        c = b + an / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (front * h).clamp(0.0, 1.0)
}

/// A law of one obstacle's move by local picture and heading:
/// `shares[picture][heading][outcome]`, each row summing to 1 over the open directions
/// and staying. It plans on a house whose states hold headings (SPEC §10); a
/// destination in the state, which the law does not see, is carried along unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingLaw {
    shares: Box<[[[f64; 5]; HEADINGS]; PICTURES]>,
}

impl HeadingLaw {
    /// The law of `counts`, each (picture, heading) pooled toward `picture`'s shares
    /// with weight [`HEADING_PRIOR_WEIGHT`].
    pub(crate) fn pooled(counts: &HeadedCounts, picture: &EstimatedLaw) -> HeadingLaw {
        let mut shares = Box::new([[[0.0; 5]; HEADINGS]; PICTURES]);
        for (p, (table, out)) in counts.iter().zip(shares.iter_mut()).enumerate() {
            let prior = picture.shares(p as u8);
            for (row, out) in table.iter().zip(out.iter_mut()) {
                let n: f64 = row.iter().sum();
                for o in 0..5 {
                    out[o] = (row[o] + HEADING_PRIOR_WEIGHT * prior[o]) / (n + HEADING_PRIOR_WEIGHT);
                }
            }
        }
        HeadingLaw { shares }
    }

    /// The probabilities of the outcomes ([`crate::MOVE_NAMES`]) in `picture` with
    /// heading `heading` (0 none, `1 + d` after a move in direction `d`).
    pub fn shares(&self, picture: u8, heading: u8) -> &[f64; 5] {
        &self.shares[usize::from(picture) % PICTURES][usize::from(heading) % HEADINGS]
    }
}

impl ObstacleLaw for HeadingLaw {
    fn law(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        house.turns().course_law_by(human, set, out, &mut |_, turn, course, mass| {
            let row = self.shares(turn.open, course.heading);
            Follow::Each(row.map(|share| (share > 0.0).then_some(mass * share)))
        });
    }
}

/// A law of one obstacle's move by its free cell, local picture and heading:
/// `shares[(cell * PICTURES + picture) * HEADINGS + heading][outcome]` (a person drawn
/// to places moves differently in different cells).
#[derive(Debug, Clone, PartialEq)]
pub struct CellLaw {
    shares: Vec<[f64; 5]>,
}

impl CellLaw {
    /// The law of `counts` (by cell, picture, heading), each pooled toward `law`'s
    /// (picture, heading) with weight [`CELL_PRIOR_WEIGHT`].
    pub(crate) fn pooled(counts: &[[f64; 5]], law: &HeadingLaw) -> CellLaw {
        let shares = counts
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let (picture, heading) = ((i / HEADINGS) % PICTURES, i % HEADINGS);
                let prior = law.shares(picture as u8, heading as u8);
                let n: f64 = row.iter().sum();
                std::array::from_fn(|o| (row[o] + CELL_PRIOR_WEIGHT * prior[o]) / (n + CELL_PRIOR_WEIGHT))
            })
            .collect();
        CellLaw { shares }
    }

    /// The free cells it has a law for.
    pub fn cells(&self) -> usize {
        self.shares.len() / (PICTURES * HEADINGS)
    }

    /// The probabilities of the outcomes of an obstacle at free cell `cell` in
    /// `picture` with heading `heading`.
    pub fn shares(&self, cell: u32, picture: u8, heading: u8) -> &[f64; 5] {
        let i =
            (cell as usize * PICTURES + usize::from(picture) % PICTURES) * HEADINGS + usize::from(heading) % HEADINGS;
        &self.shares[i]
    }
}

impl ObstacleLaw for CellLaw {
    fn law(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        house.turns().course_law_by(human, set, out, &mut |from, turn, course, mass| {
            let row = self.shares(from, turn.open, course.heading);
            Follow::Each(row.map(|share| (share > 0.0).then_some(mass * share)))
        });
    }
}

/// What the model learner plans with: the law by picture (SPEC §9's state), or by
/// picture and heading when its estimate's [`HeadingTest`] finds that headings matter,
/// or by cell, picture and heading when the cell test finds that cells matter too.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // one a plan, not in a hot loop
pub enum PlanLaw {
    /// By picture alone.
    Picture(EstimatedLaw),
    /// By picture and heading.
    Heading(HeadingLaw),
    /// By cell, picture and heading.
    Cell(CellLaw),
}

/// A law by picture alone plans as [`PlanLaw::Picture`].
impl From<EstimatedLaw> for PlanLaw {
    fn from(law: EstimatedLaw) -> Self {
        PlanLaw::Picture(law)
    }
}

impl ObstacleLaw for PlanLaw {
    fn law(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        match self {
            PlanLaw::Picture(law) => law.law(house, human, set, out),
            PlanLaw::Heading(law) => law.law(house, human, set, out),
            PlanLaw::Cell(law) => law.law(house, human, set, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chi_square_tail_has_its_known_values() {
        // Two degrees of freedom: exp(-x / 2) exactly; the 5% points of 1 and 10.
        for x in [0.1, 1.0, 5.0, 40.0] {
            assert!((chi_square_survival(x, 2) - (-x / 2.0f64).exp()).abs() < 1e-12, "{x}");
        }
        assert!((chi_square_survival(3.841_458_820_694_124, 1) - 0.05).abs() < 1e-9);
        assert!((chi_square_survival(18.307_038_053_275_146, 10) - 0.05).abs() < 1e-9);
        assert!((chi_square_survival(50.892_181_542_953_4, 30) - 0.01).abs() < 1e-9);
        assert_eq!(chi_square_survival(0.0, 3), 1.0);
        assert_eq!(chi_square_survival(7.0, 0), 1.0);
    }

    #[test]
    fn the_test_finds_a_heading_that_changes_the_moves_and_none_that_does_not() {
        // Picture 0b1111, headings none and up: alike (25 each side), then up kept.
        let mut counts = [[[0.0; 5]; HEADINGS]; PICTURES];
        counts[15][0] = [0.0, 25.0, 25.0, 25.0, 25.0];
        counts[15][1] = [0.0, 25.0, 25.0, 25.0, 25.0];
        let alike = HeadingTest::of(&counts);
        assert_eq!((alike.statistic, alike.degrees_of_freedom, alike.turns), (0.0, 3, 200.0));
        assert!(!alike.headings_matter());
        counts[15][1] = [0.0, 70.0, 10.0, 10.0, 10.0];
        let kept = HeadingTest::of(&counts);
        assert!(kept.headings_matter() && kept.p_value < 1e-8, "{kept}");
        // G by hand: the columns 95, 35, 35, 35 of 200, each row 100.
        let e = |n: f64, c: f64| 2.0 * n * (n * 200.0 / (100.0 * c)).ln();
        let g = e(25.0, 95.0) + 3.0 * e(25.0, 35.0) + e(70.0, 95.0) + 3.0 * e(10.0, 35.0);
        assert!((kept.statistic - g).abs() < 1e-9, "{} vs {g}", kept.statistic);
    }
}
