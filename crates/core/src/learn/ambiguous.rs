//! Steps that several readings explain (alike obstacles trading places across a
//! square), kept with how often each was seen ([`Ambiguous`]), and each reading weighed
//! by its likelihood under a model of the moves (EM, [`fit`]) when the counts by heading
//! and by cell are read.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One obstacle's turn as one reading of a step gives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ReadTurn {
    /// The obstacle's free cell before the step.
    pub cell: u32,
    /// Its local picture in its turn (bits `1 << d` of the open directions).
    pub picture: u8,
    /// Its heading before the step ([`crate::HEADING_NAMES`]' order).
    pub heading: u8,
    /// Its outcome ([`crate::MOVE_NAMES`]' order).
    pub outcome: u8,
}

/// The readings of one step, in the order [`crate::Estimate::observe`] finds them: each
/// the turns of the obstacles in their order of moving.
pub type Readings = Vec<Vec<ReadTurn>>;

/// Steps that two or more readings explain, each with how often it was seen. The
/// multiplicities are integers, so adding the steps of parts of a training is exact in
/// any order: the parts add up to the whole training bit for bit.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "Vec<(Readings, u64)>", into = "Vec<(Readings, u64)>")]
pub struct Ambiguous {
    steps: BTreeMap<Readings, u64>,
}

impl From<Vec<(Readings, u64)>> for Ambiguous {
    fn from(steps: Vec<(Readings, u64)>) -> Self {
        let mut out = Ambiguous::default();
        for (readings, times) in steps {
            out.add_step(readings, times);
        }
        out
    }
}

impl From<Ambiguous> for Vec<(Readings, u64)> {
    fn from(a: Ambiguous) -> Self {
        a.steps.into_iter().collect()
    }
}

impl Ambiguous {
    /// Whether no step had two readings.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The distinct steps.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// The steps seen, in their order (by readings), each with how often it was seen.
    pub fn iter(&self) -> impl Iterator<Item = (&Readings, u64)> {
        self.steps.iter().map(|(r, &t)| (r, t))
    }

    /// Counts a step with these readings `times` more times.
    pub fn add_step(&mut self, readings: Readings, times: u64) {
        let t = self.steps.entry(readings).or_insert(0);
        *t = t.saturating_add(times);
    }

    /// Adds the steps of `other`.
    pub fn add(&mut self, other: &Ambiguous) {
        for (readings, &times) in &other.steps {
            match self.steps.get_mut(readings) {
                Some(t) => *t = t.saturating_add(times),
                None => {
                    self.steps.insert(readings.clone(), times);
                }
            }
        }
    }

    /// Each turn of each step, weighed by `times / readings` (every reading in equal
    /// parts): `(turn, weight)`.
    pub fn equal_parts(&self) -> impl Iterator<Item = (&ReadTurn, f64)> {
        self.steps.iter().flat_map(|(readings, &times)| {
            let part = times as f64 / readings.len() as f64;
            readings.iter().flatten().map(move |t| (t, part))
        })
    }
}

/// EM's stopping rule: no reading's weight changed by more than this in an iteration.
const EM_TOLERANCE: f64 = 1e-12;

/// EM's iterations at most: a bound on the work where readings of thin rows settle
/// slowly (on `two-heading.toml` from 3,000 random-action episodes the cell law's
/// weights still move by about 3e-9 an iteration there, which moves its test's `G` by
/// about 1e-9).
const EM_ITERATIONS: usize = 1000;

/// A model of the moves fitted to what was seen: its counts by row, with the moves of
/// the steps that several readings explain weighed by their likelihood, and the
/// log-likelihood of what was seen.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Fit {
    /// The counts by row (of `certain`'s rows), each reading of an ambiguous step
    /// counted with its weight.
    pub completed: Vec<[f64; 5]>,
    /// The log-likelihood of the moves seen under the rows' frequencies of
    /// `completed` (for a step several readings explain: of the sum of their
    /// likelihoods).
    pub log_likelihood: f64,
}

/// Fits the model whose rows `row_of` gives a turn by maximum likelihood: the moves one
/// reading explains counted in `certain` by row, each step of `ambiguous` weighed
/// between its readings in proportion to their likelihood under the rows' frequencies,
/// from equal weights until they settle (EM: the likelihood of what was seen never
/// drops from one iteration to the next). Deterministic: the steps are visited in
/// their order.
pub(crate) fn fit(certain: &[[f64; 5]], ambiguous: &Ambiguous, row_of: impl Fn(&ReadTurn) -> usize) -> Fit {
    // The rows the steps touch, each a slot.
    let mut rows: Vec<usize> = ambiguous.steps.keys().flatten().flatten().map(&row_of).collect();
    rows.sort_unstable();
    rows.dedup();
    // Every turn as (slot, outcome); every step as (times, its first turn, readings,
    // turns a reading).
    let mut turns: Vec<(usize, usize)> = Vec::new();
    let mut steps: Vec<(f64, usize, usize, usize)> = Vec::with_capacity(ambiguous.len());
    for (readings, &times) in &ambiguous.steps {
        steps.push((times as f64, turns.len(), readings.len(), readings[0].len()));
        for t in readings.iter().flatten() {
            let slot = rows.binary_search(&row_of(t)).expect("every row was listed");
            turns.push((slot, usize::from(t.outcome)));
        }
    }
    let mut weights: Vec<f64> = steps.iter().flat_map(|&(_, _, n, _)| std::iter::repeat_n(1.0 / n as f64, n)).collect();
    let mut frequencies = vec![[0.0f64; 5]; rows.len()];
    let mut extra = vec![[0.0f64; 5]; rows.len()];
    let mut likelihoods = Vec::new();
    let mut settled = false;
    for iteration in 0..=EM_ITERATIONS {
        // M: the rows' frequencies with the readings so weighed.
        extra.fill([0.0; 5]);
        let mut w = 0;
        for &(times, first, n, k) in &steps {
            for r in 0..n {
                for &(slot, o) in &turns[first + r * k..first + (r + 1) * k] {
                    extra[slot][o] += times * weights[w];
                }
                w += 1;
            }
        }
        for ((&row, more), out) in rows.iter().zip(&extra).zip(frequencies.iter_mut()) {
            // A row that only readings weighed 0 reach has no moves: its frequencies are
            // 0, and so is the likelihood of those readings.
            let total: f64 = certain[row].iter().sum::<f64>() + more.iter().sum::<f64>();
            *out = if total > 0.0 { std::array::from_fn(|o| (certain[row][o] + more[o]) / total) } else { [0.0; 5] };
        }
        if settled || iteration == EM_ITERATIONS {
            break;
        }
        // E: each reading's weight in proportion to its likelihood.
        let (mut change, mut w) = (0.0f64, 0);
        for &(_, first, n, k) in &steps {
            likelihoods.clear();
            likelihoods.extend((0..n).map(|r| {
                turns[first + r * k..first + (r + 1) * k].iter().map(|&(slot, o)| frequencies[slot][o]).product::<f64>()
            }));
            let sum: f64 = likelihoods.iter().sum();
            if !(sum > 0.0 && sum.is_finite()) {
                // No reading is possible at these frequencies (they underflowed): the
                // step keeps its weights.
                w += n;
                continue;
            }
            for &l in &likelihoods {
                let next = l / sum;
                change = change.max((next - weights[w]).abs());
                weights[w] = next;
                w += 1;
            }
        }
        // Settled: one more M step gives the frequencies of these weights.
        settled = change < EM_TOLERANCE;
    }
    let mut completed = certain.to_vec();
    for (&row, more) in rows.iter().zip(&extra) {
        for o in 0..5 {
            completed[row][o] += more[o];
        }
    }
    // The certain moves under the completed rows' frequencies, then each step's.
    let mut log_likelihood = 0.0;
    for (c, all) in certain.iter().zip(&completed) {
        let total: f64 = all.iter().sum();
        for o in 0..5 {
            if c[o] > 0.0 {
                log_likelihood += c[o] * (all[o] / total).ln();
            }
        }
    }
    for &(times, first, n, k) in &steps {
        let sum: f64 = (0..n)
            .map(|r| {
                turns[first + r * k..first + (r + 1) * k].iter().map(|&(slot, o)| frequencies[slot][o]).product::<f64>()
            })
            .sum();
        log_likelihood += times * sum.ln();
    }
    Fit { completed, log_likelihood }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turn(row: u32, outcome: u8) -> ReadTurn {
        ReadTurn { cell: row, picture: 0b1111, heading: 0, outcome }
    }

    #[test]
    fn em_weighs_each_reading_by_its_likelihood_at_its_fixed_point() {
        // Two rows: row 0 moves up 3 times in 4, row 1 down 3 times in 4 (certain
        // moves); a step seen 10 times is read either as row 0 up and row 1 down, or
        // as row 0 down and row 1 up.
        let certain = [[0.0, 30.0, 10.0, 0.0, 0.0], [0.0, 10.0, 30.0, 0.0, 0.0]];
        let mut ambiguous = Ambiguous::default();
        let readings = vec![vec![turn(0, 1), turn(1, 2)], vec![turn(0, 2), turn(1, 1)]];
        ambiguous.add_step(readings.clone(), 4);
        ambiguous.add_step(readings, 6);
        let fit = fit(&certain, &ambiguous, |t| t.cell as usize);
        // Every move counted once: 40 certain, 10 steps of 2 turns each.
        let total: f64 = fit.completed.iter().flatten().sum();
        assert!((total - 100.0).abs() < 1e-9, "{total}");
        // The fixed point: the first reading's weight w has row 0 at (30 + 10 w) / 50
        // up, and w / (1 - w) = (p_up0 p_down1) / (p_down0 p_up1) = (p_up0 / p_down0)^2.
        let w = (fit.completed[0][1] - 30.0) / 10.0;
        let (up, down) = (fit.completed[0][1] / 50.0, fit.completed[0][2] / 50.0);
        assert!((w / (1.0 - w) - (up / down).powi(2)).abs() < 1e-9, "{w} {up} {down}");
        assert!(w > 0.9, "the likelier reading takes most of the step: {w}");
        // The log-likelihood of what was seen at that law is above equal parts'.
        let at = |w: f64| {
            let (u, d) = ((30.0 + 10.0 * w) / 50.0, (10.0 + 10.0 * (1.0 - w)) / 50.0);
            // Row 1 moves as row 0 mirrored: up `d`, down `u`.
            2.0 * (30.0 * u.ln() + 10.0 * d.ln()) + 10.0 * (u * u + d * d).ln()
        };
        assert!((fit.log_likelihood - at(w)).abs() < 1e-9, "{} {}", fit.log_likelihood, at(w));
        assert!(fit.log_likelihood > at(0.5));
        // No step: the counts themselves.
        let none = super::fit(&certain, &Ambiguous::default(), |t| t.cell as usize);
        assert_eq!(none.completed, certain.to_vec());
    }
}
