//! The house's cells (SPEC §1, §2): the grid, its furniture, the free and ball cells and
//! their indices, the robot's moves and where it holds the ball. The house owns one
//! [`Grid`] and reads every cell through it.

use crate::{Action, Cell, Error, Result};

/// Most free cells a house may have: its table of the obstacles' moves holds one entry
/// for every (human, obstacle) pair of free cells (16 bytes each: 256 MiB at most).
pub const MAX_FREE_CELLS: usize = 4096;

/// The cells of a checked layout and the tables a robot's step reads of them.
#[derive(Debug, Clone)]
pub struct Grid {
    width: u32,
    height: u32,
    /// Per grid cell: index into `names`, or `u16::MAX` when free.
    furniture_at: Vec<u16>,
    /// The furniture's names, in the layout's order.
    names: Vec<String>,
    free_cells: Vec<Cell>,
    /// Per grid cell: free-cell index or `u32::MAX`.
    free_index: Vec<u32>,
    ball_cells: Vec<Cell>,
    /// Per grid cell: ball-cell index or `u32::MAX`.
    ball_index: Vec<u32>,
    /// Per free cell and action: the robot's free cell after the move (bumps stay).
    robot_moves: Vec<[u16; 4]>,
    /// Per `ball * free + robot`: whether the robot holds the ball once at `robot`,
    /// having held it or now within Manhattan distance 1 of it (the row of
    /// [`Grid::held`] is all true), so that grasping is a lookup without a branch.
    holding: Vec<bool>,
}

impl Grid {
    /// The grid of `width x height` cells with the furniture `furniture_at` (per grid
    /// cell, row by row: an index into `names`, or `u16::MAX` for a free cell), checked
    /// by the layout: its cells indexed and its tables built.
    pub(crate) fn new(width: u32, height: u32, furniture_at: Vec<u16>, names: Vec<String>) -> Grid {
        let cells = furniture_at.len();
        let mut grid = Grid {
            width,
            height,
            furniture_at,
            names,
            free_cells: Vec::new(),
            free_index: vec![u32::MAX; cells],
            ball_cells: Vec::new(),
            ball_index: vec![u32::MAX; cells],
            robot_moves: Vec::new(),
            holding: Vec::new(),
        };
        grid.index_cells();
        grid.build_tables();
        grid
    }

    fn index_cells(&mut self) {
        for y in 0..self.height {
            for x in 0..self.width {
                let cell = Cell::new(x, y);
                if self.is_free(cell) {
                    let g = self.slot(cell);
                    self.free_index[g] = self.free_cells.len() as u32;
                    self.free_cells.push(cell);
                }
            }
        }
        for y in 0..self.height {
            for x in 0..self.width {
                let cell = Cell::new(x, y);
                if self.is_free(cell) || self.neighbours(cell).any(|n| self.is_free(n)) {
                    let g = self.slot(cell);
                    self.ball_index[g] = self.ball_cells.len() as u32;
                    self.ball_cells.push(cell);
                }
            }
        }
    }

    fn build_tables(&mut self) {
        let free = self.free_cells.len();
        // More free cells are refused by the house: their tables are not built.
        if free > MAX_FREE_CELLS {
            return;
        }
        self.robot_moves = self
            .free_cells
            .iter()
            .map(|&c| {
                Action::ALL.map(|a| {
                    let target = self.offset(c, a).filter(|&t| self.is_free(t)).unwrap_or(c);
                    self.free_index[self.slot(target)] as u16
                })
            })
            .collect();
        self.holding = Vec::with_capacity((self.ball_cells.len() + 1) * free);
        for &b in &self.ball_cells {
            for &r in &self.free_cells {
                self.holding.push(b.manhattan(r) <= 1);
            }
        }
        self.holding.extend(std::iter::repeat_n(true, free));
    }

    /// Columns.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether `cell` is inside the grid.
    pub fn contains(&self, cell: Cell) -> bool {
        cell.x < self.width && cell.y < self.height
    }

    /// The name of the furniture at `cell`, if any (`None` outside the grid too).
    pub fn furniture_at(&self, cell: Cell) -> Option<&str> {
        if !self.contains(cell) {
            return None;
        }
        match self.furniture_at[self.slot(cell)] {
            u16::MAX => None,
            i => Some(&self.names[i as usize]),
        }
    }

    /// The number of the furniture piece at `cell` (its place in the layout), if any.
    pub(crate) fn piece_at(&self, cell: Cell) -> Option<usize> {
        self.contains(cell).then(|| self.furniture_at[self.slot(cell)]).filter(|&i| i != u16::MAX).map(usize::from)
    }

    /// Whether `cell` is in the grid and not furniture.
    pub fn is_free(&self, cell: Cell) -> bool {
        self.contains(cell) && self.furniture_at[self.slot(cell)] == u16::MAX
    }

    /// The free cells, row by row from the top; a free cell's position here is its index.
    pub fn free_cells(&self) -> &[Cell] {
        &self.free_cells
    }

    /// The ball cells (free, or furniture with a free neighbour), row by row.
    pub fn ball_cells(&self) -> &[Cell] {
        &self.ball_cells
    }

    /// The free-cell index of `cell`, if it is free.
    pub fn free_index(&self, cell: Cell) -> Option<u32> {
        self.is_free(cell).then(|| self.free_index[self.slot(cell)])
    }

    /// The ball-cell index of `cell`, if it is a ball cell.
    pub fn ball_index(&self, cell: Cell) -> Option<u32> {
        if !self.contains(cell) {
            return None;
        }
        let i = self.ball_index[self.slot(cell)];
        (i != u32::MAX).then_some(i)
    }

    /// The ball index of free cell `free` (every free cell is a ball cell).
    pub(crate) fn free_to_ball(&self, free: u32) -> u32 {
        self.ball_index[self.slot(self.free_cells[free as usize])]
    }

    /// The ball index meaning *held*: one past the last ball cell.
    pub fn held(&self) -> u32 {
        self.ball_cells.len() as u32
    }

    /// The cell `(x, y)` of `what` (`robot`, `ball`, ...), if it is inside the grid;
    /// coordinates as given (negative ones too), so that the error names them.
    pub fn cell_at(&self, what: &str, x: i64, y: i64) -> Result<Cell> {
        check_cell(what, x, y, self.width, self.height)
    }

    /// SPEC §3 step 1: the free cell the robot at free cell `robot` moves to with
    /// `action` (its own when it bumps on the edge or on furniture).
    #[inline]
    pub fn robot_target(&self, robot: u32, action: Action) -> u32 {
        u32::from(self.robot_moves[robot as usize][action as usize])
    }

    /// The robot's free cell after each action from free cell `robot`, in action order.
    #[inline]
    pub(crate) fn robot_moves(&self, robot: u32) -> &[u16; 4] {
        &self.robot_moves[robot as usize]
    }

    /// Whether a robot at free cell `robot` holds ball `ball` (see [`Grid::holds_at`]).
    #[inline]
    pub(crate) fn holds(&self, ball: u32, robot: u32) -> bool {
        self.holding[ball as usize * self.free_cells.len() + robot as usize]
    }

    /// Per free cell: whether a robot there holds ball `ball` (held already, or within
    /// Manhattan distance 1 of its cell); all true for [`Grid::held`].
    #[inline]
    pub(crate) fn holds_at(&self, ball: u32) -> &[bool] {
        let free = self.free_cells.len();
        &self.holding[ball as usize * free..][..free]
    }

    /// The index of `c` in the grid's row-by-row tables.
    pub(crate) fn slot(&self, c: Cell) -> usize {
        (c.y * self.width + c.x) as usize
    }

    /// The cell next to `c` in the direction of `a`, if it is inside the grid.
    pub(crate) fn offset(&self, c: Cell, a: Action) -> Option<Cell> {
        let (dx, dy) = a.delta();
        let x = i64::from(c.x) + dx;
        let y = i64::from(c.y) + dy;
        let inside = (0..i64::from(self.width)).contains(&x) && (0..i64::from(self.height)).contains(&y);
        inside.then(|| Cell::new(x as u32, y as u32))
    }

    /// The cells next to `c` inside the grid, in action order.
    pub(crate) fn neighbours(&self, c: Cell) -> impl Iterator<Item = Cell> + '_ {
        Action::ALL.into_iter().filter_map(move |a| self.offset(c, a))
    }

    /// The error of `object` placed at `cell`, outside the grid.
    pub(crate) fn outside(&self, object: &str, cell: Cell) -> Error {
        Error::CellOutside {
            what: object.to_owned(),
            x: i64::from(cell.x),
            y: i64::from(cell.y),
            width: self.width,
            height: self.height,
        }
    }
}

/// The cell `(x, y)` of `what` if it lies in a `width x height` grid, else the error
/// naming it.
pub(crate) fn check_cell(what: &str, x: i64, y: i64, width: u32, height: u32) -> Result<Cell> {
    if (0..i64::from(width)).contains(&x) && (0..i64::from(height)).contains(&y) {
        Ok(Cell::new(x as u32, y as u32))
    } else {
        Err(Error::CellOutside { what: what.to_owned(), x, y, width, height })
    }
}
