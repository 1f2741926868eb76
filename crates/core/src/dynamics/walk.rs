//! How the obstacles move in step 5 (SPEC §3, §9): a [`Walk`] is one obstacle's turn,
//! sampled and exact in one implementation, and [`House::obstacle_turns`] is the one
//! statement of their order (one after another, in reading order, each seeing the
//! others where they are at that moment), used by the sampled step, the exact law of
//! the next set and the estimate's readings alike. The house's own walk is
//! [`RandomWalk`]; a learner's estimate is another ([`crate::EstimatedLaw`]).

use rand::Rng;

use crate::House;

/// How one obstacle moves in its turn (SPEC §3 step 5, §9), given its *local picture*:
/// which of its four neighbours are open (free, not the human's cell, not another
/// obstacle's at that moment), as the bits `1 << d` of the directions `d` (the
/// [`crate::Action`] ids: up, down, left, right).
///
/// The exact law ([`Walk::split`]) and the sampled move ([`Walk::sample`]) live in the
/// same implementation, and `sampled_turns_follow_the_exact_law` holds every walk's two
/// to each other.
pub trait Walk: Sync {
    /// Splits `mass` over the outcomes of an obstacle whose open neighbours are `open`:
    /// `out[0]` the share of staying, `out[1 + d]` of moving in direction `d` (0 for a
    /// direction that is not open). The shares sum to `mass`.
    fn split(&self, open: u8, mass: f64, out: &mut [f64; 5]);

    /// One turn drawn from `rng`, for an obstacle whose open neighbours are `open`, `n`
    /// of them (`open.count_ones()`, which the caller has at hand): `None` when it
    /// stays by the walk's choice, else `Some(j)`, a move to its `j`-th open side in
    /// direction order. With no open side (`n == 0`) it is `Some(0)`, and the obstacle
    /// stays where it is: the move tables' first entry is then its own cell, so the
    /// step reads it without a branch.
    fn sample<R: Rng + ?Sized>(&self, open: u8, n: u32, rng: &mut R) -> Option<usize>
    where
        Self: Sized;
}

/// The walk of SPEC §9: stay with probability `stay`, else move to an open neighbour
/// drawn uniformly; stay for sure with none open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomWalk {
    /// `p`, the probability of staying put.
    pub stay: f64,
    /// A stay draw below this means the obstacle stays: `p * 2^64`, 0 for `p = 0` (no
    /// draw is made then, so a house that never stays draws as SPEC §3 alone). A `p`
    /// below 2^-64 still draws, and stays once in 2^64 draws.
    stay_below: u64,
}

impl RandomWalk {
    /// The walk that stays with probability `stay` (`0 <= stay < 1`, checked by the
    /// layout).
    pub fn new(stay: f64) -> RandomWalk {
        let stay_below = ((stay * 18_446_744_073_709_551_616.0) as u64).max(u64::from(stay > 0.0));
        RandomWalk { stay, stay_below }
    }
}

impl Walk for RandomWalk {
    #[inline]
    fn split(&self, open: u8, mass: f64, out: &mut [f64; 5]) {
        *out = [0.0; 5];
        let n = open.count_ones();
        if n == 0 {
            out[0] = mass;
            return;
        }
        out[0] = mass * self.stay;
        let share = mass * (1.0 - self.stay) / f64::from(n);
        for d in 0..4 {
            if open & (1 << d) != 0 {
                out[1 + d] = share;
            }
        }
    }

    /// A lazy obstacle stays when a first draw falls below `p * 2^64`; then one 64-bit
    /// draw, made whatever the number of moves: the move is `floor(draw * n / 2^64)`,
    /// uniform to within n / 2^64 (as `random_range`), without a hard-to-predict
    /// branch on `n`.
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, _open: u8, n: u32, rng: &mut R) -> Option<usize> {
        if self.stay_below != 0 && rng.next_u64() < self.stay_below {
            return None;
        }
        Some(((u128::from(rng.next_u64()) * u128::from(n.max(1))) >> 64) as usize)
    }
}

/// One obstacle's turn as it sees it: its open sides (the bits `1 << d`) and, for each
/// open direction `d`, the free cell `to[d]` it leads to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Turn {
    pub(crate) open: u8,
    pub(crate) to: [u32; 4],
}

impl Turn {
    /// The number of open sides.
    #[inline]
    pub(crate) fn sides(&self) -> u32 {
        self.open.count_ones()
    }

    /// The direction of the `j`-th open side in direction order, if there is one.
    #[inline]
    pub(crate) fn direction(&self, j: usize) -> Option<usize> {
        // Clear the `j` lowest open bits; the lowest left is the direction.
        let mut open = self.open;
        for _ in 0..j {
            open &= open.wrapping_sub(1);
        }
        (open != 0).then(|| open.trailing_zeros() as usize)
    }
}

/// What [`House::obstacle_turns`] follows of one turn, naming an outcome `o` by 0 for
/// staying and `1 + d` for a move in open direction `d`.
pub(crate) enum Follow<S> {
    /// This one outcome, with this state (a sampled turn).
    One(usize, S),
    /// For each outcome, `Some(state)` to follow it with that state.
    Each([Option<S>; 5]),
}

impl House {
    /// The house's own walk ([`RandomWalk`] with its `p`).
    pub fn walk(&self) -> &RandomWalk {
        &self.walk
    }

    /// The turn of the obstacle at free cell `from` with the human at free cell `human`
    /// and the obstacles at `cells` (where they are at that moment).
    #[inline]
    pub(crate) fn turn(&self, human: u32, from: u32, cells: &[u32]) -> Turn {
        let moves = &self.obstacle_moves[human as usize * self.free_cells.len() + from as usize];
        let (mut open, mut to) = (0u8, [0u32; 4]);
        for (&t, &d) in moves.to[..usize::from(moves.len)].iter().zip(&moves.dir) {
            let t = u32::from(t);
            if !cells.contains(&t) {
                open |= 1 << d;
                to[usize::from(d)] = t;
            }
        }
        Turn { open, to }
    }

    /// The obstacles' turns of step 5 from `cells` (their free cells in reading order,
    /// the first `K` entries): each obstacle `i` in its turn sees the others where they
    /// are at that moment (one that moved at its new cell), and `turn(i, from, turn,
    /// state)` says which of its outcomes to follow ([`Follow`]); `end(cells, state)`
    /// sees where every followed sequence of outcomes leaves the obstacles. `cells` is
    /// as given again afterwards.
    ///
    /// The one statement of SPEC §9's order: the sampled step follows one outcome a
    /// turn, the exact law every outcome with its probability, the estimate every
    /// outcome that two observed situations allow.
    #[inline]
    pub(crate) fn obstacle_turns<S: Copy>(
        &self,
        human: u32,
        cells: &mut [u32; 4],
        state: S,
        turn: &mut impl FnMut(usize, u32, &Turn, S) -> Follow<S>,
        end: &mut impl FnMut(&[u32], S),
    ) {
        self.turns_from(0, human, cells, state, turn, end);
    }

    /// The turns from obstacle `first` on. A turn that follows one outcome goes on in
    /// the loop (the sampled step never recurses); one that follows each of several
    /// recurses into them.
    fn turns_from<S: Copy>(
        &self,
        first: usize,
        human: u32,
        cells: &mut [u32; 4],
        mut state: S,
        turn: &mut impl FnMut(usize, u32, &Turn, S) -> Follow<S>,
        end: &mut impl FnMut(&[u32], S),
    ) {
        let k = self.obstacles as usize;
        let start = *cells;
        for i in first..k {
            let from = cells[i];
            let seen = self.turn(human, from, &cells[..k]);
            let cell_of = |o: usize| if o == 0 { from } else { seen.to[o - 1] };
            match turn(i, from, &seen, state) {
                Follow::One(o, next) => {
                    cells[i] = cell_of(o);
                    state = next;
                }
                Follow::Each(each) => {
                    for (o, next) in each.into_iter().enumerate() {
                        if let Some(next) = next {
                            cells[i] = cell_of(o);
                            self.turns_from(i + 1, human, cells, next, turn, end);
                        }
                    }
                    *cells = start;
                    return;
                }
            }
        }
        end(&cells[..k], state);
        *cells = start;
    }

    /// The first `K` entries: the free cells of the obstacles' set of rank `set`.
    #[inline]
    pub(crate) fn cells_of_set(&self, set: u32) -> [u32; 4] {
        let mut cells = [0u32; 4];
        for (c, &f) in cells.iter_mut().zip(self.set_cells(set)) {
            *c = u32::from(f);
        }
        cells
    }

    /// The law of the obstacles' next set from set `set` with the human at free cell
    /// `human` (SPEC §3 step 5, §9) by the house's own walk: `(set rank, probability)`
    /// pairs, distinct, summing to 1, written into `out`. It does not depend on the
    /// robot: a next set holding the robot's cell is a collision.
    pub(crate) fn obstacle_law(&self, human: u32, set: u32, out: &mut Vec<(u32, f64)>) {
        self.obstacles_law(&self.walk, human, set, out);
    }

    /// As the house's obstacle law, with each obstacle moving by `walk` in its turn
    /// instead: `(set rank, probability)` pairs, distinct, summing to 1. Outcomes of
    /// probability 0 are left out.
    pub fn obstacles_law<W: Walk + ?Sized>(&self, walk: &W, human: u32, set: u32, out: &mut Vec<(u32, f64)>) {
        out.clear();
        let mut cells = self.cells_of_set(set);
        let mut shares = [0.0f64; 5];
        self.obstacle_turns(
            human,
            &mut cells,
            1.0,
            &mut |_, _, turn, mass| {
                walk.split(turn.open, mass, &mut shares);
                Follow::Each(shares.map(|share| (share > 0.0).then_some(share)))
            },
            &mut |cells, mass| {
                let rank = self.set_rank(cells);
                match out.iter_mut().find(|(r, _)| *r == rank) {
                    Some(entry) => entry.1 += mass,
                    None => out.push((rank, mass)),
                }
            },
        );
    }

    /// The obstacles' next set from set `set` with the human at free cell `human`, each
    /// turn drawn from `rng` by the house's walk. One obstacle takes the move tables'
    /// fast path; several go through [`House::obstacle_turns`].
    #[inline]
    pub(crate) fn sample_obstacles<R: Rng + ?Sized>(&self, human: u32, set: u32, rng: &mut R) -> u32 {
        if self.obstacles == 1 {
            let moves = &self.obstacle_moves[human as usize * self.free_cells.len() + set as usize];
            return match self.walk.sample(moves.open, u32::from(moves.len), rng) {
                None => set,
                Some(j) => u32::from(moves.to[j & 3]),
            };
        }
        let mut cells = self.cells_of_set(set);
        let mut next = set;
        self.obstacle_turns(
            human,
            &mut cells,
            (),
            &mut |_, _, turn, ()| {
                // No open side (`Some(0)` with `n == 0`): the obstacle stays too.
                match self.walk.sample(turn.open, turn.sides(), rng).and_then(|j| turn.direction(j)) {
                    Some(d) => Follow::One(1 + d, ()),
                    None => Follow::One(0, ()),
                }
            },
            &mut |cells, ()| next = self.set_rank(cells),
        );
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::seeding::episode_rng;

    /// Every walk's sampled turns, in every picture, against its exact law: each
    /// outcome's frequency within 5 standard errors of its probability, and no outcome
    /// of probability 0 ever drawn.
    fn sampled_turns_follow_the_exact_law(walk: &impl Walk) {
        let draws = 40_000u32;
        let mut rng = episode_rng(11, 0);
        for open in 0..16u8 {
            let n = open.count_ones();
            let mut exact = [0.0; 5];
            walk.split(open, 1.0, &mut exact);
            let mut seen = [0u32; 5];
            for _ in 0..draws {
                let turn = Turn { open, to: [0; 4] };
                let outcome = match walk.sample(open, n, &mut rng) {
                    None => 0,
                    Some(j) => {
                        assert!(j < n.max(1) as usize, "picture {open:04b}: side {j} of {n}");
                        turn.direction(j).map_or(0, |d| 1 + d)
                    }
                };
                seen[outcome] += 1;
            }
            for o in 0..5 {
                let p = exact[o];
                let freq = f64::from(seen[o]) / f64::from(draws);
                if p == 0.0 {
                    assert_eq!(seen[o], 0, "picture {open:04b} outcome {o}: never possible, drawn");
                } else {
                    let se = (p * (1.0 - p) / f64::from(draws)).sqrt().max(1e-9);
                    assert!((freq - p).abs() <= 5.0 * se, "picture {open:04b} outcome {o}: {freq} vs {p}");
                }
            }
        }
    }

    #[test]
    fn the_random_walk_samples_its_law() {
        for stay in [0.0, 0.25, 0.9] {
            sampled_turns_follow_the_exact_law(&RandomWalk::new(stay));
        }
    }

    #[test]
    fn an_estimated_walk_samples_its_law() {
        // Uneven counts: in every picture, staying once and each open side `d` seen
        // `1 + 3 d` times.
        let mut counts = [[0.0; 5]; 16];
        for (open, row) in counts.iter_mut().enumerate() {
            row[0] = 1.0;
            for d in 0..4 {
                if open & (1 << d) != 0 {
                    row[1 + d] = 1.0 + 3.0 * d as f64;
                }
            }
        }
        sampled_turns_follow_the_exact_law(&crate::Estimate::from_counts(counts).unwrap().law());
    }

    #[test]
    fn the_turns_see_the_others_where_they_are_at_that_moment() {
        // Two obstacles in a corridor of 5 cells, the human at cell 3.
        let house = House::from_toml("width = 5\nheight = 1\n[obstacles]\ncount = 2\n").unwrap();
        let human = 3;
        let mut law = Vec::new();
        // From {0, 1}: the first (at 0) has no open side (1 is the other's) and stays;
        // the second (at 1) sees 0 taken and goes to 2. Then {0, 2} for sure.
        house.obstacle_law(human, house.set_rank(&[0, 1]), &mut law);
        assert_eq!(law, vec![(house.set_rank(&[0, 2]), 1.0)]);
        // From {1, 2}: the first (at 1) sees 2 taken and goes to 0; the second (at 2)
        // then sees 1 free (3 is the human's) and goes there. Then {0, 1} for sure.
        house.obstacle_law(human, house.set_rank(&[1, 2]), &mut law);
        assert_eq!(law, vec![(house.set_rank(&[0, 1]), 1.0)]);
    }
}
