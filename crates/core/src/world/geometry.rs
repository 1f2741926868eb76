//! Cells of the grid and the robot's four actions (SPEC §1).

use std::fmt;

/// A cell `(x, y)` of the grid: `x` left to right, `y` top to bottom (row 0 is the top
/// row, as seen by a camera on the ceiling).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct Cell {
    /// Column, from 0 at the left.
    pub x: u32,
    /// Row, from 0 at the top.
    pub y: u32,
}

impl Cell {
    /// The cell `(x, y)`.
    pub const fn new(x: u32, y: u32) -> Self {
        Self { x, y }
    }

    /// Manhattan distance to `other`.
    pub const fn manhattan(self, other: Cell) -> u32 {
        self.x.abs_diff(other.x) + self.y.abs_diff(other.y)
    }
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`({},{})`", self.x, self.y)
    }
}

impl From<(u32, u32)> for Cell {
    fn from((x, y): (u32, u32)) -> Self {
        Self { x, y }
    }
}

/// One of the robot's moves, with the ids of SPEC §1. There is no "stay".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Action {
    /// `(0,-1)`, id 0.
    Up = 0,
    /// `(0,+1)`, id 1.
    Down = 1,
    /// `(-1,0)`, id 2.
    Left = 2,
    /// `(+1,0)`, id 3.
    Right = 3,
}

impl Action {
    /// All actions in id order.
    pub const ALL: [Action; 4] = [Action::Up, Action::Down, Action::Left, Action::Right];

    /// The action with id `i & 3`. Compiles to no instruction at all, where indexing
    /// [`Action::ALL`] is a memory load, on the training step's critical path.
    #[inline]
    pub const fn from_low_bits(i: usize) -> Action {
        match i & 3 {
            0 => Action::Up,
            1 => Action::Down,
            2 => Action::Left,
            _ => Action::Right,
        }
    }

    /// The action with this id (0..4), if any.
    pub const fn from_id(id: u8) -> Option<Action> {
        match id {
            0 => Some(Action::Up),
            1 => Some(Action::Down),
            2 => Some(Action::Left),
            3 => Some(Action::Right),
            _ => None,
        }
    }

    /// The id of SPEC §1 (0 up, 1 down, 2 left, 3 right).
    pub const fn id(self) -> u8 {
        self as u8
    }

    /// The lowercase name: `up`, `down`, `left`, `right`.
    pub const fn name(self) -> &'static str {
        match self {
            Action::Up => "up",
            Action::Down => "down",
            Action::Left => "left",
            Action::Right => "right",
        }
    }

    /// The action with this lowercase name.
    pub fn from_name(name: &str) -> Option<Action> {
        Action::ALL.into_iter().find(|a| a.name() == name)
    }

    /// The move `(dx, dy)`.
    pub const fn delta(self) -> (i64, i64) {
        match self {
            Action::Up => (0, -1),
            Action::Down => (0, 1),
            Action::Left => (-1, 0),
            Action::Right => (1, 0),
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_ids_follow_the_spec() {
        let ids: Vec<(u8, (i64, i64))> = Action::ALL.iter().map(|a| (a.id(), a.delta())).collect();
        assert_eq!(ids, vec![(0, (0, -1)), (1, (0, 1)), (2, (-1, 0)), (3, (1, 0))]);
        for a in Action::ALL {
            assert_eq!(Action::from_id(a.id()), Some(a));
            assert_eq!(Action::from_name(a.name()), Some(a));
        }
        assert_eq!(Action::from_id(4), None);
    }
}
