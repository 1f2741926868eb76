//! The obstacles' bodies and pace (SPEC §11): the `size x size` square an obstacle
//! covers around its cell, where such a body fits, and the moves of its walk in a step.
//! With `size = 1` a body is its cell and every test here is the one-cell test.

use crate::world::grid::{Grid, MAX_FREE_CELLS};
use crate::{Cell, Error, ObstaclesSpec, Result, Situation};

/// Largest body side (SPEC §11).
pub const MAX_SIZE: u32 = 9;

/// Most moves of its walk an obstacle makes in one step (SPEC §11).
pub const MAX_PACE: u32 = 4;

/// The obstacles' body and pace, with the free cells each body covers.
#[derive(Debug, Clone)]
pub struct Body {
    /// Cells a side of a body (odd).
    size: u32,
    /// `(size - 1) / 2`: a body covers the cells within this Chebyshev distance.
    reach: u32,
    /// Moves of its walk an obstacle makes in one step (rounds of step 5).
    pace: u32,
    /// Per free cell: whether a body there lies inside the grid on free cells.
    fits: Vec<bool>,
    /// Per free cell `c`, `cells[offsets[c]..offsets[c + 1]]`: the free cells a body at
    /// `c` covers (none where it does not fit), in reading order.
    offsets: Vec<u32>,
    cells: Vec<u16>,
    /// The free cells' places, for the distances between bodies (none with one-cell
    /// bodies).
    at: Vec<Cell>,
}

impl Body {
    /// One-cell obstacles that move once a step (SPEC §9, §10), before the cells are
    /// indexed.
    pub(crate) fn unit() -> Body {
        Body { size: 1, reach: 0, pace: 1, fits: Vec::new(), offsets: vec![0], cells: Vec::new(), at: Vec::new() }
    }
}

/// The body's size and pace from the layout's `[obstacles]` keys (SPEC §11), each
/// refused by name when out of range.
pub(crate) fn check_body(spec: &ObstaclesSpec) -> Result<(u32, u32)> {
    let size = spec.size.unwrap_or(1);
    if !(1..=i64::from(MAX_SIZE)).contains(&size) || size % 2 == 0 {
        return Err(Error::BodyKey {
            key: format!("[obstacles] size = `{size}`"),
            reason: format!(
                "a body is an odd number of cells a side, 1 to {MAX_SIZE} (1, 3, 5, 7 or 9: a square around its cell)"
            ),
        });
    }
    let pace = spec.pace.unwrap_or(1);
    if !(1..=i64::from(MAX_PACE)).contains(&pace) {
        return Err(Error::BodyKey {
            key: format!("[obstacles] pace = `{pace}`"),
            reason: format!("an obstacle makes 1 to {MAX_PACE} moves of its walk in a step"),
        });
    }
    Ok((size as u32, pace as u32))
}

impl Body {
    /// The bodies of `size` cells a side moving `pace` times a step on the free cells
    /// of `grid`: where each fits and what it covers.
    pub(crate) fn new(grid: &Grid, size: u32, pace: u32) -> Body {
        let reach = (size - 1) / 2;
        let free = grid.free_cells().len();
        let (mut fits, mut offsets, mut cells) = (Vec::with_capacity(free), Vec::with_capacity(free + 1), Vec::new());
        offsets.push(0);
        for &c in grid.free_cells() {
            let (x0, y0) = (i64::from(c.x) - i64::from(reach), i64::from(c.y) - i64::from(reach));
            let mut covered = Vec::with_capacity((size * size) as usize);
            'square: for y in y0..=y0 + 2 * i64::from(reach) {
                for x in x0..=x0 + 2 * i64::from(reach) {
                    let inside =
                        (0..i64::from(grid.width())).contains(&x) && (0..i64::from(grid.height())).contains(&y);
                    let cell = Cell::new(x as u32, y as u32);
                    if !inside || !grid.is_free(cell) {
                        covered.clear();
                        break 'square;
                    }
                    covered.push(grid.free_index(cell).expect("a body's cells are free") as u16);
                }
            }
            fits.push(!covered.is_empty());
            cells.extend_from_slice(&covered);
            offsets.push(cells.len() as u32);
        }
        let at = if reach == 0 { Vec::new() } else { grid.free_cells().to_vec() };
        Body { size, reach, pace, fits, offsets, cells, at }
    }

    /// SPEC §11: cells a side of an obstacle's body (1 without the key).
    pub fn size(&self) -> u32 {
        self.size
    }

    /// SPEC §11: moves of its walk an obstacle makes in one step (1 without the key).
    pub fn pace(&self) -> u32 {
        self.pace
    }

    /// `(size - 1) / 2`: a body covers the cells within this Chebyshev distance of its
    /// cell (0 for one-cell bodies).
    #[inline]
    pub(crate) fn reach(&self) -> u32 {
        self.reach
    }

    /// SPEC §11 in words when the obstacles have a body or a pace (`3 x 3 cells, 2 moves
    /// a step`), else `None`.
    pub fn summary(&self) -> Option<String> {
        let (size, pace) = (self.size, self.pace);
        let moves = if pace == 1 { "1 move".to_owned() } else { format!("{pace} moves") };
        (size != 1 || pace != 1).then(|| format!("{size} x {size} cells, {moves} a step"))
    }

    /// Whether a body at free cell `c` lies inside the grid on free cells.
    #[inline]
    pub(crate) fn fits(&self, c: u32) -> bool {
        self.reach == 0 || self.fits[c as usize]
    }

    /// The free cells whose body fits (every free cell with one-cell bodies).
    pub fn cells_count(&self) -> usize {
        if self.reach == 0 { self.fits.len() } else { self.fits.iter().filter(|&&f| f).count() }
    }

    /// The free cells a body at free cell `c` covers (`c` alone with one-cell bodies;
    /// none where a body does not fit).
    #[inline]
    pub(crate) fn of(&self, c: u32) -> &[u16] {
        if self.reach == 0 {
            return std::slice::from_ref(&IDENTITY[c as usize]);
        }
        &self.cells[self.offsets[c as usize] as usize..self.offsets[c as usize + 1] as usize]
    }

    /// The Chebyshev distance between free cells `a` and `b` (bodies of more than one
    /// cell).
    #[inline]
    fn chebyshev(&self, a: u32, b: u32) -> u32 {
        let (a, b) = (self.at[a as usize], self.at[b as usize]);
        a.x.abs_diff(b.x).max(a.y.abs_diff(b.y))
    }

    /// Whether a body at free cell `at` covers free cell `cell`.
    #[inline]
    pub(crate) fn covers(&self, at: u32, cell: u32) -> bool {
        at == cell || (self.reach != 0 && self.chebyshev(at, cell) <= self.reach)
    }

    /// Whether bodies at free cells `a` and `b` (distinct) overlap.
    #[inline]
    pub(crate) fn overlap(&self, a: u32, b: u32) -> bool {
        a == b || (self.reach != 0 && self.chebyshev(a, b) <= 2 * self.reach)
    }

    /// Whether an obstacle may stand at free cell `to` with the human at free cell
    /// `human` as far as the house goes (SPEC §11: its body fits on free cells and does
    /// not cover the human); the other obstacles are the turn's to check.
    #[inline]
    pub(crate) fn may_stand(&self, to: u32, human: u32) -> bool {
        self.fits(to) && !self.covers(to, human)
    }

    /// The number of the sets of `k` obstacles' cells (not counting courses) whose
    /// bodies all fit on free cells and overlap none other (SPEC §11), wherever the
    /// human is: the `k`-sets of the cells where a body fits with no two bodies
    /// overlapping, counted by a walk over them in increasing order that carries, as a
    /// bit set, the cells still apart from every body chosen (the last choice is a count
    /// of bits). With `stop_at_one`, 1 as soon as one is found.
    pub(crate) fn standing_sets(&self, k: u32, stop_at_one: bool) -> u64 {
        let fits: Vec<u32> = (0..self.fits.len() as u32).filter(|&c| self.fits(c)).collect();
        let words = fits.len().div_ceil(64);
        // Per fitting cell (by its place in `fits`), the later fitting cells its body
        // does not overlap.
        let apart: Vec<Vec<u64>> = (0..fits.len())
            .map(|i| {
                let mut bits = vec![0u64; words];
                for j in i + 1..fits.len() {
                    if !self.overlap(fits[i], fits[j]) {
                        bits[j / 64] |= 1 << (j % 64);
                    }
                }
                bits
            })
            .collect();
        let all: Vec<u64> = (0..words)
            .map(|w| if (w + 1) * 64 <= fits.len() { u64::MAX } else { (1u64 << (fits.len() % 64)) - 1 })
            .collect();
        fn count(apart: &[Vec<u64>], candidates: &[u64], left: u32, stop: bool) -> u64 {
            if left == 1 {
                let n: u64 = candidates.iter().map(|w| u64::from(w.count_ones())).sum();
                return if stop { n.min(1) } else { n };
            }
            let mut total = 0;
            for (w, &word) in candidates.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let i = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let next: Vec<u64> = candidates.iter().zip(&apart[i]).map(|(a, b)| a & b).collect();
                    total += count(apart, &next, left - 1, stop);
                    if stop && total > 0 {
                        return 1;
                    }
                }
            }
            total
        }
        count(&apart, &all, k, stop_at_one)
    }

    /// Whether the obstacles at free cells `cells` stand where SPEC §11 lets them with
    /// the human at free cell `human`: every body fits, covers not the human, and
    /// overlaps no other.
    pub(crate) fn stand(&self, cells: &[u32], human: u32) -> bool {
        cells
            .iter()
            .enumerate()
            .all(|(i, &c)| self.may_stand(c, human) && cells[..i].iter().all(|&other| !self.overlap(other, c)))
    }

    /// SPEC §11's places of a situation whose cells are checked (free, in `grid`):
    /// every obstacle's body fits on free cells, covers not the human and overlaps no
    /// other body, and the robot is in no body; at a start (`start`) the ball is in
    /// none either. The error names the cells, prefixed `start: ` at a start.
    pub(crate) fn check(&self, grid: &Grid, s: &Situation, start: bool) -> Result<()> {
        if self.reach == 0 {
            return Ok(());
        }
        let size = self.size;
        let fail =
            |reason: String| Err(Error::BodyPlace { reason: if start { format!("start: {reason}") } else { reason } });
        let at = |c: Cell| grid.free_index(c).unwrap_or(u32::MAX);
        let cells: Vec<u32> = s.obstacles.cells().iter().map(|&c| at(c)).collect();
        let human = at(s.human);
        for (i, (&c, &cell)) in cells.iter().zip(s.obstacles.cells()).enumerate() {
            if !self.fits(c) {
                return fail(format!(
                    "the obstacle at {cell}: a body of {size} x {size} cells there does not lie inside the grid on free cells (SPEC §11)"
                ));
            }
            if self.covers(c, human) {
                return fail(format!("the body of the obstacle at {cell} covers the human at {}", s.human));
            }
            if let Some(j) = (0..i).find(|&j| self.overlap(cells[j], c)) {
                return fail(format!(
                    "the bodies of the obstacles at {} and {cell} overlap ({size} x {size} cells each)",
                    s.obstacles.cells()[j]
                ));
            }
            if self.covers(c, at(s.robot)) {
                return fail(format!("the robot at {} is in the body of the obstacle at {cell}", s.robot));
            }
            if let (true, Some(ball)) = (start, s.ball)
                && grid.free_index(ball).is_some_and(|b| self.covers(c, b))
            {
                return fail(format!("the ball at {ball} is in the body of the obstacle at {cell}"));
            }
        }
        Ok(())
    }
}

/// `IDENTITY[i] == i`: a one-cell body's covered cell as a slice element.
static IDENTITY: [u16; MAX_FREE_CELLS] = {
    let mut t = [0u16; MAX_FREE_CELLS];
    let mut i = 0;
    while i < t.len() {
        t[i] = i as u16;
        i += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Error, House, Parts};

    /// A 7 x 5 room with one obstacle of `size` cells a side and `pace` moves, the
    /// given start (none when empty).
    fn room(size: u32, pace: u32, start: &str) -> Result<House> {
        House::from_toml(&format!(
            "width = 7\nheight = 5\n[[furniture]]\nname = 'box'\ncells = [[6, 0]]\n[obstacles]\nsize = {size}\npace = {pace}\n{start}"
        ))
    }

    fn refusal(result: Result<House>) -> String {
        match result {
            Err(e @ (Error::BodyKey { .. } | Error::BodyPlace { .. })) => e.to_string(),
            other => panic!("not refused for its body: {other:?}"),
        }
    }

    #[test]
    fn keys_out_of_range_are_refused_with_the_reason() {
        assert!(refusal(room(2, 1, "")).contains("size = `2`: a body is an odd number of cells a side"));
        assert!(refusal(room(11, 1, "")).contains("size = `11`"));
        assert!(refusal(room(1, 0, "")).contains("pace = `0`: an obstacle makes 1 to 4 moves"));
        assert!(refusal(room(1, 5, "")).contains("pace = `5`"));
        // A body taller than the house fits nowhere: no start.
        assert!(refusal(room(7, 1, "")).contains("no valid start"));
    }

    #[test]
    fn starts_whose_bodies_do_not_fit_are_refused_by_name() {
        let start = |o: &str, r: &str, h: &str, b: &str| {
            format!("[start]\nrobot = {r}\nobstacle = {o}\nhuman = {h}\nball = {b}\n")
        };
        // At (0, 2) a 3 x 3 body leaves the grid; at (5, 1) it covers the box at (6, 0).
        assert!(refusal(room(3, 1, &start("[0, 2]", "[4, 4]", "[6, 4]", "[3, 4]"))).contains("does not lie inside"));
        assert!(refusal(room(3, 1, &start("[5, 1]", "[0, 4]", "[6, 4]", "[3, 4]"))).contains("does not lie inside"));
        let covers = |r, h, b| refusal(room(3, 1, &start("[2, 2]", r, h, b)));
        assert!(covers("[5, 4]", "[3, 3]", "[6, 4]").contains("covers the human at `(3,3)`"));
        assert!(covers("[1, 1]", "[6, 4]", "[5, 4]").contains("the robot at `(1,1)` is in the body"));
        assert!(covers("[5, 4]", "[6, 4]", "[3, 1]").contains("start: the ball at `(3,1)` is in the body"));
        // Apart, it loads.
        assert!(room(3, 1, &start("[2, 2]", "[5, 4]", "[6, 4]", "[4, 0]")).is_ok());
    }

    #[test]
    fn a_body_of_one_cell_moving_once_is_the_one_cell_house() {
        let plain = House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nwalk = 'heading'\n").unwrap();
        let keyed =
            House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\nwalk = 'heading'\nsize = 1\npace = 1\n")
                .unwrap();
        assert_eq!((keyed.body().size(), keyed.body().pace(), keyed.body().summary()), (1, 1, None));
        assert_eq!(keyed.starts().valid_start_count(), plain.starts().valid_start_count());
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for set in 0..plain.sets().set_count() as u64 {
            plain.turns().obstacle_law(3, set, &mut a);
            keyed.turns().obstacle_law(3, set, &mut b);
            assert_eq!(a, b, "set {set}");
        }
    }

    #[test]
    fn bodies_cover_their_square_and_the_counts_follow() {
        let house = room(3, 2, "").unwrap();
        assert_eq!(house.body().summary().as_deref(), Some("3 x 3 cells, 2 moves a step"));
        // A 3 x 3 body fits where its cell is one cell from every edge and the box's
        // neighbours are clear: x in 1..=5, y in 1..=3, less (5, 1).
        assert_eq!(house.body().cells_count(), 14);
        let at = |x, y| house.grid().free_index(Cell::new(x, y)).unwrap();
        let set = |x, y| u64::from(at(x, y));
        assert!(house.bodies().set_has(set(2, 2), at(3, 3)) && house.bodies().set_has(set(2, 2), at(1, 1)));
        assert!(!house.bodies().set_has(set(2, 2), at(4, 2)));
        // Every valid start counted once: the count against a walk over every state.
        let mut valid = 0u64;
        for human in 0..house.grid().free_cells().len() as u32 {
            for ball in 0..house.grid().held() {
                for obstacle in 0..house.sets().set_count() as u64 {
                    for robot in 0..house.grid().free_cells().len() as u32 {
                        valid += u64::from(house.starts().is_valid_start(Parts { robot, obstacle, human, ball }));
                    }
                }
            }
        }
        assert!(valid > 0);
        assert_eq!(house.starts().valid_start_count(), valid);
        let by_slices: u64 = (0..house.grid().free_cells().len() as u32)
            .flat_map(|h| (0..=house.grid().held()).map(move |b| (h, b)))
            .map(|(h, b)| house.starts().slice_start_count(h, b))
            .sum();
        assert_eq!(by_slices, valid);
    }

    #[test]
    fn uniform_starts_with_bodies_are_valid_and_reach_every_start() {
        let house = room(3, 1, "").unwrap();
        let n = house.starts().valid_start_count();
        assert!(n > 1000, "{n} starts");
        let mut seen = std::collections::HashSet::new();
        // 25 draws a start: one missed has probability about e^-25 n.
        let mut rng = <rand_pcg::Pcg64Mcg as rand::SeedableRng>::seed_from_u64(5);
        for _ in 0..25 * n {
            let p = house.starts().uniform_start_from(rand::Rng::next_u64(&mut rng));
            assert!(house.starts().is_valid_start(p), "{p:?}");
            seen.insert(p);
        }
        assert_eq!(seen.len() as u64, n);
    }
}
