//! The house as a plan (the paper's Figure 1): the grid with its coordinates, each
//! furniture piece coloured and labelled, the human, the ball, the robot and the
//! obstacle, and optionally the paths the robot and the obstacle took.

use std::path::Path;

use househelper_core::{Cell, House, Situation};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use crate::canvas::{Drawn, Picture, picture_rgb, picture_svg};
use crate::colours::{BALL, FREE, GRID, HUMAN, INK, MUTED, OBSTACLE, ROBOT, furniture_colour};
use crate::encode::{Format, Image, write_file};
use crate::font::{Label, Pen, text_width};
use crate::geometry::PlanGeometry;
use crate::underlay::Underlay;
use crate::{Error, Result};

/// The smallest cell size drawn, in pixels.
pub(crate) const MIN_CELL_PX: u32 = 16;
/// The largest cell size drawn, in pixels.
pub(crate) const MAX_CELL_PX: u32 = 400;

/// Where the robot and the obstacle have been, one cell per step from the start.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Paths {
    /// The robot's cells, first the start.
    pub robot: Vec<Cell>,
    /// The obstacle's cells, first the start.
    pub obstacle: Vec<Cell>,
    /// Where the ball lay at the start: a ring marks it once the ball has left.
    pub ball_start: Option<Cell>,
}

/// What one plan shows: a situation, the paths so far and a caption line above.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scene {
    /// Where everything is.
    pub situation: Situation,
    /// The paths to draw (empty for none).
    pub paths: Paths,
    /// A line of text above the grid, if any.
    pub caption: Option<String>,
}

/// A plan's legend entries with paths, and a policy map's: the picture keeps the rows
/// the longer takes (a plan's destinations only on a house with the goal walk).
const PLAN_WORDS: [&str; 7] = ["robot", "obstacle", "human", "ball", "destination", "robot path", "obstacle path"];
const MAP_WORDS: [&str; 4] = ["obstacle", "human", "ball", "never visited"];

// A geometry's making and its size live here, beside the legend and the goal walk's
// destinations whose rows they hold; the struct and its cells are in `geometry`.
impl PlanGeometry {
    /// The geometry of a plan of `house` at `cell_px` pixels a cell, with or without a
    /// caption line. The margins hold the coordinates and the caption at the sizes they
    /// are drawn (text is never smaller than 6 px), and the legend's rows fit the width.
    pub fn new(house: &House, cell_px: u32, caption: bool) -> PlanGeometry {
        let c = cell_px;
        let label_px = (c / 5).max(MIN_LABEL_PX as u32);
        let pad = (c / 20).max(2);
        let widest =
            text_width(&house.grid().height().saturating_sub(1).to_string(), f64::from(label_px)).ceil() as u32;
        let left = (c * 2 / 5).max(widest + 2 * pad);
        let caption_px = if caption { (c * 3 / 5).max(caption_size(c) + 2 * pad) } else { 0 };
        let coordinates = (c * 2 / 5).max(label_px + 2 * pad);
        let mut g = PlanGeometry {
            cell_px,
            columns: house.grid().width(),
            rows: house.grid().height(),
            left,
            top: caption_px + coordinates,
            caption_px,
            body: house.body().size(),
            label_px,
            legend_rows: 1,
        };
        let goal = !destinations(house).is_empty();
        let plan: Vec<&str> = PLAN_WORDS.into_iter().filter(|w| goal || *w != "destination").collect();
        let rows = |words: &[&str]| legend_places(&g, words).last().map_or(1, |&(_, row)| row + 1);
        g.legend_rows = rows(&plan).max(rows(&MAP_WORDS));
        g
    }

    /// The picture's size: the grid, its coordinate margins and the legend below.
    pub fn size(&self) -> (u32, u32) {
        let c = self.cell_px;
        let legend = c * 3 / 5 + (self.legend_rows - 1) * legend_style(self).line as u32;
        (self.left + self.columns * c + c / 5, self.top + self.rows * c + legend)
    }
}

/// The largest side of a plan picture, in pixels (a 256x256 house at 80 px a cell
/// would need 1.2 GB).
const MAX_PLAN_PX: u32 = 16_384;

pub(crate) fn check_size(house: &House, cell_px: u32, caption: bool) -> Result<PlanGeometry> {
    if !(MIN_CELL_PX..=MAX_CELL_PX).contains(&cell_px) {
        return Err(Error::CellSize(cell_px));
    }
    let geometry = PlanGeometry::new(house, cell_px, caption);
    let (width, height) = geometry.size();
    if width > MAX_PLAN_PX || height > MAX_PLAN_PX {
        return Err(Error::Size { width, height, min: 1, max: MAX_PLAN_PX });
    }
    Ok(geometry)
}

/// The house with `situation` and `paths`, `cell_px` pixels a cell, as RGB: the
/// picture `HouseEnv.render()` returns. Its size is [`PlanGeometry::size`] (without a
/// caption), the same for every situation of a house. The situation is drawn as
/// given; overlapping objects share their cell.
pub fn render_rgb(house: &House, situation: &Situation, paths: &Paths, cell_px: u32) -> Result<Image> {
    let scene = Scene { situation: *situation, paths: paths.clone(), caption: None };
    scene_rgb(house, &scene, cell_px)
}

/// A scene as RGB, `cell_px` pixels a cell.
pub fn scene_rgb(house: &House, scene: &Scene, cell_px: u32) -> Result<Image> {
    scene_rgb_over(house, scene, cell_px, None)
}

/// A scene drawn at a checked geometry, over an occupancy map if given.
struct Plan<'a> {
    house: &'a House,
    scene: &'a Scene,
    geometry: PlanGeometry,
    underlay: Option<&'a Underlay>,
}

impl<'a> Plan<'a> {
    /// The plan of `scene`, refused (as [`check_size`] refuses it) at a size it cannot
    /// be drawn at.
    fn new(house: &'a House, scene: &'a Scene, cell_px: u32, underlay: Option<&'a Underlay>) -> Result<Plan<'a>> {
        let geometry = check_size(house, cell_px, scene.caption.is_some())?;
        Ok(Plan { house, scene, geometry, underlay })
    }
}

impl Picture for Plan<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, pen: Pen) -> Drawn<DB> {
        draw_scene(root, self.house, self.scene, &self.geometry, pen, self.underlay)
    }
}

/// A scene as RGB over an occupancy map (the one the house was imported from).
pub fn scene_rgb_over(house: &House, scene: &Scene, cell_px: u32, underlay: Option<&Underlay>) -> Result<Image> {
    let plan = Plan::new(house, scene, cell_px, underlay)?;
    picture_rgb(&plan, plan.geometry.size())
}

/// A scene as SVG text, `cell_px` pixels a cell.
pub fn scene_svg(house: &House, scene: &Scene, cell_px: u32) -> Result<String> {
    scene_svg_over(house, scene, cell_px, None)
}

/// A scene as SVG text over an occupancy map.
pub fn scene_svg_over(house: &House, scene: &Scene, cell_px: u32, underlay: Option<&Underlay>) -> Result<String> {
    let plan = Plan::new(house, scene, cell_px, underlay)?;
    picture_svg(&plan, plan.geometry.size())
}

/// Writes a scene to `path`, as PNG or SVG by its extension.
pub fn write_scene(path: &Path, house: &House, scene: &Scene, cell_px: u32) -> Result<()> {
    write_scene_over(path, house, scene, cell_px, None)
}

/// Writes a scene to `path` over an occupancy map, if given: its pixels under the
/// cells, the furniture tinted over them.
pub fn write_scene_over(
    path: &Path,
    house: &House,
    scene: &Scene,
    cell_px: u32,
    underlay: Option<&Underlay>,
) -> Result<()> {
    match Format::of_path(path, &[Format::Png, Format::Svg])? {
        Format::Svg => write_file(path, scene_svg_over(house, scene, cell_px, underlay)?.as_bytes()),
        _ => write_file(path, &scene_rgb_over(house, scene, cell_px, underlay)?.to_png()?),
    }
}

/// Centred text at `(x, y)`, `size` pixels an em.
pub(crate) fn label<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: Pen,
    text: &str,
    at: (i32, i32),
    size: i32,
    colour: RGBColor,
    h: HPos,
) -> Drawn<DB> {
    pen.write(root, text, at, Label::new(f64::from(size.max(MIN_LABEL_PX)), colour, h))
}

/// The smallest text [`label`] draws, in pixels: smaller cells keep it readable.
const MIN_LABEL_PX: i32 = 6;

/// Draws a whole plan on `root`, which has the size of `g`.
pub(crate) fn draw_scene<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    house: &House,
    scene: &Scene,
    g: &PlanGeometry,
    pen: Pen,
    underlay: Option<&Underlay>,
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    if let Some(caption) = &scene.caption {
        draw_caption(root, g, pen, caption)?;
    }
    if let Some(map) = underlay {
        map.draw(root, g)?;
    }
    draw_grid(root, house, g, pen, &|_| None, underlay.is_some())?;
    draw_paths(root, &scene.paths, g)?;
    if let Some(cell) = scene.paths.ball_start.filter(|&c| scene.situation.ball != Some(c)) {
        root.draw(&Circle::new(g.centre(cell), g.f(0.13), BALL.stroke_width((g.cell_px / 30).max(1))))?;
    }
    draw_objects(root, &scene.situation, g, pen, true)?;
    draw_legend(root, g, pen, !scene.paths.robot.is_empty(), false, !destinations(house).is_empty())
}

/// The grid: furniture, free cells (in `fill`'s colour where it gives one), the grid
/// lines, the coordinates and the furniture's names.
pub(crate) fn draw_grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    house: &House,
    g: &PlanGeometry,
    pen: Pen,
    fill: &dyn Fn(Cell) -> Option<RGBColor>,
    over_map: bool,
) -> Drawn<DB> {
    let c = g.cell_px as i32;
    let names: Vec<&str> = house.layout().furniture.iter().map(|p| p.name.as_str()).collect();
    for y in 0..g.rows {
        for x in 0..g.columns {
            let cell = Cell::new(x, y);
            let (x0, y0) = g.corner(cell);
            let square = [(x0, y0), (x0 + c, y0 + c)];
            match house.grid().furniture_at(cell) {
                Some(name) => {
                    let colour = furniture_colour(name, names.iter().position(|n| *n == name).unwrap_or(0));
                    // Over a map, tinted: the map's pixels show through.
                    let style = if over_map { colour.mix(0.55).filled() } else { colour.filled() };
                    root.draw(&Rectangle::new(square, style))?;
                }
                None if over_map => {}
                None => root.draw(&Rectangle::new(square, fill(cell).unwrap_or(FREE).filled()))?,
            }
        }
    }
    // Grid lines over the fills, then a frame around the whole house.
    let line = GRID.stroke_width(1);
    let (gx, gy) = (g.left as i32, g.top as i32);
    let (gw, gh) = (g.columns as i32 * c, g.rows as i32 * c);
    for x in 0..=g.columns as i32 {
        root.draw(&PathElement::new(vec![(gx + x * c, gy), (gx + x * c, gy + gh)], line))?;
    }
    for y in 0..=g.rows as i32 {
        root.draw(&PathElement::new(vec![(gx, gy + y * c), (gx + gw, gy + y * c)], line))?;
    }
    root.draw(&Rectangle::new([(gx, gy), (gx + gw, gy + gh)], INK.stroke_width(2)))?;
    // Coordinates: x along the top, y down the left (row 0 is the top row), each in
    // the middle of its margin.
    let small = g.label_px as i32;
    let along_top = gy - (g.top - g.caption_px) as i32 / 2;
    for x in 0..g.columns {
        let (cx, _) = g.centre(Cell::new(x, 0));
        label(root, pen, &x.to_string(), (cx, along_top), small, MUTED, HPos::Center)?;
    }
    let down_left = gx - g.left as i32 / 2;
    for y in 0..g.rows {
        let (_, cy) = g.centre(Cell::new(0, y));
        label(root, pen, &y.to_string(), (down_left, cy), small, MUTED, HPos::Center)?;
    }
    // Each piece's name once, inside the grid and clear of the names before it; a
    // piece whose name finds no room anywhere on it gets its letter.
    let letters = house.furniture_letters();
    let mut placed: Vec<[i32; 4]> = Vec::new();
    for (piece, letter) in house.layout().furniture.iter().zip(letters) {
        let cells: Vec<Cell> = piece.cells.iter().map(|xy| Cell::new(xy.0[0] as u32, xy.0[1] as u32)).collect();
        let size = label_size(&piece.name, cells.len(), g);
        let spot = [size, MIN_LABEL_PX]
            .into_iter()
            .find_map(|size| place_label(&piece.name, &cells, size, g, &placed).map(|(at, b)| (at, b, size)));
        if let Some((at, b, size)) = spot {
            label(root, pen, &piece.name, at, size, INK, HPos::Center)?;
            placed.push(b);
        } else {
            let at = label_point(&cells, g);
            label(root, pen, &letter.to_string(), at, size.max(MIN_LABEL_PX), INK, HPos::Center)?;
            placed.push(text_box(&letter.to_string(), at, size.max(MIN_LABEL_PX)));
        }
    }
    for (i, &free) in destinations(house).iter().enumerate() {
        let (x0, y0) = g.corner(house.grid().free_cells()[free as usize]);
        draw_destination(root, pen, (x0 + g.f(0.8), y0 + g.f(0.2)), g.f(0.15), Some(i))?;
    }
    Ok(())
}

/// The free cells of the goal walk's destinations (SPEC §10), in the layout's order;
/// none for the other walks.
fn destinations(house: &House) -> &[u32] {
    house.walk().destinations()
}

/// A destination's mark: a diamond of half-diagonal `r` at `(x, y)` in the obstacles'
/// colour, light, with the destination's index (its number in a layout's `[start]
/// destinations`) when given.
fn draw_destination<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: Pen,
    (x, y): (i32, i32),
    r: i32,
    index: Option<usize>,
) -> Drawn<DB> {
    let diamond = vec![(x, y - r), (x + r, y), (x, y + r), (x - r, y)];
    root.draw(&Polygon::new(diamond.clone(), light(OBSTACLE).filled()))?;
    root.draw(&PathElement::new([diamond.clone(), vec![diamond[0]]].concat(), OBSTACLE.stroke_width(1)))?;
    match index {
        Some(i) => label(root, pen, &i.to_string(), (x, y), r, INK, HPos::Center),
        None => Ok(()),
    }
}

/// Where a piece's name goes: the middle of its cells, or its cell nearest to that
/// middle when the middle is not on the piece (an L shape).
fn label_point(cells: &[Cell], g: &PlanGeometry) -> (i32, i32) {
    let n = cells.len() as f64;
    let mx = cells.iter().map(|c| f64::from(c.x)).sum::<f64>() / n;
    let my = cells.iter().map(|c| f64::from(c.y)).sum::<f64>() / n;
    let on_piece = cells.iter().any(|c| (f64::from(c.x) - mx).abs() <= 0.5 && (f64::from(c.y) - my).abs() <= 0.5);
    let (x, y) = if on_piece {
        (mx, my)
    } else {
        let d = |c: &Cell| (f64::from(c.x) - mx).powi(2) + (f64::from(c.y) - my).powi(2);
        let nearest = cells.iter().min_by(|a, b| d(a).total_cmp(&d(b))).expect("a piece has cells");
        (f64::from(nearest.x), f64::from(nearest.y))
    };
    let c = f64::from(g.cell_px);
    ((f64::from(g.left) + (x + 0.5) * c).round() as i32, (f64::from(g.top) + (y + 0.5) * c).round() as i32)
}

/// The box `[x0, y0, x1, y1]` a centred label of `size` pixels takes at `at`.
fn text_box(text: &str, (x, y): (i32, i32), size: i32) -> [i32; 4] {
    let half = (text_width(text, f64::from(size)) / 2.0).ceil() as i32;
    [x - half, y - size / 2 - 1, x + half, y + size / 2 + 1]
}

/// Where a piece's name of `size` pixels goes: the piece's middle
/// ([`label_point`]) or else the centre of its cell nearest to it, the first whose box
/// lies inside the grid and clear of the boxes `placed`.
fn place_label(
    name: &str,
    cells: &[Cell],
    size: i32,
    g: &PlanGeometry,
    placed: &[[i32; 4]],
) -> Option<((i32, i32), [i32; 4])> {
    let (gx, gy) = (g.left as i32, g.top as i32);
    let (gw, gh) = ((g.columns * g.cell_px) as i32, (g.rows * g.cell_px) as i32);
    let middle = label_point(cells, g);
    let d = |p: (i32, i32)| (i64::from(p.0 - middle.0)).pow(2) + (i64::from(p.1 - middle.1)).pow(2);
    let mut spots: Vec<(i32, i32)> = cells.iter().map(|&c| g.centre(c)).collect();
    spots.sort_by_key(|&p| d(p));
    std::iter::once(middle).chain(spots).find_map(|at| {
        let b = text_box(name, at, size);
        let inside = b[0] >= gx && b[1] >= gy && b[2] <= gx + gw && b[3] <= gy + gh;
        let clear = placed.iter().all(|p| p[2] <= b[0] || b[2] <= p[0] || p[3] <= b[1] || b[3] <= p[1]);
        (inside && clear).then_some((at, b))
    })
}

/// A label size that fits a one-cell piece's name in its cell.
fn label_size(name: &str, cells: usize, g: &PlanGeometry) -> i32 {
    let chars = name.chars().count().max(1) as f64;
    let width = if cells == 1 { 0.9 } else { 1.6 };
    // DejaVu Sans letters average about 0.6 em wide.
    let fit = f64::from(g.cell_px) * width / (chars * 0.6);
    (fit.min(f64::from(g.cell_px) * 0.22)).round() as i32
}

/// `colour` lightened towards white: paths are opaque so that a stretch walked twice
/// looks like one walked once.
fn light(colour: RGBColor) -> RGBColor {
    let mix = |c: u8| (f64::from(c) * 0.55 + 255.0 * 0.45).round() as u8;
    RGBColor(mix(colour.0), mix(colour.1), mix(colour.2))
}

fn draw_paths<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, paths: &Paths, g: &PlanGeometry) -> Drawn<DB> {
    // The two paths are offset a little so that a shared stretch shows both.
    let half = (g.cell_px as i32 / 32).max(1);
    for (cells, colour, shift) in [(&paths.obstacle, OBSTACLE, g.f(0.08)), (&paths.robot, ROBOT, -g.f(0.08))] {
        if cells.is_empty() {
            continue;
        }
        let points: Vec<(i32, i32)> = cells
            .iter()
            .map(|&c| {
                let (x, y) = g.centre(c);
                (x + shift, y + shift)
            })
            .collect();
        let fill = light(colour).filled();
        // Moves are between 4-neighbours, so each stretch is a horizontal or vertical
        // bar: drawn as a rectangle, its width is exact.
        for pair in points.windows(2) {
            let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
            let corner = (x0.min(x1) - half, y0.min(y1) - half);
            let far = (x0.max(x1) + half, y0.max(y1) + half);
            root.draw(&Rectangle::new([corner, far], fill))?;
        }
        for &p in &points {
            root.draw(&Circle::new(p, half * 2 + 1, fill))?;
        }
        // The start: a ring.
        root.draw(&Circle::new(points[0], g.f(0.09), colour.stroke_width((half * 2) as u32)))?;
    }
    Ok(())
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Object {
    Human,
    Obstacle,
    Robot,
}

/// The objects of `s`; without `robot`, all but the robot (a policy map's others),
/// and a held ball is not drawn.
pub(crate) fn draw_objects<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &Situation,
    g: &PlanGeometry,
    pen: Pen,
    robot: bool,
) -> Drawn<DB> {
    let mut placed = vec![(Object::Human, s.human)];
    placed.extend(s.obstacles.cells().iter().map(|&c| (Object::Obstacle, c)));
    if robot {
        placed.push((Object::Robot, s.robot));
    } else if s.ball.is_none() {
        return Ok(());
    }
    if g.body > 1 {
        // SPEC §11: each body as the square of cells it covers, tinted and outlined
        // under the objects.
        let reach = (g.body / 2) as i32;
        for &c in s.obstacles.cells() {
            let (x, y) = g.corner(c);
            let side = g.cell_px as i32;
            let corner = (x - reach * side, y - reach * side);
            let far = (x + (reach + 1) * side, y + (reach + 1) * side);
            root.draw(&Rectangle::new([corner, far], OBSTACLE.mix(0.22).filled()))?;
            root.draw(&Rectangle::new([corner, far], OBSTACLE.stroke_width(2)))?;
        }
    }
    let mut robot_at = g.centre(s.robot);
    let mut robot_r = g.f(0.3);
    for &(object, cell) in &placed {
        let sharing: Vec<Object> = placed.iter().filter(|(_, c)| *c == cell).map(|(o, _)| *o).collect();
        let k = sharing.len() as i32;
        let i = sharing.iter().position(|o| *o == object).unwrap_or(0) as i32;
        let (cx, cy) = g.centre(cell);
        // Objects sharing a cell stand side by side, smaller.
        let (r, x) = match k {
            1 => (g.f(0.3), cx),
            2 => (g.f(0.2), cx + (2 * i - 1) * g.f(0.22)),
            _ => (g.f(0.15), cx + (i - 1) * g.f(0.3)),
        };
        draw_object(root, pen, object, (x, cy), r)?;
        if object == Object::Obstacle {
            // SPEC §10: an obstacle's heading, the way it last moved, as an arrowhead
            // on its rim (none at a start, after a stay, and always with the random walk).
            let at = s.obstacles.cells().iter().position(|&c| c == cell);
            if let Some(a) = at.and_then(|i| s.obstacles.headings()[i]) {
                draw_heading(root, a, (x, cy), r)?;
            }
        }
        if object == Object::Robot {
            (robot_at, robot_r) = ((x, cy), r);
        }
    }
    let ball_r = g.f(0.13);
    let ball_at = match s.ball {
        // Held: at the robot's lower right.
        None => (robot_at.0 + robot_r * 3 / 4, robot_at.1 + robot_r * 3 / 4),
        Some(cell) if placed.iter().any(|(_, c)| *c == cell) => {
            let (cx, cy) = g.centre(cell);
            (cx + g.f(0.32), cy + g.f(0.32))
        }
        Some(cell) => g.centre(cell),
    };
    draw_ball(root, ball_at, ball_r)
}

fn draw_object<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: Pen,
    object: Object,
    (x, y): (i32, i32),
    r: i32,
) -> Drawn<DB> {
    let (colour, letter) = match object {
        Object::Human => (HUMAN, "H"),
        Object::Obstacle => (OBSTACLE, "O"),
        Object::Robot => (ROBOT, "R"),
    };
    let outline = INK.stroke_width(1);
    match object {
        // The robot is a square, the others are discs: distinct even without colour.
        Object::Robot => {
            let d = r * 17 / 20;
            root.draw(&Rectangle::new([(x - d, y - d), (x + d, y + d)], colour.filled()))?;
            root.draw(&Rectangle::new([(x - d, y - d), (x + d, y + d)], outline))?;
        }
        Object::Human | Object::Obstacle => {
            root.draw(&Circle::new((x, y), r, colour.filled()))?;
            root.draw(&Circle::new((x, y), r, outline))?;
        }
    }
    label(root, pen, letter, (x, y), r, WHITE, HPos::Center)
}

/// An arrowhead on the rim of the disc of radius `r` at `(x, y)`, pointing in
/// direction `a`.
fn draw_heading<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: househelper_core::Action,
    (x, y): (i32, i32),
    r: i32,
) -> Drawn<DB> {
    let (dx, dy) = a.delta();
    let (dx, dy) = (dx as i32, dy as i32);
    let at = |along: i32, across: i32| (x + dx * along - dy * across, y + dy * along + dx * across);
    let head = vec![at(r * 3 / 2, 0), at(r * 4 / 5, r / 2), at(r * 4 / 5, -r / 2)];
    root.draw(&Polygon::new(head.clone(), OBSTACLE.filled()))?;
    root.draw(&PathElement::new([head.clone(), vec![head[0]]].concat(), INK.stroke_width(1)))
}

fn draw_ball<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, at: (i32, i32), r: i32) -> Drawn<DB> {
    root.draw(&Circle::new(at, r, BALL.filled()))?;
    root.draw(&Circle::new(at, r, INK.stroke_width(1)))
}

/// The legend line under the grid: the objects, the goal walk's destinations with
/// `destinations`, the paths' colours with `paths`; a policy map's (`map`) has no robot
/// and names the cells never visited.
/// The legend's sizes: its text, its marks' radius, the gaps and a row's height.
pub(crate) struct LegendStyle {
    size: i32,
    r: i32,
    gap: i32,
    space: i32,
    line: i32,
}

pub(crate) fn legend_style(g: &PlanGeometry) -> LegendStyle {
    let size = g.f(0.21).max(MIN_LABEL_PX);
    let r = g.f(0.15).max(3);
    LegendStyle { size, r, gap: g.f(0.1).max(2), space: g.f(0.25).max(4), line: (size * 3 / 2).max(2 * r + 3) }
}

/// Where each of `words`' entries goes: its mark's centre `x` and its row, the entries
/// wrapping to a new row where the next would pass the picture's right edge.
fn legend_places(g: &PlanGeometry, words: &[&str]) -> Vec<(i32, u32)> {
    let st = legend_style(g);
    let right = (g.left + g.columns * g.cell_px + g.cell_px / 5) as i32 - 1;
    let start = g.left as i32 + st.r;
    let (mut x, mut row) = (start, 0);
    let mut out = Vec::with_capacity(words.len());
    for word in words {
        let text = text_width(word, f64::from(st.size)).ceil() as i32;
        if x + st.r + st.gap + text > right && x != start {
            (x, row) = (start, row + 1);
        }
        out.push((x, row));
        x += 2 * st.r + 2 * st.gap + text + st.space;
    }
    out
}

#[derive(Clone, Copy)]
enum Mark {
    Object(Object),
    Ball,
    Destination,
    Unvisited,
    Path(RGBColor),
}

pub(crate) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    g: &PlanGeometry,
    pen: Pen,
    paths: bool,
    map: bool,
    destinations: bool,
) -> Drawn<DB> {
    let mut entries = Vec::new();
    if !map {
        entries.push((Mark::Object(Object::Robot), "robot"));
    }
    entries.extend([
        (Mark::Object(Object::Obstacle), "obstacle"),
        (Mark::Object(Object::Human), "human"),
        (Mark::Ball, "ball"),
    ]);
    if destinations {
        entries.push((Mark::Destination, "destination"));
    }
    if map {
        entries.push((Mark::Unvisited, "never visited"));
    }
    if paths {
        entries.extend([(Mark::Path(ROBOT), "robot path"), (Mark::Path(OBSTACLE), "obstacle path")]);
    }
    let st = legend_style(g);
    let words: Vec<&str> = entries.iter().map(|e| e.1).collect();
    let first = (g.top + g.rows * g.cell_px) as i32 + g.f(0.3);
    for (&(mark, word), (x, row)) in entries.iter().zip(legend_places(g, &words)) {
        let y = first + row as i32 * st.line;
        match mark {
            Mark::Object(object) => draw_object(root, pen, object, (x, y), st.r)?,
            Mark::Ball => draw_ball(root, (x, y), g.f(0.11).max(2))?,
            Mark::Destination => draw_destination(root, pen, (x, y), st.r, None)?,
            Mark::Unvisited => label(root, pen, "?", (x, y), st.size, MUTED, HPos::Center)?,
            Mark::Path(colour) => {
                let half = (g.cell_px as i32 / 32).max(1);
                root.draw(&Rectangle::new([(x - st.r, y - half), (x + st.r, y + half)], light(colour).filled()))?;
            }
        }
        label(root, pen, word, (x + st.r + st.gap, y), st.size, INK, HPos::Left)?;
    }
    Ok(())
}

/// The caption's text size at `cell_px` pixels a cell.
pub(crate) fn caption_size(cell_px: u32) -> u32 {
    (cell_px / 4).max(MIN_LABEL_PX as u32)
}

/// Draws `caption` in the caption band, smaller (not below 6 px) when it would pass
/// the picture's width.
pub(crate) fn draw_caption<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    g: &PlanGeometry,
    pen: Pen,
    caption: &str,
) -> Drawn<DB> {
    let room = f64::from(g.size().0 - g.left - g.cell_px / 5);
    let size = f64::from(caption_size(g.cell_px));
    let fit = (size * room / text_width(caption, size).max(1.0)).floor().min(size);
    label(root, pen, caption, (g.left as i32, (g.caption_px / 2) as i32), fit as i32, INK, HPos::Left)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_places_cells_in_a_grid() {
        let house = House::default();
        let g = PlanGeometry::new(&house, 80, false);
        assert_eq!(g.size(), (32 + 9 * 80 + 16, 32 + 5 * 80 + 48));
        assert_eq!(g.centre(Cell::new(0, 0)), (72, 72));
        assert_eq!(g.centre(Cell::new(8, 4)), (72 + 8 * 80, 72 + 4 * 80));
        let with_caption = PlanGeometry::new(&house, 80, true);
        assert_eq!(with_caption.size().1, g.size().1 + 48);
    }

    #[test]
    fn a_huge_plan_is_refused() {
        // 210 cells in a row, the right 110 a wall: few enough states for the core.
        let wall: Vec<String> = (100..210).map(|x| format!("[{x}, 0]")).collect();
        let toml = format!("width = 210\nheight = 1\n[[furniture]]\nname = 'wall'\ncells = [{}]\n", wall.join(", "));
        let house = House::from_toml(&toml).unwrap();
        let cell = |x| Cell::new(x, 0);
        let s = Situation {
            robot: cell(0),
            obstacles: househelper_core::Obstacles::one(cell(1)),
            human: cell(2),
            ball: None,
        };
        // At 80 px a cell: 32 + 210 * 80 + 16 px wide, past the 16,384 px limit.
        let err = render_rgb(&house, &s, &Paths::default(), 80).unwrap_err();
        assert!(matches!(err, Error::Size { width: 16_848, height: 160, min: 1, max: 16_384 }), "{err}");
        assert_eq!(err.to_string(), "picture size `16848x160` px is out of range: each side must be 1 to 16384 px");
        // At 16 px a cell: 8 + 210 * 16 + 3 px wide (the margin holds a 6 px digit),
        // within it, drawn at that size.
        let image = render_rgb(&house, &s, &Paths::default(), 16).unwrap();
        assert_eq!((image.width, image.height), (3371, 35));
        assert_eq!(image.rgb.len(), 3371 * 35 * 3);
        // Drawn, not only sized: the wall's cells are painted unlike the free ones.
        let g = PlanGeometry::new(&house, 16, false);
        let at = |x| {
            let (px, py) = g.centre(cell(x));
            image.pixel(px as u32, py as u32)
        };
        assert_ne!(at(150), at(50), "the wall is drawn");
    }

    #[test]
    fn cell_sizes_are_checked() {
        let house = House::default();
        let s = house.start().unwrap();
        for bad in [0, 15, 401] {
            let err = render_rgb(&house, &s, &Paths::default(), bad).unwrap_err();
            assert!(matches!(err, Error::CellSize(_)), "{err}");
        }
    }
}
