//! The colours of the pictures: the objects, the free floor and the furniture.

use plotters::style::RGBColor;

/// The robot (blue).
pub const ROBOT: RGBColor = RGBColor(31, 95, 191);
/// The moving obstacle (red).
pub const OBSTACLE: RGBColor = RGBColor(204, 37, 41);
/// The human (green).
pub const HUMAN: RGBColor = RGBColor(34, 139, 58);
/// The ball (orange).
pub const BALL: RGBColor = RGBColor(255, 140, 0);
/// A free floor cell.
pub const FREE: RGBColor = RGBColor(250, 248, 240);
/// The grid lines.
pub(crate) const GRID: RGBColor = RGBColor(190, 186, 176);
/// Labels and outlines.
pub(crate) const INK: RGBColor = RGBColor(40, 40, 40);
/// Coordinates and secondary text.
pub(crate) const MUTED: RGBColor = RGBColor(110, 110, 110);

/// Light, distinct fills for furniture without a colour of its own.
const SPARE: [RGBColor; 6] = [
    RGBColor(190, 215, 170),
    RGBColor(235, 200, 220),
    RGBColor(200, 210, 160),
    RGBColor(170, 215, 210),
    RGBColor(225, 210, 170),
    RGBColor(205, 195, 235),
];

/// The fill of furniture piece number `index` (its place in the layout) named `name`.
/// The pieces of the default house and walls have fixed colours; others take spare colours
/// by their place in the layout.
pub fn furniture_colour(name: &str, index: usize) -> RGBColor {
    match name.to_ascii_lowercase().as_str() {
        "bed" => RGBColor(196, 178, 226),
        "sofa" => RGBColor(158, 196, 232),
        "stove" => RGBColor(176, 180, 188),
        "table" => RGBColor(222, 190, 140),
        "chair" => RGBColor(186, 146, 104),
        "wall" | "walls" => RGBColor(150, 148, 144),
        _ => SPARE[index % SPARE.len()],
    }
}

/// An ANSI 256-colour background close to [`furniture_colour`], for the text form.
pub(crate) fn furniture_ansi(name: &str, index: usize) -> u8 {
    match name.to_ascii_lowercase().as_str() {
        "bed" => 183,
        "sofa" => 153,
        "stove" => 250,
        "table" => 180,
        "chair" => 137,
        "wall" | "walls" => 246,
        _ => [151, 218, 187, 152, 223, 189][index % 6],
    }
}
