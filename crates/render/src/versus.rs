//! The learners compared: greedy success and collisions against episodes of
//! experience (log scale), one column per house, with each house's optimum.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use crate::canvas::{Drawn, Picture, picture_rgb, picture_svg, write_picture};
use crate::colours::{INK, MUTED};
use crate::curves::{episodes_label, fitted};
use crate::encode::Image;
use crate::font::{Label, Pen};
use crate::{Error, Result};

/// One learner's results on one house: `(episodes of experience, success, collision)`
/// per point, rates 0 to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The learner's name, shown in the legend (`q`, `model`, ...).
    pub learner: String,
    /// The points, in any order.
    pub points: Vec<(u64, f64, f64)>,
}

/// One house's column.
#[derive(Debug, Clone, PartialEq)]
pub struct HouseColumn {
    /// The house's name, drawn above its column.
    pub title: String,
    /// Each learner's points.
    pub series: Vec<Series>,
    /// The best success within the horizon, if known, drawn as a dashed line.
    pub optimum: Option<f64>,
}

const PALETTE: [RGBColor; 4] = [RGBColor(31, 95, 191), RGBColor(230, 120, 20), RGBColor(120, 60, 170), MUTED];

/// The colour of the `i`-th learner of the legend.
fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn learners(columns: &[HouseColumn]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for s in columns.iter().flat_map(|c| &c.series) {
        if !names.contains(&s.learner) {
            names.push(s.learner.clone());
        }
    }
    names
}

fn check(columns: &[HouseColumn], size: (u32, u32)) -> Result<()> {
    if !(400..=8000).contains(&size.0) || !(400..=8000).contains(&size.1) {
        return Err(Error::Size { width: size.0, height: size.1, min: 400, max: 8000 });
    }
    if columns.iter().all(|c| c.series.iter().all(|s| s.points.is_empty())) {
        return Err(Error::Empty("no results to compare".to_owned()));
    }
    Ok(())
}

/// The learners compared on some houses under a title, as one picture.
struct Versus<'a> {
    title: &'a str,
    columns: &'a [HouseColumn],
}

impl Picture for Versus<'_> {
    fn check(&self, size: (u32, u32)) -> Result<()> {
        check(self.columns, size)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, pen: Pen) -> Drawn<DB> {
        draw(root, pen, self.title, self.columns)
    }
}

/// The comparison as RGB, `size` pixels.
pub fn versus_rgb(title: &str, columns: &[HouseColumn], size: (u32, u32)) -> Result<Image> {
    picture_rgb(&Versus { title, columns }, size)
}

/// The comparison as SVG text.
pub fn versus_svg(title: &str, columns: &[HouseColumn], size: (u32, u32)) -> Result<String> {
    picture_svg(&Versus { title, columns }, size)
}

/// Writes the comparison to `path`, PNG or SVG by its extension.
pub fn write_versus(path: &Path, title: &str, columns: &[HouseColumn], size: (u32, u32)) -> Result<()> {
    write_picture(path, &Versus { title, columns }, size)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: Pen,
    title: &str,
    columns: &[HouseColumn],
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    pen.write(
        root,
        title,
        ((w / 2) as i32, 22),
        Label::new(fitted(title, 22.0, f64::from(w) - 40.0), INK, HPos::Center),
    )?;
    let (_, body) = root.split_vertically(44);
    let (body, legend) = body.split_vertically(body.dim_in_pixel().1.saturating_sub(40));
    let names = learners(columns);
    let all = columns.iter().flat_map(|c| &c.series).flat_map(|s| &s.points);
    let (lo, hi) = all.fold((u64::MAX, 0), |(lo, hi), p| (lo.min(p.0.max(1)), hi.max(p.0)));
    let x = ((lo as f64).log10().floor(), (hi.max(lo + 1) as f64).log10().ceil());
    let parts = body.split_evenly((1, columns.len().max(1)));
    for (area, column) in parts.iter().zip(columns) {
        let (w, _) = area.dim_in_pixel();
        pen.write(area, &column.title, ((w / 2) as i32, 10), Label::new(15.0, INK, HPos::Center))?;
        let (_, area) = area.split_vertically(24);
        let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
        let worst_success =
            column.series.iter().flat_map(|s| &s.points).map(|p| p.1).fold(column.optimum.unwrap_or(1.0), f64::min);
        let y_low = ((worst_success * 100.0 - 2.0) / 10.0).floor().clamp(0.0, 9.0) * 10.0;
        panel(&top, pen, column, &names, x, (y_low, 100.0), "greedy success, %", |p| p.1, column.optimum)?;
        let worst = column.series.iter().flat_map(|s| &s.points).map(|p| p.2).fold(0.0, f64::max) * 100.0;
        let y_end = ((worst * 1.1 / 0.5).ceil() * 0.5).max(0.5);
        panel(&bottom, pen, column, &names, x, (0.0, y_end), "collisions, %", |p| p.2, None)?;
    }
    let mut lx = 20;
    for (i, name) in names.iter().enumerate() {
        legend.draw(&PathElement::new(vec![(lx, 20), (lx + 30, 20)], colour(i).stroke_width(3)))?;
        legend.draw(&Circle::new((lx + 15, 20), 4, colour(i).filled()))?;
        pen.write(&legend, &format!("{name} learner"), (lx + 38, 20), Label::new(14.0, INK, HPos::Left))?;
        lx += 200;
    }
    for e in DashedLineSeries::new([(lx, 20), (lx + 30, 20)], 8, 5, INK.stroke_width(2)) {
        legend.draw(&e)?;
    }
    pen.write(&legend, "optimum (solver, the runs' horizon)", (lx + 38, 20), Label::new(14.0, INK, HPos::Left))?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pen: Pen,
    column: &HouseColumn,
    names: &[String],
    x: (f64, f64),
    y: (f64, f64),
    heading: &str,
    value: impl Fn(&(u64, f64, f64)) -> f64,
    level: Option<f64>,
) -> Drawn<DB> {
    let chart = ChartBuilder::on(area)
        .margin_top(26)
        .margin_right(16)
        .margin_left(8)
        .x_label_area_size(40)
        .y_label_area_size(52)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    let plot = chart.plotting_area();
    let grid = RGBColor(228, 228, 228).stroke_width(1);
    for k in (x.0 as i32)..=(x.1 as i32) {
        let e = f64::from(k);
        plot.draw(&PathElement::new(vec![(e, y.0), (e, y.1)], grid))?;
        pen.write(plot, &episodes_label(10f64.powi(k)), (e, y.0), Label::new(12.0, INK, HPos::Center).offset(0, 14))?;
    }
    let step = nice_step(y.1 - y.0);
    let mut t = y.0;
    while t <= y.1 + 1e-9 {
        plot.draw(&PathElement::new(vec![(x.0, t), (x.1, t)], grid))?;
        pen.write(plot, &format!("{t:.1}"), (x.0, t), Label::new(12.0, INK, HPos::Right).offset(-6, 0))?;
        t += step;
    }
    pen.write(plot, heading, (x.0, y.1), Label::new(13.0, INK, HPos::Left).offset(0, -13))?;
    for s in &column.series {
        let i = names.iter().position(|n| *n == s.learner).unwrap_or(0);
        let mut points: Vec<(f64, f64)> =
            s.points.iter().map(|p| ((p.0.max(1) as f64).log10(), (100.0 * value(p)).clamp(y.0, y.1))).collect();
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        plot.draw(&PathElement::new(points.clone(), colour(i).stroke_width(2)))?;
        for p in points {
            plot.draw(&Circle::new(p, 3, colour(i).filled()))?;
        }
    }
    if let Some(level) = level {
        let v = (100.0 * level).clamp(y.0, y.1);
        for e in DashedLineSeries::new([(x.0, v), (x.1, v)], 10, 6, INK.stroke_width(2)) {
            plot.draw(&e)?;
        }
    }
    plot.draw(&Rectangle::new([(x.0, y.0), (x.1, y.1)], MUTED.stroke_width(1)))?;
    Ok(())
}

/// A round step for about five ticks over `span`.
fn nice_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let power = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * power).find(|&s| s >= raw).unwrap_or(10.0 * power)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn columns() -> Vec<HouseColumn> {
        vec![HouseColumn {
            title: "default house".into(),
            series: vec![
                Series { learner: "q".into(), points: vec![(1000, 0.3, 0.5), (5_000_000, 0.992, 0.005)] },
                Series { learner: "model".into(), points: vec![(100, 0.994, 0.002), (20_000, 0.995, 0.0018)] },
            ],
            optimum: Some(0.9958),
        }]
    }

    #[test]
    fn the_comparison_draws_in_both_formats_and_refuses_nothing_to_draw() {
        let image = versus_rgb("t", &columns(), (900, 600)).unwrap();
        assert!(image.rgb.chunks(3).any(|p| p == [31, 95, 191]), "the q learner's colour is drawn");
        assert!(versus_svg("t", &columns(), (900, 600)).unwrap().contains("model learner"));
        let empty = vec![HouseColumn { title: "x".into(), series: vec![], optimum: None }];
        assert!(versus_rgb("t", &empty, (900, 600)).is_err());
    }
}
