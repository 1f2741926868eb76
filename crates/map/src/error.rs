//! What can be wrong with a map, each error naming the file or value and a next step.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::FreePiece;

/// A map that makes no house.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// The YAML cannot be read.
    #[error("cannot read map file `{}`: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not YAML, or not a mapping of `map_server`'s keys.
    #[error("map file `{}` is not map_server YAML: {reason}", path.display())]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's words.
        reason: String,
    },
    /// A key missing or out of range.
    #[error("map file `{}`: `{key}` {reason}", path.display())]
    Key {
        /// The file.
        path: PathBuf,
        /// The key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The image is missing, not PGM or PNG, or damaged.
    #[error("map image `{}` (named by `{}`) cannot be read: {reason}", image.display(), path.display())]
    Image {
        /// The YAML that names it.
        path: PathBuf,
        /// The image.
        image: PathBuf,
        /// Why.
        reason: String,
    },
    /// A cell side that is no length.
    #[error("--cell {0}: a cell's side must be a number of metres above 0 (e.g. --cell 0.1)")]
    Cell(f64),
    /// A radius that is no length.
    #[error("--inflate {0}: the robot's radius must be a number of metres, 0 or more (e.g. --inflate 0.15)")]
    Inflate(f64),
    /// Cells finer than the map's pixels.
    #[error(
        "--cell {cell} is finer than the map's resolution of {resolution} m a pixel: a cell holds at least one pixel (try --cell {resolution})"
    )]
    CellTooSmall {
        /// The cell side asked for.
        cell: f64,
        /// The map's.
        resolution: f64,
    },
    /// No cell is free.
    #[error(
        "no cell of {cell} m is free: the map has {free} free, {occupied} occupied and {unknown} unknown pixels, and a cell is free only when every pixel it overlaps is free (is `negate` right? try a smaller --cell or --inflate)"
    )]
    NoFree {
        /// The cell side.
        cell: f64,
        /// Free pixels.
        free: usize,
        /// Occupied pixels.
        occupied: usize,
        /// Unknown pixels.
        unknown: usize,
    },
    /// Free space in pieces the robot cannot cross between.
    #[error("{}", pieces_text(pieces, *cell))]
    Pieces {
        /// The pieces, largest first.
        pieces: Vec<FreePiece>,
        /// The cell side.
        cell: f64,
    },
    /// More cells than a house holds.
    #[error(
        "at --cell {cell} m the house is {columns} x {rows} cells with {free} free; a house has at most {max_side} cells a side and {max_free} free cells: try --cell {suggest}"
    )]
    TooLarge {
        /// Columns.
        columns: u32,
        /// Rows.
        rows: u32,
        /// Free cells.
        free: usize,
        /// The cell side.
        cell: f64,
        /// The largest side.
        max_side: u32,
        /// The most free cells.
        max_free: usize,
        /// A cell side that fits.
        suggest: f64,
    },
    /// The layout made is no house (too many obstacle sets, ...).
    #[error("the imported house: {0}")]
    House(#[from] househelper_core::Error),
}

fn pieces_text(pieces: &[FreePiece], cell: f64) -> String {
    let mut out = format!(
        "at --cell {cell} m the map's free space falls apart into {} pieces the robot cannot cross between:",
        pieces.len()
    );
    const SHOWN: usize = 5;
    for (i, p) in pieces.iter().take(SHOWN).enumerate() {
        let _ = write!(out, " piece {} has {} cell(s), one at ({:.2}, {:.2}) m;", i + 1, p.cells, p.at[0], p.at[1]);
    }
    if pieces.len() > SHOWN {
        let _ = write!(out, " and {} more;", pieces.len() - SHOWN);
    }
    out.push_str(
        " join them (a doorway drawn free in the map, a smaller --inflate or --cell), or pass --keep-largest to block every piece but piece 1",
    );
    out
}
