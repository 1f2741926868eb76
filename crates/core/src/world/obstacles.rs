//! The obstacles' cells as a set (SPEC §9): [`Obstacles`], and the ranks of the sets of
//! `K` free cells in the combinatorial number system (with one obstacle, its free-cell
//! index).

use crate::{Cell, House};

/// The cells of a house's obstacles (SPEC §9): a set of one to four cells, kept in
/// reading order (by `y`, then `x`), the order in which they move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Obstacles {
    cells: [Cell; 4],
    len: u8,
}

impl Obstacles {
    /// One obstacle at `cell`.
    pub fn one(cell: Cell) -> Obstacles {
        Obstacles { cells: [cell; 4], len: 1 }
    }

    /// The obstacles at `cells` (one to four, in any order; sorted into reading order).
    /// `None` for no cell or more than four.
    pub fn new(cells: &[Cell]) -> Option<Obstacles> {
        if cells.is_empty() || cells.len() > 4 {
            return None;
        }
        let mut o = Obstacles { cells: [cells[0]; 4], len: cells.len() as u8 };
        o.cells[..cells.len()].copy_from_slice(cells);
        o.cells[..cells.len()].sort_by_key(|c| (c.y, c.x));
        // The unused slots repeat the last cell: equal sets are equal values.
        let last = o.cells[cells.len() - 1];
        o.cells[cells.len()..].fill(last);
        Some(o)
    }

    /// The cells, in reading order.
    pub fn cells(&self) -> &[Cell] {
        &self.cells[..usize::from(self.len)]
    }

    /// The first cell in reading order (the only one with one obstacle).
    pub fn first(&self) -> Cell {
        self.cells[0]
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Never: a set of obstacles has at least one.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Whether an obstacle is at `cell`.
    pub fn contains(&self, cell: Cell) -> bool {
        self.cells().contains(&cell)
    }
}

impl House {
    /// The set ranks: every set of `K` free cells in the combinatorial number system's
    /// order (colex), rank `sum C(c_i, i + 1)` of its cells `c_0 < c_1 < ...`.
    pub(crate) fn build_sets(&mut self) {
        let (free, k) = (self.free_cells.len(), self.obstacles as usize);
        self.binom = (0..=free as u64)
            .map(|n| {
                let mut row = [0u64; 5];
                row[0] = 1;
                for j in 1..5 {
                    row[j] = row[j - 1] * n.saturating_sub(j as u64 - 1) / j as u64;
                }
                row
            })
            .collect();
        let sets = self.binom[free][k] as usize;
        self.set_cells = (0..sets as u64).map(|rank| self.unrank(rank)).collect();
    }

    /// The cells of the set of rank `rank` (increasing; unused entries repeat the last).
    fn unrank(&self, rank: u64) -> [u16; 4] {
        let k = self.obstacles as usize;
        let mut cells = [0u32; 4];
        self.unrank_among(rank, self.free_cells.len(), &mut cells[..k]);
        let mut out = [0u16; 4];
        for i in 0..4 {
            out[i] = cells[i.min(k - 1)] as u16;
        }
        out
    }

    /// The `cells.len()` numbers below `n` (increasing) of the subset of rank `rank` in
    /// the combinatorial number system.
    pub(crate) fn unrank_among(&self, mut rank: u64, n: usize, cells: &mut [u32]) {
        let mut top = n;
        for i in (0..cells.len()).rev() {
            // The largest c below `top` with C(c, i + 1) <= rank.
            let mut c = top - 1;
            while self.binom[c][i + 1] > rank {
                c -= 1;
            }
            rank -= self.binom[c][i + 1];
            cells[i] = c as u32;
            top = c;
        }
    }

    /// C(n, k) for `n <= free`, `k <= 4`.
    pub(crate) fn subset_count(&self, n: usize, k: usize) -> u64 {
        self.binom[n][k]
    }

    /// The rank of the set of `K` free cells `cells` (any order, distinct).
    pub fn set_rank(&self, cells: &[u32]) -> u32 {
        let mut sorted = [0u32; 4];
        let k = cells.len();
        sorted[..k].copy_from_slice(cells);
        sorted[..k].sort_unstable();
        sorted[..k].iter().enumerate().map(|(i, &c)| self.binom[c as usize][i + 1]).sum::<u64>() as u32
    }

    /// The free cells (indices, increasing) of the obstacles' set of rank `set`.
    #[inline]
    pub fn set_cells(&self, set: u32) -> &[u16] {
        &self.set_cells[set as usize][..self.obstacles as usize]
    }

    /// Whether free cell `cell` is one of the obstacles' cells of set `set`.
    #[inline]
    pub fn set_has(&self, set: u32, cell: u32) -> bool {
        if self.obstacles == 1 { set == cell } else { self.set_cells(set).contains(&(cell as u16)) }
    }

    /// The number of obstacle sets, `C(free, K)`.
    pub fn set_count(&self) -> usize {
        self.set_cells.len()
    }
}
