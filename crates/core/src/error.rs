//! The one error type of the core crate: everything a layout, a situation or an
//! experience log can get wrong.

use crate::Cell;

/// What went wrong while reading a layout, checking a situation or reading an
/// experience log.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The layout text is not valid TOML or does not have the expected shape.
    #[error("layout is not a valid house: {0}")]
    Toml(String),
    /// A width or height of zero.
    #[error("house size `{width}x{height}` is empty: width and height must be at least 1")]
    ZeroSize {
        /// The width given.
        width: i64,
        /// The height given.
        height: i64,
    },
    /// A width or height beyond what the index supports.
    #[error("house size `{width}x{height}` is too large: width and height must be at most {max}")]
    SizeTooLarge {
        /// The width given.
        width: i64,
        /// The height given.
        height: i64,
        /// The largest side supported.
        max: u32,
    },
    /// A cell outside the grid.
    #[error("{what} cell `({x},{y})` is outside the {width}x{height} house")]
    CellOutside {
        /// What the cell belongs to, e.g. ``furniture `sofa` `` or `robot`.
        what: String,
        /// The x given.
        x: i64,
        /// The y given.
        y: i64,
        /// The house width.
        width: u32,
        /// The house height.
        height: u32,
    },
    /// More furniture pieces than any house can hold.
    #[error("layout has {pieces} furniture pieces; at most {max} are supported")]
    TooManyPieces {
        /// Pieces given.
        pieces: usize,
        /// The limit.
        max: usize,
    },
    /// A furniture piece without a name.
    #[error("furniture number {index} has an empty name")]
    EmptyName {
        /// Its position in the list, from 1.
        index: usize,
    },
    /// Two furniture pieces with one name.
    #[error("furniture name `{name}` is used twice")]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// A furniture piece without cells.
    #[error("furniture `{name}` has no cells")]
    EmptyFurniture {
        /// The name.
        name: String,
    },
    /// A cell listed twice in one furniture piece.
    #[error("furniture `{name}` lists cell {cell} twice")]
    DuplicateCell {
        /// The name.
        name: String,
        /// The cell.
        cell: Cell,
    },
    /// Two furniture pieces on one cell.
    #[error("furniture `{first}` and `{second}` overlap at cell {cell}")]
    FurnitureOverlap {
        /// The first piece.
        first: String,
        /// The second piece.
        second: String,
        /// The shared cell.
        cell: Cell,
    },
    /// A robot, obstacle or human on furniture.
    #[error("{object} cell {cell} is on furniture `{furniture}`")]
    OnFurniture {
        /// `robot`, `obstacle` or `human`.
        object: &'static str,
        /// The cell.
        cell: Cell,
        /// The furniture there.
        furniture: String,
    },
    /// Two objects of a situation on one cell.
    #[error("{first} and {second} are both at cell {cell}")]
    Overlap {
        /// The first object.
        first: &'static str,
        /// The second object.
        second: &'static str,
        /// The shared cell.
        cell: Cell,
    },
    /// A ball on furniture that no free cell touches.
    #[error("ball cell {cell} on furniture `{furniture}` has no free neighbour: the robot could never reach it")]
    BallUnreachable {
        /// The cell.
        cell: Cell,
        /// The furniture there.
        furniture: String,
    },
    /// A start situation with the ball held.
    #[error("a start situation must not have the ball held")]
    StartHeld,
    /// Not enough free cells for a valid start.
    #[error(
        "house has {free} free cells and {ball} ball cells: a start needs {needed} distinct free cells and a ball cell apart from them"
    )]
    TooFewCells {
        /// Free cells.
        free: usize,
        /// Ball cells.
        ball: usize,
        /// Free cells a start needs: the robot, the human and every obstacle.
        needed: usize,
    },
    /// A whole table (Q-learning, the whole-table solver, a dense policy) asked of a
    /// house with more states than the dense state index holds.
    #[error(
        "{what}: the house has {} states, and a whole table indexes at most {} (the dense state index is 32 bits); its (human, ball) slices are planned one at a time: `househelper solve` plans them, `househelper layout --plan` gives their sizes",
        crate::thousands(*states),
        crate::thousands(*max)
    )]
    TooManyStates {
        /// What asked for the whole table.
        what: String,
        /// States of this house.
        states: u128,
        /// The limit.
        max: u64,
    },
    /// A house whose own tables would be too large: the obstacles' moves from every
    /// free cell with the human at every free cell.
    #[error(
        "house has {free} free cells; at most {max} are supported (its tables of the obstacles' moves grow with the square of the free cells): a coarser grid"
    )]
    TooManyFreeCells {
        /// Free cells of this house.
        free: usize,
        /// The limit.
        max: usize,
    },
    /// More obstacle configurations than a situation's 64-bit rank holds. A set counts
    /// once for each of its headings and destinations with the walks that have them
    /// (SPEC §10).
    #[error(
        "{obstacles} obstacles on {free} free cells make {} obstacle configurations; at most {} are supported (a situation holds its configuration's rank in 64 bits): fewer obstacles or a coarser grid",
        crate::thousands(*sets),
        crate::thousands(*max)
    )]
    TooManySets {
        /// The obstacles' number.
        obstacles: u32,
        /// Free cells.
        free: usize,
        /// Sets of `obstacles` free cells, times the walk's headings and destinations.
        sets: u128,
        /// The limit.
        max: u64,
    },
    /// A situation whose human's part of the table was not loaded.
    #[error("the human's cell {cell} (human {human}) was not loaded: this policy holds only humans {loaded}")]
    HumanNotLoaded {
        /// The human's cell.
        cell: crate::Cell,
        /// Its index among the free cells.
        human: u32,
        /// The humans that were loaded.
        loaded: String,
    },
    /// A situation with another number of obstacles than the house's.
    #[error("the situation has {given} obstacle(s) and the house {house}")]
    ObstacleNumber {
        /// Obstacles given.
        given: usize,
        /// The house's `K`.
        house: u32,
    },
    /// A state of the chain given with destinations its walk does not have, or without
    /// those it has (SPEC §10: the goal walk's state holds one per obstacle).
    #[error("the `{walk}` walk's state holds {wanted} destination(s), and {given} were given")]
    DestinationsNeeded {
        /// The house's walk.
        walk: &'static str,
        /// Destinations given.
        given: usize,
        /// Destinations its state holds.
        wanted: usize,
    },
    /// A destination index past the goal walk's list.
    #[error("destination `{index}` is not one of the house's {count} destinations")]
    DestinationIndex {
        /// The index given.
        index: u32,
        /// The number of destinations.
        count: u32,
    },
    /// A refinement factor below 2.
    #[error("refine factor `{r}` must be at least 2")]
    Refine {
        /// The factor given.
        r: i64,
    },
    /// An `[obstacles] count` outside 1..=4.
    #[error("obstacle count `{count}` must be between 1 and 4")]
    ObstacleCount {
        /// The count given.
        count: i64,
    },
    /// An `[obstacles] count` that differs from the start's number of obstacles.
    #[error("`[obstacles] count = {count}` but the start has {start} obstacle(s)")]
    StartObstacleCount {
        /// The count given.
        count: i64,
        /// The start's obstacles.
        start: usize,
    },
    /// A start that gives both `obstacle` and `obstacles`, or neither.
    #[error("the start must give its obstacles once: `obstacle = [x, y]` or `obstacles = [[x, y], ...]`{found}")]
    StartObstacleKeys {
        /// What it gives.
        found: &'static str,
    },
    /// A stay probability outside `[0, 1)`.
    #[error("obstacle stay probability `{stay}` must be a number in [0, 1)")]
    Stay {
        /// The probability given, as written.
        stay: String,
    },
    /// An `[obstacles]` key of the walks (SPEC §10) that is wrong: an unknown walk, a key
    /// of another walk, a value out of range, a destination off the free cells,
    /// repeated or unreachable; or a start's `destinations` that do not fit.
    #[error("{key}: {reason}")]
    WalkKey {
        /// The key, as written (``[obstacles] keep = `1.5` ``).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A `[map]` value that places no house: a cell side not above 0, a number not finite.
    #[error("[map] {key} = `{value}`: {reason}")]
    MapKey {
        /// The key.
        key: &'static str,
        /// Its value as written.
        value: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A furniture rectangle whose corners are not top left, bottom right.
    #[error("{what}: {reason}")]
    BadRect {
        /// The piece and the rectangle, as written.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An `[obstacles]` key of bodies and pace (SPEC §11) out of range.
    #[error("{key}: {reason}")]
    BodyKey {
        /// The key, as written (``[obstacles] size = `4` ``).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A situation (a start, or one a policy is asked about) whose obstacles' bodies
    /// (SPEC §11) do not fit: off the free cells, over the human, over each other, or
    /// over the robot (or, at a start, the ball).
    #[error(
        "{reason}: each obstacle's body (its `size` x `size` square) must lie on free cells, apart from the other bodies, the human and the robot (at a start the ball too); `househelper layout FILE --plan` draws the house"
    )]
    BodyPlace {
        /// What is wrong, with the cells.
        reason: String,
    },
    /// A walk (SPEC §10) that a part of the project does not model yet: refused rather
    /// than answered as if the obstacles walked at random.
    #[error("walk `{walk}` is not yet supported by {what}")]
    WalkNotSupported {
        /// The walk's name.
        walk: &'static str,
        /// What refuses it.
        what: String,
    },
    /// A refined start whose ball lands on furniture that no free cell touches.
    #[error(
        "refining by {r} puts the start's ball at cell {cell} on furniture `{furniture}`, which has no free neighbour (the original cell's free side was to its right or below): move the start's ball"
    )]
    RefinedBallUnreachable {
        /// The refinement factor.
        r: u32,
        /// The refined ball cell.
        cell: Cell,
        /// The furniture on it.
        furniture: String,
    },
    /// A memory limit that leaves a slice cache no room for one slice beside what the
    /// rest of the process keeps ([`crate::cache_budget`]).
    #[error(
        "a memory limit of {} leaves {} for a slice cache beside what the process keeps for itself, less than one (human, ball) slice of {}: give a limit of at least {}",
        crate::bytes_text(*limit),
        crate::bytes_text(*budget),
        crate::bytes_text(*slice),
        crate::bytes_text(*least)
    )]
    CacheRoom {
        /// The limit.
        limit: u64,
        /// What it leaves for the cache.
        budget: u64,
        /// Bytes of one slice in the cache.
        slice: u64,
        /// The least limit that holds one.
        least: u64,
    },
    /// A table larger than the memory limit, refused before it is allocated.
    #[error(
        "{what} needs {} for the house's {states} states, more than the memory limit of {}: use fewer seeds, fewer humans a part (--humans), fewer obstacles or a coarser grid, or raise the limit (--max-memory)",
        crate::bytes_text(*bytes),
        crate::bytes_text(*limit)
    )]
    Memory {
        /// The table.
        what: String,
        /// Bytes it needs.
        bytes: u64,
        /// The house's states.
        states: u64,
        /// The limit.
        limit: u64,
    },
    /// A list of humans (`--humans`) that names no human, one outside the house or one
    /// twice.
    #[error("{0}")]
    Humans(String),
    /// A choice of (human, ball) slices that names a cell outside the grid, a human on
    /// furniture, a ball off the ball cells or on its human's cell.
    #[error("{0}")]
    SliceChoice(String),
    /// A training setting out of range.
    #[error("invalid training setting: {0}")]
    Config(String),
    /// A state index past the end of the state space.
    #[error("state `{state}` is outside the state space of {states} states")]
    StateOutOfRange {
        /// The index given.
        state: u64,
        /// The number of states.
        states: u64,
    },
    /// A line of an experience log that breaks the log's rules (read strictly).
    #[error("experience log line {line}: {reason}")]
    Experience {
        /// Its number, from 1.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A file that is not an experience log at all: its first line is not text (a
    /// binary file, such as a policy file), so no line of it is counted as a bad frame.
    #[error("not an experience log: {reason}")]
    NotExperienceLog {
        /// What its first line is.
        reason: String,
    },
    /// An experience log that could not be read (the reader failed).
    #[error("cannot read the experience log after line {line}: {reason}")]
    ExperienceRead {
        /// The lines read before the failure.
        line: usize,
        /// The reader's error.
        reason: String,
    },
    /// A policy evaluated in a house whose map is not its own (SPEC §10's
    /// evaluation elsewhere): the first difference.
    #[error("the houses' maps differ: {difference}")]
    MapDiffers {
        /// What differs, with both values.
        difference: String,
    },
    /// A policy that sees headings viewed on a chain that holds none.
    #[error(
        "a policy that sees headings reads a chain that holds them, and the `{walk}` walk's holds none (its chain with headings is the heading walk with keep 0)"
    )]
    HeadingsNotHeld {
        /// The chain's walk.
        walk: &'static str,
    },
    /// A learned table whose rows are not the states of what it is said to see.
    #[error("the policy's table has {rows} rows, and a policy that sees {sees} in this house has {states} states")]
    TableSize {
        /// The table's rows.
        rows: usize,
        /// What it is said to see (`cells`, `headings`).
        sees: &'static str,
        /// The states of that view.
        states: usize,
    },
    /// A controller other than a learned policy given where only one is read through a
    /// view.
    #[error("`{policy}` is not a learned policy: only a learned policy is read through a view of another house")]
    NotLearned {
        /// The controller's name.
        policy: &'static str,
    },
}
