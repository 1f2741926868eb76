//! The one error type of the render crate.

use std::path::PathBuf;

/// What can go wrong while drawing or writing a picture.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An output file name whose extension is not a supported picture format.
    #[error("cannot tell the picture format of `{path}`: its name must end in {allowed}")]
    Format {
        /// The file name given.
        path: PathBuf,
        /// The extensions accepted here, e.g. `` `.png` or `.svg` ``.
        allowed: &'static str,
    },
    /// Writing the file failed.
    #[error("cannot write `{path}`")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Plotters could not draw.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// PNG or GIF encoding failed.
    #[error("encoding failed: {0}")]
    Encode(String),
    /// A cell size outside the range drawn well.
    #[error("cell size `{0}` px is out of range: use {min} to {max}", min = crate::plan::MIN_CELL_PX, max = crate::plan::MAX_CELL_PX)]
    CellSize(u32),
    /// A picture size outside the range drawn well.
    #[error("picture size `{width}x{height}` px is out of range: each side must be {min} to {max} px")]
    Size {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// The smallest side allowed.
        min: u32,
        /// The largest side allowed.
        max: u32,
    },
    /// A picture too large for the GIF format (at most 65535 pixels a side).
    #[error("a {width}x{height} px picture is too large for GIF (at most 65535 px a side)")]
    TooLargeForGif {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// Nothing to draw: no runs, no blocks, no frames.
    #[error("nothing to draw: {0}")]
    Empty(String),
    /// A situation that does not fit the house.
    #[error(transparent)]
    House(#[from] househelper_core::Error),
}

impl Error {
    /// A plotters drawing error, kept as its message.
    pub(crate) fn draw(e: impl std::fmt::Display) -> Error {
        Error::Draw(e.to_string())
    }
}
