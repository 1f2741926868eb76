//! The obstacles as a policy sees them (SPEC §9, §10): [`Obstacles`], their cells and
//! headings; the ranks of the sets of `K` free cells in the combinatorial number system
//! (with one obstacle, its free-cell index), and of the obstacles' configurations (a set
//! with each obstacle's course, for the walks that have one).

use crate::dynamics::walk::Course;
use crate::world::house::MAX_SETS;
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

impl House {
    /// The configuration ranks: every set of `K` free cells in the combinatorial number
    /// system's order (colex), rank `sum C(c_i, i + 1)` of its cells `c_0 < c_1 < ...`,
    /// each set [`House::courses_per_set`] times, once for each of its courses.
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
        // The table of every configuration's cells where planners read them; past
        // [`MAX_SETS`] each is unranked when asked ([`House::set_cells`]).
        let sets = self.binom[free][k];
        let per_set = self.per_set as usize;
        self.configs = sets * self.per_set;
        self.set_cells = if sets * self.per_set <= MAX_SETS {
            (0..sets).flat_map(|rank| std::iter::repeat_n(self.unrank(rank), per_set)).collect()
        } else {
            Vec::new()
        };
    }

    /// How many configurations each set of cells has: `5^K` headings with the walks
    /// that have them, times `D^K` destinations with the goal walk; 1 for the random
    /// walk, whose configuration is its set.
    pub fn courses_per_set(&self) -> u32 {
        self.heading_radix().pow(self.obstacles) * self.destination_radix().pow(self.obstacles)
    }

    /// 5 with headings, else 1.
    fn heading_radix(&self) -> u32 {
        if self.walk.has_headings() { 5 } else { 1 }
    }

    /// `D` with the goal walk, else 1.
    fn destination_radix(&self) -> u32 {
        self.walk.destination_count()
    }

    /// The rank of the configuration of the obstacles at free cells `cells` (any order,
    /// distinct) on courses `courses` (the same order): its set's rank times
    /// [`House::courses_per_set`], plus the headings (radix 5) and then the destinations
    /// (radix `D`), digit `i` for the `i`-th cell in reading order. The random walk's is
    /// the set's rank.
    #[inline]
    pub(crate) fn config_rank(&self, cells: &[u32], courses: &[Course]) -> u64 {
        if self.per_set == 1 {
            return self.set_rank(cells);
        }
        let k = cells.len();
        let mut order = [0usize, 1, 2, 3];
        order[..k].sort_unstable_by_key(|&i| cells[i]);
        let (hr, dr) = (self.heading_radix(), self.destination_radix());
        let (mut headings, mut destinations, mut scale_h, mut scale_d) = (0, 0, 1, 1);
        for &i in &order[..k] {
            headings += u32::from(courses[i].heading) % hr * scale_h;
            destinations += u32::from(courses[i].destination) * scale_d;
            scale_h *= hr;
            scale_d *= dr;
        }
        self.set_rank(cells) * self.per_set + u64::from(headings * scale_d + destinations)
    }

    /// The courses of configuration `set`, one per cell of [`House::set_cells`] (in the
    /// first `K` entries).
    #[inline]
    pub(crate) fn courses_of(&self, set: u64) -> [Course; 4] {
        let mut courses = [Course::default(); 4];
        if self.per_set == 1 {
            return courses;
        }
        let (hr, dr) = (self.heading_radix(), self.destination_radix());
        let rest = (set % self.per_set) as u32;
        let all_d = dr.pow(self.obstacles);
        let (mut headings, mut destinations) = (rest / all_d, rest % all_d);
        for c in &mut courses[..self.obstacles as usize] {
            *c = Course { heading: (headings % hr) as u8, destination: (destinations % dr) as u8 };
            headings /= hr;
            destinations /= dr;
        }
        courses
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
            // The largest c below `top` with C(c, i + 1) <= rank (C(c, i + 1) grows
            // with c).
            let c = self.binom[..top].partition_point(|row| row[i + 1] <= rank) - 1;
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
    pub fn set_rank(&self, cells: &[u32]) -> u64 {
        let mut sorted = [0u32; 4];
        let k = cells.len();
        sorted[..k].copy_from_slice(cells);
        sorted[..k].sort_unstable();
        let rank = sorted[..k].iter().enumerate().map(|(i, &c)| self.binom[c as usize][i + 1]).sum::<u64>();
        if self.set_cells.is_empty() && k > 0 {
            let mut out = [0u16; 4];
            for i in 0..4 {
                out[i] = sorted[i.min(k - 1)] as u16;
            }
            LAST_SET.with(|last| last.set(Some((self.id, rank, out))));
        }
        rank
    }

    /// The free cells (indices, increasing) of the obstacles' configuration of rank
    /// `set`: from the table where the planners' houses keep one, else unranked.
    #[allow(clippy::inline_always)] // measured: the training loop is 1.35x slower out of line
    #[inline(always)]
    pub fn set_cells(&self, set: u64) -> SetCells {
        let cells = match self.set_cells.get(set as usize) {
            Some(&cells) => cells,
            None => self.unranked(set),
        };
        SetCells { cells, len: self.obstacles as u8 }
    }

    /// The cells of configuration `set` of a house without a table of them: the last
    /// set this thread ranked or unranked in this house when it is that one (a step
    /// reads its set's cells several times, and ranks the next set it unranks next),
    /// else unranked.
    #[cold]
    #[inline(never)]
    fn unranked(&self, set: u64) -> [u16; 4] {
        let rank = set / self.per_set;
        if let Some(cells) =
            LAST_SET.with(|last| last.get().and_then(|(id, r, cells)| (id == self.id && r == rank).then_some(cells)))
        {
            return cells;
        }
        let cells = self.unrank(rank);
        LAST_SET.with(|last| last.set(Some((self.id, rank, cells))));
        cells
    }

    /// Whether free cell `cell` is in an obstacle's body of set `set` (SPEC §11; with
    /// one-cell bodies, whether it is one of the set's cells).
    #[allow(clippy::inline_always)] // measured: the training loop is 1.35x slower out of line
    #[inline(always)]
    pub fn set_has(&self, set: u64, cell: u32) -> bool {
        if self.body.reach != 0 {
            self.bodies_have(set, cell)
        } else if self.obstacles == 1 && self.per_set == 1 {
            set == u64::from(cell)
        } else {
            self.set_cells(set).contains(&(cell as u16))
        }
    }

    /// [`House::set_has`] with bodies (SPEC §11), out of the one-cell hot path.
    #[inline(never)]
    fn bodies_have(&self, set: u64, cell: u32) -> bool {
        self.set_cells(set).iter().any(|&c| self.covers(u32::from(c), cell))
    }

    /// Calls `f` with each free cell the obstacles' bodies of set `set` cover, body by
    /// body (SPEC §11; with one-cell bodies, the set's cells). Bodies that overlap (in no
    /// live state) repeat their shared cells.
    #[allow(clippy::inline_always)] // measured: the training loop is 1.35x slower out of line
    #[inline(always)]
    pub(crate) fn each_covered(&self, set: u64, mut f: impl FnMut(usize)) {
        let cells = self.set_cells(set);
        if self.body.reach == 0 {
            for &c in &cells {
                f(usize::from(c));
            }
        } else {
            for &c in &cells {
                for &b in self.body_of(u32::from(c)) {
                    f(usize::from(b));
                }
            }
        }
    }

    /// Whether the bodies of set `set` stand where SPEC §11 lets them with the human at
    /// free cell `human` (always with one-cell bodies, whose checks are the live ones).
    #[inline]
    pub(crate) fn set_stands(&self, set: u64, human: u32) -> bool {
        if self.body.reach == 0 {
            return true;
        }
        let cells = self.cells_of_set(set);
        self.bodies_stand(&cells[..self.obstacles as usize], human)
    }

    /// The number of obstacle configurations: `C(free, K)` sets, times
    /// [`House::courses_per_set`] with the walks that have courses (SPEC §10).
    #[inline]
    pub fn set_count(&self) -> usize {
        self.configs as usize
    }

    /// Whether the house keeps a table of every configuration's cells (at most
    /// [`MAX_SETS`] configurations); past it each is unranked when asked, and the
    /// house's tables are bounded by their memory.
    #[inline]
    pub fn has_set_table(&self) -> bool {
        !self.set_cells.is_empty()
    }
}

thread_local! {
    /// The last set of a house without a table of its sets that this thread ranked or
    /// unranked: (the house's id, the set's rank, its cells).
    static LAST_SET: std::cell::Cell<Option<(u64, u64, [u16; 4])>> = const { std::cell::Cell::new(None) };
}

/// A new house's id ([`House::id`]).
pub(crate) fn next_house_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// The free cells (indices, increasing) of one configuration of the obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SetCells {
    cells: [u16; 4],
    len: u8,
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
