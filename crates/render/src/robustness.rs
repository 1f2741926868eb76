//! The robustness table as a picture: each policy's exact success and collisions (as
//! bars) on each walk of one map, beside each walk's optimum (SPEC §10; the goal
//! walk's is the full-information bound).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use crate::canvas::{Drawn, Picture, picture_rgb, picture_svg, write_picture};
use crate::colours::{INK, MUTED};
use crate::curves::fitted;
use crate::encode::Image;
use crate::font::{self, Label, Pen};
use crate::{Error, Result};

/// One walk's group of bars.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkBars {
    /// The walk, drawn under its group (`heading (keep 0.6)`).
    pub walk: String,
    /// Each policy's `(success, collision)`, rates 0 to 1, in the order of
    /// [`Robustness::policies`]; `None` where it is not available.
    pub rates: Vec<Option<(f64, f64)>>,
}

/// The robustness table: policies (the last one usually the optimum) by walks.
#[derive(Debug, Clone, PartialEq)]
pub struct Robustness {
    /// The policies' names, shown in the legend.
    pub policies: Vec<String>,
    /// One group a walk.
    pub walks: Vec<WalkBars>,
}

const PALETTE: [RGBColor; 4] = [RGBColor(31, 95, 191), RGBColor(230, 120, 20), RGBColor(120, 60, 170), MUTED];

fn check(table: &Robustness, size: (u32, u32)) -> Result<()> {
    if !(400..=8000).contains(&size.0) || !(400..=8000).contains(&size.1) {
        return Err(Error::Size { width: size.0, height: size.1, min: 400, max: 8000 });
    }
    if table.walks.iter().all(|w| w.rates.iter().all(Option::is_none)) {
        return Err(Error::Empty("no rates to draw".to_owned()));
    }
    Ok(())
}

/// The robustness table under a title, as one picture.
struct Bars<'a> {
    title: &'a str,
    table: &'a Robustness,
}

impl Picture for Bars<'_> {
    fn check(&self, size: (u32, u32)) -> Result<()> {
        check(self.table, size)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, pen: Pen) -> Drawn<DB> {
        draw(root, pen, self.title, self.table)
    }
}

/// The picture as RGB, `size` pixels.
pub fn robustness_rgb(title: &str, table: &Robustness, size: (u32, u32)) -> Result<Image> {
    picture_rgb(&Bars { title, table }, size)
}

/// The picture as SVG text.
pub fn robustness_svg(title: &str, table: &Robustness, size: (u32, u32)) -> Result<String> {
    picture_svg(&Bars { title, table }, size)
}

/// Writes the picture to `path`, PNG or SVG by its extension.
pub fn write_robustness(path: &Path, title: &str, table: &Robustness, size: (u32, u32)) -> Result<()> {
    write_picture(path, &Bars { title, table }, size)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, pen: Pen, title: &str, table: &Robustness) -> Drawn<DB> {
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let title_size = fitted(title, 20.0, f64::from(w) - 40.0);
    pen.write(root, title, ((w / 2) as i32, 20), Label::new(title_size, INK, HPos::Center))?;
    let (_, body) = root.split_vertically(40);
    let (body, legend) = body.split_vertically(body.dim_in_pixel().1.saturating_sub(36));
    let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 / 2);
    let rates = || table.walks.iter().flat_map(|w| w.rates.iter().flatten());
    let worst = rates().map(|r| r.0).fold(1.0, f64::min);
    let low = ((worst * 100.0 - 2.0) / 10.0).floor().clamp(0.0, 9.0) * 10.0;
    panel(&top, pen, table, (low, 100.0), "exact success, %", |r| r.0)?;
    let most = rates().map(|r| r.1).fold(0.0, f64::max) * 100.0;
    panel(&bottom, pen, table, (0.0, (most * 1.15).max(0.5)), "exact collisions, %", |r| r.1)?;
    let mut x = 20;
    for (i, name) in table.policies.iter().enumerate() {
        legend.draw(&Rectangle::new([(x, 12), (x + 18, 28)], PALETTE[i % PALETTE.len()].filled()))?;
        pen.write(&legend, name, (x + 24, 20), Label::new(13.0, INK, HPos::Left))?;
        x += 30 + font::text_width(name, 13.0) as i32 + 20;
    }
    Ok(())
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pen: Pen,
    table: &Robustness,
    y: (f64, f64),
    heading: &str,
    value: impl Fn(&(f64, f64)) -> f64,
) -> Drawn<DB> {
    let groups = table.walks.len() as f64;
    let chart = ChartBuilder::on(area)
        .margin_top(26)
        .margin_right(16)
        .margin_left(8)
        .x_label_area_size(30)
        .y_label_area_size(52)
        .build_cartesian_2d(0.0..groups, y.0..y.1)?;
    let plot = chart.plotting_area();
    let grid = RGBColor(228, 228, 228).stroke_width(1);
    let span = y.1 - y.0;
    let step = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0].into_iter().find(|s| span / s <= 6.0).unwrap_or(25.0);
    let mut t = y.0;
    while t <= y.1 + 1e-9 {
        plot.draw(&PathElement::new(vec![(0.0, t), (groups, t)], grid))?;
        pen.write(plot, &format!("{t:.1}"), (0.0, t), Label::new(12.0, INK, HPos::Right).offset(-6, 0))?;
        t += step;
    }
    pen.write(plot, heading, (0.0, y.1), Label::new(13.0, INK, HPos::Left).offset(0, -13))?;
    let bars = table.policies.len().max(1) as f64;
    for (g, walk) in table.walks.iter().enumerate() {
        let g = g as f64;
        pen.write(plot, &walk.walk, (g + 0.5, y.0), Label::new(12.0, INK, HPos::Center).offset(0, 14))?;
        for (i, rate) in walk.rates.iter().enumerate() {
            let Some(rate) = rate else { continue };
            let x0 = g + 0.1 + 0.8 * i as f64 / bars;
            let v = (100.0 * value(rate)).clamp(y.0, y.1);
            let colour = PALETTE[i % PALETTE.len()];
            plot.draw(&Rectangle::new([(x0, y.0), (x0 + 0.8 / bars * 0.9, v)], colour.filled()))?;
        }
    }
    plot.draw(&Rectangle::new([(0.0, y.0), (groups, y.1)], MUTED.stroke_width(1)))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robustness_picture_draws_in_both_formats_and_refuses_nothing_to_draw() {
        let table = Robustness {
            policies: vec!["q (random)".into(), "optimum".into()],
            walks: vec![
                WalkBars { walk: "random".into(), rates: vec![Some((0.992, 0.005)), Some((0.996, 0.002))] },
                WalkBars { walk: "goal".into(), rates: vec![Some((0.95, 0.04)), None] },
            ],
        };
        let image = robustness_rgb("t", &table, (900, 600)).unwrap();
        assert!(image.rgb.chunks(3).any(|p| p == [31, 95, 191]), "the first policy's colour is drawn");
        assert!(robustness_svg("t", &table, (900, 600)).unwrap().contains("q (random)"));
        let empty =
            Robustness { policies: vec!["q".into()], walks: vec![WalkBars { walk: "x".into(), rates: vec![None] }] };
        assert!(robustness_rgb("t", &empty, (900, 600)).is_err());
    }
}
