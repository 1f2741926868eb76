//! Where things land in a plan picture: the grid's place, each cell's square and the
//! sizes drawn at, shared by the plan, the policy map and the map under them.

use househelper_core::Cell;

/// Where things land in a plan picture: the grid's place and each cell's square.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanGeometry {
    /// Pixels per cell side.
    pub cell_px: u32,
    /// Columns and rows of the house.
    pub columns: u32,
    /// Rows of the house.
    pub rows: u32,
    /// The grid's left edge, in pixels.
    pub left: u32,
    /// The grid's top edge, in pixels.
    pub top: u32,
    /// The caption band's height (0 without a caption).
    pub caption_px: u32,
    /// Cells a side of an obstacle's body (SPEC §11; 1 for one-cell obstacles).
    pub body: u32,
    /// The coordinates' text size, pixels an em.
    pub label_px: u32,
    /// The legend's rows: its entries wrap to the picture's width.
    pub legend_rows: u32,
}

impl PlanGeometry {
    /// The top-left pixel of `cell`'s square.
    pub fn corner(&self, cell: Cell) -> (i32, i32) {
        ((self.left + cell.x * self.cell_px) as i32, (self.top + cell.y * self.cell_px) as i32)
    }

    /// The centre pixel of `cell`'s square.
    pub fn centre(&self, cell: Cell) -> (i32, i32) {
        let (x, y) = self.corner(cell);
        let half = (self.cell_px / 2) as i32;
        (x + half, y + half)
    }

    pub(crate) fn f(&self, fraction: f64) -> i32 {
        (f64::from(self.cell_px) * fraction).round() as i32
    }
}
