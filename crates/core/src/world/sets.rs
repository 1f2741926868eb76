//! The obstacles' configurations (SPEC §9, §10): every set of `K` free cells ranked in
//! the combinatorial number system, each with its courses (headings, destinations), and
//! the table of their cells where it fits. The house owns one [`Sets`].

use crate::dynamics::walk::Course;
use crate::world::obstacles::SetCells;

/// Most obstacle sets a house indexes (its table of the sets' cells holds 8 bytes a
/// set: 32 MiB at most). One phase of a slice holds `sets * free` states.
pub const MAX_SETS: u64 = 1 << 22;

/// Most obstacle configurations a house ranks (a situation's [`crate::Parts`] holds the
/// rank in 64 bits).
pub const MAX_CONFIGS: u64 = 1 << 62;

/// The ranks of the obstacles' configurations and their cells.
#[derive(Debug, Clone)]
pub struct Sets {
    /// `K`, the number of obstacles.
    obstacles: u32,
    /// The number of free cells.
    free: usize,
    /// 5 with headings, else 1.
    heading_radix: u32,
    /// `D` with the goal walk, else 1.
    destination_radix: u32,
    /// [`Sets::courses_per_set`], at hand for the hot loop.
    per_set: u64,
    /// `binom[n][k]` = C(n, k) for `n <= free`, `k <= 4`: the set ranks.
    binom: Vec<[u64; 5]>,
    /// The obstacles' configurations: `C(free, K)` sets times [`Sets::courses_per_set`].
    configs: u64,
    /// Per configuration rank: its set's `K` free cells in increasing order (reading
    /// order); empty past [`MAX_SETS`] configurations.
    set_cells: Vec<[u16; 4]>,
    /// A number of this house's own (its clones share it): the key of the last set
    /// unranked or ranked on a thread, for houses without a table of the sets.
    id: u64,
}

/// How many configurations each set of `k` cells has with these radices (5 with
/// headings, else 1; `D` destinations, else 1).
pub(crate) fn courses_per_set(heading_radix: u32, destination_radix: u32, k: u32) -> u32 {
    heading_radix.pow(k) * destination_radix.pow(k)
}

impl Sets {
    /// The configurations of `obstacles` obstacles on `free` free cells, with headings
    /// (`headings`) and `destinations` destinations each (1 without them). The caller
    /// has checked that their number stays below [`MAX_CONFIGS`].
    pub(crate) fn new(obstacles: u32, free: usize, headings: bool, destinations: u32) -> Sets {
        let heading_radix = if headings { 5 } else { 1 };
        let per_set = u64::from(courses_per_set(heading_radix, destinations, obstacles));
        let mut sets = Sets {
            obstacles,
            free,
            heading_radix,
            destination_radix: destinations,
            per_set,
            binom: Vec::new(),
            configs: 0,
            set_cells: Vec::new(),
            id: next_house_id(),
        };
        sets.build();
        sets
    }

    /// `K`, the number of obstacles.
    #[inline]
    pub fn count(&self) -> u32 {
        self.obstacles
    }

    /// [`Sets::courses_per_set`] as a number of configurations.
    #[inline]
    pub(crate) fn per_set(&self) -> u64 {
        self.per_set
    }

    /// The house's own number, shared by its clones (a key of per-house caches).
    #[inline]
    pub(crate) fn id(&self) -> u64 {
        self.id
    }

    /// The configuration ranks: every set of `K` free cells in the combinatorial number
    /// system's order (colex), rank `sum C(c_i, i + 1)` of its cells `c_0 < c_1 < ...`,
    /// each set [`Sets::courses_per_set`] times, once for each of its courses.
    fn build(&mut self) {
        let (free, k) = (self.free, self.obstacles as usize);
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
        // [`MAX_SETS`] each is unranked when asked ([`Sets::set_cells`]).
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
        courses_per_set(self.heading_radix, self.destination_radix, self.obstacles)
    }

    /// 5 with headings, else 1.
    fn heading_radix(&self) -> u32 {
        self.heading_radix
    }

    /// `D` with the goal walk, else 1.
    fn destination_radix(&self) -> u32 {
        self.destination_radix
    }

    /// The rank of the configuration of the obstacles at free cells `cells` (any order,
    /// distinct) on courses `courses` (the same order): its set's rank times
    /// [`Sets::courses_per_set`], plus the headings (radix 5) and then the destinations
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

    /// The courses of configuration `set`, one per cell of [`Sets::set_cells`] (in the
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
        self.unrank_among(rank, self.free, &mut cells[..k]);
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

    /// The number of obstacle configurations: `C(free, K)` sets, times
    /// [`Sets::courses_per_set`] with the walks that have courses (SPEC §10).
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

/// A new house's id ([`Sets::id`]).
fn next_house_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}
