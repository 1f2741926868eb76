//! The house: a checked layout and every table a step needs (the free and ball cells,
//! the robot's and the obstacles' moves, grasping). The obstacles' sets are in
//! `obstacles.rs`, situations and the dense state index in `state.rs`, the house as
//! text in `text.rs`.

use crate::Cell;
use crate::ObstaclesSpec;
use crate::dynamics::walks::HouseWalk;
use crate::world::body::{Body, check_body};
use crate::world::grid::{Grid, check_cell};
use crate::world::index::StateIndex;
use crate::world::sets::{Sets, courses_per_set};
use crate::{DEFAULT_LAYOUT_TOML, Layout, MapSpec, StartSpec, Xy};
use crate::{Error, Obstacles, Parts, Result, Situation};

/// Largest width or height accepted.
pub const MAX_SIDE: u32 = 256;

pub use crate::world::grid::MAX_FREE_CELLS;

use crate::world::moves::MoveTable;
use crate::world::sets::MAX_CONFIGS;

/// A checked house with its precomputed tables. Build it once; it is immutable.
#[derive(Debug, Clone)]
pub struct House {
    pub(crate) layout: Layout,
    /// The cells, their indices and the robot's moves.
    pub(crate) grid: Grid,
    /// Per `human * free + obstacle`: the obstacle's moves.
    pub(crate) obstacle_moves: MoveTable,
    /// The obstacles' number `K` and the ranks of their configurations (SPEC §9, §10).
    pub(crate) sets: Sets,
    /// The dense state index and its slices (SPEC §2).
    pub(crate) states: StateIndex,
    /// How the obstacles move in their turns (SPEC §9, §10).
    pub(crate) walk: HouseWalk,
    /// The obstacles' bodies and pace (SPEC §11).
    pub(crate) body: Body,
    pub(crate) start: Option<Parts>,
    /// Whether the start's destinations are the layout's own (else each is drawn
    /// uniformly among those not on the human's cell: SPEC §10).
    pub(crate) start_fixed: bool,
}

impl Default for House {
    /// The default house of SPEC §1 (the paper's Table 1) with the Table 1 start.
    fn default() -> Self {
        House::from_toml(DEFAULT_LAYOUT_TOML).expect("the shipped default layout is valid")
    }
}

impl House {
    /// Reads and checks layout TOML.
    pub fn from_toml(text: &str) -> Result<House> {
        House::from_layout(Layout::from_toml(text)?)
    }

    /// This house refined by `r` (SPEC §9, [`Layout::refine`]): every cell becomes
    /// `r x r` cells, the start's objects go to `(r*x, r*y)`. A start whose refined ball
    /// cell is furniture with no free neighbour is refused with that reason.
    pub fn refine(&self, r: u32) -> Result<House> {
        let layout = self.layout.refine(r)?;
        let ball = layout.start.as_ref().map(|s| s.ball);
        House::from_layout(layout).map_err(|e| match (e, ball) {
            (Error::BallUnreachable { cell, furniture }, Some(Xy([x, y])))
                if (i64::from(cell.x), i64::from(cell.y)) == (x, y) =>
            {
                Error::RefinedBallUnreachable { r, cell, furniture }
            }
            (e, _) => e,
        })
    }

    /// Checks a layout and builds the house. Every problem is an [`Error`] naming it.
    pub fn from_layout(mut layout: Layout) -> Result<House> {
        let (width, height) = check_size(layout.width, layout.height)?;
        if let Some(map) = &layout.map {
            check_map(map)?;
        }
        expand_rects(&mut layout, width, height)?;
        let cells = (width * height) as usize;
        // Piece numbers must stay below `u16::MAX`, the free-cell mark. More pieces than
        // cells fail below anyway (overlap, or no free cell left), with the real reason.
        let max_pieces = usize::from(u16::MAX - 1);
        if layout.furniture.len() > max_pieces {
            return Err(Error::TooManyPieces { pieces: layout.furniture.len(), max: max_pieces });
        }
        let mut furniture_at = vec![u16::MAX; cells];
        let mut names = std::collections::HashSet::with_capacity(layout.furniture.len());
        for (i, piece) in layout.furniture.iter().enumerate() {
            if piece.name.trim().is_empty() {
                return Err(Error::EmptyName { index: i + 1 });
            }
            if !names.insert(piece.name.as_str()) {
                return Err(Error::DuplicateName { name: piece.name.clone() });
            }
            if piece.cells.is_empty() {
                return Err(Error::EmptyFurniture { name: piece.name.clone() });
            }
            for &Xy([x, y]) in &piece.cells {
                let what = format!("furniture `{}`", piece.name);
                let cell = check_cell(&what, x, y, width, height)?;
                let slot = &mut furniture_at[(cell.y * width + cell.x) as usize];
                if *slot == i as u16 {
                    return Err(Error::DuplicateCell { name: piece.name.clone(), cell });
                }
                if *slot != u16::MAX {
                    return Err(Error::FurnitureOverlap {
                        first: layout.furniture[*slot as usize].name.clone(),
                        second: piece.name.clone(),
                        cell,
                    });
                }
                *slot = i as u16;
            }
        }

        let names = layout.furniture.iter().map(|piece| piece.name.clone()).collect();
        let mut house = House {
            layout,
            grid: Grid::new(width, height, furniture_at, names),
            obstacle_moves: MoveTable::default(),
            sets: Sets::new(1, 0, false, 1),
            states: StateIndex::new(0, 0, 0),
            walk: HouseWalk::default(),
            body: Body::unit(),
            start: None,
            start_fixed: true,
        };
        let obstacles = check_obstacles(&house)?;
        let spec = house.layout.obstacles.clone().unwrap_or_default();
        // The walk's kind and numbers first: its courses count in the index's size.
        house.walk = HouseWalk::from_spec(&spec)?;
        let (size, pace) = check_body(&spec)?;
        let heading_radix = if house.walk.has_headings() { 5 } else { 1 };
        let per_set = courses_per_set(heading_radix, house.walk.destination_count(), obstacles);
        check_cells(&house, obstacles, u64::from(per_set))?;
        house.body = Body::new(&house.grid, size, pace);
        house.obstacle_moves = MoveTable::new(&house.grid, &house.body);
        if house.walk.has_destinations() {
            let destinations = check_destinations(&house, &spec)?;
            house.walk = house.walk.with_destinations(&house, destinations);
        }
        let free = house.grid.free_cells().len();
        house.sets = Sets::new(obstacles, free, house.walk.has_headings(), house.walk.destination_count());
        house.states = StateIndex::new(free, house.sets.set_count(), house.grid.ball_cells().len());
        if house.body.reach() != 0
            && (house.starts().starts_per_standing_set() == 0
                || house.body.standing_sets(house.sets.count(), true) == 0)
        {
            let size = house.body.size();
            return Err(Error::BodyKey {
                key: format!("[obstacles] size = `{size}`"),
                reason: format!(
                    "no valid start: {} bodies of {size} x {size} cells do not fit apart on the free cells with a human, a robot and a ball beside them (SPEC §11); a smaller size or fewer obstacles",
                    house.sets.count()
                ),
            });
        }
        if let Some(spec) = house.layout.start.clone() {
            house.start = Some(check_start(&mut house, &spec)?);
        }
        Ok(house)
    }

    /// The house's cells: the grid, its furniture, the free and ball cells, the robot's
    /// moves.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The obstacles' bodies and pace (SPEC §11).
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The obstacles' configurations: their number, ranks and cells (SPEC §9, §10).
    pub fn sets(&self) -> &Sets {
        &self.sets
    }

    /// The dense state index of its situations and its (human, ball) slices (SPEC §2).
    pub fn states(&self) -> &StateIndex {
        &self.states
    }

    /// `K`, the number of obstacles (SPEC §9).
    pub fn obstacle_count(&self) -> u32 {
        self.sets.count()
    }

    /// `p`, the probability that an obstacle stays put in its turn (SPEC §9).
    pub fn stay(&self) -> f64 {
        self.walk.stay()
    }

    /// The layout this house was built from.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The layout as TOML text that [`House::from_toml`] reads back to the same house.
    pub fn to_toml(&self) -> String {
        self.layout.to_toml()
    }

    /// The layout's start situation, if the layout has one.
    pub fn start(&self) -> Option<Situation> {
        self.start.map(|p| self.situations().situation(p))
    }

    /// The layout's start as indices. With the goal walk and a start that does not fix
    /// the destinations, the first of its equally likely starts ([`Starts::layout_starts`](crate::Starts::layout_starts)).
    pub fn start_parts(&self) -> Option<Parts> {
        self.start
    }
}

fn check_size(width: i64, height: i64) -> Result<(u32, u32)> {
    if width < 1 || height < 1 {
        return Err(Error::ZeroSize { width, height });
    }
    if width > i64::from(MAX_SIDE) || height > i64::from(MAX_SIDE) {
        return Err(Error::SizeTooLarge { width, height, max: MAX_SIDE });
    }
    Ok((width as u32, height as u32))
}

/// A `[map]` table's numbers: finite, the cell's side above 0.
fn check_map(map: &MapSpec) -> Result<()> {
    let bad = |key, value: String, reason| Err(Error::MapKey { key, value, reason });
    if !(map.cell.is_finite() && map.cell > 0.0) {
        return bad("cell", map.cell.to_string(), "a cell's side must be a number of metres above 0");
    }
    if !map.origin.iter().all(|v| v.is_finite()) {
        return bad("origin", format!("{:?}", map.origin), "both coordinates must be finite numbers of metres");
    }
    if !map.yaw.is_finite() {
        return bad("yaw", map.yaw.to_string(), "the angle must be a finite number of radians");
    }
    Ok(())
}

/// Every piece's `rects` (corners inclusive) moved into its `cells`, in order, each
/// rectangle's corners checked inside the grid first (so that no huge rectangle is
/// made), then its rows top to bottom.
fn expand_rects(layout: &mut Layout, width: u32, height: u32) -> Result<()> {
    for piece in &mut layout.furniture {
        for rect in std::mem::take(&mut piece.rects) {
            let [x0, y0, x1, y1] = rect;
            let what = format!("furniture `{}` rectangle `[{x0}, {y0}, {x1}, {y1}]`", piece.name);
            if x0 > x1 || y0 > y1 {
                return Err(Error::BadRect {
                    what,
                    reason: "its first corner must be the top left: [x0, y0, x1, y1] with x0 <= x1 and y0 <= y1"
                        .to_owned(),
                });
            }
            check_cell(&what, x0, y0, width, height)?;
            check_cell(&what, x1, y1, width, height)?;
            piece.cells.extend((y0..=y1).flat_map(|y| (x0..=x1).map(move |x| Xy([x, y]))));
        }
    }
    Ok(())
}

/// The number of obstacles: `[obstacles] count`, else the start's, else 1, checked
/// against each other.
fn check_obstacles(house: &House) -> Result<u32> {
    let start = match &house.layout.start {
        Some(s) => match (&s.obstacle, &s.obstacles) {
            (Some(_), Some(_)) => return Err(Error::StartObstacleKeys { found: ", not both" }),
            (None, None) => return Err(Error::StartObstacleKeys { found: ", and it gives neither" }),
            (Some(_), None) => Some(1),
            (None, Some(list)) => Some(list.len()),
        },
        None => None,
    };
    let given = house.layout.obstacles.as_ref().and_then(|o| o.count);
    let count = given.unwrap_or(start.map_or(1, |n| n as i64));
    if !(1..=4).contains(&count) {
        return Err(Error::ObstacleCount { count });
    }
    if let (Some(count), Some(start)) = (given, start)
        && count != start as i64
    {
        return Err(Error::StartObstacleCount { count, start });
    }
    Ok(count as u32)
}

/// The house's cells against its obstacles: enough for a start, not too many for
/// the tables and the ranks.
fn check_cells(house: &House, obstacles: u32, per_set: u64) -> Result<()> {
    let (free, ball) = (house.grid.free_cells().len(), house.grid.ball_cells().len());
    // Every free cell is a ball cell, so a start exists iff there are K + 2 free
    // cells and one more ball cell.
    let needed = obstacles as usize + 2;
    if free < needed || ball < needed + 1 {
        return Err(Error::TooFewCells { free, ball, needed });
    }
    if free > MAX_FREE_CELLS {
        return Err(Error::TooManyFreeCells { free, max: MAX_FREE_CELLS });
    }
    // Past MAX_SETS the house loads without a table of its sets, whose ranks stay
    // below 2^63 (4 obstacles of the goal walk on 4,096 cells would not).
    let sets = (0..u64::from(obstacles)).fold(1u128, |c, i| c * (free as u128 - u128::from(i)) / u128::from(i + 1))
        * u128::from(per_set);
    if sets > u128::from(MAX_CONFIGS) {
        return Err(Error::TooManySets { obstacles, free, sets, max: MAX_CONFIGS });
    }
    Ok(())
}

/// The goal walk's destinations (SPEC §10) as free cells: 2 to 8 distinct free
/// cells, each reachable from every free cell.
fn check_destinations(house: &House, spec: &ObstaclesSpec) -> Result<Vec<u32>> {
    let list = spec.destinations.as_deref().unwrap_or_default();
    let key = |xy: Xy| format!("[obstacles] destinations: cell `{xy}`");
    if !(2..=8).contains(&list.len()) {
        return Err(Error::WalkKey {
            key: "[obstacles] destinations".to_owned(),
            reason: format!("the goal walk needs 2 to 8 destinations, not {}", list.len()),
        });
    }
    let mut cells = Vec::with_capacity(list.len());
    for &xy in list {
        let Xy([x, y]) = xy;
        let cell = check_cell("destination", x, y, house.grid.width(), house.grid.height())?;
        let Some(free) = house.grid().free_index(cell) else {
            let furniture = house.grid().furniture_at(cell).unwrap_or_default();
            return Err(Error::WalkKey { key: key(xy), reason: format!("is on furniture `{furniture}`") });
        };
        if cells.contains(&free) {
            return Err(Error::WalkKey { key: key(xy), reason: "is listed twice".to_owned() });
        }
        if !house.body().fits(free) {
            let size = house.body.size();
            return Err(Error::WalkKey {
                key: key(xy),
                reason: format!("a body of {size} x {size} cells there does not lie on free cells (SPEC §11)"),
            });
        }
        let distances = house.paths().distances_from(free);
        if let Some(far) = (0..distances.len()).position(|c| distances[c] == u32::MAX && house.body().fits(c as u32)) {
            let from = house.grid.free_cells()[far];
            return Err(Error::WalkKey {
                key: key(xy),
                reason: format!("cannot be reached from free cell {from} (furniture walls it off)"),
            });
        }
        cells.push(free);
    }
    Ok(cells)
}

fn check_start(house: &mut House, spec: &StartSpec) -> Result<Parts> {
    let at = |what: &str, Xy([x, y]): Xy| check_cell(what, x, y, house.grid.width(), house.grid.height());
    let cells = spec.obstacle_cells().into_iter().map(|xy| at("obstacle", xy)).collect::<Result<Vec<Cell>>>()?;
    for (i, &c) in cells.iter().enumerate() {
        if cells[..i].contains(&c) {
            return Err(Error::Overlap { first: "obstacle", second: "obstacle", cell: c });
        }
    }
    let obstacles = Obstacles::new(&cells).ok_or(Error::StartObstacleKeys { found: "" })?;
    let situation = Situation {
        robot: at("robot", spec.robot)?,
        obstacles,
        human: at("human", spec.human)?,
        ball: Some(at("ball", spec.ball)?),
    };
    let count = house.walk.destination_count();
    let key = |list: &[i64]| {
        let list: Vec<String> = list.iter().map(i64::to_string).collect();
        format!("[start] destinations = `[{}]`", list.join(", "))
    };
    let goal = house.walk.has_destinations();
    let destinations = match &spec.destinations {
        None if goal => {
            // The first of the equally likely destinations; see `layout_starts`.
            house.start_fixed = false;
            let human = house.grid().free_index(situation.human).unwrap_or(u32::MAX);
            let first = house.walk.open_destinations(human).first().copied().unwrap_or(0);
            vec![first; cells.len()]
        }
        None => Vec::new(),
        Some(list) if goal => {
            if list.len() != cells.len() {
                let reason = format!("gives {} destinations for {} start obstacles", list.len(), cells.len());
                return Err(Error::WalkKey { key: key(list), reason });
            }
            // Each in the order the start lists its obstacle; the parts want them
            // in the reading order of the cells.
            let mut order: Vec<usize> = (0..cells.len()).collect();
            order.sort_by_key(|&i| (cells[i].y, cells[i].x));
            let mut out = Vec::with_capacity(list.len());
            for &i in &order {
                let d = list[i];
                if !(0..i64::from(count)).contains(&d) {
                    let reason = format!("index `{d}` is not one of the {count} destinations (0 to {})", count - 1);
                    return Err(Error::WalkKey { key: key(list), reason });
                }
                out.push(d as u32);
            }
            out
        }
        Some(list) => {
            let reason =
                format!("only the goal walk has destinations, and this house's walk is `{}`", house.walk.name());
            return Err(Error::WalkKey { key: key(list), reason });
        }
    };
    house.situations().parts_with(&situation, None)?;
    house.body.check(&house.grid, &situation, true)?;
    house.situations().check_live(&situation)?;
    house.situations().chain_parts(&situation, &destinations)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::State;

    fn house(text: &str) -> Result<House> {
        House::from_toml(text)
    }

    const SMALL: &str = "width = 4\nheight = 3\n";

    #[test]
    fn default_house_is_table_1() {
        let h = House::default();
        assert_eq!((h.grid().width(), h.grid().height()), (9, 5));
        let expect = [
            ("bed", vec![(0, 3), (0, 4), (1, 3), (1, 4)]),
            ("sofa", vec![(2, 2), (2, 3), (2, 4)]),
            ("stove", vec![(8, 0), (8, 1)]),
            ("table", vec![(8, 3), (8, 4)]),
            ("chair", vec![(6, 4)]),
        ];
        for (name, cells) in expect {
            for (x, y) in cells {
                assert_eq!(h.grid().furniture_at(Cell::new(x, y)), Some(name));
            }
        }
        assert_eq!(h.grid().free_cells().len(), 33);
        assert_eq!(h.grid().ball_cells().len(), 43);
        assert!(h.grid().ball_index(Cell::new(0, 4)).is_none());
        assert!(h.grid().ball_index(Cell::new(1, 4)).is_none());
        assert!(h.grid().ball_index(Cell::new(8, 4)).is_some());
        assert_eq!(h.states().count(), 33 * 33 * 33 * 44);
        assert_eq!(h.starts().valid_start_count(), 1_309_440);
        let start = h.start().unwrap();
        assert_eq!(start.robot, Cell::new(0, 0));
        assert_eq!(start.obstacles.cells(), [Cell::new(5, 1)]);
        assert_eq!(start.human, Cell::new(4, 4));
        assert_eq!(start.ball, Some(Cell::new(8, 4)));
    }

    #[test]
    fn valid_start_count_matches_enumeration() {
        let h = House::default();
        let mut count = 0u64;
        for state in 0..h.states().count() as State {
            if h.starts().is_valid_start(h.states().parts_of(state)) {
                count += 1;
            }
        }
        assert_eq!(count, 1_309_440);
    }

    #[test]
    fn encode_decode_round_trip() {
        let h = House::default();
        for state in (0..h.states().count() as State).step_by(7) {
            let s = h.situations().decode(u64::from(state)).unwrap();
            assert_eq!(h.situations().encode(&s).unwrap(), state);
        }
        let last = h.states().count() as u64 - 1;
        assert_eq!(u64::from(h.situations().encode(&h.situations().decode(last).unwrap()).unwrap()), last);
        assert!(matches!(h.situations().decode(last + 1), Err(Error::StateOutOfRange { .. })));
    }

    #[test]
    fn an_episode_stays_in_its_slice() {
        // Human and ball outermost: robot and obstacle moves stay within free^2 states.
        let h = House::default();
        let p = h.start_parts().unwrap();
        let base = h.states().slice_start(p.human, p.ball);
        let s = h.states().index(p);
        assert!(s >= base && s < base + 33 * 33);
    }

    #[test]
    fn furniture_rectangles_are_their_cells() {
        // The project's flat, written with `rects`, has exactly the cells of
        // shared/layouts/flat-60x40.toml, which lists them one by one: per piece, the
        // count and two sums of `64 x + y` (plain and squared), taken from that file.
        let flat = House::from_toml(include_str!("../../layouts/flat-60x40.toml")).unwrap();
        let expected = [
            ("wall", 38, 100_048, 272_995_124),
            ("sofa", 85, 68_000, 62_756_010),
            ("table", 60, 71_790, 87_924_430),
            ("chair", 8, 9_572, 13_066_724),
            ("tv", 18, 16_821, 16_210_749),
            ("bed", 182, 589_680, 1_922_679_668),
            ("wardrobe", 35, 89_705, 230_200_775),
            ("counter", 128, 458_688, 1_646_463_680),
            ("fridge", 25, 64_925, 168_815_075),
        ];
        assert_eq!(flat.layout().furniture.len(), expected.len());
        for (piece, (name, count, sum, squares)) in flat.layout().furniture.iter().zip(expected) {
            let keys: Vec<i64> = piece.cells.iter().map(|&Xy([x, y])| 64 * x + y).collect();
            let got =
                (piece.name.as_str(), keys.len(), keys.iter().sum::<i64>(), keys.iter().map(|k| k * k).sum::<i64>());
            assert_eq!(got, (name, count, sum, squares));
            assert!(piece.rects.is_empty(), "the house's layout lists the cells");
        }
        // Corners out of order, or outside the grid, are refused by name.
        let bad = |rect: &str| {
            house(&format!("width = 5\nheight = 4\n[[furniture]]\nname = 'desk'\nrects = [{rect}]\n"))
                .unwrap_err()
                .to_string()
        };
        assert!(
            bad("[3, 0, 1, 2]")
                .contains("furniture `desk` rectangle `[3, 0, 1, 2]`: its first corner must be the top left")
        );
        assert!(bad("[0, 0, 9, 1]").contains("rectangle `[0, 0, 9, 1]` cell `(9,1)` is outside the 5x4 house"));
        // Beside cells, and round trip through the TOML as cells.
        let both =
            house("width = 5\nheight = 4\n[[furniture]]\nname = 'desk'\ncells = [[4, 3]]\nrects = [[0, 0, 1, 1]]\n")
                .unwrap();
        assert_eq!(both.grid().free_cells().len(), 20 - 5);
        assert_eq!(House::from_toml(&both.to_toml()).unwrap().grid().free_cells(), both.grid().free_cells());
    }

    #[test]
    fn sizes_are_checked() {
        assert!(matches!(house("width = 0\nheight = 5\n"), Err(Error::ZeroSize { .. })));
        assert!(matches!(house("width = 5\nheight = -2\n"), Err(Error::ZeroSize { .. })));
        assert!(matches!(house("width = 1000000000\nheight = 5\n"), Err(Error::SizeTooLarge { .. })));
        let err = house("width = 200\nheight = 200\n").unwrap_err();
        assert!(matches!(err, Error::TooManyFreeCells { free: 40_000, max: 4096 }), "{err}");
        // Past the table of the sets, a house unranks its configurations when asked:
        // they round trip.
        let past = house("width = 64\nheight = 64\n[obstacles]\ncount = 3\n").unwrap();
        assert!(!past.sets().has_set_table());
        assert_eq!(past.sets().set_count(), 11_444_858_880);
        for rank in [0, 1, 4_095, 11_444_858_879, 5_000_000_000] {
            let cells: Vec<u32> = past.sets().set_cells(rank).iter().map(|&c| u32::from(c)).collect();
            assert_eq!(past.sets().set_rank(&cells), rank, "{cells:?}");
        }
        // Past 2^62 configurations no rank holds them: 4 walkers bound for 8 places.
        let text = "width = 64\nheight = 64\n[obstacles]\ncount = 4\nwalk = 'goal'\ndestinations = [[0,0],[1,0],[2,0],[3,0],[4,0],[5,0],[6,0],[7,0]]\n";
        assert!(matches!(house(text), Err(Error::TooManySets { .. })));
        // A house past the dense index is a house: counted, its slices planned; a whole
        // table of it is refused, naming the figures.
        let big = house("width = 40\nheight = 30\n").unwrap();
        assert_eq!((big.states().count(), big.states().slice_states()), (1_200 * 1_200 * 1_200 * 1_201, 1_200 * 1_200));
        let err = big.states().check_dense("a Q table").unwrap_err().to_string();
        assert!(
            err.starts_with(
                "a Q table: the house has 2,075,328,000,000 states, and a whole table indexes at most 4,294,967,295"
            ),
            "{err}"
        );
        assert!(
            big.situations()
                .encode(&big.situations().situation(Parts { robot: 0, obstacle: 1, human: 2, ball: 3 }))
                .is_err()
        );
        assert!(crate::check_memory("a Q table", 1, &big, u64::MAX).is_err());
        assert!(matches!(house("width = 2\nheight = 1\n"), Err(Error::TooFewCells { .. })));
        assert!(matches!(house("width = 3\nheight = 1\n"), Err(Error::TooFewCells { .. })));
        // 3 free cells and a table the ball can lie on: just enough.
        assert!(house("width = 4\nheight = 1\n[[furniture]]\nname='t'\ncells=[[3,0]]\n").is_ok());
        // More pieces than cells: the error says what is wrong with them.
        let pieces =
            |n: usize| (0..n).map(|i| format!("[[furniture]]\nname='p{i}'\ncells=[[0,0]]\n")).collect::<Vec<_>>();
        let stacked = pieces(5).concat();
        let err = house(&format!("width = 2\nheight = 2\n{stacked}")).unwrap_err();
        assert_eq!(err.to_string(), "furniture `p0` and `p1` overlap at cell `(0,0)`");
        let many = pieces(70_000).concat();
        let err = house(&format!("width = 2\nheight = 2\n{many}")).unwrap_err();
        assert!(matches!(err, Error::TooManyPieces { pieces: 70_000, .. }), "{err}");
    }

    #[test]
    fn furniture_is_checked() {
        let outside = house(&format!("{SMALL}[[furniture]]\nname='bed'\ncells=[[4,0]]\n")).unwrap_err();
        assert_eq!(outside.to_string(), "furniture `bed` cell `(4,0)` is outside the 4x3 house");
        let negative = house(&format!("{SMALL}[[furniture]]\nname='bed'\ncells=[[-1,0]]\n")).unwrap_err();
        assert!(negative.to_string().contains("`(-1,0)`"), "{negative}");
        let overlap = house(&format!(
            "{SMALL}[[furniture]]\nname='bed'\ncells=[[0,0]]\n[[furniture]]\nname='sofa'\ncells=[[1,0],[0,0]]\n"
        ))
        .unwrap_err();
        assert_eq!(overlap.to_string(), "furniture `bed` and `sofa` overlap at cell `(0,0)`");
        let dup = house(&format!("{SMALL}[[furniture]]\nname='bed'\ncells=[[0,0],[0,0]]\n")).unwrap_err();
        assert!(matches!(dup, Error::DuplicateCell { .. }), "{dup}");
        let name = house(&format!(
            "{SMALL}[[furniture]]\nname='bed'\ncells=[[0,0]]\n[[furniture]]\nname='bed'\ncells=[[1,1]]\n"
        ))
        .unwrap_err();
        assert!(matches!(name, Error::DuplicateName { .. }), "{name}");
        let empty = house(&format!("{SMALL}[[furniture]]\nname='bed'\ncells=[]\n")).unwrap_err();
        assert!(matches!(empty, Error::EmptyFurniture { .. }), "{empty}");
        let blank = house(&format!("{SMALL}[[furniture]]\nname=' '\ncells=[[0,0]]\n")).unwrap_err();
        assert!(matches!(blank, Error::EmptyName { index: 1 }), "{blank}");
    }

    #[test]
    fn starts_are_checked() {
        let bed = "[[furniture]]\nname='bed'\ncells=[[0,0],[1,0],[0,1],[1,1]]\n";
        let with = |start: &str| house(&format!("{SMALL}{bed}[start]\n{start}"));
        let ok = "robot=[3,0]\nobstacle=[3,1]\nhuman=[3,2]\nball=[2,2]\n";
        assert!(with(ok).is_ok());
        let err = with("robot=[0,0]\nobstacle=[3,1]\nhuman=[3,2]\nball=[2,2]\n").unwrap_err();
        assert_eq!(err.to_string(), "robot cell `(0,0)` is on furniture `bed`");
        let err = with("robot=[3,0]\nobstacle=[3,0]\nhuman=[3,2]\nball=[2,2]\n").unwrap_err();
        assert_eq!(err.to_string(), "robot and obstacle are both at cell `(3,0)`");
        let err = with("robot=[3,0]\nobstacle=[3,1]\nhuman=[3,2]\nball=[3,2]\n").unwrap_err();
        assert_eq!(err.to_string(), "ball and human are both at cell `(3,2)`");
        let err = with("robot=[3,0]\nobstacle=[3,1]\nhuman=[3,2]\nball=[0,0]\n").unwrap_err();
        assert!(matches!(err, Error::BallUnreachable { .. }), "{err}");
        let err = with("robot=[3,0]\nobstacle=[3,1]\nhuman=[3,9]\nball=[2,2]\n").unwrap_err();
        assert_eq!(err.to_string(), "human cell `(3,9)` is outside the 4x3 house");
        let err = with("robot=[3,0]\nobstacle=[3,1]\nhuman=[3,2]\n").unwrap_err();
        assert!(err.to_string().contains("ball"), "{err}");
        // The ball may lie on furniture that a free cell touches.
        assert!(with("robot=[3,0]\nobstacle=[3,1]\nhuman=[3,2]\nball=[1,1]\n").is_ok());
    }

    #[test]
    fn walks_and_their_keys_are_checked() {
        let with =
            |keys: &str| house(&format!("{SMALL}[[furniture]]\nname='wall'\ncells=[[1,0],[1,1]]\n[obstacles]\n{keys}"));
        let err = |keys: &str| with(keys).unwrap_err().to_string();
        assert_eq!(with("walk = 'heading'\nkeep = 0.6\n").unwrap().walk().name(), "heading");
        assert_eq!(with("walk = 'random'\nstay = 0.5\n").unwrap().walk().to_string(), "random (stay 0.5)");
        let goal = |rest: &str| format!("walk = 'goal'\n{rest}");
        let two = "walk = 'goal'\ndestinations = [[0,0],[3,2]]\n";
        for (keys, message) in [
            ("walk = 'drunk'\n", "[obstacles] walk = `drunk`: the walk is one of `random`, `heading`, `goal`"),
            ("keep = 0.5\n", "[obstacles] keep: is not a key of the `random` walk"),
            (
                "walk = 'heading'\nrationality = 1.0\n",
                "[obstacles] rationality: is not a key of the `heading` walk (its keys: `keep`)",
            ),
            (
                &format!("{two}keep = 0.1\n"),
                "[obstacles] keep: is not a key of the `goal` walk (its keys: `destinations`, `rationality`)",
            ),
            ("walk = 'heading'\nkeep = 1.0\n", "[obstacles] keep = `1`: must be a number in [0, 1)"),
            ("walk = 'heading'\nkeep = -0.1\n", "[obstacles] keep = `-0.1`: must be a number in [0, 1)"),
            (
                &format!("{two}rationality = -1.0\n"),
                "[obstacles] rationality = `-1`: must be a finite number at least 0",
            ),
            (
                &format!("{two}rationality = nan\n"),
                "[obstacles] rationality = `NaN`: must be a finite number at least 0",
            ),
            (
                &goal("destinations = [[0,0]]\n"),
                "[obstacles] destinations: the goal walk needs 2 to 8 destinations, not 1",
            ),
            (
                &goal("destinations = [[0,0],[1,1]]\n"),
                "[obstacles] destinations: cell `[1, 1]`: is on furniture `wall`",
            ),
            (&goal("destinations = [[0,0],[3,2],[0,0]]\n"), "[obstacles] destinations: cell `[0, 0]`: is listed twice"),
            (&goal("destinations = [[0,0],[4,0]]\n"), "destination cell `(4,0)` is outside the 4x3 house"),
        ] {
            assert_eq!(err(keys), message, "{keys}");
        }
        // A wall across the house: (0,0) is cut off from the cells right of it.
        let walled = "width = 3\nheight = 2\n[[furniture]]\nname='wall'\ncells=[[1,0],[1,1]]\n[obstacles]\nwalk = 'goal'\ndestinations = [[0,0],[2,1]]\n";
        assert_eq!(
            house(walled).unwrap_err().to_string(),
            "[obstacles] destinations: cell `[0, 0]`: cannot be reached from free cell `(2,0)` (furniture walls it off)"
        );
        // A start's destinations: indices into the list, one per start obstacle, and the
        // goal walk's only.
        let start = |d: &str| {
            format!(
                "{}[start]\nrobot=[3,0]\nobstacle=[2,0]\nhuman=[3,2]\nball=[2,2]\n{d}",
                goal("destinations = [[0,0],[3,1]]\n")
            )
        };
        let fixed = with(&start("destinations = [1]\n")).unwrap();
        assert_eq!(fixed.situations().destinations(fixed.start_parts().unwrap()), [1]);
        assert_eq!(fixed.starts().layout_starts().len(), 1);
        let drawn = with(&start("")).unwrap();
        assert_eq!(drawn.starts().layout_starts().len(), 2, "either destination, neither on the human's cell");
        assert_eq!(
            err(&start("destinations = [2]\n")),
            "[start] destinations = `[2]`: index `2` is not one of the 2 destinations (0 to 1)"
        );
        assert_eq!(
            err(&start("destinations = [0, 1]\n")),
            "[start] destinations = `[0, 1]`: gives 2 destinations for 1 start obstacles"
        );
        // Two obstacles: the destinations in the order the start lists them, whatever
        // their cells' reading order.
        let two = format!(
            "{SMALL}[obstacles]\nwalk = 'goal'\ndestinations = [[0, 0], [3, 1], [0, 2]]\n[start]\nrobot=[3,0]\nobstacles=[[2,2],[2,0]]\nhuman=[3,2]\nball=[1,2]\ndestinations = [2, 1]\n"
        );
        let two = house(&two).unwrap();
        let start = two.start_parts().unwrap();
        assert_eq!(two.situations().situation(start).obstacles.cells(), [Cell::new(2, 0), Cell::new(2, 2)]);
        assert_eq!(two.situations().destinations(start), [1, 2], "(2,0) bound for 1, (2,2) for 2");
        let random = "[start]\nrobot=[3,0]\nobstacle=[2,0]\nhuman=[3,2]\nball=[2,2]\ndestinations = [0]\n";
        assert_eq!(
            err(random),
            "[start] destinations = `[0]`: only the goal walk has destinations, and this house's walk is `random`"
        );
    }

    #[test]
    fn a_random_walk_keeps_its_layout_and_index() {
        // No key of SPEC §10 is written for a random walk, and its configurations are its
        // sets.
        let h = House::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap();
        assert_eq!(h.to_toml(), Layout::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap().to_toml());
        assert!(!h.to_toml().contains("walk"));
        assert_eq!(h.sets().set_count(), 528);
        let heading = House::from_toml(include_str!("../../layouts/people-heading.toml")).unwrap();
        assert_eq!(heading.sets().set_count(), 25 * 5, "each cell with each of 5 headings");
        let goal = House::from_toml(include_str!("../../layouts/people-goal.toml")).unwrap();
        assert_eq!(goal.sets().set_count(), 25 * 5 * 3, "and each of 3 destinations");
        // A situation round-trips with its headings and destinations.
        for house in [&heading, &goal] {
            for set in (0..house.sets().set_count() as u64).step_by(7) {
                let p = Parts { robot: 0, obstacle: set, human: 1, ball: 2 };
                let back = house
                    .situations()
                    .chain_parts(&house.situations().situation(p), &house.situations().destinations(p))
                    .unwrap();
                assert_eq!(back, p);
            }
        }
        let s = goal.start().unwrap();
        assert_eq!(
            goal.situations().parts(&s).unwrap_err().to_string(),
            "the `goal` walk's state holds 1 destination(s), and 0 were given"
        );
        assert_eq!(goal.starts().layout_starts().len(), 3);
    }

    #[test]
    fn live_parts_and_cell_at_name_the_problem() {
        let h = House::default();
        let err = h.grid().cell_at("robot", -1, 2).unwrap_err();
        assert_eq!(err.to_string(), "robot cell `(-1,2)` is outside the 9x5 house");
        assert_eq!(h.grid().cell_at("ball", 8, 4), Ok(Cell::new(8, 4)));
        let s = h.start().unwrap();
        assert_eq!(h.situations().live_parts(&s), Ok(h.start_parts().unwrap()));
        let err = h.situations().live_parts(&Situation { ball: Some(s.robot), ..s }).unwrap_err();
        assert_eq!(err.to_string(), "ball and robot are both at cell `(0,0)`");
    }

    #[test]
    fn robot_moves_bump_on_edges_and_furniture() {
        let h = House::default();
        let at = |x, y| h.grid().free_index(Cell::new(x, y)).unwrap() as u16;
        assert_eq!(*h.grid.robot_moves(u32::from(at(0, 0))), [at(0, 0), at(0, 1), at(0, 0), at(1, 0)]);
        // (1,2): the sofa is to the right, the bed below.
        assert_eq!(*h.grid.robot_moves(u32::from(at(1, 2))), [at(1, 1), at(1, 2), at(0, 2), at(1, 2)]);
    }

    #[test]
    fn obstacle_sets_are_equal_in_any_order() {
        let (a, b, c) = (Cell::new(5, 1), Cell::new(3, 0), Cell::new(1, 4));
        assert_eq!(Obstacles::new(&[a, b]), Obstacles::new(&[b, a]));
        assert_eq!(Obstacles::new(&[a, b, c]).unwrap().cells(), [b, a, c], "reading order");
        assert_ne!(Obstacles::new(&[a, b]), Obstacles::new(&[a, c]));
        assert!(Obstacles::new(&[]).is_none() && Obstacles::new(&[a; 5]).is_none());
        let two = House::from_toml(include_str!("../../layouts/two-obstacles.toml")).unwrap();
        let s = two.start().unwrap();
        assert_eq!(two.situations().situation(two.situations().parts(&s).unwrap()), s);
        let swapped = Situation { obstacles: Obstacles::new(&[a, b]).unwrap(), ..s };
        assert_eq!(two.situations().encode(&swapped).unwrap(), two.situations().encode(&s).unwrap());
    }

    #[test]
    fn plan_marks_objects() {
        let h = House::default();
        let plan = h.plan(h.start().as_ref());
        assert_eq!(plan.lines().next().unwrap(), "R . . . . . . . T");
        assert_eq!(plan.lines().nth(3).unwrap(), "B B S . . . . . A");
        assert_eq!(plan.lines().nth(4).unwrap(), "B B S . H . C . b");
        assert_eq!(
            plan.lines().nth(5).unwrap(),
            "R robot  O obstacle  H human  b ball  B bed  S sofa  T stove  A table  C chair"
        );
        assert_eq!(h.furniture_letters(), ['B', 'S', 'T', 'A', 'C'], "each piece its own letter");
    }
}
