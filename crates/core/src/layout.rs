//! The TOML layout file: width, height, named furniture and an optional start.
//!
//! ```toml
//! width = 9
//! height = 5
//! [[furniture]]
//! name = "sofa"
//! cells = [[2, 2], [2, 3], [2, 4]]
//! [start]           # optional
//! robot = [0, 0]
//! obstacle = [5, 1]
//! human = [4, 4]
//! ball = [8, 4]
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
pub const DEFAULT_LAYOUT_TOML: &str = include_str!("../layouts/default.toml");

/// A house as written in a layout file, before it is checked.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Columns of the grid.
    pub width: i64,
    /// Rows of the grid.
    pub height: i64,
    /// The furniture, each piece named with its blocked cells.
    #[serde(default)]
    pub furniture: Vec<FurnitureSpec>,
    /// The layout's own start situation, if it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartSpec>,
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
    pub cells: Vec<Xy>,
}

/// A start situation as written: every object at a cell, the ball not held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// The robot's cell.
    pub robot: Xy,
    /// The obstacle's cell.
    pub obstacle: Xy,
    /// The human's cell.
    pub human: Xy,
    /// The ball's cell.
    pub ball: Xy,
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
        for piece in &self.furniture {
            let cells: Vec<String> = piece.cells.iter().map(Xy::to_string).collect();
            let _ =
                writeln!(out, "\n[[furniture]]\nname = {}\ncells = [{}]", toml_string(&piece.name), cells.join(", "));
        }
        if let Some(s) = &self.start {
            let _ = writeln!(
                out,
                "\n[start]\nrobot = {}\nobstacle = {}\nhuman = {}\nball = {}",
                s.robot, s.obstacle, s.human, s.ball
            );
        }
        out
    }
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
