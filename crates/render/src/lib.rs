//! Pictures of the househelper task, the same in the command line and in Python: the
//! house as a plan (the paper's Figure 1), learning curves per block of episodes (the
//! paper's curves of successes and collisions per 10,000 periods) and replays of one
//! episode, as PNG, SVG, animated GIF or text.
//!
//! Drawing is [plotters](https://docs.rs/plotters) (bitmap and SVG backends), PNG and
//! GIF encoding the `png` and `gif` crates. Text on bitmaps is laid out with
//! `ab_glyph` from the DejaVu Sans font bundled in `fonts/` (also registered with
//! plotters), never a system font, so a fresh machine draws the same pixels; SVG text
//! is left to the viewer.
//!
//! # The API
//! - The house: [`render_rgb`] draws a [`Situation`] (and optional [`Paths`]) into an
//!   RGB [`Image`], `cell_px` pixels a cell: what `HouseEnv.render()` returns as
//!   `rgb_array`. [`scene_rgb`] and [`scene_svg`] draw a [`Scene`] (a situation, paths
//!   and a caption); [`write_scene`] writes one as `.png` or `.svg`.
//!   [`PlanGeometry`] says where each cell lands in the picture.
//! - Policies: [`PolicyMap::new`] is a Q table's greedy action and its value in every
//!   cell the robot can stand on, the others fixed; [`PolicyMap::text`],
//!   [`policy_map_rgb`], [`policy_map_svg`] and [`write_policy_map`] show it.
//! - Text: [`situation_text`] is one situation as a text grid (with ANSI colours or
//!   plain), what `HouseEnv.render()` returns as `ansi`.
//! - Episodes: [`Replay::play`] plays one episode with any core [`Agent`] through
//!   `House::play` and records every situation; [`replay_text`] prints it step by
//!   step, [`write_replay`] writes an animated `.gif` (one frame a step) or the last
//!   frame with the whole paths as `.png` or `.svg`.
//! - Learning curves: [`CurveGroup`] holds the per-block counts of the runs of one
//!   training configuration; [`curve_stats`] reduces them to mean, minimum and maximum
//!   over the runs; [`curves_rgb`], [`curves_svg`] and [`write_curves`] draw them.
//! - The robustness table: [`Robustness`] holds each policy's exact success and
//!   collisions on each walk of one map ([`WalkBars`]); [`robustness_rgb`],
//!   [`robustness_svg`] and [`write_robustness`] draw them as bars.
//! - Encoding: [`Image::to_png`], [`gif_bytes`].
//!
//! ```
//! use househelper_core::House;
//! use househelper_render::{Paths, PlanGeometry, render_rgb};
//!
//! let house = House::default();
//! let start = house.start().unwrap();
//! let image = render_rgb(&house, &start, &Paths::default(), 40).unwrap();
//! let geometry = PlanGeometry::new(&house, 40, false);
//! assert_eq!((image.width, image.height), geometry.size());
//! assert_eq!(image.rgb.len(), (image.width * image.height * 3) as usize);
//! ```
#![deny(missing_docs)]

mod canvas;
mod colours;
mod curves;
mod encode;
mod error;
mod font;
mod geometry;
mod plan;
mod policy_map;
mod replay;
mod robustness;
mod text;
mod underlay;
mod versus;

pub use colours::{BALL, FREE, HUMAN, OBSTACLE, ROBOT, furniture_colour};
pub use curves::{BlockStats, CurveGroup, Optimum, curve_stats, curves_rgb, curves_svg, write_curves};
pub use encode::{Format, Image, gif_bytes};
pub use error::Error;
pub use geometry::PlanGeometry;
pub use plan::{
    Paths, Scene, render_rgb, scene_rgb, scene_rgb_over, scene_svg, scene_svg_over, write_scene, write_scene_over,
};
pub use policy_map::{ARROWS, MapCell, PolicyMap, policy_map_rgb, policy_map_svg, write_policy_map};
pub use replay::{Frame, Replay, write_replay};
pub use robustness::{Robustness, WalkBars, robustness_rgb, robustness_svg, write_robustness};
pub use text::{replay_text, situation_text};
pub use underlay::Underlay;
pub use versus::{HouseColumn, Series, versus_rgb, versus_svg, write_versus};

#[doc(no_inline)]
pub use househelper_core::{Agent, House, Situation};

/// A `Result` whose error is this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests;
