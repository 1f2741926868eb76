//! The obstacles' moves (SPEC §3 step 5, §11): from each free cell, the neighbours where its body fits, without the human's cell.

use crate::Action;
use crate::world::body::Body;
use crate::world::grid::Grid;

/// The obstacle's possible moves from one cell with the human at another: `to[..len]`,
/// in direction order, `open` their directions' bits (the obstacle's local picture when
/// no other obstacle is next to it). When there is none, `to[0]` is the cell itself
/// (where the obstacle stays), so that a sampled step can always read `to[k]` with
/// `k < len.max(1)`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ObstacleMoves {
    pub(crate) len: u8,
    pub(crate) open: u8,
    pub(crate) to: [u16; 4],
    /// The direction (an [`Action`] id) of each move in `to[..len]`.
    pub(crate) dir: [u8; 4],
}

impl ObstacleMoves {
    /// No move yet from free cell `from`.
    fn none(from: u32) -> ObstacleMoves {
        ObstacleMoves { len: 0, open: 0, to: [from as u16; 4], dir: [0; 4] }
    }

    /// Adds the move to free cell `to` in direction `dir`.
    #[inline]
    fn push(&mut self, to: u16, dir: u8) {
        self.to[usize::from(self.len)] = to;
        self.dir[usize::from(self.len)] = dir;
        self.open |= 1 << dir;
        self.len += 1;
    }

    /// These moves without those onto which a body would cover free cell `human`.
    #[inline]
    fn without_human(&self, from: u32, body: &Body, human: u32) -> ObstacleMoves {
        let mut moves = ObstacleMoves::none(from);
        for k in 0..usize::from(self.len) {
            if !body.covers(u32::from(self.to[k]), human) {
                moves.push(self.to[k], self.dir[k]);
            }
        }
        moves
    }
}

/// Houses of at most this many free cells keep their obstacles' moves by (human, cell)
/// pair, read without a check (`free^2` entries of 14 bytes: 3.5 MiB at most); a larger
/// house keeps them by cell and leaves the human's cell out as it reads them (the flat
/// of `flat-60x40.toml`, 1,821 free cells: 25 KB instead of 46 MB).
const BY_HUMAN_MAX_FREE: usize = 512;

/// The obstacles' moves of a house, read by [`MoveTable::of`].
#[derive(Debug, Clone, Default)]
pub(crate) struct MoveTable {
    free: usize,
    by_human: bool,
    moves: Vec<ObstacleMoves>,
}

impl MoveTable {
    /// The moves of the free cells of `grid` for bodies like `body`.
    pub(crate) fn new(grid: &Grid, body: &Body) -> MoveTable {
        let free = grid.free_cells().len();
        let by_cell: Vec<ObstacleMoves> = (0..free as u32)
            .map(|o| {
                let mut moves = ObstacleMoves::none(o);
                for a in Action::ALL {
                    let to = grid.offset(grid.free_cells()[o as usize], a).and_then(|t| grid.free_index(t));
                    if let Some(t) = to.filter(|&t| body.fits(t)) {
                        moves.push(t as u16, a as u8);
                    }
                }
                moves
            })
            .collect();
        if free > BY_HUMAN_MAX_FREE {
            return MoveTable { free, by_human: false, moves: by_cell };
        }
        let mut moves = Vec::with_capacity(free * free);
        for h in 0..free as u32 {
            moves.extend(by_cell.iter().enumerate().map(|(o, m)| m.without_human(o as u32, body, h)));
        }
        MoveTable { free, by_human: true, moves }
    }

    /// The moves of an obstacle at free cell `from` with the human at free cell `human`:
    /// onto free cells where its body fits and does not cover the human. A house that
    /// keeps them by cell writes them into `scratch`; the others' are read in place (the
    /// one-obstacle step reads them in its hot loop).
    #[allow(clippy::inline_always)]
    #[inline(always)]
    pub(crate) fn of<'a>(
        &'a self,
        body: &Body,
        human: u32,
        from: u32,
        scratch: &'a mut ObstacleMoves,
    ) -> &'a ObstacleMoves {
        if self.by_human {
            &self.moves[human as usize * self.free + from as usize]
        } else {
            *scratch = self.by_cell(body, human, from);
            scratch
        }
    }

    /// [`MoveTable::of`] in a house that keeps its moves by cell.
    #[inline(never)]
    fn by_cell(&self, body: &Body, human: u32, from: u32) -> ObstacleMoves {
        self.moves[from as usize].without_human(from, body, human)
    }
}
