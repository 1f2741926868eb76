//! Occupancy maps in: a ROS `map_server` map (its YAML and its PGM or PNG image) read
//! pixel by pixel and resampled to a house of square cells, with a `[map]` table tying
//! the cells to the map's metres.
//!
//! The rules, in order (docs/layouts.md, "A house from an occupancy map"):
//! 1. Each pixel is free, occupied or unknown, as `map_server` reads it (`trinary`,
//!    `scale` or `raw` mode, `negate`, both thresholds).
//! 2. With a robot radius `R`, occupied space grows by `R`: a pixel becomes occupied
//!    when it overlaps a disk of radius `R` around any point of an occupied pixel.
//! 3. Cells of side `cell` are laid from the map's origin (its lower-left corner); a
//!    cell is free when every pixel it overlaps is free, blocked when one is occupied or
//!    unknown or when it reaches past the image.
//! 4. The house is the smallest rectangle of cells holding every free cell. Its free
//!    cells must form one piece the robot can cross (4-neighbours).
//! 5. Blocked cells split into pieces (8-neighbours): those touching the house's edge,
//!    and those at least 1 m long and on average at most 30 cm thick (a wall between
//!    doorways), are `walls`; each other one is `furniture 1`, `furniture 2`, ... in
//!    reading order of its first cell.

mod cells;
mod error;
mod occupancy;
mod yaml;

pub use cells::{CellGrid, DEFAULT_CELL, FreePiece, Resample, WALL_LENGTH, WALL_THICKNESS, WALLS};
pub use error::MapError;
pub use occupancy::{Occupancy, Pixel};
pub use yaml::{MapFile, Mode};

use std::path::Path;

use househelper_core::{House, Layout};

/// What an import made: the layout (with its `[map]` table) and the counts a user is
/// told.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The house, as a layout whose furniture is written with rectangles.
    pub layout: Layout,
    /// The map's image size, in pixels (columns, rows).
    pub pixels: (u32, u32),
    /// The map's resolution, metres a pixel.
    pub resolution: f64,
    /// Free cells of the house.
    pub free: usize,
    /// Furniture pieces apart from the walls.
    pub furniture: usize,
    /// Free cells blocked by `keep_largest` (0 without it).
    pub dropped: usize,
}

/// Reads the map at `yaml` and resamples it as `how` says; the layout it gives is
/// checked as a house before it is returned. `source` is written as the `[map]`
/// table's `source` (the path as the user gave it).
pub fn import(yaml: &Path, how: &Resample) -> Result<Imported, MapError> {
    how.check()?;
    let file = MapFile::read(yaml)?;
    let occupancy = Occupancy::read(&file)?;
    let grid = CellGrid::new(&occupancy, how)?;
    let (grid, dropped) = grid.one_piece(&occupancy, how.keep_largest)?;
    grid.check_size(&occupancy)?;
    let layout = grid.layout(&occupancy, Some(yaml.to_string_lossy().into_owned()));
    let free = grid.free_count();
    let furniture = layout.furniture.iter().filter(|p| p.name != cells::WALLS).count();
    House::from_layout(layout.clone())?;
    Ok(Imported {
        layout,
        pixels: (occupancy.width, occupancy.height),
        resolution: occupancy.resolution,
        free,
        furniture,
        dropped,
    })
}

/// The map named by a layout's `[map] source`: read relative to the layout file's
/// folder, else the working directory.
pub fn source_path(layout_file: Option<&Path>, source: &str) -> std::path::PathBuf {
    let given = Path::new(source);
    if given.is_relative()
        && let Some(beside) = layout_file.and_then(Path::parent).map(|dir| dir.join(given))
        && beside.exists()
    {
        return beside;
    }
    given.to_path_buf()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_of_the_pixels_size_are_the_example_maps_free_pixels() {
        // At 5 cm, the resolution: a cell a pixel, the house the free pixels' rectangle
        // (too large for a house, so refused by size, with a cell that fits).
        let yaml = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/maps/flat.yaml");
        let map = Occupancy::read(&MapFile::read(&yaml).unwrap()).unwrap();
        let grid = CellGrid::new(&map, &Resample::new(0.05)).unwrap();
        let free = map.pixels.iter().filter(|&&p| p == Pixel::Free).count();
        assert_eq!(grid.free_count(), free);
        // The flat's floor is columns 12..=127 and rows 12..=87 of the image.
        assert_eq!((grid.columns, grid.rows, grid.left, grid.bottom), (116, 76, 12, 12));
        let err = grid.check_size(&map).unwrap_err();
        assert!(matches!(err, MapError::TooLarge { suggest, .. } if suggest > 0.05 && suggest < 0.1), "{err}");
    }
}
