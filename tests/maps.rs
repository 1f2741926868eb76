//! Occupancy maps in, end to end: `layout --from-map` on the example flat against the
//! resampling rule computed here from the image's bytes, the `[map]` table's metres,
//! each bad map refused by name, and `render --underlay`.

use std::path::{Path, PathBuf};

use househelper_core::{House, Layout};

use crate::common::{assert_fails, househelper, succeeds};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/maps").join(name)
}

/// The example flat's pixels as `map_server` reads them with its YAML's thresholds
/// (trinary, not negated): `Some(true)` free, `Some(false)` occupied, `None` unknown;
/// rows from the image's top.
fn pixels() -> (usize, usize, Vec<Option<bool>>) {
    let bytes = std::fs::read(example("flat.pgm")).unwrap();
    // "P5\n140 100\n255\n": three header lines, then one byte a pixel.
    let mut lines = 0;
    let start = bytes.iter().position(|&b| {
        lines += usize::from(b == b'\n');
        lines == 3
    });
    let header = String::from_utf8_lossy(&bytes[..start.unwrap()]).into_owned();
    let numbers: Vec<usize> = header.split_whitespace().skip(1).map(|n| n.parse().unwrap()).collect();
    let (w, h) = (numbers[0], numbers[1]);
    let values = &bytes[start.unwrap() + 1..];
    assert_eq!(values.len(), w * h);
    let class = values
        .iter()
        .map(|&v| {
            let occ = 1.0 - f64::from(v) / 255.0;
            if occ > 0.65 {
                Some(false)
            } else if occ < 0.196 {
                Some(true)
            } else {
                None
            }
        })
        .collect();
    (w, h, class)
}

/// The rule, written out for cells of `k` pixels that divide the image: a cell is free
/// when all its pixels are, cells laid from the image's lower-left corner, the house
/// the rectangle of the free cells. Free cells row by row from the top, the columns
/// and rows, and the rectangle's lower-left cell counted from the image's.
fn expected(k: usize) -> (Vec<bool>, usize, usize, (usize, usize)) {
    let (w, h, px) = pixels();
    let (cw, ch) = (w / k, h / k);
    assert_eq!((cw * k, ch * k), (w, h), "the cells divide the image");
    // Cell row 0 is the top one, as the image's rows.
    let free = |x: usize, y: usize| (0..k).all(|j| (0..k).all(|i| px[(y * k + j) * w + x * k + i] == Some(true)));
    let ys: Vec<usize> = (0..ch).filter(|&y| (0..cw).any(|x| free(x, y))).collect();
    let xs: Vec<usize> = (0..cw).filter(|&x| (0..ch).any(|y| free(x, y))).collect();
    let (x0, x1, y0, y1) = (xs[0], *xs.last().unwrap(), ys[0], *ys.last().unwrap());
    let cells = (y0..=y1).flat_map(|y| (x0..=x1).map(move |x| (x, y))).map(|(x, y)| free(x, y)).collect();
    (cells, x1 - x0 + 1, y1 - y0 + 1, (x0, ch - 1 - y1))
}

/// The example flat imported at `cell` metres.
fn imported(cell: &str) -> Layout {
    let yaml = example("flat.yaml");
    let o = succeeds(&["layout", "--from-map", yaml.to_str().unwrap(), "--cell", cell]);
    Layout::from_toml(&String::from_utf8(o.stdout).unwrap()).unwrap()
}

/// The sizes of the pieces of free cells (4-neighbours), largest first.
fn pieces(free: &[bool], columns: usize) -> Vec<usize> {
    let mut seen = vec![false; free.len()];
    let mut sizes = Vec::new();
    for start in 0..free.len() {
        if !free[start] || seen[start] {
            continue;
        }
        let (mut stack, mut n) = (vec![start], 0);
        seen[start] = true;
        while let Some(i) = stack.pop() {
            n += 1;
            let (x, y) = (i % columns, i / columns);
            let mut near = vec![];
            if x > 0 {
                near.push(i - 1);
            }
            if x + 1 < columns {
                near.push(i + 1);
            }
            if y > 0 {
                near.push(i - columns);
            }
            if i + columns < free.len() {
                near.push(i + columns);
            }
            for j in near {
                if free[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        sizes.push(n);
    }
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    sizes
}

#[test]
fn the_example_flat_is_imported_by_the_resampling_rule() {
    for (cell, k) in [("0.1", 2), ("0.2", 4)] {
        let layout = imported(cell);
        let (free, columns, rows, (left, bottom)) = expected(k);
        assert_eq!(pieces(&free, columns).len(), 1, "at {cell} m the flat is one piece");
        assert_eq!((layout.width, layout.height), (columns as i64, rows as i64), "at {cell} m");
        let house = House::from_layout(layout.clone()).unwrap();
        let got: Vec<bool> = (0..rows as u32)
            .flat_map(|y| (0..columns as u32).map(move |x| (x, y)))
            .map(|(x, y)| house.grid().furniture_at(househelper_core::Cell::new(x, y)).is_none())
            .collect();
        assert_eq!(got, free, "the free cells at {cell} m");
        // The [map] table: the house's lower-left corner, `left` and `bottom` cells from
        // the image's at (-1.2, -0.8) m.
        let map = layout.map.as_ref().unwrap();
        let c: f64 = cell.parse().unwrap();
        assert_eq!(map.cell, c);
        assert!((map.origin[0] - (-1.2 + left as f64 * c)).abs() < 1e-9, "{map:?}");
        assert!((map.origin[1] - (-0.8 + bottom as f64 * c)).abs() < 1e-9, "{map:?}");
        assert_eq!(map.source.as_deref(), Some(example("flat.yaml").to_str().unwrap()));
        // Walls first, then the furniture numbered in reading order.
        let names: Vec<&str> = layout.furniture.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names[0], "walls");
        for (i, name) in names[1..].iter().enumerate() {
            assert_eq!(*name, format!("furniture {}", i + 1));
        }
    }
    // At 10 cm: 1,522 free cells in 58 x 38; walls and 9 pieces (sofa, wardrobe, bed,
    // coffee table, the laser's speck, counter, dining table with its chairs, the
    // unseen mirror, bath); at 20 cm 311 free cells in 29 x 19.
    let layout = imported("0.1");
    let house = House::from_layout(layout.clone()).unwrap();
    assert_eq!(
        (layout.width, layout.height, house.grid().free_cells().len(), layout.furniture.len()),
        (58, 38, 1522, 10)
    );
    assert_eq!(House::from_layout(imported("0.2")).unwrap().grid().free_cells().len(), 311);
    // `layout FILE --obstacles 2` on the printed house keeps its rectangles and map.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("flat.toml");
    std::fs::write(&file, layout.to_toml()).unwrap();
    let o = succeeds(&["layout", file.to_str().unwrap(), "--obstacles", "2"]);
    let two = Layout::from_toml(&String::from_utf8(o.stdout).unwrap()).unwrap();
    assert_eq!((two.obstacles.unwrap().count, two.map, two.furniture), (Some(2), layout.map, layout.furniture));
}

#[test]
fn a_map_too_fine_for_a_house_names_a_cell_that_fits() {
    let yaml = example("flat.yaml");
    let o = househelper(&["layout", "--from-map", yaml.to_str().unwrap(), "--cell", "0.05"]);
    assert_fails(&o, "at --cell 0.05 m the house is 116 x 76 cells with");
    assert!(o.stdout.is_empty(), "nothing printed");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let suggest = err.split("try --cell ").nth(1).unwrap().trim();
    succeeds(&["layout", "--from-map", yaml.to_str().unwrap(), "--cell", suggest]);
}

#[test]
fn a_points_metres_come_back_to_its_cell_within_half_a_cell() {
    // The layout alone ties cells to metres: a cell's centre, from the [map] table,
    // goes back to the same cell by the same table.
    let layout = imported("0.1");
    let map = layout.map.clone().unwrap();
    let h = layout.height;
    let centre = |x: i64, y: i64| {
        [map.origin[0] + (x as f64 + 0.5) * map.cell, map.origin[1] + ((h - 1 - y) as f64 + 0.5) * map.cell]
    };
    // The pixel at image column 30, row 20 (a sofa pixel: the sofa spans columns 14-53
    // and rows 14-29) is at (-1.2 + 30.5 * 0.05, -0.8 + (100 - 20.5) * 0.05) m.
    let (px, py) = (-1.2 + 30.5 * 0.05, -0.8 + 79.5 * 0.05);
    let x = ((px - map.origin[0]) / map.cell).floor() as i64;
    let y = h - 1 - ((py - map.origin[1]) / map.cell).floor() as i64;
    let house = House::from_layout(layout).unwrap();
    let cell = househelper_core::Cell::new(x as u32, y as u32);
    assert_eq!(house.grid().furniture_at(cell), Some("furniture 1"), "the sofa's cell {cell}");
    let [cx, cy] = centre(x, y);
    assert!((cx - px).abs() <= 0.05 + 1e-9 && (cy - py).abs() <= 0.05 + 1e-9, "({cx}, {cy}) vs ({px}, {py})");
}

/// An image file to write beside a map's YAML: its name and bytes.
type Image<'a> = Option<(&'a str, &'a [u8])>;

/// A folder with the example map's image and a YAML of `text`, with `image` naming the
/// image file `image` (copied from the example or written as given).
fn bad_map(text: &str, image: Image) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(example("flat.pgm"), dir.path().join("flat.pgm")).unwrap();
    if let Some((name, bytes)) = image {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    let yaml = dir.path().join("map.yaml");
    std::fs::write(&yaml, text).unwrap();
    (dir, yaml)
}

#[test]
fn bad_maps_are_refused_by_name_and_nothing_is_printed() {
    let good = std::fs::read_to_string(example("flat.yaml")).unwrap();
    // Two rooms with no door: free space in two pieces.
    let mut split = b"P5\n12 5\n255\n".to_vec();
    for y in 0..5 {
        for x in 0..12 {
            split.push(if y == 0 || y == 4 || x == 0 || x == 11 || x == 6 { 0 } else { 254 });
        }
    }
    let cases: Vec<(String, Image, &[&str], &str)> = vec![
        (good.replace("flat.pgm", "gone.pgm"), None, &[], "gone.pgm"),
        (
            good.replace("flat.pgm", "map.gif"),
            Some(("map.gif", b"GIF89a\x01\x00\x01\x00\x00\x00\x00;")),
            &[],
            "not PGM or PNG",
        ),
        (good.replace("resolution: 0.05\n", ""), None, &[], "`resolution` is missing"),
        (good.replace("resolution: 0.05", "resolution: -0.05"), None, &[], "`resolution` = -0.05"),
        (good.replace("free_thresh: 0.196", "free_thresh: 0.9"), None, &[], "out of order"),
        (good.clone(), None, &["--cell", "0.02"], "finer than the map's resolution of 0.05 m"),
        (
            good.replace("flat.pgm", "split.pgm"),
            Some(("split.pgm", &split)),
            &["--cell", "0.05"],
            "falls apart into 2 pieces",
        ),
        (good.clone(), None, &["--cell", "0.05"], "a house has at most 256 cells a side and 4096 free cells"),
        (good.clone(), None, &["--inflate", "-1"], "--inflate -1"),
    ];
    for (text, image, flags, said) in cases {
        let (_dir, yaml) = bad_map(&text, image);
        let mut args = vec!["layout", "--from-map", yaml.to_str().unwrap()];
        args.extend(flags);
        let o = househelper(&args);
        assert_fails(&o, said);
        assert!(o.stdout.is_empty(), "{said}: nothing printed");
    }
    // The map's flags without a map.
    let o = househelper(&["layout", "--default", "--cell", "0.2"]);
    assert_fails(&o, "are for --from-map");
    // The split map with --keep-largest: the left room, the right one blocked.
    let (_dir, yaml) = bad_map(&good.replace("flat.pgm", "split.pgm"), Some(("split.pgm", &split)));
    let o = succeeds(&["layout", "--from-map", yaml.to_str().unwrap(), "--cell", "0.05", "--keep-largest"]);
    let layout = Layout::from_toml(&String::from_utf8(o.stdout).unwrap()).unwrap();
    assert_eq!((layout.width, layout.height), (5, 3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("12 free cell(s) apart from the largest piece blocked"));
}

#[test]
fn the_map_is_drawn_under_the_house() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = example("flat.yaml");
    let o = househelper(&["layout", "--from-map", yaml.to_str().unwrap()]);
    let layout = dir.path().join("flat.toml");
    std::fs::write(&layout, &o.stdout).unwrap();
    let situation = ["--robot", "0,0", "--obstacle", "4,0", "--human", "8,0", "--ball", "12,0"];
    let (plain, over) = (dir.path().join("plain.png"), dir.path().join("over.png"));
    for (out, extra) in [(&plain, &[][..]), (&over, &["--underlay"][..])] {
        let mut args = vec!["render", "--layout", layout.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend(situation);
        args.extend(extra);
        succeeds(&args);
    }
    let (a, b) = (std::fs::read(&plain).unwrap(), std::fs::read(&over).unwrap());
    assert_ne!(a, b, "the map's pixels show");
    // A layout with no [map] table is refused with the way to get one.
    let o = househelper(&[
        "render",
        "--out",
        dir.path().join("x.png").to_str().unwrap(),
        "--layout",
        concat!(env!("CARGO_MANIFEST_DIR"), "/crates/core/layouts/studio.toml"),
        "--underlay",
    ]);
    assert_fails(&o, "has no [map] table");
}
