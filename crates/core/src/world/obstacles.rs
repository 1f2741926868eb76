//! The obstacles as a policy sees them (SPEC §9, §10): [`Obstacles`], their cells and
//! headings; the ranks of the sets of `K` free cells in the combinatorial number system
//! (with one obstacle, its free-cell index), and of the obstacles' configurations (a set
//! with each obstacle's course, for the walks that have one).

use crate::{Action, Cell, House};

/// A heading (SPEC §10): the direction of an obstacle's last move, or `None`.
pub type Heading = Option<Action>;

/// The obstacles of a house as a policy sees them (SPEC §9, §10): a set of one to four
/// cells, kept in reading order (by `y`, then `x`, the order in which they move), each
/// with its heading (all `None` for the random walk, which has none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Obstacles {
    cells: [Cell; 4],
    headings: [Heading; 4],
    len: u8,
}

impl Obstacles {
    /// One obstacle at `cell`.
    pub fn one(cell: Cell) -> Obstacles {
        Obstacles { cells: [cell; 4], headings: [None; 4], len: 1 }
    }

    /// The obstacles at `cells` (one to four, in any order; sorted into reading order),
    /// every heading none. `None` for no cell or more than four.
    pub fn new(cells: &[Cell]) -> Option<Obstacles> {
        Obstacles::with_headings(cells, &[None; 4][..cells.len().min(4)])
    }

    /// The obstacles at `cells` with headings `headings` (one each, in the same order;
    /// sorted together into reading order). `None` for no cell, more than four, or
    /// another number of headings.
    pub fn with_headings(cells: &[Cell], headings: &[Heading]) -> Option<Obstacles> {
        if cells.is_empty() || cells.len() > 4 || headings.len() != cells.len() {
            return None;
        }
        let mut pairs: Vec<(Cell, Heading)> = cells.iter().copied().zip(headings.iter().copied()).collect();
        pairs.sort_by_key(|(c, _)| (c.y, c.x));
        // The unused slots repeat the last: equal sets are equal values.
        let last = pairs[pairs.len() - 1];
        let mut o = Obstacles { cells: [last.0; 4], headings: [last.1; 4], len: cells.len() as u8 };
        for (i, (c, h)) in pairs.into_iter().enumerate() {
            (o.cells[i], o.headings[i]) = (c, h);
        }
        Some(o)
    }

    /// The cells, in reading order.
    pub fn cells(&self) -> &[Cell] {
        &self.cells[..usize::from(self.len)]
    }

    /// The headings, one per cell in the same order.
    pub fn headings(&self) -> &[Heading] {
        &self.headings[..usize::from(self.len)]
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

/// The free cells (indices, increasing) of one configuration of the obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SetCells {
    pub(crate) cells: [u16; 4],
    pub(crate) len: u8,
}

impl std::ops::Deref for SetCells {
    type Target = [u16];
    #[inline]
    fn deref(&self) -> &[u16] {
        &self.cells[..usize::from(self.len)]
    }
}

impl<'a> IntoIterator for &'a SetCells {
    type Item = &'a u16;
    type IntoIter = std::slice::Iter<'a, u16>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// What the obstacles' bodies of a configuration cover and where they may stand (SPEC §11).
#[derive(Clone, Copy)]
pub struct Bodies<'a> {
    house: &'a House,
}

impl House {
    /// What the obstacles' bodies of a configuration cover and where they may stand (SPEC §11).
    pub fn bodies(&self) -> Bodies<'_> {
        Bodies { house: self }
    }
}

impl Bodies<'_> {
    /// Whether free cell `cell` is in an obstacle's body of set `set` (SPEC §11; with
    /// one-cell bodies, whether it is one of the set's cells).
    #[allow(clippy::inline_always)] // measured: the training loop is 1.35x slower out of line
    #[inline(always)]
    pub fn set_has(&self, set: u64, cell: u32) -> bool {
        if self.house.body.reach() != 0 {
            self.bodies_have(set, cell)
        } else if self.house.sets.count() == 1 && self.house.sets.per_set() == 1 {
            set == u64::from(cell)
        } else {
            self.house.sets().set_cells(set).contains(&(cell as u16))
        }
    }

    /// [`Bodies::set_has`] with bodies (SPEC §11), out of the one-cell hot path.
    #[inline(never)]
    fn bodies_have(&self, set: u64, cell: u32) -> bool {
        self.house.sets().set_cells(set).iter().any(|&c| self.house.body().covers(u32::from(c), cell))
    }

    /// Calls `f` with each free cell the obstacles' bodies of set `set` cover, body by
    /// body (SPEC §11; with one-cell bodies, the set's cells). Bodies that overlap (in no
    /// live state) repeat their shared cells.
    #[allow(clippy::inline_always)] // measured: the training loop is 1.35x slower out of line
    #[inline(always)]
    pub(crate) fn each_covered(&self, set: u64, mut f: impl FnMut(usize)) {
        let cells = self.house.sets().set_cells(set);
        if self.house.body.reach() == 0 {
            for &c in &cells {
                f(usize::from(c));
            }
        } else {
            for &c in &cells {
                for &b in self.house.body().of(u32::from(c)) {
                    f(usize::from(b));
                }
            }
        }
    }

    /// Whether the bodies of set `set` stand where SPEC §11 lets them with the human at
    /// free cell `human` (always with one-cell bodies, whose checks are the live ones).
    #[inline]
    pub(crate) fn set_stands(&self, set: u64, human: u32) -> bool {
        if self.house.body.reach() == 0 {
            return true;
        }
        let cells = self.house.turns().cells_of_set(set);
        self.house.body().stand(&cells[..self.house.sets.count() as usize], human)
    }
}
