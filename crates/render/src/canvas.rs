//! The one way a picture is drawn: what a plotters drawing returns, and a
//! [`Picture`] drawn into RGB, SVG text or a PNG or SVG file.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::encode::{Format, Image, write_file};
use crate::font::{self, Pen};
use crate::{Error, Result};

/// What drawing on a plotters area returns.
pub(crate) type Drawn<DB> = std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something drawn the same on a bitmap and in SVG.
pub(crate) trait Picture {
    /// Refuses a `size` or contents it cannot be drawn at, before anything is drawn
    /// (none refused unless the picture says so).
    fn check(&self, _size: (u32, u32)) -> Result<()> {
        Ok(())
    }

    /// Draws the whole picture on `root` with `pen`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, pen: Pen) -> Drawn<DB>;
}

/// `picture` as RGB, `size` pixels, once checked.
pub(crate) fn picture_rgb(picture: &impl Picture, size: (u32, u32)) -> Result<Image> {
    picture.check(size)?;
    font::ensure();
    let mut image = Image::white(size.0, size.1);
    {
        let root = BitMapBackend::with_buffer(&mut image.rgb, size).into_drawing_area();
        picture.draw(&root, Pen::Bitmap).map_err(Error::draw)?;
        root.present().map_err(Error::draw)?;
    }
    Ok(image)
}

/// `picture` as SVG text, `size` pixels, once checked.
pub(crate) fn picture_svg(picture: &impl Picture, size: (u32, u32)) -> Result<String> {
    picture.check(size)?;
    font::ensure();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        picture.draw(&root, Pen::Svg).map_err(Error::draw)?;
        root.present().map_err(Error::draw)?;
    }
    Ok(svg)
}

/// Writes `picture` to `path`, as PNG or SVG by its extension.
pub(crate) fn write_picture(path: &Path, picture: &impl Picture, size: (u32, u32)) -> Result<()> {
    match Format::of_path(path, &[Format::Png, Format::Svg])? {
        Format::Svg => write_file(path, picture_svg(picture, size)?.as_bytes()),
        _ => write_file(path, &picture_rgb(picture, size)?.to_png()?),
    }
}
