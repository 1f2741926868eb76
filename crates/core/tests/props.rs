//! Property tests of the layout parser and the house: random layouts are accepted
//! exactly when an independent reading of the rules says they are valid, a house that
//! builds round-trips its states and its TOML, and no text, however broken, panics.

use househelper_core::{DEFAULT_LAYOUT_TOML, FurnitureSpec, House, Layout, StartSpec, Xy};
use proptest::prelude::*;

/// The rules of a valid layout (README "Layout files", SPEC §1-2), written out
/// directly on the grid: `Some((free cells, ball cells))` when valid.
fn oracle(layout: &Layout) -> Option<(usize, usize)> {
    let (w, h) = (layout.width, layout.height);
    if !(1..=256).contains(&w) || !(1..=256).contains(&h) {
        return None;
    }
    let inside = |[x, y]: [i64; 2]| (0..w).contains(&x) && (0..h).contains(&y);
    let mut blocked = vec![false; (w * h) as usize];
    for (i, piece) in layout.furniture.iter().enumerate() {
        let named_before = layout.furniture[..i].iter().any(|p| p.name == piece.name);
        if piece.name.trim().is_empty() || named_before || piece.cells.is_empty() {
            return None;
        }
        for &Xy(c) in &piece.cells {
            if !inside(c) || std::mem::replace(&mut blocked[(c[1] * w + c[0]) as usize], true) {
                return None;
            }
        }
    }
    let free = |[x, y]: [i64; 2]| inside([x, y]) && !blocked[(y * w + x) as usize];
    let ball_cell =
        |[x, y]: [i64; 2]| free([x, y]) || [[x, y - 1], [x, y + 1], [x - 1, y], [x + 1, y]].into_iter().any(free);
    let cells = || (0..h).flat_map(move |y| (0..w).map(move |x| [x, y]));
    let n_free = cells().filter(|&c| free(c)).count();
    let n_ball = cells().filter(|&c| inside(c) && ball_cell(c)).count();
    if n_free < 3 || n_ball < 4 || n_free > 4096 {
        return None;
    }
    if let Some(o) = &layout.obstacles {
        // The layouts drawn here give one obstacle, staying put with a probability in [0, 1).
        if o.count.is_some_and(|k| k != 1) || o.stay.is_some_and(|p| !(0.0..1.0).contains(&p)) {
            return None;
        }
    }
    if let Some(s) = &layout.start {
        let obstacle = match (&s.obstacle, &s.obstacles) {
            (Some(o), None) => *o,
            (None, Some(list)) if list.len() == 1 => list[0],
            _ => return None,
        };
        let [r, o, hu, b] = [s.robot.0, obstacle.0, s.human.0, s.ball.0];
        let apart = r != o && r != hu && o != hu && b != r && b != hu;
        if !(free(r) && free(o) && free(hu) && inside(b) && ball_cell(b) && apart) {
            return None;
        }
    }
    Some((n_free, n_ball))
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
    prop_assert_eq!(house.free_cells().len(), free);
    prop_assert_eq!(house.ball_cells().len(), ball);
    let mut valid_starts = 0u64;
    for state in 0..house.state_count() as u32 {
        let situation = house.decode(u64::from(state)).unwrap();
        prop_assert_eq!(house.encode(&situation).unwrap(), state);
        let parts = house.parts_of(state);
        prop_assert_eq!(house.check_live(&situation).is_ok(), house.is_live(parts));
        valid_starts += u64::from(house.is_valid_start(parts));
    }
    prop_assert_eq!(valid_starts, house.valid_start_count());
    prop_assert!(house.decode(house.state_count() as u64).is_err());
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
            (Ok(house), Some((free, ball))) => check_house(&house, free, ball)?,
            (Err(e), None) => prop_assert!(!e.to_string().is_empty()),
            (Ok(_), None) => prop_assert!(false, "accepted an invalid layout: {:?}", layout),
            (Err(e), Some(_)) => prop_assert!(false, "refused a valid layout ({}): {:?}", e, layout),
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
                prop_assert!(expected.is_some(), "accepted an invalid layout: {:?}", layout);
                let again = House::from_toml(&house.to_toml()).unwrap();
                prop_assert_eq!(again.layout(), house.layout());
            }
            Err(e) => prop_assert!(expected.is_none(), "refused a valid layout ({}): {:?}", e, layout),
        }
    }
}
