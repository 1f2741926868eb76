//! The TOML layout file: width, height, named furniture and an optional start.
//!
//! ```toml
//! width = 9
//! height = 5
//! [[furniture]]
//! name = "sofa"
//! cells = [[2, 2], [2, 3], [2, 4]]
//! [obstacles]       # optional (SPEC §9, §10): their number, stay probability and walk
//! count = 1
//! stay = 0.25
//! walk = "heading"  # "random" (default), "heading" (with `keep`), "goal" (with
//! keep = 0.6        # `destinations` and `rationality`)
//! [start]           # optional
//! robot = [0, 0]
//! obstacle = [5, 1] # or obstacles = [[5, 1], ...], one cell per obstacle
//! human = [4, 4]
//! ball = [8, 4]
//! destinations = [0] # goal walk only: each start obstacle's destination, an index
//! [map]             # optional: where the house lies in an occupancy map's frame
//! origin = [-1.2, 0.5] # the house's bottom-left corner, metres (x, y)
//! cell = 0.1        # a cell's side, metres
//! yaw = 0.0         # the map frame's rotation, radians (default 0)
//! source = "maps/flat.yaml" # the map it was imported from, if any
//! ```
//!
//! Parsing keeps numbers as written (`i64`) so that a cell like `[-1, 3]` or a size of
//! `10^9` gets an error naming it; [`crate::House::from_layout`] does the checking.

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

use crate::Error;

type Result<T, E = Error> = std::result::Result<T, E>;

/// The default house of SPEC §1 (the paper's Table 1), as shipped in
/// `crates/core/layouts/default.toml`.
pub const DEFAULT_LAYOUT_TOML: &str = include_str!("../../layouts/default.toml");

/// A house as written in a layout file, before it is checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Columns of the grid.
    pub width: i64,
    /// Rows of the grid.
    pub height: i64,
    /// The furniture, each piece named with its blocked cells.
    #[serde(default)]
    pub furniture: Vec<FurnitureSpec>,
    /// The obstacles' number and stay probability, if given (SPEC §9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<ObstaclesSpec>,
    /// The layout's own start situation, if it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartSpec>,
    /// Where the house lies in an occupancy map's frame, if it is tied to one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<MapSpec>,
}

/// The `[map]` table: the house's place in a map's frame (ROS `map_server`'s: `x`
/// right, `y` up, metres). The frame's `y` runs up while the house's rows run down, so
/// the origin is the house's bottom-left corner: the outer corner of cell
/// `(0, height - 1)`. A point `p` of the frame is at `R(-yaw) (p - origin)` in the
/// house's own metres, `x` along its columns and `y` up its rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// The house's bottom-left corner in the map frame, `[x, y]` metres.
    pub origin: [f64; 2],
    /// A cell's side, metres.
    pub cell: f64,
    /// The angle from the map frame's `x` axis to the house's columns, radians
    /// counter-clockwise (a `map_server` origin's yaw); default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub yaw: f64,
    /// The map's YAML file the house was imported from, as given to `--from-map`
    /// (read relative to the layout file's folder, else the working directory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// A cell as written, `[x, y]`; exactly two integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<i64>", into = "Vec<i64>")]
pub struct Xy(pub [i64; 2]);

impl TryFrom<Vec<i64>> for Xy {
    type Error = String;
    fn try_from(v: Vec<i64>) -> Result<Self, String> {
        match v[..] {
            [x, y] => Ok(Xy([x, y])),
            _ => Err(format!("a cell is two integers `[x, y]`, not {} numbers", v.len())),
        }
    }
}

impl From<Xy> for Vec<i64> {
    fn from(xy: Xy) -> Vec<i64> {
        xy.0.to_vec()
    }
}

impl std::fmt::Display for Xy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}, {}]", self.0[0], self.0[1])
    }
}

/// One named piece of furniture and its cells.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurnitureSpec {
    /// Its name (`bed`, `sofa`, ...).
    pub name: String,
    /// Its cells as `[x, y]`.
    #[serde(default)]
    pub cells: Vec<Xy>,
    /// Rectangles of its cells as `[x0, y0, x1, y1]`, corners inclusive, beside `cells`;
    /// a house reads them as their cells (its layout lists them in `cells`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rects: Vec<[i64; 4]>,
}

/// The `[obstacles]` table as written (SPEC §9, §10): how many obstacles the house has,
/// how likely each is to stay put in its turn, and how they walk. Every key is optional;
/// the house checks that the walk's keys are the walk's.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstaclesSpec {
    /// `K`, the number of obstacles; default: the start's number, or 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<i64>,
    /// `p`, the probability that an obstacle stays put in its turn; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stay: Option<f64>,
    /// The walk (SPEC §10): `random` (the default), `heading` or `goal`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walk: Option<String>,
    /// `q`, the heading walk's extra probability of repeating the last move.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keep: Option<f64>,
    /// The goal walk's destinations (2 to 8 distinct free cells).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub destinations: Option<Vec<Xy>>,
    /// `b`, the goal walk's rationality.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rationality: Option<f64>,
    /// SPEC §11: the cells a side of an obstacle's body (odd, 1 to 9); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<i64>,
    /// SPEC §11: the moves of its walk an obstacle makes in one step (1 to 4); default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<i64>,
}

/// A start situation as written: every object at a cell, the ball not held. The
/// obstacles are given as `obstacle = [x, y]` (one) or `obstacles = [[x, y], ...]`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// The robot's cell.
    pub robot: Xy,
    /// The obstacle's cell, when written `obstacle = [x, y]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacle: Option<Xy>,
    /// The obstacles' cells, when written `obstacles = [[x, y], ...]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<Xy>>,
    /// The human's cell.
    pub human: Xy,
    /// The ball's cell.
    pub ball: Xy,
    /// With the goal walk (SPEC §10): each start obstacle's destination, an index into
    /// `[obstacles] destinations`, in the order the start lists the obstacles; drawn
    /// at random when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub destinations: Option<Vec<i64>>,
}

impl StartSpec {
    /// The obstacles' cells as written, whichever key gives them (`obstacle`,
    /// `obstacles`, or both: the house refuses both).
    pub fn obstacle_cells(&self) -> Vec<Xy> {
        self.obstacle.into_iter().chain(self.obstacles.iter().flatten().copied()).collect()
    }
}

impl Layout {
    /// Parses layout TOML; unknown keys and wrong types are errors naming the place.
    pub fn from_toml(text: &str) -> Result<Layout> {
        toml::from_str(text).map_err(|e| Error::Toml(e.to_string().trim_end().to_owned()))
    }

    /// The layout as TOML text that [`Layout::from_toml`] reads back to an equal layout.
    pub fn to_toml(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "width = {}\nheight = {}", self.width, self.height);
        if let Some(m) = &self.map {
            let _ = writeln!(
                out,
                "\n[map]\norigin = [{}, {}]\ncell = {}",
                toml_float(m.origin[0]),
                toml_float(m.origin[1]),
                toml_float(m.cell)
            );
            if m.yaw != 0.0 {
                let _ = writeln!(out, "yaw = {}", toml_float(m.yaw));
            }
            if let Some(source) = &m.source {
                let _ = writeln!(out, "source = {}", toml_string(source));
            }
        }
        for piece in &self.furniture {
            let _ = write!(out, "\n[[furniture]]\nname = {}\n", toml_string(&piece.name));
            if !piece.cells.is_empty() || piece.rects.is_empty() {
                let cells: Vec<String> = piece.cells.iter().map(Xy::to_string).collect();
                let _ = writeln!(out, "cells = [{}]", cells.join(", "));
            }
            if !piece.rects.is_empty() {
                let rects: Vec<String> =
                    piece.rects.iter().map(|[x0, y0, x1, y1]| format!("[{x0}, {y0}, {x1}, {y1}]")).collect();
                let _ = writeln!(out, "rects = [{}]", rects.join(", "));
            }
        }
        if let Some(o) = &self.obstacles {
            out.push_str("\n[obstacles]\n");
            if let Some(count) = o.count {
                let _ = writeln!(out, "count = {count}");
            }
            if let Some(stay) = o.stay {
                let _ = writeln!(out, "stay = {}", toml_float(stay));
            }
            if let Some(walk) = &o.walk {
                let _ = writeln!(out, "walk = {}", toml_string(walk));
            }
            if let Some(keep) = o.keep {
                let _ = writeln!(out, "keep = {}", toml_float(keep));
            }
            if let Some(list) = &o.destinations {
                let cells: Vec<String> = list.iter().map(Xy::to_string).collect();
                let _ = writeln!(out, "destinations = [{}]", cells.join(", "));
            }
            if let Some(b) = o.rationality {
                let _ = writeln!(out, "rationality = {}", toml_float(b));
            }
            if let Some(size) = o.size {
                let _ = writeln!(out, "size = {size}");
            }
            if let Some(pace) = o.pace {
                let _ = writeln!(out, "pace = {pace}");
            }
        }
        if let Some(s) = &self.start {
            let _ = writeln!(out, "\n[start]\nrobot = {}", s.robot);
            if let Some(o) = s.obstacle {
                let _ = writeln!(out, "obstacle = {o}");
            }
            if let Some(list) = &s.obstacles {
                let cells: Vec<String> = list.iter().map(Xy::to_string).collect();
                let _ = writeln!(out, "obstacles = [{}]", cells.join(", "));
            }
            let _ = writeln!(out, "human = {}\nball = {}", s.human, s.ball);
            if let Some(list) = &s.destinations {
                let indices: Vec<String> = list.iter().map(i64::to_string).collect();
                let _ = writeln!(out, "destinations = [{}]", indices.join(", "));
            }
        }
        out
    }

    /// The start's obstacle cells as written, whichever key gives them (`obstacle`,
    /// `obstacles`, or both: the house refuses both).
    pub fn start_obstacles(&self) -> Option<Vec<Xy>> {
        self.start.as_ref().map(StartSpec::obstacle_cells)
    }

    /// This layout refined by `r` (SPEC §9): the `r*W x r*H` house in which cell `(x, y)`
    /// becomes the cells `(r*x + i, r*y + j)`, `0 <= i, j < r`, each furniture cell
    /// and rectangle likewise (same piece, same name; a `[map]` cell `r` times smaller); a start's objects go to `(r*x, r*y)`, and so do
    /// the goal walk's destinations (SPEC §10). The obstacles' count, stay probability
    /// and walk are kept. `r` must be at least 2; the
    /// refined layout is checked when a house is built from it.
    pub fn refine(&self, r: u32) -> Result<Layout> {
        if r < 2 {
            return Err(Error::Refine { r: i64::from(r) });
        }
        let r = i64::from(r);
        let (width, height) = (self.width.saturating_mul(r), self.height.saturating_mul(r));
        let max = i64::from(crate::world::house::MAX_SIDE);
        if width > max || height > max {
            // Refused before the refined cells are made: they could take gigabytes.
            return Err(Error::SizeTooLarge { width, height, max: crate::world::house::MAX_SIDE });
        }
        let at = |Xy([x, y]): Xy| Xy([r * x, r * y]);
        let furniture = self
            .furniture
            .iter()
            .map(|piece| FurnitureSpec {
                name: piece.name.clone(),
                rects: piece
                    .rects
                    .iter()
                    .map(|&[x0, y0, x1, y1]| [r * x0, r * y0, r * x1 + r - 1, r * y1 + r - 1])
                    .collect(),
                cells: piece
                    .cells
                    .iter()
                    .flat_map(|&Xy([x, y])| (0..r).flat_map(move |j| (0..r).map(move |i| Xy([r * x + i, r * y + j]))))
                    .collect(),
            })
            .collect();
        let start = self.start.as_ref().map(|s| StartSpec {
            robot: at(s.robot),
            obstacle: s.obstacle.map(at),
            obstacles: s.obstacles.as_ref().map(|list| list.iter().copied().map(at).collect()),
            human: at(s.human),
            ball: at(s.ball),
            destinations: s.destinations.clone(),
        });
        let obstacles = self.obstacles.as_ref().map(|o| ObstaclesSpec {
            destinations: o.destinations.as_ref().map(|list| list.iter().copied().map(at).collect()),
            ..o.clone()
        });
        // The map's metres stay where they were: a cell is `r` times smaller.
        let map = self.map.as_ref().map(|m| MapSpec { cell: m.cell / r as f64, ..m.clone() });
        Ok(Layout {
            width: self.width.saturating_mul(r),
            height: self.height.saturating_mul(r),
            furniture,
            obstacles,
            start,
            map,
        })
    }
}

/// A float as TOML writes it: always with a fraction or an exponent.
fn toml_float(x: f64) -> String {
    let text = x.to_string();
    if text.contains(['.', 'e', 'E']) || !x.is_finite() { text } else { format!("{text}.0") }
}

/// A TOML basic string with the escapes TOML needs.
fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_layout_round_trips_through_toml() {
        let layout = Layout::from_toml(DEFAULT_LAYOUT_TOML).unwrap();
        assert_eq!(Layout::from_toml(&layout.to_toml()).unwrap(), layout);
    }

    #[test]
    fn obstacles_and_refinements_round_trip() {
        let text = "width = 3\nheight = 2\n\n[obstacles]\ncount = 2\nstay = 0.25\n\n[start]\nrobot = [0, 0]\nobstacles = [[1, 0], [2, 1]]\nhuman = [2, 0]\nball = [0, 1]\n";
        let layout = Layout::from_toml(text).unwrap();
        assert_eq!(layout.to_toml(), text);
        assert_eq!(layout.start_obstacles(), Some(vec![Xy([1, 0]), Xy([2, 1])]));
        let fine = layout.refine(2).unwrap();
        assert_eq!((fine.width, fine.height), (6, 4));
        assert_eq!(fine.start_obstacles(), Some(vec![Xy([2, 0]), Xy([4, 2])]));
        assert_eq!(fine.obstacles, layout.obstacles);
        let stay = Layout::from_toml("width = 3\nheight = 2\n[obstacles]\nstay = 0\n").unwrap();
        assert_eq!(Layout::from_toml(&stay.to_toml()).unwrap(), stay, "{}", stay.to_toml());
        let house = Layout::from_toml(DEFAULT_LAYOUT_TOML).unwrap();
        let fine = house.refine(3).unwrap();
        assert_eq!(fine.furniture[4].cells.len(), 9, "the chair's one cell becomes 3 x 3");
        assert!(fine.furniture[4].cells.contains(&Xy([20, 14])));
        assert!(matches!(house.refine(1), Err(Error::Refine { r: 1 })));
        // Too large a refinement is refused before its cells are made.
        assert!(matches!(house.refine(20_000), Err(Error::SizeTooLarge { width: 180_000, .. })));
    }

    #[test]
    fn walks_round_trip_and_refine() {
        let text = "width = 4\nheight = 2\n\n[obstacles]\ncount = 1\nstay = 0.1\nwalk = \"goal\"\ndestinations = [[0, 0], [3, 1]]\nrationality = 1.5\n\n[start]\nrobot = [1, 0]\nobstacle = [2, 0]\nhuman = [1, 1]\nball = [2, 1]\ndestinations = [1]\n";
        let layout = Layout::from_toml(text).unwrap();
        assert_eq!(layout.to_toml(), text);
        let fine = layout.refine(3).unwrap();
        let o = fine.obstacles.as_ref().unwrap();
        assert_eq!(o.destinations, Some(vec![Xy([0, 0]), Xy([9, 3])]));
        assert_eq!((o.walk.as_deref(), o.rationality, o.stay), (Some("goal"), Some(1.5), Some(0.1)));
        assert_eq!(fine.start.unwrap().destinations, Some(vec![1]));
        let heading = "width = 4\nheight = 2\n\n[obstacles]\nwalk = \"heading\"\nkeep = 0.6\n";
        assert_eq!(Layout::from_toml(heading).unwrap().to_toml(), heading);
    }

    #[test]
    fn odd_names_round_trip() {
        let mut layout = Layout::from_toml(DEFAULT_LAYOUT_TOML).unwrap();
        layout.furniture[0].name = "b\"e\\d\n\u{1}é".to_owned();
        assert_eq!(Layout::from_toml(&layout.to_toml()).unwrap(), layout);
    }

    #[test]
    fn unknown_keys_are_named() {
        let err = Layout::from_toml("width = 3\nheight = 3\ncolour = 1\n").unwrap_err();
        assert!(err.to_string().contains("colour"), "{err}");
        let err =
            Layout::from_toml("width = 3\nheight = 3\n[[furniture]]\nname='a'\ncells=[[0,0]]\nsize=2\n").unwrap_err();
        assert!(err.to_string().contains("size"), "{err}");
    }

    #[test]
    fn wrong_types_are_named() {
        let err = Layout::from_toml("width = \"nine\"\nheight = 5\n").unwrap_err();
        assert!(err.to_string().contains("width"), "{err}");
        let err = Layout::from_toml("width = 9\nheight = 5\n[[furniture]]\nname='a'\ncells=[[0,0,1]]\n").unwrap_err();
        assert!(err.to_string().contains("cells"), "{err}");
    }
}
