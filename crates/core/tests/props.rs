//! Property tests of the layout parser and the house: random layouts are accepted
//! exactly when an independent reading of the rules says they are valid, a house that
//! builds round-trips its states and its TOML, and no text, however broken, panics.

use househelper_core::{DEFAULT_LAYOUT_TOML, FurnitureSpec, House, Layout, StartSpec, Xy};
use proptest::prelude::*;

/// The rules of a valid layout (README "Layout files", SPEC §1-2), written out
/// directly on the grid: `Ok((free cells, ball cells))` when valid, else the message of
/// the first rule it breaks, in the order the house checks them (the size; each piece
/// in turn, its name, then its cells; the start's obstacle keys and the obstacles; the
/// counts of cells; the start's cells outside, on furniture, then shared).
fn oracle(layout: &Layout) -> Result<(usize, usize), String> {
    let (w, h) = (layout.width, layout.height);
    if w < 1 || h < 1 {
        return Err(format!("house size `{w}x{h}` is empty: width and height must be at least 1"));
    }
    if w > 256 || h > 256 {
        return Err(format!("house size `{w}x{h}` is too large: width and height must be at most 256"));
    }
    let inside = |[x, y]: [i64; 2]| (0..w).contains(&x) && (0..h).contains(&y);
    let outside = |what: &str, [x, y]: [i64; 2]| format!("{what} cell `({x},{y})` is outside the {w}x{h} house");
    // The piece on each cell, by its number.
    let mut piece_at: Vec<Option<usize>> = vec![None; (w * h) as usize];
    for (i, piece) in layout.furniture.iter().enumerate() {
        let name = &piece.name;
        if name.trim().is_empty() {
            return Err(format!("furniture number {} has an empty name", i + 1));
        }
        if layout.furniture[..i].iter().any(|p| &p.name == name) {
            return Err(format!("furniture name `{name}` is used twice"));
        }
        if piece.cells.is_empty() {
            return Err(format!("furniture `{name}` has no cells"));
        }
        for &Xy(c) in &piece.cells {
            if !inside(c) {
                return Err(outside(&format!("furniture `{name}`"), c));
            }
            let [x, y] = c;
            match piece_at[(y * w + x) as usize].replace(i) {
                Some(j) if j == i => return Err(format!("furniture `{name}` lists cell `({x},{y})` twice")),
                Some(j) => {
                    let first = &layout.furniture[j].name;
                    return Err(format!("furniture `{first}` and `{name}` overlap at cell `({x},{y})`"));
                }
                None => {}
            }
        }
    }
    let obstacle = match &layout.start {
        None => None,
        Some(s) => match (&s.obstacle, &s.obstacles) {
            (Some(o), None) => Some(*o),
            (None, Some(list)) if list.len() == 1 => Some(list[0]),
            (Some(_), Some(_)) => return Err(start_keys(", not both")),
            (None, None) => return Err(start_keys(", and it gives neither")),
            (None, Some(list)) => return Err(format!("{} obstacles: the oracle reads one", list.len())),
        },
    };
    if let Some(o) = &layout.obstacles {
        // The layouts drawn here give one obstacle, staying put with a probability in [0, 1).
        if let Some(k) = o.count.filter(|&k| k != 1) {
            return Err(format!("{k} obstacles: the oracle reads one"));
        }
        if let Some(p) = o.stay.filter(|p| !(0.0..1.0).contains(p)) {
            return Err(format!("obstacle stay probability `{p}` must be a number in [0, 1)"));
        }
    }
    let furniture = |[x, y]: [i64; 2]| piece_at[(y * w + x) as usize].map(|i| &layout.furniture[i].name);
    let free = |c: [i64; 2]| inside(c) && furniture(c).is_none();
    let ball_cell =
        |[x, y]: [i64; 2]| free([x, y]) || [[x, y - 1], [x, y + 1], [x - 1, y], [x + 1, y]].into_iter().any(free);
    let cells = || (0..h).flat_map(move |y| (0..w).map(move |x| [x, y]));
    let n_free = cells().filter(|&c| free(c)).count();
    let n_ball = cells().filter(|&c| ball_cell(c)).count();
    if n_free < 3 || n_ball < 4 {
        return Err(format!(
            "house has {n_free} free cells and {n_ball} ball cells: a start needs 3 distinct free cells and a ball cell apart from them"
        ));
    }
    if n_free > 4096 {
        return Err(format!(
            "house has {n_free} free cells; at most 4096 are supported (its tables of the obstacles' moves grow with the square of the free cells): a coarser grid"
        ));
    }
    if let (Some(s), Some(Xy(o))) = (&layout.start, obstacle) {
        let [r, hu, b] = [s.robot.0, s.human.0, s.ball.0];
        for (what, c) in [("obstacle", o), ("robot", r), ("human", hu), ("ball", b)] {
            if !inside(c) {
                return Err(outside(what, c));
            }
        }
        let at = |[x, y]: [i64; 2]| format!("`({x},{y})`");
        if !ball_cell(b) {
            let on = furniture(b).unwrap();
            return Err(format!(
                "ball cell {} on furniture `{on}` has no free neighbour: the robot could never reach it",
                at(b)
            ));
        }
        for (what, c) in [("obstacle", o), ("robot", r), ("human", hu)] {
            if let Some(on) = furniture(c) {
                return Err(format!("{what} cell {} is on furniture `{on}`", at(c)));
            }
        }
        for (first, second, a, b) in [
            ("robot", "obstacle", r, o),
            ("robot", "human", r, hu),
            ("obstacle", "human", o, hu),
            ("ball", "robot", b, r),
            ("ball", "human", b, hu),
        ] {
            if a == b {
                return Err(format!("{first} and {second} are both at cell {}", at(a)));
            }
        }
    }
    Ok((n_free, n_ball))
}

/// The refusal of a start that does not give its obstacle once.
fn start_keys(found: &str) -> String {
    format!("the start must give its obstacles once: `obstacle = [x, y]` or `obstacles = [[x, y], ...]`{found}")
}

/// Small layouts, valid or not: sizes from -1 to 6, cells one past every edge,
/// repeated names, empty pieces, starts anywhere.
fn layouts() -> impl Strategy<Value = Layout> {
    (-1i64..=6, -1i64..=6).prop_flat_map(|(w, h)| {
        let cell = (-1..=w.max(0), -1..=h.max(0)).prop_map(|(x, y)| Xy([x, y]));
        // Mostly valid pieces and cells inside, so that a layout is often wrong in
        // just one way.
        let inner = (0..w.max(1), 0..h.max(1)).prop_map(|(x, y)| Xy([x, y]));
        let at = prop_oneof![6 => inner, 1 => cell];
        let name = prop::sample::select(vec!["bed", "sofa", "table", "bed", " "]);
        let piece = (name, prop::collection::vec(at.clone(), 1..4), prop::bool::weighted(0.1)).prop_map(
            |(name, cells, empty)| FurnitureSpec {
                name: name.to_owned(),
                cells: if empty { Vec::new() } else { cells },
                rects: Vec::new(),
            },
        );
        // Often two objects of the start on one cell.
        let start = prop::option::weighted(0.7, (at.clone(), at.clone(), at.clone(), at, 0..8u8)).prop_map(|s| {
            s.map(|(robot, mut obstacle, mut human, mut ball, alias)| {
                match alias {
                    0 => ball = human,
                    1 => ball = robot,
                    2 => ball = obstacle,
                    3 => obstacle = robot,
                    4 => human = obstacle,
                    _ => {}
                }
                StartSpec { robot, obstacle: Some(obstacle), obstacles: None, human, ball, destinations: None }
            })
        });
        (prop::collection::vec(piece, 0..3), start).prop_map(move |(furniture, start)| Layout {
            width: w,
            height: h,
            furniture,
            obstacles: None,
            start,
            map: None,
        })
    })
}

/// Byte-level damage to a text: replace, insert or delete at random places.
#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, u8),
    Insert(usize, u8),
    Delete(usize, usize),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let digit_or_any = prop_oneof![b'0'..=b'9', Just(b'-'), Just(b'['), Just(b']'), Just(b'\n'), any::<u8>()];
    let edit = prop_oneof![
        (any::<usize>(), digit_or_any.clone()).prop_map(|(i, b)| Edit::Replace(i, b)),
        (any::<usize>(), digit_or_any).prop_map(|(i, b)| Edit::Insert(i, b)),
        (any::<usize>(), 1usize..20).prop_map(|(i, n)| Edit::Delete(i, n)),
    ];
    prop::collection::vec(edit, 1..6)
}

fn apply(text: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut out = text.to_vec();
    for e in edits {
        let len = out.len().max(1);
        match *e {
            Edit::Replace(i, b) if !out.is_empty() => out[i % len] = b,
            Edit::Replace(..) => {}
            Edit::Insert(i, b) => out.insert(i % (out.len() + 1), b),
            Edit::Delete(i, n) => {
                let at = i % len;
                out.drain(at.min(out.len())..(at + n).min(out.len()));
            }
        }
    }
    out
}

/// What every house that builds must satisfy: its counts are the oracle's, its states
/// decode and encode back, its valid starts are as many as enumeration finds, and
/// its TOML reads back to the same layout.
fn check_house(house: &House, free: usize, ball: usize) -> Result<(), TestCaseError> {
    prop_assert_eq!(house.grid().free_cells().len(), free);
    prop_assert_eq!(house.grid().ball_cells().len(), ball);
    let mut valid_starts = 0u64;
    for state in 0..house.states().count() as u32 {
        let situation = house.situations().decode(u64::from(state)).unwrap();
        prop_assert_eq!(house.situations().encode(&situation).unwrap(), state);
        let parts = house.states().parts_of(state);
        prop_assert_eq!(house.situations().check_live(&situation).is_ok(), house.situations().is_live(parts));
        valid_starts += u64::from(house.starts().is_valid_start(parts));
    }
    prop_assert_eq!(valid_starts, house.starts().valid_start_count());
    prop_assert!(house.situations().decode(house.states().count() as u64).is_err());
    let again = House::from_toml(&house.to_toml()).unwrap();
    prop_assert_eq!(again.layout(), house.layout());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn a_layout_builds_exactly_when_the_rules_allow(layout in layouts()) {
        let expected = oracle(&layout);
        let built = House::from_layout(layout.clone());
        match (built, expected) {
            (Ok(house), Ok((free, ball))) => check_house(&house, free, ball)?,
            // Refused with the message of the rule it breaks, naming its values.
            (Err(e), Err(reason)) => prop_assert_eq!(e.to_string(), reason, "{:?}", layout),
            (Ok(_), Err(reason)) => prop_assert!(false, "accepted an invalid layout ({}): {:?}", reason, layout),
            (Err(e), Ok(_)) => prop_assert!(false, "refused a valid layout ({}): {:?}", e, layout),
        }
    }

    #[test]
    fn a_layout_reads_back_from_its_toml(layout in layouts()) {
        prop_assert_eq!(Layout::from_toml(&layout.to_toml()).unwrap(), layout);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn random_text_is_an_error_not_a_panic(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        prop_assert!(House::from_toml(&text).is_err());
    }

    #[test]
    fn damaged_default_layouts_build_or_fail_cleanly(edits in edits()) {
        let text = apply(DEFAULT_LAYOUT_TOML.as_bytes(), &edits);
        let Ok(text) = String::from_utf8(text) else { return Ok(()) };
        let Ok(layout) = Layout::from_toml(&text) else { return Ok(()) };
        let expected = oracle(&layout);
        match House::from_layout(layout.clone()) {
            Ok(house) => {
                prop_assert!(expected.is_ok(), "accepted an invalid layout ({:?}): {:?}", expected, layout);
                let again = House::from_toml(&house.to_toml()).unwrap();
                prop_assert_eq!(again.layout(), house.layout());
            }
            Err(e) => prop_assert_eq!(Err(e.to_string()), expected, "{:?}", layout),
        }
    }
}
