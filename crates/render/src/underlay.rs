//! An occupancy map drawn under a plan's cells: the pixels a house was imported from,
//! free, occupied or unknown, each where its metres fall on the grid.

use househelper_core::MapSpec;
use househelper_map::{Occupancy, Pixel};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::canvas::Drawn;
use crate::geometry::PlanGeometry;

/// The shades the map's pixels are drawn in.
const FREE_SHADE: RGBColor = RGBColor(252, 252, 252);
const OCCUPIED_SHADE: RGBColor = RGBColor(70, 70, 70);
const UNKNOWN_SHADE: RGBColor = RGBColor(190, 196, 204);

/// A map's pixels placed on a house's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Underlay {
    map: Occupancy,
    /// The house's bottom-left corner in the image's own frame (metres from the
    /// image's lower-left corner, along its columns and up its rows).
    corner: [f64; 2],
    /// The house's cell side, metres.
    cell: f64,
}

impl Underlay {
    /// The map `occupancy` under a house placed in its frame by `spec` (the house's
    /// `[map]` table).
    pub fn new(occupancy: Occupancy, spec: &MapSpec) -> Underlay {
        // The corner in the map frame, brought back into the image's frame: both are
        // turned by the map's yaw from the map frame.
        let (dx, dy) = (spec.origin[0] - occupancy.origin[0], spec.origin[1] - occupancy.origin[1]);
        let (s, c) = occupancy.yaw.sin_cos();
        let corner = [c * dx + s * dy, -s * dx + c * dy];
        Underlay { map: occupancy, corner, cell: spec.cell }
    }

    /// Draws the pixels that fall on the grid of `g`, each as the rectangle its metres
    /// cover there.
    pub(crate) fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, g: &PlanGeometry) -> Drawn<DB> {
        let m = &self.map;
        let px_per_m = f64::from(g.cell_px) / self.cell;
        let (w, h) = (f64::from(g.columns) * self.cell, f64::from(g.rows) * self.cell);
        let (gx, gy) = (f64::from(g.left), f64::from(g.top));
        // The picture's x of image-frame metres `x`; its y of image-frame metres `y`
        // (up), clipped to the grid.
        let px = |x: f64| gx + ((x - self.corner[0]).clamp(0.0, w) * px_per_m);
        let py = |y: f64| gy + ((h - (y - self.corner[1])).clamp(0.0, h) * px_per_m);
        let first = |origin: f64| ((origin / m.resolution).floor().max(0.0)) as u32;
        let last = |origin: f64, side: f64, n: u32| (((origin + side) / m.resolution).ceil() as u32).min(n);
        for j in first(self.corner[1])..last(self.corner[1], h, m.height) {
            for i in first(self.corner[0])..last(self.corner[0], w, m.width) {
                let shade = match m.at(i, j) {
                    Pixel::Free => FREE_SHADE,
                    Pixel::Occupied => OCCUPIED_SHADE,
                    Pixel::Unknown => UNKNOWN_SHADE,
                };
                let (x0, x1) = (px(f64::from(i) * m.resolution), px(f64::from(i + 1) * m.resolution));
                let (y1, y0) = (py(f64::from(j) * m.resolution), py(f64::from(j + 1) * m.resolution));
                if x1 > x0 && y1 > y0 {
                    let corners = [(x0.round() as i32, y0.round() as i32), (x1.round() as i32, y1.round() as i32)];
                    root.draw(&Rectangle::new(corners, shade.filled()))?;
                }
            }
        }
        Ok(())
    }
}
