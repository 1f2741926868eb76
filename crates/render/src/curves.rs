//! Learning curves (the paper's Figures 2-6): per block of episodes, the share that
//! succeeded, collided, met the human empty-handed and timed out, as the mean over
//! the runs of one configuration with a min-max band, against the optimum success
//! and the paper's levels (80% success, 20% collisions).

use std::path::Path;

use househelper_core::Block;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;

use crate::canvas::{Drawn, Picture, picture_rgb, picture_svg, write_picture};
use crate::colours::{INK, MUTED};
use crate::encode::Image;
use crate::font::{Label, Pen, text_width};
use crate::{Error, Result};

/// The best success any policy can reach, drawn as a horizontal line.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// The success probability, 0 to 1.
    pub success: f64,
    /// Where it comes from, e.g. `solver, uniform starts`.
    pub label: String,
}

/// The runs of one training configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveGroup {
    /// A line describing the configuration, drawn above its panels.
    pub title: String,
    /// Each run's blocks, in order.
    pub runs: Vec<Vec<Block>>,
    /// The optimum success for this configuration, if known.
    pub optimum: Option<Optimum>,
}

/// The outcomes of a block, in the order of [`BlockStats`]' arrays.
pub const OUTCOMES: [&str; 4] = ["success", "collision", "empty-handed", "timeout"];

/// One block over the runs that reached it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockStats {
    /// Episodes played by the end of the block (the largest over the runs).
    pub episodes: u64,
    /// Runs that have this block.
    pub runs: usize,
    /// Mean share of episodes per outcome (success, collision, empty-handed, timeout).
    pub mean: [f64; 4],
    /// Smallest share over the runs.
    pub min: [f64; 4],
    /// Largest share over the runs.
    pub max: [f64; 4],
}

fn shares(b: &Block) -> [f64; 4] {
    let n = f64::from(b.episodes.max(1));
    [b.ends.success, b.ends.collision, b.ends.empty_handed, b.ends.timeout].map(|k| f64::from(k) / n)
}

/// Mean, minimum and maximum per block over `runs`; a block that only some runs
/// reached (an interrupted run is shorter) is over those runs.
pub fn curve_stats(runs: &[Vec<Block>]) -> Vec<BlockStats> {
    let longest = runs.iter().map(Vec::len).max().unwrap_or(0);
    let mut ends: Vec<u64> = vec![0; longest];
    for run in runs {
        let mut total = 0u64;
        for (i, b) in run.iter().enumerate() {
            total += u64::from(b.episodes);
            ends[i] = ends[i].max(total);
        }
    }
    (0..longest)
        .map(|i| {
            let rows: Vec<[f64; 4]> = runs.iter().filter_map(|r| r.get(i)).map(shares).collect();
            let mut s = BlockStats {
                episodes: ends[i],
                runs: rows.len(),
                mean: [0.0; 4],
                min: [f64::INFINITY; 4],
                max: [f64::NEG_INFINITY; 4],
            };
            for row in &rows {
                for (k, &v) in row.iter().enumerate() {
                    s.mean[k] += v / rows.len() as f64;
                    s.min[k] = s.min[k].min(v);
                    s.max[k] = s.max[k].max(v);
                }
            }
            s
        })
        .collect()
}

const SUCCESS: RGBColor = RGBColor(0, 128, 64);
const COLLISION: RGBColor = RGBColor(204, 37, 41);
const EMPTY: RGBColor = RGBColor(123, 62, 175);
const TIMEOUT: RGBColor = RGBColor(222, 132, 0);
const COLOURS: [RGBColor; 4] = [SUCCESS, COLLISION, EMPTY, TIMEOUT];
const LEGEND_PX: u32 = 290;

fn check(groups: &[CurveGroup], (w, h): (u32, u32)) -> Result<()> {
    if !(200..=8000).contains(&w) || !(200..=8000).contains(&h) {
        return Err(Error::Size { width: w, height: h, min: 200, max: 8000 });
    }
    if groups.is_empty() || groups.iter().all(|g| g.runs.iter().all(Vec::is_empty)) {
        return Err(Error::Empty("the runs have no blocks of episodes".to_owned()));
    }
    Ok(())
}

/// The learning curves of some runs under a title, as one picture.
struct Curves<'a> {
    title: &'a str,
    groups: &'a [CurveGroup],
}

impl Picture for Curves<'_> {
    fn check(&self, size: (u32, u32)) -> Result<()> {
        check(self.groups, size)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, pen: Pen) -> Drawn<DB> {
        draw_curves(root, pen, self.title, self.groups)
    }
}

/// The learning curves of `groups` under `title`, `size` pixels, as RGB.
pub fn curves_rgb(title: &str, groups: &[CurveGroup], size: (u32, u32)) -> Result<Image> {
    picture_rgb(&Curves { title, groups }, size)
}

/// The learning curves as SVG text.
pub fn curves_svg(title: &str, groups: &[CurveGroup], size: (u32, u32)) -> Result<String> {
    picture_svg(&Curves { title, groups }, size)
}

/// Writes the learning curves to `path`, as PNG or SVG by its extension.
pub fn write_curves(path: &Path, title: &str, groups: &[CurveGroup], size: (u32, u32)) -> Result<()> {
    write_picture(path, &Curves { title, groups }, size)
}

/// The largest size up to `size` at which `text` fits in `width` pixels.
pub(crate) fn fitted(text: &str, size: f64, width: f64) -> f64 {
    let w = text_width(text, size);
    if w <= width { size } else { (size * width / w).max(8.0) }
}

fn draw_curves<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pen: Pen,
    title: &str,
    groups: &[CurveGroup],
) -> Drawn<DB> {
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let size = fitted(title, 24.0, f64::from(w) - 40.0);
    pen.write(root, title, ((w / 2) as i32, 22), Label::new(size, INK, HPos::Center))?;
    let (_, body) = root.split_vertically(44);
    let (plots, legend) = body.split_horizontally(body.dim_in_pixel().0.saturating_sub(LEGEND_PX));
    let parts = plots.split_evenly((groups.len(), 1));
    for (area, group) in parts.iter().zip(groups) {
        draw_group(area, pen, group)?;
    }
    draw_legend(&legend, pen, groups)
}

fn draw_group<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, pen: Pen, group: &CurveGroup) -> Drawn<DB> {
    let (w, _) = area.dim_in_pixel();
    let size = fitted(&group.title, 15.0, f64::from(w) - 80.0);
    pen.write(area, &group.title, (72, 8), Label::new(size, MUTED, HPos::Left))?;
    let (_, area) = area.split_vertically(18);
    let stats = curve_stats(&group.runs);
    let x_end = stats.last().map_or(1, |s| s.episodes).max(1) as f64;
    let (top, bottom) = area.split_vertically(area.dim_in_pixel().1 / 2);
    let levels = [(0.8, SUCCESS, true), (group.optimum.as_ref().map_or(f64::NAN, |o| o.success), INK, false)];
    let success =
        Panel { heading: "success, % of the episodes of each block", which: &[0], y_end: 104.0, x_axis: false };
    success.draw(&top, pen, &stats, x_end, &levels)?;
    let worst = stats.iter().flat_map(|s| s.max[1..].iter().copied()).fold(0.0f64, f64::max) * 100.0;
    let y_end = ((worst * 1.08 / 5.0).ceil() * 5.0).clamp(25.0, 100.0);
    let failures = Panel {
        heading: "collision, empty-handed and timeout, % of the episodes of each block",
        which: &[1, 2, 3],
        y_end,
        x_axis: true,
    };
    failures.draw(&bottom, pen, &stats, x_end, &[(0.2, COLLISION, true)])
}

/// One chart of some outcomes.
struct Panel<'a> {
    heading: &'a str,
    /// The outcomes drawn (indices into [`OUTCOMES`]).
    which: &'a [usize],
    /// The top of the y axis, in percent.
    y_end: f64,
    /// Whether to name the x axis under this chart.
    x_axis: bool,
}

impl Panel<'_> {
    /// The outcomes as mean lines over min-max bands, and horizontal reference lines
    /// `(level 0-1, colour, dotted)` (a NaN level is skipped). The axes are drawn
    /// here rather than by plotters' mesh, so that their labels use [`Pen`].
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        pen: Pen,
        stats: &[BlockStats],
        x_end: f64,
        levels: &[(f64, RGBColor, bool)],
    ) -> Drawn<DB> {
        let chart = ChartBuilder::on(area)
            .margin_top(30)
            .margin_right(20)
            .margin_left(8)
            .x_label_area_size(if self.x_axis { 52 } else { 30 })
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..x_end, 0.0..self.y_end)?;
        let plot = chart.plotting_area();
        let grid = RGBColor(228, 228, 228).stroke_width(1);
        let xs = ticks(x_end, 8);
        let ys = ticks(self.y_end, 6);
        for &x in &xs {
            plot.draw(&PathElement::new(vec![(x, 0.0), (x, self.y_end)], grid))?;
            pen.write(plot, &episodes_label(x), (x, 0.0), Label::new(13.0, INK, HPos::Center).offset(0, 14))?;
        }
        for &y in &ys {
            plot.draw(&PathElement::new(vec![(0.0, y), (x_end, y)], grid))?;
            pen.write(plot, &format!("{y:.0}%"), (0.0, y), Label::new(13.0, INK, HPos::Right).offset(-8, 0))?;
        }
        pen.write(plot, self.heading, (0.0, self.y_end), Label::new(14.0, INK, HPos::Left).offset(0, -14))?;
        if self.x_axis {
            let label = Label::new(14.0, INK, HPos::Center).offset(0, 38);
            pen.write(plot, "episodes played (a point per block)", (x_end / 2.0, 0.0), label)?;
        }
        for &k in self.which {
            let colour = COLOURS[k];
            if stats.iter().any(|s| s.runs > 1) {
                let mut band: Vec<(f64, f64)> = stats.iter().map(|s| (s.episodes as f64, 100.0 * s.max[k])).collect();
                band.extend(stats.iter().rev().map(|s| (s.episodes as f64, 100.0 * s.min[k])));
                plot.draw(&Polygon::new(band, colour.mix(0.22).filled()))?;
            }
            let mean: Vec<(f64, f64)> =
                stats.iter().map(|s| (s.episodes as f64, (100.0 * s.mean[k]).min(self.y_end))).collect();
            plot.draw(&PathElement::new(mean, colour.stroke_width(2)))?;
        }
        for &(level, colour, dotted) in levels {
            if level.is_nan() {
                continue;
            }
            let y = 100.0 * level;
            let (dash, gap) = if dotted { (4, 5) } else { (12, 6) };
            for e in DashedLineSeries::new([(0.0, y), (x_end, y)], dash, gap, colour.stroke_width(2)) {
                plot.draw(&e)?;
            }
        }
        plot.draw(&Rectangle::new([(0.0, 0.0), (x_end, self.y_end)], MUTED.stroke_width(1)))?;
        Ok(())
    }
}

/// Round tick values from 0 to `end`, at most about `most` of them: steps of 1, 2,
/// 2.5 or 5 times a power of ten.
fn ticks(end: f64, most: u32) -> Vec<f64> {
    if end <= 0.0 {
        return vec![0.0];
    }
    let raw = end / f64::from(most);
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * power).find(|&s| s >= raw).unwrap_or(10.0 * power);
    let n = (end / step + 1e-9).floor() as u32;
    (0..=n).map(|i| f64::from(i) * step).collect()
}

/// `0`, `250k`, `1M`, `2.5M`.
pub(crate) fn episodes_label(x: f64) -> String {
    if x == 0.0 {
        "0".to_owned()
    } else if x.abs() >= 1e6 {
        format!("{}M", trim(x / 1e6))
    } else if x.abs() >= 1e3 {
        format!("{}k", trim(x / 1e3))
    } else {
        trim(x)
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, pen: Pen, groups: &[CurveGroup]) -> Drawn<DB> {
    let runs = groups.iter().map(|g| g.runs.len()).max().unwrap_or(0);
    let mut entries: Vec<(RGBColor, Swatch, String)> = Vec::new();
    for (k, name) in OUTCOMES.iter().enumerate() {
        entries.push((COLOURS[k], Swatch::Line, (*name).to_owned()));
    }
    if runs > 1 {
        entries.push((MUTED, Swatch::Band, format!("min-max over {runs} runs")));
    }
    let optimum: Vec<&Optimum> = groups.iter().filter_map(|g| g.optimum.as_ref()).collect();
    if let Some(o) = optimum.first() {
        let label = if optimum.len() == 1 {
            format!("optimum success {:.2}%", 100.0 * o.success)
        } else {
            "optimum success".to_owned()
        };
        entries.push((INK, Swatch::Dashed, label));
        entries.push((MUTED, Swatch::None, format!("({})", o.label)));
    }
    entries.push((SUCCESS, Swatch::Dotted, "paper: 80% success".to_owned()));
    entries.push((COLLISION, Swatch::Dotted, "paper: 20% collisions".to_owned()));
    let x = 8;
    let mut y = 70;
    let header = if runs > 1 { format!("mean of {runs} runs, per block") } else { "one run, per block".to_owned() };
    pen.write(area, &header, (x, y), Label::new(15.0, INK, HPos::Left))?;
    y += 30;
    for (colour, swatch, label) in entries {
        match swatch {
            Swatch::Line => {
                area.draw(&PathElement::new(vec![(x, y), (x + 34, y)], colour.stroke_width(3)))?;
            }
            Swatch::Band => {
                area.draw(&Rectangle::new([(x, y - 7), (x + 34, y + 7)], colour.mix(0.25).filled()))?;
            }
            Swatch::Dashed | Swatch::Dotted => {
                let (dash, gap) = if matches!(swatch, Swatch::Dashed) { (10, 5) } else { (4, 5) };
                let mut sx = x;
                while sx < x + 34 {
                    let ex = (sx + dash).min(x + 34);
                    area.draw(&PathElement::new(vec![(sx, y), (ex, y)], colour.stroke_width(2)))?;
                    sx += dash + gap;
                }
            }
            Swatch::None => {}
        }
        let text = if matches!(swatch, Swatch::None) { MUTED } else { INK };
        let size = fitted(&label, 14.0, f64::from(LEGEND_PX) - 60.0);
        pen.write(area, &label, (x + 44, y), Label::new(size, text, HPos::Left))?;
        y += 26;
    }
    Ok(())
}

#[derive(Clone, Copy)]
enum Swatch {
    Line,
    Band,
    Dashed,
    Dotted,
    None,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(episodes: u32, success: u32, collision: u32) -> Block {
        let ends =
            househelper_core::Ends { success, collision, empty_handed: 0, timeout: episodes - success - collision };
        Block { episodes, ends, steps: 0 }
    }

    #[test]
    fn stats_are_over_the_runs_that_reached_a_block() {
        let runs = vec![vec![block(10, 2, 8), block(10, 6, 4)], vec![block(10, 4, 6)]];
        let s = curve_stats(&runs);
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].episodes, s[0].runs), (10, 2));
        assert!((s[0].mean[0] - 0.3).abs() < 1e-12);
        assert_eq!((s[0].min[0], s[0].max[0]), (0.2, 0.4));
        assert_eq!((s[1].episodes, s[1].runs, s[1].mean[1]), (20, 1, 0.4));
    }

    #[test]
    fn ticks_are_round() {
        assert_eq!(ticks(100.0, 6), vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
        assert_eq!(ticks(5e6, 8), vec![0.0, 1e6, 2e6, 3e6, 4e6, 5e6]);
        assert_eq!(ticks(1e6, 8), (0..=5).map(|i| f64::from(i) * 200_000.0).collect::<Vec<_>>());
        assert_eq!(ticks(25.0, 6), vec![0.0, 5.0, 10.0, 15.0, 20.0, 25.0]);
    }

    #[test]
    fn labels_of_episode_counts() {
        assert_eq!(episodes_label(0.0), "0");
        assert_eq!(episodes_label(250_000.0), "250k");
        assert_eq!(episodes_label(2_500_000.0), "2.5M");
        assert_eq!(episodes_label(1_000_000.0), "1M");
    }

    #[test]
    fn nothing_to_draw_is_an_error() {
        let err = curves_rgb("t", &[], (800, 600)).unwrap_err();
        assert!(matches!(err, Error::Empty(_)), "{err}");
        let group = CurveGroup { title: "g".to_owned(), runs: vec![vec![block(10, 5, 5)]], optimum: None };
        assert!(matches!(curves_rgb("t", &[group], (10, 600)), Err(Error::Size { .. })));
    }
}
