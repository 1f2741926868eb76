//! Pixels to cells: occupied space inflated by the robot's radius, the cell rule, the
//! house's rectangle, its one free piece, its walls and its furniture pieces.

use std::collections::VecDeque;

use househelper_core::{FurnitureSpec, Layout, MAX_FREE_CELLS, MAX_SIDE, MapSpec};

use crate::{MapError, Occupancy, Pixel};

/// The name of the blocked pieces that touch the house's edge.
pub const WALLS: &str = "walls";

/// A free-standing blocked piece at least this long (metres) ...
pub const WALL_LENGTH: f64 = 1.0;
/// ... and on average at most this thick (metres) is a wall.
pub const WALL_THICKNESS: f64 = 0.3;

/// Slack for sums of metres that should land on a pixel's edge (`0.3 / 0.1`).
const EDGE: f64 = 1e-9;

/// The cell side `layout --from-map` and `House.from_map` take unless told: 10 cm.
pub const DEFAULT_CELL: f64 = 0.1;

/// How a map becomes cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resample {
    /// A cell's side, metres.
    pub cell: f64,
    /// The robot's radius, metres: occupied space grows by it (0 for none).
    pub inflate: f64,
    /// Block every free piece but the largest instead of refusing a map whose free
    /// space falls apart.
    pub keep_largest: bool,
}

impl Resample {
    /// Cells of `cell` metres, no inflation, a map in pieces refused.
    pub fn new(cell: f64) -> Resample {
        Resample { cell, inflate: 0.0, keep_largest: false }
    }

    pub(crate) fn check(&self) -> Result<(), MapError> {
        if !(self.cell.is_finite() && self.cell > 0.0) {
            return Err(MapError::Cell(self.cell));
        }
        if !(self.inflate.is_finite() && self.inflate >= 0.0) {
            return Err(MapError::Inflate(self.inflate));
        }
        Ok(())
    }
}

/// A piece of free space the others cannot be reached from.
#[derive(Debug, Clone, PartialEq)]
pub struct FreePiece {
    /// Its cells.
    pub cells: usize,
    /// The centre of one of its cells, in the map frame (metres).
    pub at: [f64; 2],
}

/// The house's cells, cropped to the rectangle of its free cells.
#[derive(Debug, Clone, PartialEq)]
pub struct CellGrid {
    /// Columns.
    pub columns: u32,
    /// Rows.
    pub rows: u32,
    /// Whether each cell is free, row by row from the top row.
    pub free: Vec<bool>,
    /// The first column, counted in cells from the map's origin.
    pub left: u32,
    /// The bottom row, counted in cells up from the map's origin.
    pub bottom: u32,
    /// A cell's side, metres.
    pub cell: f64,
}

impl CellGrid {
    /// The cells of `map` as `how` says, cropped to the free ones; refused when the
    /// cell is finer than a pixel or no cell is free.
    pub fn new(map: &Occupancy, how: &Resample) -> Result<CellGrid, MapError> {
        how.check()?;
        let res = map.resolution;
        if how.cell < res * (1.0 - EDGE) {
            return Err(MapError::CellTooSmall { cell: how.cell, resolution: res });
        }
        let blocked = inflated(map, how.inflate / res);
        let ratio = how.cell / res;
        let columns = cells_over(map.width, ratio);
        let rows = cells_over(map.height, ratio);
        let mut free = vec![false; (columns * rows) as usize];
        let spans_x: Vec<Option<(u32, u32)>> = (0..columns).map(|k| span(k, ratio, map.width)).collect();
        let spans_y: Vec<Option<(u32, u32)>> = (0..rows).map(|m| span(m, ratio, map.height)).collect();
        for (m, sy) in spans_y.iter().enumerate() {
            let Some((j0, j1)) = *sy else { continue };
            for (k, sx) in spans_x.iter().enumerate() {
                let Some((i0, i1)) = *sx else { continue };
                let open = (j0..=j1).all(|j| {
                    let row = ((map.height - 1 - j) * map.width) as usize;
                    blocked[row + i0 as usize..=row + i1 as usize].iter().all(|b| !b)
                });
                // Row `m` counts up from the origin; the grid's rows run down.
                free[(rows as usize - 1 - m) * columns as usize + k] = open;
            }
        }
        let full = CellGrid { columns, rows, free, left: 0, bottom: 0, cell: how.cell };
        full.cropped().ok_or_else(|| {
            let count = |p: Pixel| map.pixels.iter().filter(|&&q| q == p).count();
            MapError::NoFree {
                cell: how.cell,
                free: count(Pixel::Free),
                occupied: count(Pixel::Occupied),
                unknown: count(Pixel::Unknown),
            }
        })
    }

    /// The grid cut to the smallest rectangle holding its free cells; `None` without
    /// any.
    fn cropped(&self) -> Option<CellGrid> {
        let (w, h) = (self.columns as usize, self.rows as usize);
        let at = |x: usize, y: usize| self.free[y * w + x];
        let ys: Vec<usize> = (0..h).filter(|&y| (0..w).any(|x| at(x, y))).collect();
        let xs: Vec<usize> = (0..w).filter(|&x| (0..h).any(|y| at(x, y))).collect();
        let (&y0, &y1, &x0, &x1) = (ys.first()?, ys.last()?, xs.first()?, xs.last()?);
        let free = (y0..=y1).flat_map(|y| (x0..=x1).map(move |x| at(x, y))).collect();
        Some(CellGrid {
            columns: (x1 - x0 + 1) as u32,
            rows: (y1 - y0 + 1) as u32,
            free,
            left: self.left + x0 as u32,
            bottom: self.bottom + (h - 1 - y1) as u32,
            cell: self.cell,
        })
    }

    /// Free cells.
    pub fn free_count(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }

    /// The free cells' pieces (4-neighbours: the robot's moves), largest first: each
    /// piece's cells, by index.
    fn free_pieces(&self) -> Vec<Vec<usize>> {
        let mut pieces = components(self.columns, self.rows, &self.free, false);
        pieces.sort_by_key(|p| std::cmp::Reverse(p.len()));
        pieces
    }

    /// The grid when its free space is one piece; otherwise, with `keep_largest`, the
    /// grid with every other piece blocked (and the count of cells blocked), or the
    /// pieces named.
    pub fn one_piece(self, map: &Occupancy, keep_largest: bool) -> Result<(CellGrid, usize), MapError> {
        let pieces = self.free_pieces();
        if pieces.len() <= 1 {
            return Ok((self, 0));
        }
        if !keep_largest {
            let named = pieces.iter().map(|p| FreePiece { cells: p.len(), at: self.centre(map, p[0]) }).collect();
            return Err(MapError::Pieces { pieces: named, cell: self.cell });
        }
        let mut grid = self;
        let mut dropped = 0;
        for piece in &pieces[1..] {
            for &i in piece {
                grid.free[i] = false;
            }
            dropped += piece.len();
        }
        let grid = grid.cropped().expect("the largest piece is kept");
        Ok((grid, dropped))
    }

    /// Refuses a grid larger than a house may be, with a cell size that would fit.
    pub fn check_size(&self, map: &Occupancy) -> Result<(), MapError> {
        let free = self.free_count();
        let side = f64::from(self.columns.max(self.rows)) / f64::from(MAX_SIDE);
        let cells = (free as f64 / MAX_FREE_CELLS as f64).sqrt();
        let scale = side.max(cells);
        if scale <= 1.0 {
            return Ok(());
        }
        // Free cells shrink with the square of the side, the sides with it: a side
        // `scale` times larger (rounded up to a centimetre, never finer than a pixel).
        let suggest = ((self.cell * scale * 1.02 * 100.0).ceil() / 100.0).max(map.resolution);
        Err(MapError::TooLarge {
            columns: self.columns,
            rows: self.rows,
            free,
            cell: self.cell,
            max_side: MAX_SIDE,
            max_free: MAX_FREE_CELLS,
            suggest,
        })
    }

    /// The centre of cell `index` in the map frame, metres.
    pub fn centre(&self, map: &Occupancy, index: usize) -> [f64; 2] {
        let (x, y) = (index as u32 % self.columns, index as u32 / self.columns);
        let up = self.bottom + (self.rows - 1 - y);
        map.to_map([(f64::from(self.left + x) + 0.5) * self.cell, (f64::from(up) + 0.5) * self.cell])
    }

    /// Whether a blocked piece is a wall standing free (between doorways): at least
    /// [`WALL_LENGTH`] long and on average at most [`WALL_THICKNESS`] thick.
    fn thin(&self, piece: &[usize]) -> bool {
        let w = self.columns as usize;
        let (xs, ys) = (piece.iter().map(|i| i % w), piece.iter().map(|i| i / w));
        let extent = |v: Vec<usize>| v.iter().max().unwrap_or(&0) - v.iter().min().unwrap_or(&0) + 1;
        let long = extent(xs.collect()).max(extent(ys.collect())) as f64;
        long * self.cell >= WALL_LENGTH - EDGE && piece.len() as f64 / long * self.cell <= WALL_THICKNESS + EDGE
    }

    /// The house as a layout: its size, its blocked pieces written as rectangles, and a
    /// `[map]` table placing its bottom-left corner in the map frame.
    pub fn layout(&self, map: &Occupancy, source: Option<String>) -> Layout {
        let blocked: Vec<bool> = self.free.iter().map(|f| !f).collect();
        let (w, h) = (self.columns as usize, self.rows as usize);
        let touches_edge = |&i: &usize| {
            let (x, y) = (i % w, i / w);
            x == 0 || y == 0 || x == w - 1 || y == h - 1
        };
        let mut walls = Vec::new();
        let mut furniture = Vec::new();
        // Components come in reading order of their first cell.
        for piece in components(self.columns, self.rows, &blocked, true) {
            if piece.iter().any(touches_edge) || self.thin(&piece) {
                walls.extend(piece);
            } else {
                furniture.push(piece);
            }
        }
        let mut pieces = Vec::new();
        if !walls.is_empty() {
            pieces.push(FurnitureSpec { name: WALLS.to_owned(), cells: Vec::new(), rects: rects(w, h, &walls) });
        }
        for (n, piece) in furniture.iter().enumerate() {
            let name = format!("furniture {}", n + 1);
            pieces.push(FurnitureSpec { name, cells: Vec::new(), rects: rects(w, h, piece) });
        }
        let corner = [f64::from(self.left) * self.cell, f64::from(self.bottom) * self.cell];
        Layout {
            width: i64::from(self.columns),
            height: i64::from(self.rows),
            furniture: pieces,
            obstacles: None,
            start: None,
            map: Some(MapSpec { origin: map.to_map(corner).map(tidy), cell: self.cell, yaw: map.yaw, source }),
        }
    }
}

/// A coordinate rounded to a nanometre: `0.1 * 3` written as `0.3`.
fn tidy(v: f64) -> f64 {
    let r = (v * 1e9).round() / 1e9;
    if r == 0.0 { 0.0 } else { r }
}

/// Cells of side `ratio` pixels that cover `pixels` pixels.
fn cells_over(pixels: u32, ratio: f64) -> u32 {
    (f64::from(pixels) / ratio - EDGE).ceil().max(1.0) as u32
}

/// The pixels cell `k` overlaps (first, last), or `None` when it reaches past the
/// image's `pixels`.
fn span(k: u32, ratio: f64, pixels: u32) -> Option<(u32, u32)> {
    let lo = (f64::from(k) * ratio + EDGE).floor() as u32;
    let hi = (f64::from(k + 1) * ratio - EDGE).ceil() as u32 - 1;
    (hi < pixels).then_some((lo, hi))
}

/// Whether each pixel (row by row from the top) is not free once occupied space is
/// inflated by `radius` pixels: a pixel is then blocked when a disk of that radius
/// around a point of an occupied pixel overlaps it, i.e. when the gap between the two
/// squares is below the radius.
fn inflated(map: &Occupancy, radius: f64) -> Vec<bool> {
    let mut blocked: Vec<bool> = map.pixels.iter().map(|&p| p != Pixel::Free).collect();
    if radius <= 0.0 {
        return blocked;
    }
    let reach = (radius + 1.0).floor() as i64;
    let gap = |d: i64| (d.abs() - 1).max(0) as f64;
    let kernel: Vec<(i64, i64)> = (-reach..=reach)
        .flat_map(|dy| (-reach..=reach).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| gap(dx).hypot(gap(dy)) < radius - EDGE)
        .collect();
    let (w, h) = (i64::from(map.width), i64::from(map.height));
    let occupied = |x: i64, y: i64| map.pixels[(y * w + x) as usize] == Pixel::Occupied;
    for y in 0..h {
        for x in 0..w {
            if !occupied(x, y) {
                continue;
            }
            // Only a pixel beside space that is not occupied can reach past its
            // neighbours' own disks.
            let edge = (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    (0..w).contains(&nx) && (0..h).contains(&ny) && !occupied(nx, ny)
                })
            });
            if !edge {
                continue;
            }
            for &(dx, dy) in &kernel {
                let (nx, ny) = (x + dx, y + dy);
                if (0..w).contains(&nx) && (0..h).contains(&ny) {
                    blocked[(ny * w + nx) as usize] = true;
                }
            }
        }
    }
    blocked
}

/// The connected pieces of the marked cells of a `columns x rows` grid (4-neighbours,
/// or 8 with `diagonal`), each in breadth-first order, the pieces in reading order of
/// their first cell.
fn components(columns: u32, rows: u32, marked: &[bool], diagonal: bool) -> Vec<Vec<usize>> {
    let (w, h) = (i64::from(columns), i64::from(rows));
    let mut seen = vec![false; marked.len()];
    let mut pieces = Vec::new();
    let steps: &[(i64, i64)] = if diagonal {
        &[(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
    } else {
        &[(1, 0), (-1, 0), (0, 1), (0, -1)]
    };
    for start in 0..marked.len() {
        if !marked[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        let mut piece = vec![start];
        let mut queue = VecDeque::from([start]);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i as i64 % w, i as i64 / w);
            for &(dx, dy) in steps {
                let (nx, ny) = (x + dx, y + dy);
                if !((0..w).contains(&nx) && (0..h).contains(&ny)) {
                    continue;
                }
                let n = (ny * w + nx) as usize;
                if marked[n] && !seen[n] {
                    seen[n] = true;
                    piece.push(n);
                    queue.push_back(n);
                }
            }
        }
        pieces.push(piece);
    }
    pieces
}

/// `cells` of a `w x h` grid as rectangles `[x0, y0, x1, y1]` (corners inclusive):
/// from each cell not yet covered, in reading order, as far right as the piece goes,
/// then as far down as the whole row does.
fn rects(w: usize, h: usize, cells: &[usize]) -> Vec<[i64; 4]> {
    let mut left = vec![false; w * h];
    for &i in cells {
        left[i] = true;
    }
    let mut out = Vec::new();
    for start in 0..w * h {
        if !left[start] {
            continue;
        }
        let (x0, y0) = (start % w, start / w);
        let mut x1 = x0;
        while x1 + 1 < w && left[y0 * w + x1 + 1] {
            x1 += 1;
        }
        let mut y1 = y0;
        while y1 + 1 < h && (x0..=x1).all(|x| left[(y1 + 1) * w + x]) {
            y1 += 1;
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                left[y * w + x] = false;
            }
        }
        out.push([x0 as i64, y0 as i64, x1 as i64, y1 as i64]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn map(width: u32, height: u32, text: &str, resolution: f64) -> Occupancy {
        let pixels = text
            .lines()
            .flat_map(|l| {
                l.trim().chars().map(|c| match c {
                    '.' => Pixel::Free,
                    '#' => Pixel::Occupied,
                    _ => Pixel::Unknown,
                })
            })
            .collect::<Vec<_>>();
        assert_eq!(pixels.len(), (width * height) as usize);
        Occupancy { width, height, pixels, resolution, origin: [1.0, -2.0], yaw: 0.0 }
    }

    #[test]
    fn a_cell_is_free_when_every_pixel_it_overlaps_is() {
        // 6 x 4 pixels of 0.05 m; cells of 0.1 m hold 2 x 2 pixels, laid from the
        // bottom-left corner.
        let m = map(6, 4, "......\n.#....\n......\n....?.", 0.05);
        let grid = CellGrid::new(&m, &Resample::new(0.1)).unwrap();
        assert_eq!((grid.columns, grid.rows), (3, 2));
        assert_eq!(grid.free, [false, true, true, true, true, false]);
        // Cells of 0.15 m (3 pixels) cover 6 x 4 pixels with 2 x 2 cells; the top row
        // reaches past the image (pixels 3..6 from the bottom) and is blocked, and so is
        // the cell over the unknown pixel.
        let m3 = map(6, 4, "......\n......\n......\n....?.", 0.05);
        let grid = CellGrid::new(&m3, &Resample::new(0.15)).unwrap();
        assert_eq!((grid.columns, grid.rows, grid.bottom), (1, 1, 0));
        assert_eq!(grid.free, [true]);
        assert_eq!(grid.left, 0);
        // Cells of the pixel's own size are the pixels.
        let grid = CellGrid::new(&m, &Resample::new(0.05)).unwrap();
        assert_eq!(grid.free_count(), 22);
        let err = CellGrid::new(&m, &Resample::new(0.04)).unwrap_err().to_string();
        assert!(err.contains("--cell 0.04") && err.contains("--cell 0.05"), "{err}");
    }

    #[test]
    fn the_house_is_cropped_to_its_free_cells_and_keeps_its_metres() {
        let m = map(6, 4, "??????\n??..??\n??..??\n??????", 0.5);
        let grid = CellGrid::new(&m, &Resample::new(0.5)).unwrap();
        assert_eq!((grid.columns, grid.rows, grid.left, grid.bottom), (2, 2, 2, 1));
        let layout = grid.layout(&m, None);
        let spec = layout.map.unwrap();
        // The origin (1, -2) plus two pixels right and one up.
        assert_eq!(spec.origin, [2.0, -1.5]);
        // Cell (0, 0) is the top-left: its centre 0.25 m right and 0.75 m up.
        assert_eq!(grid.centre(&m, 0), [2.25, -0.75]);
        assert!(layout.furniture.is_empty());
    }

    #[test]
    fn inflation_blocks_what_a_disk_around_occupied_space_overlaps() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for _ in 0..20 {
            let (w, h) = (9u32, 7u32);
            let pixels: Vec<Pixel> =
                (0..w * h).map(|_| if rng.random_range(0..10) == 0 { Pixel::Occupied } else { Pixel::Free }).collect();
            let m = Occupancy { width: w, height: h, pixels, resolution: 0.05, origin: [0.0, 0.0], yaw: 0.0 };
            for radius in [0.0, 0.5, 1.0, 1.5, 2.3] {
                let got = inflated(&m, radius);
                // By brute force: the gap between two squares against the radius.
                let (wi, hi) = (i64::from(w), i64::from(h));
                for y in 0..hi {
                    for x in 0..wi {
                        let near = (0..hi).any(|oy| {
                            (0..wi).any(|ox| {
                                let occupied = m.pixels[(oy * i64::from(w) + ox) as usize] == Pixel::Occupied;
                                let g = |d: i64| (d.abs() - 1).max(0) as f64;
                                occupied && (ox == x && oy == y || g(ox - x).hypot(g(oy - y)) < radius - EDGE)
                            })
                        });
                        assert_eq!(got[(y * i64::from(w) + x) as usize], near, "({x}, {y}) at radius {radius}");
                    }
                }
            }
        }
    }

    #[test]
    fn free_space_in_pieces_is_named_or_cut_to_the_largest() {
        let m = map(7, 3, ".....#.\n.....#.\n.....#?", 0.1);
        let grid = CellGrid::new(&m, &Resample::new(0.1)).unwrap();
        let err = grid.clone().one_piece(&m, false).unwrap_err();
        let MapError::Pieces { pieces, .. } = &err else { panic!("{err}") };
        assert_eq!(pieces.iter().map(|p| p.cells).collect::<Vec<_>>(), [15, 2]);
        // The small piece's first cell: column 6, top row; 0.65 m right, 0.25 m up.
        assert!((pieces[1].at[0] - 1.65).abs() < 1e-9 && (pieces[1].at[1] + 1.75).abs() < 1e-9, "{pieces:?}");
        let text = err.to_string();
        assert!(text.contains("2 pieces") && text.contains("--keep-largest"), "{text}");
        let (kept, dropped) = grid.one_piece(&m, true).unwrap();
        assert_eq!((kept.columns, kept.rows, dropped), (5, 3, 2));
    }

    #[test]
    fn blocked_cells_become_walls_and_furniture_in_rectangles() {
        let m = map(6, 5, "######\n#....#\n#.##.#\n#....#\n######", 0.1);
        let grid = CellGrid::new(&m, &Resample::new(0.1)).unwrap();
        let layout = grid.layout(&m, Some("m.yaml".to_owned()));
        // Cropped to the free cells: the frame is gone, one table in the middle.
        assert_eq!((layout.width, layout.height), (4, 3));
        let names: Vec<&str> = layout.furniture.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["furniture 1"]);
        assert_eq!(layout.furniture[0].rects, [[1, 1, 2, 1]]);
        // Pieces that touch the edge, also diagonally joined, are the walls.
        let m = map(7, 7, "#######\n#.....#\n#.#...#\n##....#\n#...#.#\n#.....#\n#######", 0.1);
        let grid = CellGrid::new(&m, &Resample::new(0.1)).unwrap();
        let layout = grid.layout(&m, None);
        let names: Vec<&str> = layout.furniture.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, [WALLS, "furniture 1"]);
        assert_eq!(layout.furniture[0].rects, [[1, 1, 1, 1], [0, 2, 0, 2]]);
        assert_eq!(layout.furniture[1].rects, [[3, 3, 3, 3]]);
        // A wall between two doorways, 1 m long and 10 cm thick, stands free of the
        // others: a wall still; a block of 1 x 0.4 m is furniture.
        let m = map(14, 5, "..............\n..##########..\n..............\n..##########..\n..##########..", 0.1);
        let layout = CellGrid::new(&m, &Resample::new(0.1)).unwrap().layout(&m, None);
        let names: Vec<&str> = layout.furniture.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, [WALLS]);
        let m = map(
            14,
            6,
            "..............\n..##########..\n..##########..\n..##########..\n..##########..\n..............",
            0.1,
        );
        let layout = CellGrid::new(&m, &Resample::new(0.1)).unwrap().layout(&m, None);
        assert_eq!(layout.furniture[0].name, "furniture 1");
        househelper_core::House::from_layout(layout).unwrap();
    }

    #[test]
    fn rectangles_cover_exactly_their_cells() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for _ in 0..50 {
            let (w, h) = (rng.random_range(1..9usize), rng.random_range(1..9usize));
            let cells: Vec<usize> = (0..w * h).filter(|_| rng.random_range(0..3) > 0).collect();
            let mut covered = vec![0u8; w * h];
            for [x0, y0, x1, y1] in rects(w, h, &cells) {
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        covered[y as usize * w + x as usize] += 1;
                    }
                }
            }
            for (i, &times) in covered.iter().enumerate() {
                assert_eq!(times, u8::from(cells.contains(&i)), "cell {i} of {w} x {h}");
            }
        }
    }
}
