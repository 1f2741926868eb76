//! The text form, like Gymnasium's `ansi` render: a situation as a grid of letters,
//! with ANSI colours for a terminal or plain for a file, and a replay step by step.

use std::fmt::Write as _;

use househelper_core::{Cell, House, Situation};

use crate::colours::furniture_ansi;
use crate::replay::Replay;

/// One situation as a text grid: column numbers on top, row numbers on the left, `.`
/// for a free cell, a furniture piece's first letter in capitals, `R` the robot, `O`
/// the obstacle, `H` the human, `b` the ball (drawn in that order of precedence when
/// they share a cell), each line ending in `\n`. With `ansi`, objects are coloured
/// and furniture has a coloured background.
pub fn situation_text(house: &House, s: &Situation, ansi: bool) -> String {
    let cw = digits(house.width() - 1);
    let rw = digits(house.height() - 1);
    let mut out = String::new();
    let _ = write!(out, "{:rw$} ", "");
    for x in 0..house.width() {
        let _ = write!(out, " {x:>cw$}");
    }
    out.push('\n');
    let pieces: Vec<&str> = house.layout().furniture.iter().map(|p| p.name.as_str()).collect();
    for y in 0..house.height() {
        let _ = write!(out, "{y:>rw$} ");
        for x in 0..house.width() {
            let cell = Cell::new(x, y);
            let furniture = house.furniture_at(cell);
            let (glyph, colour) = glyph(s, cell, furniture);
            out.push(' ');
            let pad = " ".repeat(cw - 1);
            if ansi {
                let background = furniture
                    .map(|n| format!(";48;5;{}", furniture_ansi(n, pieces.iter().position(|p| *p == n).unwrap_or(0))))
                    .unwrap_or_default();
                let _ = write!(out, "{pad}\x1b[{colour}{background}m{glyph}\x1b[0m");
            } else {
                let _ = write!(out, "{pad}{glyph}");
            }
        }
        out.push('\n');
    }
    out
}

/// The letter of a cell and its ANSI colour code.
fn glyph(s: &Situation, cell: Cell, furniture: Option<&str>) -> (char, &'static str) {
    if s.robot == cell {
        ('R', "1;34")
    } else if s.obstacle == cell {
        ('O', "1;31")
    } else if s.human == cell {
        ('H', "1;32")
    } else if s.ball == Some(cell) {
        ('b', "1;33")
    } else if let Some(name) = furniture {
        (name.chars().next().map_or('#', |c| c.to_uppercase().next().unwrap_or(c)), "30")
    } else {
        ('.', "2")
    }
}

fn digits(n: u32) -> usize {
    n.max(1).ilog10() as usize + 1
}

/// Where each object is, in words: `robot (0,0)  obstacle (5,1)  human (4,4)  ball (8,4)`.
fn positions(s: &Situation) -> String {
    let at = |c: Cell| format!("({},{})", c.x, c.y);
    let ball = s.ball.map_or_else(|| "held by the robot".to_owned(), at);
    format!("robot {}  obstacle {}  human {}  ball {ball}", at(s.robot), at(s.obstacle), at(s.human))
}

/// A replay step by step: per frame its caption, where everything is and the grid,
/// frames apart by a blank line, then the outcome.
pub fn replay_text(house: &House, replay: &Replay, ansi: bool) -> String {
    let mut out = String::new();
    for (i, frame) in replay.frames.iter().enumerate() {
        let caption = replay.step_text(i, false);
        let _ = writeln!(out, "{caption}\n{}", positions(&frame.situation));
        out.push_str(&situation_text(house, &frame.situation, ansi));
        out.push('\n');
    }
    let outcome = replay.outcome_text();
    if ansi {
        let colour = if matches!(replay.end, househelper_core::End::Outcome(househelper_core::Outcome::Success)) {
            "1;32"
        } else {
            "1;31"
        };
        let _ = writeln!(out, "\x1b[{colour}m{outcome}\x1b[0m");
    } else {
        let _ = writeln!(out, "{outcome}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_start_as_text() {
        let house = House::default();
        let text = situation_text(&house, &house.start().unwrap(), false);
        let expect = "   0 1 2 3 4 5 6 7 8
0  R . . . . . . . S
1  . . . . . O . . S
2  . . S . . . . . .
3  B B S . . . . . T
4  B B S . H . C . b
";
        assert_eq!(text, expect);
        let ansi = situation_text(&house, &house.start().unwrap(), true);
        assert!(ansi.contains("\x1b[1;34mR\x1b[0m"), "{ansi}");
        assert!(ansi.contains("\x1b[1;33;48;5;180mb\x1b[0m"), "the ball on the table: {ansi}");
    }
}
