//! The text form, like Gymnasium's `ansi` render: a situation as a grid of letters,
//! with ANSI colours for a terminal or plain for a file, and a replay step by step.

use std::fmt::Write as _;

use househelper_core::{Cell, House, OBJECT_LETTERS, Situation};

use crate::colours::furniture_ansi;
use crate::replay::Replay;

/// The objects' letters and names ([`OBJECT_LETTERS`]) with their ANSI colours, in
/// order of precedence when they share a cell.
const OBJECTS: [(char, &str, &str); 4] = {
    let [r, o, h, b] = OBJECT_LETTERS;
    [(r.0, "1;34", r.1), (o.0, "1;31", o.1), (h.0, "1;32", h.1), (b.0, "1;33", b.1)]
};

/// The letter and ANSI colour of a cell in an obstacle's body but not its own (SPEC
/// §11).
const BODY: (char, &str) = ('+', "31");

/// The ANSI colour of a furniture letter (on the piece's background).
const FURNITURE: &str = "30";

/// One situation as a text grid and its legend: column numbers on top, row numbers
/// on the left, `.` for a free cell, each furniture piece's own letter (see
/// [`House::furniture_letters`]), `R` the robot, `O` the obstacle, `H` the human, `b` the ball
/// (drawn in that order of precedence when they share a cell), then a line naming
/// every letter (`R robot  O obstacle  H human  b ball  B bed  S sofa ...`), each line
/// ending in `\n`. With `ansi`, objects are coloured and furniture has a coloured
/// background.
pub fn situation_text(house: &House, s: &Situation, ansi: bool) -> String {
    let letters = house.furniture_letters();
    let mut out = grid_text(house, &letters, s, ansi);
    out.push_str(&legend(house, &letters, ansi));
    out
}

/// The grid of [`situation_text`], without the legend.
fn grid_text(house: &House, letters: &[char], s: &Situation, ansi: bool) -> String {
    let (width, height) = (house.grid().width(), house.grid().height());
    let cw = digits(width - 1);
    let rw = digits(height - 1);
    let pieces = &house.layout().furniture;
    // Per grid cell, the number of the piece on it: the layout's cells are checked
    // to be inside the house.
    let mut piece_at = vec![None; (width * height) as usize];
    for (i, piece) in pieces.iter().enumerate() {
        for xy in &piece.cells {
            piece_at[(xy.0[1] as u32 * width + xy.0[0] as u32) as usize] = Some(i);
        }
    }
    let mut out = String::new();
    let _ = write!(out, "{:rw$} ", "");
    for x in 0..width {
        let _ = write!(out, " {x:>cw$}");
    }
    out.push('\n');
    let pad = " ".repeat(cw - 1);
    for y in 0..height {
        let _ = write!(out, "{y:>rw$} ");
        for x in 0..width {
            let cell = Cell::new(x, y);
            let piece = piece_at[(y * width + x) as usize];
            let (glyph, colour) = match glyph(s, cell, piece.map(|i| letters[i])) {
                // SPEC §11: the rest of an obstacle's body.
                ('.', _) if house.body().size() > 1 && house.in_body(s, cell) => BODY,
                other => other,
            };
            out.push(' ');
            out.push_str(&pad);
            let background = piece.filter(|_| ansi).map(|i| furniture_ansi(&pieces[i].name, i));
            paint(&mut out, glyph, colour, background, ansi);
        }
        out.push('\n');
    }
    out
}

/// The legend line: every object's letter and every piece's, with its name.
fn legend(house: &House, letters: &[char], ansi: bool) -> String {
    let mut out = String::new();
    let objects = OBJECTS.iter().map(|&(letter, colour, name)| (letter, colour, None, name));
    let pieces = house.layout().furniture.iter().zip(letters).enumerate();
    let pieces = pieces.map(|(i, (p, &letter))| (letter, FURNITURE, Some(furniture_ansi(&p.name, i)), &*p.name));
    let size = house.body().size();
    let body_name = format!("body ({size} x {size})");
    let body = (size > 1).then_some((BODY.0, BODY.1, None, body_name.as_str()));
    let objects = objects.chain(body);
    for (k, (letter, colour, background, name)) in objects.chain(pieces).enumerate() {
        if k > 0 {
            out.push_str("  ");
        }
        paint(&mut out, letter, colour, background, ansi);
        let _ = write!(out, " {name}");
    }
    out.push('\n');
    out
}

/// Writes a letter, in ANSI colour `colour` on 256-colour `background` when `ansi`.
fn paint(out: &mut String, letter: char, colour: &str, background: Option<u8>, ansi: bool) {
    if ansi {
        let background = background.map(|b| format!(";48;5;{b}")).unwrap_or_default();
        let _ = write!(out, "\x1b[{colour}{background}m{letter}\x1b[0m");
    } else {
        out.push(letter);
    }
}

/// The letter of a cell and its ANSI colour code, given the letter of the furniture
/// piece on it.
fn glyph(s: &Situation, cell: Cell, furniture: Option<char>) -> (char, &'static str) {
    let on = [Some(s.robot), s.obstacles.contains(cell).then_some(cell), Some(s.human), s.ball];
    match OBJECTS.iter().zip(on).find(|(_, at)| *at == Some(cell)) {
        Some((&(letter, colour, _), _)) => (letter, colour),
        None => furniture.map_or(('.', "2"), |letter| (letter, FURNITURE)),
    }
}

fn digits(n: u32) -> usize {
    n.max(1).ilog10() as usize + 1
}

/// Where each object is, in words: `robot (0,0)  obstacle (5,1)  human (4,4)  ball (8,4)`.
fn positions(s: &Situation) -> String {
    let at = |c: Cell| format!("({},{})", c.x, c.y);
    let ball = s.ball.map_or_else(|| "held by the robot".to_owned(), at);
    let obstacles: Vec<String> = s.obstacles.cells().iter().map(|&c| at(c)).collect();
    let obstacle = if obstacles.len() == 1 { "obstacle" } else { "obstacles" };
    format!("robot {}  {obstacle} {}  human {}  ball {ball}", at(s.robot), obstacles.join(" "), at(s.human))
}

/// A replay step by step: per frame its caption, where everything is and the grid
/// (the legend of [`situation_text`] under the first), frames apart by a blank line,
/// then the outcome.
pub fn replay_text(house: &House, replay: &Replay, ansi: bool) -> String {
    let letters = house.furniture_letters();
    let mut out = String::new();
    for (i, frame) in replay.frames.iter().enumerate() {
        let caption = replay.step_text(i, false);
        let _ = writeln!(out, "{caption}\n{}", positions(&frame.situation));
        out.push_str(&grid_text(house, &letters, &frame.situation, ansi));
        // The legend once, under the first grid: the letters stay the same.
        if i == 0 {
            out.push_str(&legend(house, &letters, ansi));
        }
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
0  R . . . . . . . T
1  . . . . . O . . T
2  . . S . . . . . .
3  B B S . . . . . A
4  B B S . H . C . b
R robot  O obstacle  H human  b ball  B bed  S sofa  T stove  A table  C chair
";
        assert_eq!(text, expect);
        let ansi = situation_text(&house, &house.start().unwrap(), true);
        assert!(ansi.contains("\x1b[1;34mR\x1b[0m"), "{ansi}");
        assert!(ansi.contains("\x1b[1;33;48;5;180mb\x1b[0m"), "the ball on the table: {ansi}");
        assert!(ansi.contains("\x1b[30;48;5;250mT\x1b[0m stove"), "the legend in the grid's colours: {ansi}");
    }

    #[test]
    fn a_body_is_drawn_as_the_cells_it_covers() {
        // SPEC §11: the 3 x 3 body around (4, 2) at body-studio's start.
        let text = include_str!("../../core/layouts/body-studio.toml");
        let house = House::from_toml(text).unwrap();
        let picture = situation_text(&house, &house.start().unwrap(), false);
        let expect = "   0 1 2 3 4 5 6 7 8
0  B B . . . . . H S
1  . . . + + + . . S
2  . . . + O + . . .
3  . . . + + + . . .
4  . . . . . . . . T
5  R . . . C . . . b
R robot  O obstacle  H human  b ball  + body (3 x 3)  B bed  S stove  T table  C chair
";
        assert_eq!(picture, expect);
        assert_eq!(house.plan(house.start().as_ref()).matches('+').count(), 8 + 1, "8 cells and the legend's");
    }

    #[test]
    fn every_piece_of_the_default_house_has_its_own_letter() {
        let house = House::default();
        let letters = house.furniture_letters();
        assert_eq!(letters, ['B', 'S', 'T', 'A', 'C']);
        let text = situation_text(&house, &house.start().unwrap(), false);
        let legend = text.lines().last().unwrap();
        for (piece, letter) in house.layout().furniture.iter().zip(&letters) {
            assert!(legend.contains(&format!("{letter} {}", piece.name)), "{legend}");
            assert!(!"ROHb".contains(*letter));
        }
        for (i, a) in letters.iter().enumerate() {
            assert!(!letters[..i].contains(a), "{letters:?}");
        }
    }

    #[test]
    fn letters_fall_back_to_the_name_then_the_alphabet() {
        let piece = |name: &str, x: u32| format!("[[furniture]]\nname = '{name}'\ncells = [[{x}, 0]]\n");
        let names = ["sink", "shelf", "hob", "sis", "oh", "42", "rack"];
        let pieces: String = names.iter().zip(0..).map(|(n, x)| piece(n, x)).collect();
        let house = House::from_toml(&format!("width = 9\nheight = 3\n{pieces}")).unwrap();
        // sink S; shelf: S taken, H is the human's, E; hob: H, O taken, B; sis: I; oh:
        // O, H taken, A (the first free letter); 42: C; rack: R taken, then A, C, K.
        assert_eq!(house.furniture_letters(), ['S', 'E', 'B', 'I', 'A', 'C', 'K']);
        let away = Situation {
            robot: Cell::new(0, 2),
            obstacles: househelper_core::Obstacles::one(Cell::new(1, 2)),
            human: Cell::new(2, 2),
            ball: Some(Cell::new(3, 2)),
        };
        let text = situation_text(&house, &away, false);
        assert!(text.lines().nth(1).unwrap().starts_with("0  S E B I A C K"), "{text}");
        // More pieces than letters: the last ones share `#`.
        let many: String =
            (0..60).map(|i| piece(&format!("p{i}"), i % 9).replace("0]]", &format!("{}]]", i / 9))).collect();
        let house = House::from_toml(&format!("width = 9\nheight = 9\n{many}")).unwrap();
        let letters = house.furniture_letters();
        assert_eq!(letters.iter().filter(|&&c| c == '#').count(), 60 - 23 - 25);
        assert_eq!(letters[0], 'P');
    }
}
