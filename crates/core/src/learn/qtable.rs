//! The Q table: a flat array of four `f32` action values per dense state, and the
//! greedy choices read from it.

use rand::{Rng, RngExt};

use crate::Action;
use crate::State;

/// Action values, one row of four (`up, down, left, right`) per dense state, all 0 at
/// the start (SPEC §5), and which states were ever the origin of a training step.
///
/// The visited marks are a byte per state (1.6 MB for the default house) so that the
/// table splits into disjoint parts per human ([`QTable::parts_mut`]) that training
/// updates in parallel.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    rows: Vec<[f32; 4]>,
    visited: Vec<bool>,
}

/// One contiguous part of a [`QTable`], writable: its rows and visited marks.
#[derive(Debug)]
pub(crate) struct QPart<'a> {
    /// Its rows.
    pub rows: &'a mut [[f32; 4]],
    /// Its visited marks.
    pub visited: &'a mut [bool],
}

impl QTable {
    /// A table of `states` rows of zeros, none visited.
    pub fn new(states: usize) -> Self {
        Self { rows: vec![[0.0; 4]; states], visited: vec![false; states] }
    }

    /// A table from its rows and the states marked visited (as read from a policy file).
    pub fn from_rows(rows: Vec<[f32; 4]>, visited: impl IntoIterator<Item = State>) -> Self {
        let mut q = Self { visited: vec![false; rows.len()], rows };
        for s in visited {
            q.visit(s);
        }
        q
    }

    /// The table cut into consecutive parts of `len` states (the last may be shorter).
    pub(crate) fn parts_mut(&mut self, len: usize) -> Vec<QPart<'_>> {
        self.rows
            .chunks_mut(len)
            .zip(self.visited.chunks_mut(len))
            .map(|(rows, visited)| QPart { rows, visited })
            .collect()
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no states.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The four values of `state`.
    #[inline]
    pub fn row(&self, state: State) -> &[f32; 4] {
        &self.rows[state as usize]
    }

    /// The four values of `state`, writable.
    #[inline]
    pub fn row_mut(&mut self, state: State) -> &mut [f32; 4] {
        &mut self.rows[state as usize]
    }

    /// All rows.
    pub fn rows(&self) -> &[[f32; 4]] {
        &self.rows
    }

    /// Whether `state` was ever the origin of a training step.
    #[inline]
    pub fn is_visited(&self, state: State) -> bool {
        self.visited[state as usize]
    }

    /// Marks `state` visited.
    #[inline]
    pub fn visit(&mut self, state: State) {
        self.visited[state as usize] = true;
    }

    /// Number of states visited at least once.
    pub fn visited(&self) -> usize {
        self.visited.iter().filter(|&&v| v).count()
    }

    /// The visited states, in increasing order.
    pub fn visited_states(&self) -> impl Iterator<Item = State> + '_ {
        (0..self.rows.len() as State).filter(|&s| self.is_visited(s))
    }

    /// The greedy action of `state` with ties to the lowest id: the deterministic
    /// policy that evaluation, the policy file's view and the Python lookup all use.
    #[inline]
    pub fn best_action(&self, state: State) -> Action {
        best_lowest(self.row(state))
    }

    /// The greedy action of every state (ties to the lowest id), by state: one byte a
    /// state, so that batch lookups read a table that fits in the cache (1.6 MB for
    /// the default house instead of 25 MB of values).
    pub fn best_actions(&self) -> Vec<Action> {
        self.rows.iter().map(best_lowest).collect()
    }

    /// The greedy action of `state` with ties broken uniformly at random (the paper's
    /// action choice, SPEC §5). Draws from `rng` only on a tie.
    #[inline]
    pub fn best_action_random_tie<R: Rng + ?Sized>(&self, state: State, rng: &mut R) -> Action {
        best_random_tie(self.row(state), rng)
    }
}

/// The highest of four values (none of them NaN).
///
/// Comparisons rather than `f32::max`: Q values are never NaN (rewards are finite,
/// and the policy-file reader refuses NaN), and `f32::max`'s NaN handling cost about
/// 30 instructions per training step, a tenth of it (callgrind).
#[inline]
pub fn max4(q: &[f32; 4]) -> f32 {
    let max = |a: f32, b: f32| if a > b { a } else { b };
    max(max(q[0], q[1]), max(q[2], q[3]))
}

/// Set bits of each 4-bit number: the default x86-64 target has no `popcnt`
/// instruction, and its software `count_ones` cost a dozen instructions a step.
const BITS_SET: [u32; 16] = [0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4];

/// The first action with the highest value.
#[inline]
pub fn best_lowest(q: &[f32; 4]) -> Action {
    let m = max4(q);
    let i = q.iter().position(|&v| v == m).unwrap_or(0);
    Action::ALL[i]
}

/// An action with the highest value, ties broken uniformly at random.
#[inline]
pub fn best_random_tie<R: Rng + ?Sized>(q: &[f32; 4], rng: &mut R) -> Action {
    let m = max4(q);
    // Equal values compared as bits (adding 0 turns -0 into +0, the one pair of
    // values equal but unlike in bits): a few instructions less than four float
    // compares, each of which tests for NaN.
    let key = |v: f32| (v + 0.0).to_bits();
    let m = key(m);
    let ties = u32::from(key(q[0]) == m)
        | u32::from(key(q[1]) == m) << 1
        | u32::from(key(q[2]) == m) << 2
        | u32::from(key(q[3]) == m) << 3;
    if ties & ties.wrapping_sub(1) == 0 {
        // One best action (the usual case once learned).
        return Action::from_low_bits(ties.trailing_zeros() as usize);
    }
    let n = BITS_SET[ties as usize & 15];
    // The k-th set bit, k uniform in 0..n.
    let mut bits = ties;
    for _ in 0..rng.random_range(0..n) {
        bits &= bits - 1;
    }
    Action::from_low_bits(bits.trailing_zeros() as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn best_actions_are_the_greedy_action_of_each_state() {
        let q = QTable::from_rows(vec![[0.0; 4], [0.0, 0.5, 0.5, -1.0], [-1.0, -1.0, -1.0, -0.5]], []);
        assert_eq!(q.best_actions(), vec![Action::Up, Action::Down, Action::Right]);
    }

    #[test]
    fn greedy_ties() {
        assert_eq!(best_lowest(&[0.0, 0.5, 0.5, -1.0]), Action::Down);
        assert_eq!(best_lowest(&[0.0; 4]), Action::Up);
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let mut counts = [0u32; 4];
        for _ in 0..40_000 {
            counts[best_random_tie(&[0.2, -1.0, 0.2, 0.2], &mut rng) as usize] += 1;
        }
        assert_eq!(counts[1], 0);
        for c in [counts[0], counts[2], counts[3]] {
            assert!((f64::from(c) - 40_000.0 / 3.0).abs() < 400.0, "{counts:?}");
        }
        assert_eq!(best_random_tie(&[0.0, 0.1, 0.0, 0.0], &mut rng), Action::Down);
        // 0 and -0 are equal values, so they tie.
        let picked: Vec<Action> = (0..64).map(|_| best_random_tie(&[-0.0, -1.0, 0.0, -1.0], &mut rng)).collect();
        assert!(picked.contains(&Action::Up) && picked.contains(&Action::Left), "{picked:?}");
    }
}
