//! A policy map: for one situation of the others (the obstacles, the human, the ball
//! or the robot holding it), the greedy action of a Q table in every cell the robot
//! can stand on, each cell coloured by that action's Q value; as a picture over the
//! house plan (`plan.rs` draws the house) or as text, one arrow a cell.

use std::fmt::Write as _;
use std::path::Path;

use househelper_core::{Action, Cell, Error as CoreError, House, Obstacles, QTable, Situation, max4};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use crate::canvas::{Drawn, Picture, picture_rgb, picture_svg};
use crate::colours::{GRID, INK, MUTED};
use crate::encode::{Format, Image, write_file};
use crate::font::Pen;
use crate::geometry::PlanGeometry;
use crate::plan::{check_size, draw_caption, draw_grid, draw_legend, draw_objects, label};
use crate::{Error, Result};

/// What one cell of a policy map holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MapCell {
    /// A furniture piece: the robot cannot stand there.
    Furniture,
    /// An obstacle's cell.
    Obstacle,
    /// The human's cell.
    Human,
    /// The ball's cell (perhaps on furniture): the robot stepping there picks the
    /// ball up, so no state has the robot on the ball.
    Ball,
    /// A state training never visited: its Q values are the table's initial ones,
    /// and its greedy action says nothing.
    Unvisited,
    /// A visited state: its greedy action (ties to the lowest id, as evaluation
    /// plays) and that action's Q value.
    Greedy {
        /// The greedy action.
        action: Action,
        /// Its Q value, the highest of the state's four.
        value: f32,
    },
}

impl MapCell {
    /// The cell's letter in the text form: an arrow (`^ v < >`) for a visited state,
    /// `?` for one never visited, `O`, `H`, `b` for the others and the furniture
    /// piece's letter.
    fn glyph(self, furniture: Option<char>) -> char {
        match self {
            MapCell::Furniture => furniture.unwrap_or('#'),
            MapCell::Obstacle => 'O',
            MapCell::Human => 'H',
            MapCell::Ball => 'b',
            MapCell::Unvisited => '?',
            MapCell::Greedy { action, .. } => ARROWS[action as usize],
        }
    }
}

/// The text arrows of the actions, by id (up, down, left, right).
pub const ARROWS: [char; 4] = ['^', 'v', '<', '>'];

/// The greedy policy of a Q table over the robot's cells, the others fixed.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyMap {
    /// Columns of the house.
    pub width: u32,
    /// Rows of the house.
    pub height: u32,
    /// Every cell, row by row from the top (`cells[y * width + x]`).
    pub cells: Vec<MapCell>,
    /// The obstacles' cells.
    pub obstacles: Obstacles,
    /// The human's cell.
    pub human: Cell,
    /// The ball's cell, `None` when the robot holds it.
    pub ball: Option<Cell>,
}

impl PolicyMap {
    /// The map of `q` (a Q table of `house`) with the obstacles, the human and the
    /// ball where given. The others must be a situation that can occur: on free
    /// cells (the ball on a ball cell), the obstacles and the ball apart from the
    /// human; the core's error names the object and its cell.
    pub fn new(house: &House, q: &QTable, obstacles: Obstacles, human: Cell, ball: Option<Cell>) -> Result<PolicyMap> {
        if q.len() != house.states().count() {
            return Err(Error::Empty(format!(
                "a Q table of {} states does not fit this house of {} states",
                q.len(),
                house.states().count()
            )));
        }
        // The others' cells checked by the core, the robot on any free cell (the
        // check allows overlaps, tested below).
        let others = Situation { robot: house.grid().free_cells()[0], obstacles, human, ball };
        house.situations().parts(&others)?;
        for &o in obstacles.cells() {
            if o == human {
                return Err(CoreError::Overlap { first: "obstacle", second: "human", cell: o }.into());
            }
        }
        if ball == Some(human) {
            return Err(CoreError::Overlap { first: "ball", second: "human", cell: human }.into());
        }
        let mut cells = Vec::with_capacity((house.grid().width() * house.grid().height()) as usize);
        for y in 0..house.grid().height() {
            for x in 0..house.grid().width() {
                let robot = Cell::new(x, y);
                let cell = if ball == Some(robot) {
                    MapCell::Ball
                } else if house.grid().furniture_at(robot).is_some() {
                    MapCell::Furniture
                } else if obstacles.contains(robot) {
                    MapCell::Obstacle
                } else if robot == human {
                    MapCell::Human
                } else {
                    let state = house.situations().encode(&Situation { robot, obstacles, human, ball })?;
                    if q.is_visited(state) {
                        MapCell::Greedy { action: q.best_action(state), value: max4(q.row(state)) }
                    } else {
                        MapCell::Unvisited
                    }
                };
                cells.push(cell);
            }
        }
        Ok(PolicyMap { width: house.grid().width(), height: house.grid().height(), cells, obstacles, human, ball })
    }

    /// The cell at `cell`.
    pub fn at(&self, cell: Cell) -> MapCell {
        self.cells[(cell.y * self.width + cell.x) as usize]
    }

    /// The lowest and the highest Q value of the visited cells, if any is visited.
    pub fn value_range(&self) -> Option<(f32, f32)> {
        self.cells.iter().fold(None, |range, c| match (*c, range) {
            (MapCell::Greedy { value, .. }, None) => Some((value, value)),
            (MapCell::Greedy { value, .. }, Some((lo, hi))) => Some((lo.min(value), hi.max(value))),
            _ => range,
        })
    }

    /// The map as text: column numbers on top, row numbers on the left, one letter a
    /// cell ([`ARROWS`] for the greedy action, `?` for a state never visited, `O`,
    /// `H`, `b` for the obstacles, the human and the ball, each furniture piece's
    /// letter), then a legend line; each line ends in `\n`.
    pub fn text(&self, house: &House) -> String {
        let letters = house.furniture_letters();
        let pieces = &house.layout().furniture;
        let letter_at = |cell: Cell| {
            pieces.iter().position(|p| p.cells.iter().any(|xy| xy.0 == [i64::from(cell.x), i64::from(cell.y)]))
        };
        let cw = digits(self.width - 1);
        let rw = digits(self.height - 1);
        let mut out = String::new();
        let _ = write!(out, "{:rw$} ", "");
        for x in 0..self.width {
            let _ = write!(out, " {x:>cw$}");
        }
        out.push('\n');
        for y in 0..self.height {
            let _ = write!(out, "{y:>rw$} ");
            for x in 0..self.width {
                let cell = Cell::new(x, y);
                let glyph = self.at(cell).glyph(letter_at(cell).map(|i| letters[i]));
                let _ = write!(out, " {glyph:>cw$}");
            }
            out.push('\n');
        }
        out.push_str("^ v < > greedy action  ? never visited  O obstacle  H human  b ball");
        for (piece, letter) in pieces.iter().zip(&letters) {
            let _ = write!(out, "  {letter} {}", piece.name);
        }
        out.push('\n');
        if self.ball.is_none() {
            out.push_str("the robot holds the ball\n");
        }
        out
    }

    /// The caption of the picture: what the colours say.
    fn caption(&self, name: &str) -> String {
        let held = if self.ball.is_none() { ", ball held" } else { "" };
        match self.value_range() {
            Some((lo, hi)) => format!("{name}: greedy action, coloured by its Q value ({lo:.3} to {hi:.3}){held}"),
            None => format!("{name}: no state of this situation was visited{held}"),
        }
    }
}

fn digits(n: u32) -> usize {
    n.max(1).ilog10() as usize + 1
}

/// The colour of a Q value between `lo` and `hi`: pale yellow for the lowest, deep
/// teal for the highest.
fn shade(value: f32, (lo, hi): (f32, f32)) -> RGBColor {
    let t = if hi > lo { f64::from((value - lo) / (hi - lo)) } else { 1.0 };
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
    let (low, high) = ((255u8, 244u8, 196u8), (38u8, 150u8, 140u8));
    RGBColor(mix(low.0, high.0), mix(low.1, high.1), mix(low.2, high.2))
}

/// A policy map as RGB, `cell_px` pixels a cell, with a caption naming `name` (the
/// run) and the value range.
pub fn policy_map_rgb(house: &House, map: &PolicyMap, name: &str, cell_px: u32) -> Result<Image> {
    let picture = MapPicture::new(house, map, name, cell_px)?;
    picture_rgb(&picture, picture.geometry.size())
}

/// A policy map as SVG text.
pub fn policy_map_svg(house: &House, map: &PolicyMap, name: &str, cell_px: u32) -> Result<String> {
    let picture = MapPicture::new(house, map, name, cell_px)?;
    picture_svg(&picture, picture.geometry.size())
}

/// A policy map drawn at a checked geometry, its caption naming the run.
struct MapPicture<'a> {
    house: &'a House,
    map: &'a PolicyMap,
    name: &'a str,
    geometry: PlanGeometry,
}

impl<'a> MapPicture<'a> {
    /// The picture of `map`, refused (as [`check_size`] refuses it) at a size it cannot
    /// be drawn at.
    fn new(house: &'a House, map: &'a PolicyMap, name: &'a str, cell_px: u32) -> Result<MapPicture<'a>> {
        let geometry = check_size(house, cell_px, true)?;
        Ok(MapPicture { house, map, name, geometry })
    }
}

impl Picture for MapPicture<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, pen: Pen) -> Drawn<DB> {
        draw_map(root, self.house, self.map, self.name, &self.geometry, pen)
    }
}

/// Writes a policy map to `path`: `.png`, `.svg` or `.txt` by its extension.
pub fn write_policy_map(path: &Path, house: &House, map: &PolicyMap, name: &str, cell_px: u32) -> Result<()> {
    match Format::of_path(path, &[Format::Png, Format::Svg, Format::Txt])? {
        Format::Svg => write_file(path, policy_map_svg(house, map, name, cell_px)?.as_bytes()),
        Format::Txt => write_file(path, map.text(house).as_bytes()),
        _ => write_file(path, &policy_map_rgb(house, map, name, cell_px)?.to_png()?),
    }
}

fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    house: &House,
    map: &PolicyMap,
    name: &str,
    g: &PlanGeometry,
    pen: Pen,
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    draw_caption(root, g, pen, &map.caption(name))?;
    let range = map.value_range().unwrap_or((0.0, 0.0));
    let fill = |cell: Cell| match map.at(cell) {
        MapCell::Greedy { value, .. } => Some(shade(value, range)),
        _ => None,
    };
    draw_grid(root, house, g, pen, &fill, false)?;
    let c = g.cell_px as i32;
    for y in 0..map.height {
        for x in 0..map.width {
            let cell = Cell::new(x, y);
            match map.at(cell) {
                MapCell::Greedy { action, .. } => draw_arrow(root, g, cell, action)?,
                MapCell::Unvisited => {
                    // Hatched, with a question mark: never visited, no action.
                    let (x0, y0) = g.corner(cell);
                    let step = (c / 6).max(3);
                    let mut k = step;
                    while k < 2 * c {
                        let (a, b) = ((x0 + (k - c).max(0), y0 + k.min(c)), (x0 + k.min(c), y0 + (k - c).max(0)));
                        root.draw(&PathElement::new(vec![a, b], GRID.stroke_width(1)))?;
                        k += step;
                    }
                    label(root, pen, "?", g.centre(cell), g.f(0.4), MUTED, HPos::Center)?;
                }
                _ => {}
            }
        }
    }
    let others = Situation { robot: map.human, obstacles: map.obstacles, human: map.human, ball: map.ball };
    draw_objects(root, &others, g, pen, false)?;
    draw_legend(root, g, pen, false, true, false)
}

/// An arrow from a cell's centre towards `action`'s neighbour.
fn draw_arrow<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    g: &PlanGeometry,
    cell: Cell,
    action: Action,
) -> Drawn<DB> {
    let (cx, cy) = g.centre(cell);
    let (dx, dy) = match action {
        Action::Up => (0, -1),
        Action::Down => (0, 1),
        Action::Left => (-1, 0),
        Action::Right => (1, 0),
    };
    let (tail, head, wing) = (g.f(0.28), g.f(0.32), g.f(0.14));
    let from = (cx - dx * tail, cy - dy * tail);
    let tip = (cx + dx * head, cy + dy * head);
    let base = (cx + dx * (head - wing * 3 / 2), cy + dy * (head - wing * 3 / 2));
    let width = (g.cell_px / 20).max(1);
    root.draw(&PathElement::new(vec![from, base], INK.stroke_width(width)))?;
    let wings = [(base.0 + dy * wing, base.1 + dx * wing), (base.0 - dy * wing, base.1 - dx * wing)];
    root.draw(&Polygon::new(vec![tip, wings[0], wings[1]], INK.filled()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trained_corner() -> (House, QTable) {
        let house = House::from_toml("width = 3\nheight = 2\n[[furniture]]\nname = 'bed'\ncells = [[2, 0]]\n").unwrap();
        let mut q = QTable::new(house.states().count());
        let obstacles = Obstacles::one(Cell::new(1, 1));
        let (human, ball) = (Cell::new(2, 1), Some(Cell::new(0, 1)));
        // (0,0) visited with the best action down, (1,0) never visited.
        let s = house.situations().encode(&Situation { robot: Cell::new(0, 0), obstacles, human, ball }).unwrap();
        *q.row_mut(s) = [0.0, 0.5, -0.1, 0.2];
        q.visit(s);
        (house, q)
    }

    #[test]
    fn a_small_map_as_text() {
        let (house, q) = trained_corner();
        let map = PolicyMap::new(&house, &q, Obstacles::one(Cell::new(1, 1)), Cell::new(2, 1), Some(Cell::new(0, 1)))
            .unwrap();
        let expect = "   0 1 2\n0  v ? B\n1  b O H\n^ v < > greedy action  ? never visited  O obstacle  H human  b ball  B bed\n";
        assert_eq!(map.text(&house), expect);
        assert_eq!(map.value_range(), Some((0.5, 0.5)));
        assert_eq!(map.at(Cell::new(0, 0)), MapCell::Greedy { action: Action::Down, value: 0.5 });
    }

    #[test]
    fn the_others_must_be_a_situation_that_can_occur() {
        let (house, q) = trained_corner();
        let on_bed = PolicyMap::new(&house, &q, Obstacles::one(Cell::new(1, 1)), Cell::new(2, 0), None).unwrap_err();
        assert!(on_bed.to_string().contains("human") && on_bed.to_string().contains("bed"), "{on_bed}");
        let apart = PolicyMap::new(&house, &q, Obstacles::one(Cell::new(1, 1)), Cell::new(1, 1), None).unwrap_err();
        assert!(apart.to_string().contains("obstacle") && apart.to_string().contains("human"), "{apart}");
        let ball = PolicyMap::new(&house, &q, Obstacles::one(Cell::new(1, 1)), Cell::new(0, 0), Some(Cell::new(0, 0)))
            .unwrap_err();
        assert!(ball.to_string().contains("ball"), "{ball}");
    }

    #[test]
    fn the_picture_has_the_plan_size_with_a_caption() {
        let (house, q) = trained_corner();
        let map = PolicyMap::new(&house, &q, Obstacles::one(Cell::new(1, 1)), Cell::new(2, 1), None).unwrap();
        let image = policy_map_rgb(&house, &map, "run 1", 40).unwrap();
        assert_eq!((image.width, image.height), PlanGeometry::new(&house, 40, true).size());
        assert!(policy_map_svg(&house, &map, "run 1", 40).unwrap().contains("never visited"));
    }
}
