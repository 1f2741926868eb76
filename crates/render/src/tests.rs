//! The pictures as a person sees them: sizes, colours at known places, the text
//! replay of a fixed seed against its committed snapshot.

use househelper_core::{Action, Cell, End, House, Outcome, Parts, Policy, RunRng, Situation, StartDistribution};
use rand::SeedableRng;

use crate::{
    CurveGroup, FREE, HUMAN, Image, PlanGeometry, ROBOT, Replay, Scene, curves_rgb, furniture_colour, gif_bytes,
    render_rgb, replay_text, scene_rgb, scene_svg,
};

fn rgb(c: plotters::style::RGBColor) -> [u8; 3] {
    [c.0, c.1, c.2]
}

/// The default house with every object on a free cell.
fn free_situation() -> Situation {
    Situation {
        robot: Cell::new(0, 0),
        obstacles: househelper_core::Obstacles::one(Cell::new(5, 1)),
        human: Cell::new(4, 4),
        ball: Some(Cell::new(7, 2)),
    }
}

/// A point in the upper left of a cell, clear of the grid lines, of the labels
/// (centred on a piece) and of the objects' letters.
fn probe(g: &PlanGeometry, cell: Cell) -> (u32, u32) {
    let (x, y) = g.centre(cell);
    let d = (g.cell_px as i32 * 3) / 10;
    ((x - d) as u32, (y - d) as u32)
}

#[test]
fn each_furniture_cell_has_its_piece_colour() {
    let house = House::default();
    let cell_px = 80;
    let image = render_rgb(&house, &free_situation(), &crate::Paths::default(), cell_px).unwrap();
    let g = PlanGeometry::new(&house, cell_px, false);
    assert_eq!((image.width, image.height), g.size());
    for (i, piece) in house.layout().furniture.iter().enumerate() {
        for xy in &piece.cells {
            let cell = Cell::new(xy.0[0] as u32, xy.0[1] as u32);
            let (x, y) = probe(&g, cell);
            assert_eq!(image.pixel(x, y), rgb(furniture_colour(&piece.name, i)), "{} at {cell}", piece.name);
        }
    }
    let (x, y) = probe(&g, Cell::new(3, 3));
    assert_eq!(image.pixel(x, y), rgb(FREE));
    // The robot is a blue square, the human a green disc.
    let (cx, cy) = g.centre(Cell::new(0, 0));
    assert_eq!(image.pixel((cx - 16) as u32, (cy - 16) as u32), rgb(ROBOT));
    let (hx, hy) = g.centre(Cell::new(4, 4));
    assert_eq!(image.pixel((hx - 14) as u32, (hy - 14) as u32), rgb(HUMAN));
}

#[test]
fn an_obstacles_heading_is_an_arrowhead_on_its_rim() {
    // SPEC §10: the obstacle at (5, 1) last moved left; the red arrowhead stands
    // outside its disc on the left, and on no other side.
    let house = House::default();
    let cell_px = 80;
    let g = PlanGeometry::new(&house, cell_px, false);
    let (cx, cy) = g.centre(Cell::new(5, 1));
    let rim = (cell_px as i32) * 3 / 10;
    let outside = |dx: i32, dy: i32| ((cx + dx * (rim * 6 / 5)) as u32, (cy + dy * (rim * 6 / 5)) as u32);
    let mut s = free_situation();
    let plain = render_rgb(&house, &s, &crate::Paths::default(), cell_px).unwrap();
    s.obstacles = househelper_core::Obstacles::with_headings(&[Cell::new(5, 1)], &[Some(Action::Left)]).unwrap();
    let headed = render_rgb(&house, &s, &crate::Paths::default(), cell_px).unwrap();
    let (lx, ly) = outside(-1, 0);
    assert_eq!(headed.pixel(lx, ly), rgb(crate::colours::OBSTACLE));
    assert_eq!(plain.pixel(lx, ly), rgb(FREE), "no heading, no arrowhead");
    for (dx, dy) in [(1, 0), (0, -1), (0, 1)] {
        let (x, y) = outside(dx, dy);
        assert_eq!(headed.pixel(x, y), plain.pixel(x, y), "side ({dx}, {dy})");
    }
}

#[test]
fn the_goal_walks_destinations_are_marked_in_their_cells() {
    // SPEC §10: each destination's cell carries a diamond in its top-right corner; a
    // house of the same map with the random walk has none there.
    let map = "width = 4\nheight = 3\n";
    let goal =
        House::from_toml(&format!("{map}[obstacles]\nwalk = 'goal'\ndestinations = [[0, 0], [3, 2]]\n")).unwrap();
    let random = House::from_toml(map).unwrap();
    let s = Situation {
        robot: Cell::new(1, 1),
        obstacles: househelper_core::Obstacles::one(Cell::new(2, 1)),
        human: Cell::new(0, 2),
        ball: Some(Cell::new(3, 0)),
    };
    let cell_px = 80;
    let g = PlanGeometry::new(&goal, cell_px, false);
    let marked = render_rgb(&goal, &s, &crate::Paths::default(), cell_px).unwrap();
    let plain = render_rgb(&random, &s, &crate::Paths::default(), cell_px).unwrap();
    for cell in [Cell::new(0, 0), Cell::new(3, 2), Cell::new(1, 2)] {
        let (x0, y0) = g.corner(cell);
        // Inside the diamond, beside its number.
        let (x, y) = ((x0 + g.f(0.8) + g.f(0.15) / 2) as u32, (y0 + g.f(0.2)) as u32);
        assert_eq!(plain.pixel(x, y), rgb(FREE), "{cell:?}");
        let destination = cell != Cell::new(1, 2);
        assert_eq!(marked.pixel(x, y) != rgb(FREE), destination, "{cell:?}");
    }
}

#[test]
fn the_plan_keeps_its_size_and_scales_with_the_cell() {
    let house = House::default();
    let s = free_situation();
    let small = render_rgb(&house, &s, &crate::Paths::default(), 20).unwrap();
    assert_eq!((small.width, small.height), PlanGeometry::new(&house, 20, false).size());
    let held = Situation { ball: None, ..s };
    let other = render_rgb(&house, &held, &crate::Paths::default(), 20).unwrap();
    assert_eq!((other.width, other.height), (small.width, small.height), "rgb_array frames share one size");
    assert_ne!(other.rgb, small.rgb);
    let corridor = House::from_toml("width = 5\nheight = 1\n").unwrap();
    let s = Situation {
        robot: Cell::new(0, 0),
        obstacles: househelper_core::Obstacles::one(Cell::new(1, 0)),
        human: Cell::new(2, 0),
        ball: None,
    };
    let image = render_rgb(&corridor, &s, &crate::Paths::default(), 40).unwrap();
    assert_eq!((image.width, image.height), PlanGeometry::new(&corridor, 40, false).size());
}

#[test]
fn png_and_svg_encode_the_plan() {
    let house = House::default();
    let scene = Scene { situation: free_situation(), paths: crate::Paths::default(), caption: Some("t".into()) };
    let image = scene_rgb(&house, &scene, 40).unwrap();
    let decoded = decode_png(&image.to_png().unwrap());
    assert_eq!(decoded, image);
    let svg = scene_svg(&house, &scene, 40).unwrap();
    let (w, h) = PlanGeometry::new(&house, 40, true).size();
    assert!(svg.starts_with("<svg"), "{}", &svg[..60]);
    assert!(svg.contains(&format!("width=\"{w}\" height=\"{h}\"")), "{}", &svg[..200]);
    for name in ["bed", "sofa", "stove", "table", "chair"] {
        assert!(svg.contains(&format!(">\n{name}\n</text>")), "no label {name}");
    }
}

pub(crate) fn decode_png(bytes: &[u8]) -> Image {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    rgb.truncate(info.buffer_size());
    Image { width: info.width, height: info.height, rgb }
}

/// Walks to the ball (columns first), then to the human: a fixed policy for the
/// snapshot that needs no training and no solver.
fn walker(house: &House) -> impl FnMut(&mut RunRng, u32, Parts) -> Action + '_ {
    move |_, _, p| {
        let s = house.situations().situation(p);
        let goal = s.ball.unwrap_or(s.human);
        if goal.x > s.robot.x {
            Action::Right
        } else if goal.x < s.robot.x {
            Action::Left
        } else if goal.y > s.robot.y {
            Action::Down
        } else {
            Action::Up
        }
    }
}

fn seeded_replay(house: &House, seed: u64) -> Replay {
    let mut rng = RunRng::seed_from_u64(seed);
    let start = StartDistribution::Uniform.sample(house, &mut rng);
    Replay::play(house, start, 100, &mut rng, &mut Policy(walker(house)))
}

#[test]
fn the_text_replay_of_seed_3_matches_its_snapshot() {
    let house = House::default();
    let replay = seeded_replay(&house, 3);
    let text = replay_text(&house, &replay, false);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/replay_seed_3.txt");
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(path, &text).unwrap();
    }
    let snapshot = std::fs::read_to_string(path).expect("the committed snapshot");
    assert_eq!(text, snapshot, "the replay changed; rerun with UPDATE_SNAPSHOTS=1 if that is intended");
    assert!(!text.contains('\x1b'));
    let ansi = replay_text(&house, &replay, true);
    assert!(ansi.contains("\x1b[1;34mR\x1b[0m"));
    // Same lines once the colours are taken out.
    assert_eq!(strip_ansi(&ansi), text);
}

fn strip_ansi(s: &str) -> String {
    let mut out = String::new();
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '\x1b' {
            for d in chars.by_ref() {
                if d == 'm' {
                    break;
                }
            }
        } else {
            out.push(c);
        }
    }
    out
}

#[test]
fn a_gif_has_a_frame_per_step() {
    let house = House::default();
    let replay = seeded_replay(&house, 3);
    let frames: Vec<Image> =
        (0..replay.frames.len()).map(|i| scene_rgb(&house, &replay.scene(i), 24).unwrap()).collect();
    let bytes = gif_bytes(&frames, 50, 300).unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::io::Cursor::new(bytes)).unwrap();
    let (w, h) = PlanGeometry::new(&house, 24, true).size();
    assert_eq!((u32::from(decoder.width()), u32::from(decoder.height())), (w, h));
    let mut count = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((u32::from(frame.width), u32::from(frame.height)), (w, h));
        count += 1;
    }
    assert_eq!(count, replay.frames.len());
    assert_eq!(replay.frames.len() as u32, replay.steps() + 1);
    assert_eq!(replay.end, End::Outcome(Outcome::Success), "the snapshot's episode succeeds");
}

#[test]
fn curves_draw_at_the_size_asked() {
    let block = househelper_core::Block {
        episodes: 100,
        ends: househelper_core::Ends { success: 60, collision: 30, empty_handed: 5, timeout: 5 },
        steps: 900,
    };
    let group = CurveGroup { title: "test".to_owned(), runs: vec![vec![block; 5], vec![block; 4]], optimum: None };
    let image = curves_rgb("curves", &[group], (640, 480)).unwrap();
    assert_eq!((image.width, image.height), (640, 480));
    assert!(image.rgb.chunks(3).any(|p| p == [0, 128, 64]), "the success line is drawn");
}

/// Every label of an SVG picture as a box `(x0, y0, x1, y1)` with its text: measured
/// with the bundled font at its size, placed by its anchor, centred on its `y`.
fn text_boxes(svg: &str) -> Vec<(String, [f64; 4])> {
    let attr = |tag: &str, name: &str| -> Option<String> {
        let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
        Some(tag[at..at + tag[at..].find('"')?].to_owned())
    };
    let mut boxes = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find("<text ") {
        let open_end = start + rest[start..].find('>').expect("a text tag closes");
        let tag = &rest[start..open_end];
        let close = open_end + rest[open_end..].find("</text>").expect("a text element ends");
        let text = rest[open_end + 1..close].trim().to_owned();
        let num =
            |name| attr(tag, name).and_then(|v| v.parse::<f64>().ok()).unwrap_or_else(|| panic!("{name} in {tag}"));
        let (x, y, size) = (num("x"), num("y"), num("font-size"));
        let width = crate::font::text_width(&text, size);
        let x0 = match attr(tag, "text-anchor").as_deref() {
            Some("middle") => x - width / 2.0,
            Some("end") => x - width,
            _ => x,
        };
        boxes.push((text, [x0, y - size * 0.45, x0 + width, y + size * 0.45]));
        rest = &rest[close..];
    }
    boxes
}

/// The first two labels whose boxes overlap, if any.
fn overlapping(boxes: &[(String, [f64; 4])]) -> Option<(String, String)> {
    for (i, (a, p)) in boxes.iter().enumerate() {
        for (b, q) in &boxes[i + 1..] {
            if p[0] < q[2] && q[0] < p[2] && p[1] < q[3] && q[1] < p[3] {
                return Some((format!("{a:?} {p:?}"), format!("{b:?} {q:?}")));
            }
        }
    }
    None
}

#[test]
fn the_flats_labels_never_overlap_at_any_size() {
    let flat = House::from_toml(include_str!("../../core/layouts/flat-60x40.toml")).unwrap();
    labels_never_overlap(&flat);
    // The example map's flat: sixteen pieces, long names, some of one cell.
    let yaml = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/maps/flat.yaml");
    let imported = househelper_map::import(&yaml, &househelper_map::Resample::new(0.1)).unwrap();
    labels_never_overlap(&House::from_layout(imported.layout).unwrap());
}

/// Every label of a plan of `flat` (with paths and a caption, so the whole legend) at
/// 16, 24 and 80 px a cell lies inside the picture, clear of every other; each piece's
/// name is drawn once.
fn labels_never_overlap(flat: &House) {
    let s = Situation {
        robot: Cell::new(2, 2),
        obstacles: househelper_core::Obstacles::one(Cell::new(30, 30)),
        human: Cell::new(50, 30),
        ball: Some(Cell::new(8, 20)),
    };
    let s = Situation { obstacles: flat.start().map_or(s.obstacles, |st| st.obstacles), ..s };
    let paths = crate::Paths {
        robot: vec![Cell::new(2, 2), Cell::new(2, 3)],
        obstacle: vec![Cell::new(30, 30), Cell::new(31, 30)],
        ball_start: None,
    };
    for cell_px in [16, 24, 80] {
        let scene = Scene { situation: s, paths: paths.clone(), caption: Some("a caption".to_owned()) };
        let svg = scene_svg(flat, &scene, cell_px).unwrap();
        let boxes = text_boxes(&svg);
        // The coordinates (60 + 40), a name a piece, the legend's words, the caption.
        assert!(boxes.len() >= 100 + flat.layout().furniture.len() + 6, "{} labels", boxes.len());
        for piece in &flat.layout().furniture {
            let drawn = boxes.iter().filter(|(t, _)| *t == piece.name).count();
            assert_eq!(drawn, 1, "{} is labelled {drawn} times at {cell_px} px", piece.name);
        }
        let g = PlanGeometry::new(flat, cell_px, true);
        let (w, h) = g.size();
        for (text, b) in &boxes {
            assert!(
                b[0] >= 0.0 && b[1] >= 0.0 && b[2] <= f64::from(w) && b[3] <= f64::from(h),
                "{text:?} {b:?} outside {w} x {h}"
            );
        }
        assert_eq!(overlapping(&boxes), None, "at {cell_px} px a cell");
    }
}
