//! Fuzzes the occupancy-map importer: any YAML text, and any image bytes with any cell,
//! inflation and mode, give a layout or an error, never a panic; a layout it gives
//! is a house, or a house's own refusal.
#![no_main]

use std::path::Path;

use househelper_core::House;
use househelper_map::{CellGrid, MapFile, Occupancy, Resample};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let [pick, ratio, rest @ ..] = data else { return };
    if pick % 4 == 0 {
        // The YAML alone.
        if let Ok(text) = std::str::from_utf8(rest) {
            let _ = MapFile::parse(Path::new("fuzz.yaml"), text);
        }
        return;
    }
    let mode = ["trinary", "scale", "raw"][usize::from(pick % 3)];
    let negate = u8::from(pick & 8 != 0);
    let yaml = format!(
        "image: m.pgm\nmode: {mode}\nresolution: 0.05\norigin: [0.5, -1.0, {}]\nnegate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        f64::from(pick >> 4) * 0.1
    );
    let file = MapFile::parse(Path::new("fuzz.yaml"), &yaml).expect("a valid YAML");
    let Ok(map) = Occupancy::decode(rest, &file) else { return };
    if u64::from(map.width) * u64::from(map.height) > 1 << 20 {
        return;
    }
    let how = Resample {
        cell: 0.05 * (1.0 + f64::from(ratio % 16) / 4.0),
        inflate: f64::from(ratio >> 4) * 0.02,
        keep_largest: pick & 2 != 0,
    };
    let Ok(grid) = CellGrid::new(&map, &how) else { return };
    let Ok((grid, _)) = grid.one_piece(&map, how.keep_largest) else { return };
    if grid.check_size(&map).is_err() {
        return;
    }
    let layout = grid.layout(&map, None);
    let free = grid.free_count();
    // Building a large house (its tables of moves) would take most of the time.
    if free > 400 {
        return;
    }
    if let Ok(house) = House::from_layout(layout) {
        assert_eq!(house.free_cells().len(), free, "the house has the grid's free cells");
    }
});
