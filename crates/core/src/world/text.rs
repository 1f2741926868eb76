//! The house as text: a plan with one character a cell, and the furniture's letters.

use crate::{Cell, House, Situation};

/// The objects' letters in plans and text pictures, with their names, in order of
/// precedence when they share a cell: the robot, the obstacle, the human, the ball.
pub const OBJECT_LETTERS: [(char, &str); 4] = [('R', "robot"), ('O', "obstacle"), ('H', "human"), ('b', "ball")];

impl House {
    /// A text plan of the house, one character a cell: each furniture piece's letter
    /// ([`House::furniture_letters`]), `.` for free cells, and `R O H b` for a
    /// situation's objects (`+` for the rest of an obstacle's body, SPEC §11); then a
    /// legend line naming every letter.
    pub fn plan(&self, situation: Option<&Situation>) -> String {
        let letters = self.furniture_letters();
        let mut out = String::new();
        for y in 0..self.grid.height() {
            for x in 0..self.grid.width() {
                let cell = Cell::new(x, y);
                let piece = self.grid.piece_at(cell);
                let mut ch = piece.map_or('.', |i| letters[i]);
                if let Some(s) = situation {
                    if self.body.reach() != 0 && self.in_body(s, cell) {
                        ch = '+';
                    }
                    if s.ball == Some(cell) {
                        ch = 'b';
                    }
                    if s.human == cell {
                        ch = 'H';
                    }
                    if s.obstacles.contains(cell) {
                        ch = 'O';
                    }
                    if s.robot == cell {
                        ch = 'R';
                    }
                }
                if x > 0 {
                    out.push(' ');
                }
                out.push(ch);
            }
            out.push('\n');
        }
        let mut legend: Vec<String> = Vec::new();
        if situation.is_some() {
            legend.extend(OBJECT_LETTERS.iter().map(|(l, name)| format!("{l} {name}")));
            if self.body.reach() != 0 {
                legend.push(format!("+ body ({0} x {0})", self.body.size()));
            }
        }
        legend.extend(self.layout.furniture.iter().zip(&letters).map(|(p, l)| format!("{l} {}", p.name)));
        if !legend.is_empty() {
            out.push_str(&legend.join("  "));
            out.push('\n');
        }
        out
    }

    /// Whether `cell` is in the body of one of `s`'s obstacles (SPEC §11: the
    /// `size x size` square around its cell; with one-cell bodies, its cell).
    pub fn in_body(&self, s: &Situation, cell: Cell) -> bool {
        let Some(c) = self.grid().free_index(cell) else { return false };
        s.obstacles.cells().iter().any(|&o| self.grid().free_index(o).is_some_and(|o| self.body().covers(o, c)))
    }

    /// One letter per furniture piece, in layout order, none of them an object's
    /// (`R`, `O`, `H`, `b`): the first letter of the piece's name (ASCII letters, in
    /// capitals) not taken by an earlier piece nor by an object; failing that the first
    /// free letter `A`-`Z`, then `a`-`z` (not `b`); `#` once all are taken. In the
    /// default house: `B` bed, `S` sofa, `T` stove, `A` table, `C` chair. The plans,
    /// the text pictures and their legends use these.
    pub fn furniture_letters(&self) -> Vec<char> {
        let mut taken: Vec<char> = OBJECT_LETTERS.iter().map(|o| o.0).filter(|&c| c != 'b').collect();
        let spare = ('A'..='Z').chain(('a'..='z').filter(|&c| c != 'b'));
        self.layout
            .furniture
            .iter()
            .map(|piece| {
                let own = piece.name.chars().filter(char::is_ascii_alphabetic).map(|c| c.to_ascii_uppercase());
                let letter = own.chain(spare.clone()).find(|c| !taken.contains(c)).unwrap_or('#');
                taken.push(letter);
                letter
            })
            .collect()
    }
}
