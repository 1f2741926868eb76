//! Text: the bundled DejaVu Sans font and how labels are drawn with it.
//!
//! On bitmaps, labels are laid out and rasterised here with `ab_glyph` (the glyph
//! crate plotters itself uses) from the font bundled in `fonts/`, never a system font:
//! plotters' own `ab_glyph` text drops each glyph's side bearing, which spaces
//! letters unevenly ("m ax"). In SVG, labels are `<text>` elements that the viewer
//! lays out. The font is also registered with plotters, for any text plotters draws.

use std::sync::{Once, OnceLock};

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::coord::CoordTranslate;
use plotters::element::{Drawable, EmptyElement, PointCollection, Text};
use plotters::prelude::{DrawingArea, DrawingAreaErrorKind, DrawingBackend, RGBColor};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color as _, FontStyle, IntoFont as _, TextStyle, register_font};
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};

/// The family name every picture uses.
pub(crate) const FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37 (see `fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// DejaVu Sans' capital height, in ems: half of it below the anchor centres a label.
const CAP_HEIGHT: f32 = 0.729;

/// The bundled font, parsed once.
pub(crate) fn dejavu() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(DEJAVU_SANS).expect("the bundled DejaVu Sans font is valid"))
}

/// Registers the bundled font with plotters for every style it may ask for (bold
/// falls back to the regular face). Cheap after the first call.
pub(crate) fn ensure() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            let ok = register_font(FAMILY, style, DEJAVU_SANS).is_ok();
            debug_assert!(ok, "the bundled DejaVu Sans font is valid");
        }
    });
}

/// The width of `text` at `size` pixels an em.
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    let font = dejavu().as_scaled(PxScale::from(size as f32));
    let mut width = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            width += font.kern(p, id);
        }
        width += font.h_advance(id);
        prev = Some(id);
    }
    f64::from(width)
}

/// How labels are drawn on a backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pen {
    /// Rasterised here.
    Bitmap,
    /// SVG `<text>`.
    Svg,
}

/// One label: its anchor and how the text sits on it.
#[derive(Clone, Copy)]
pub(crate) struct Label {
    /// Pixels an em.
    pub(crate) size: f64,
    /// Its colour.
    pub(crate) colour: RGBColor,
    /// Left, centred or right of the anchor (always centred vertically).
    pub(crate) h: HPos,
    /// Pixels from the anchor's point to the anchor.
    pub(crate) offset: (i32, i32),
}

impl Label {
    pub(crate) fn new(size: f64, colour: RGBColor, h: HPos) -> Label {
        Label { size, colour, h, offset: (0, 0) }
    }

    pub(crate) fn offset(self, dx: i32, dy: i32) -> Label {
        Label { offset: (dx, dy), ..self }
    }
}

impl Pen {
    /// Draws `text` at the point `at` of `area` (in its coordinates).
    pub(crate) fn write<DB, CT>(
        self,
        area: &DrawingArea<DB, CT>,
        text: &str,
        at: CT::From,
        label: Label,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
    where
        DB: DrawingBackend,
        CT: CoordTranslate,
        CT::From: Clone,
    {
        match self {
            Pen::Bitmap => area.draw(&GlyphText { at, text: text.to_owned(), label }),
            Pen::Svg => {
                let colour: &RGBColor = &label.colour;
                // Plotters writes an SVG font size of `size / 1.24`; undo that so that
                // an em is `label.size` pixels, as on bitmaps.
                let style = TextStyle::from((FAMILY, label.size * 1.24).into_font())
                    .color(colour)
                    .pos(Pos::new(label.h, VPos::Center));
                area.draw(&(EmptyElement::at(at) + Text::new(text.to_owned(), label.offset, style)))
            }
        }
    }
}

/// A label rasterised with `ab_glyph`, glyph by glyph at its pen position.
struct GlyphText<C> {
    at: C,
    text: String,
    label: Label,
}

impl<'a, C: 'a> PointCollection<'a, C> for &'a GlyphText<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for GlyphText<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else { return Ok(()) };
        let Label { size, colour, h, offset } = self.label;
        let font = dejavu();
        let scaled = font.as_scaled(PxScale::from(size as f32));
        let width = text_width(&self.text, size) as f32;
        let left = match h {
            HPos::Left => 0.0,
            HPos::Center => -width / 2.0,
            HPos::Right => -width,
        };
        let origin_x = (x + offset.0) as f32 + left;
        let baseline = (y + offset.1) as f32 + CAP_HEIGHT * size as f32 / 2.0;
        let mut caret = 0.0f32;
        let mut prev = None;
        let mut pixels: Vec<(i32, i32, f32)> = Vec::new();
        for c in self.text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                caret += scaled.kern(p, id);
            }
            let glyph = id.with_scale_and_position(PxScale::from(size as f32), point(origin_x + caret, baseline));
            if let Some(outline) = font.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                let (bx, by) = (bounds.min.x as i32, bounds.min.y as i32);
                outline.draw(|gx, gy, coverage| pixels.push((bx + gx as i32, by + gy as i32, coverage)));
            }
            caret += scaled.h_advance(id);
            prev = Some(id);
        }
        let rgb = (colour.0, colour.1, colour.2);
        for (px, py, coverage) in pixels {
            if coverage > 0.0 {
                let alpha = f64::from(coverage.min(1.0)) * colour.alpha();
                backend.draw_pixel((px, py), BackendColor { alpha, rgb })?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_font_has_the_glyphs_used() {
        let font = dejavu();
        for c in
            "robot obstacle human ball 0123456789%,.:-() success collision empty-handed timeout \u{d7}\u{2014}".chars()
        {
            assert_ne!(font.glyph_id(c).0, 0, "no glyph for {c:?}");
        }
        assert!(text_width("obstacle", 20.0) > text_width("ball", 20.0));
    }
}
