//! The SQL schema of the policy file (versions 5 to 7), each table's columns declared once.

use std::borrow::Cow;

/// The value of `meta.format` in every policy file.
pub const FORMAT: &str = "househelper-policy";

/// The newest schema version this build writes and reads (`meta.schema_version`): a
/// policy planned on demand is version 7 (its phases in table `phases`, five bytes a
/// state); a whole-table file that keeps the steps several readings explain
/// ([`keeps_ambiguous`]) is version 6, every other file version 5, whose tables
/// versions 6 and 7 leave as they were.
pub const SCHEMA_VERSION: u32 = 7;

/// The first schema version whose policies planned on demand keep their phases in table
/// `phases` (one row a phase); earlier ones kept a row a state in `q_values`, which
/// this build no longer reads.
pub const PHASES_VERSION: u32 = 7;

/// The oldest schema version this build reads: a version 5 file of two or more
/// obstacles with headings has no `model_ambiguous_moves` (its counts by heading and by
/// cell split such a step in equal parts).
pub const OLDEST_SCHEMA_VERSION: u32 = 5;

/// The first schema version with `model_ambiguous_moves`.
pub const AMBIGUOUS_MOVES_VERSION: u32 = 6;

/// Whether the policy file of `house` keeps the steps several readings explain (table
/// `model_ambiguous_moves`): its obstacles walk with headings (SPEC §10), two or more.
pub fn keeps_ambiguous(house: &househelper_core::House) -> bool {
    house.walk().has_headings() && house.obstacle_count() >= 2
}

/// The schema version of the policy file of `house`, a policy planned on demand when
/// `on_demand`.
pub fn schema_version_of(house: &househelper_core::House, on_demand: bool) -> u32 {
    if on_demand {
        PHASES_VERSION
    } else if keeps_ambiguous(house) {
        AMBIGUOUS_MOVES_VERSION
    } else {
        OLDEST_SCHEMA_VERSION
    }
}

/// One column of a table of the policy file, declared once: the table's CREATE TABLE
/// text, its INSERT and SELECT, and the column's row in `docs/policy-file.md` (a test
/// compares them) all come from it.
///
/// A column is added in its table's declaration below, then given a value by name in
/// `write.rs` (a row that leaves it out is refused) and read by name in `read.rs`; the
/// doc's table of it gets its row (the test prints the table it expects). The order on
/// disk then changes: a new schema version, with a reader for the old one.
#[derive(Debug, Clone)]
pub(crate) struct Column {
    /// Its name.
    pub name: Cow<'static, str>,
    /// Its SQL type and constraints, as the CREATE TABLE text says them.
    pub sql: &'static str,
    /// What it holds (Markdown), as the doc's table of its SQL table says it.
    // Only the test that holds `docs/policy-file.md` to the declarations reads it.
    #[cfg_attr(not(test), expect(dead_code, reason = "read by the test of the doc"))]
    pub doc: &'static str,
}

/// A column of a fixed name (a `const` declaration).
const fn column(name: &'static str, sql: &'static str, doc: &'static str) -> Column {
    Column { name: Cow::Borrowed(name), sql, doc }
}

/// A table of the policy file: its columns in their order on disk, and its key.
#[derive(Debug, Clone)]
pub(crate) struct Table {
    /// Its name.
    pub name: &'static str,
    /// Its columns, in the order of the CREATE TABLE text (which is the order on disk
    /// of a table with a rowid, and of a `WITHOUT ROWID` table's columns outside its
    /// key).
    pub columns: Cow<'static, [Column]>,
    /// The columns of its `PRIMARY KEY (...)` clause, in key order; empty when one
    /// column's `sql` says `PRIMARY KEY` itself.
    pub key: Cow<'static, [Cow<'static, str>]>,
    /// Whether it is a `WITHOUT ROWID` table: its records hold the key's columns first.
    pub without_rowid: bool,
    /// Where a column's type begins in the CREATE TABLE text (4 spaces, then the
    /// name padded to `width - 1`). Every file stores that text, so it stays as the
    /// first builds wrote it, byte for byte.
    width: usize,
}

const INT: &str = "INTEGER NOT NULL";
const REAL: &str = "REAL NOT NULL";
const TEXT: &str = "TEXT NOT NULL";
/// A column naming its run: every table's but `meta`'s and `runs`'.
const RUN_ID: Column = column("run_id", "INTEGER NOT NULL REFERENCES runs (run_id)", "the run (`runs.run_id`)");
// The moves an obstacle was seen to make in its turns, counted (a step that several
// readings explain in equal parts in `model_counts`).
const STAY: Column = column("stay", REAL, "the turns it stayed");
const UP: Column = column("up", REAL, "the turns it moved up");
const DOWN: Column = column("down", REAL, "the turns it moved down");
const LEFT: Column = column("left", REAL, "the turns it moved left");
const RIGHT: Column = column("right", REAL, "the turns it moved right");
const PICTURE: Column = column("picture", INT, "which neighbours are open: bits `1` up, `2` down, `4` left, `8` right");
const HEADING: Column = column("heading", INT, "`-1` none, else the action id of the obstacle's last move");

/// A key of fixed names.
const fn key(names: &'static [Cow<'static, str>]) -> Cow<'static, [Cow<'static, str>]> {
    Cow::Borrowed(names)
}

/// `meta`: the file's facts, one `key` a row (`docs/policy-file.md` lists the keys).
pub(crate) const META: Table = Table {
    name: "meta",
    columns: Cow::Borrowed(&[
        column("key", "TEXT PRIMARY KEY NOT NULL", "the fact's name"),
        column("value", TEXT, "its value, as text"),
    ]),
    key: key(&[]),
    without_rowid: true,
    width: 6,
};

/// `runs`: one row a run.
pub(crate) const RUNS: Table = Table {
    name: "runs",
    columns: Cow::Borrowed(&[
        column("run_id", "INTEGER PRIMARY KEY", "the run's id, from 0"),
        column("seed", INT, "the seed of its episode generators (a u64 stored as the i64 of the same bits)"),
        column("master_seed", INT, "the training's master seed, which `seed` came from"),
        column("exploration", TEXT, "`paper` or `epsilon`"),
        column("start", TEXT, "`uniform` or `layout`"),
        column("alpha", REAL, "the learning rate"),
        column("gamma", REAL, "the discount"),
        column("max_steps", INT, "the most steps of an episode"),
        column("block_size", INT, "the episodes of a block of `blocks`"),
        column("config", TEXT, "the whole training configuration, as JSON"),
        column("episodes", INT, "the episodes played, over every resume"),
        column("steps", INT, "the steps of all its episodes"),
        column("wall_seconds", REAL, "the seconds spent learning, summed over resumes"),
        column("interrupted", INT, "1 when Ctrl-C or SIGTERM stopped its last training early"),
        column("visited_states", INT, "its rows in `q_values`"),
        column("eval_episodes", INT, "the episodes its greedy evaluation drew"),
        column("eval_seed", INT, "that evaluation's seed"),
        column("eval_success", REAL, "the fraction of them that succeeded"),
        column("eval_collision", REAL, "the fraction that ended in a collision"),
        column("eval_empty_handed", REAL, "the fraction that ended empty-handed"),
        column("eval_timeout", REAL, "the fraction that timed out"),
        column("eval_mean_steps", REAL, "the mean steps of the successful ones"),
        column("is_default", INT, "1 for the file's default policy (exactly one run)"),
        column("learner", TEXT, "`q` for Q-learning, `model` for the model learner"),
        column("evaluation", TEXT, "that evaluation's counts, as JSON"),
    ]),
    key: key(&[]),
    without_rowid: false,
    width: 18,
};

/// `blocks`: the learning curves, one row a block of a run.
pub(crate) const BLOCKS: Table = Table {
    name: "blocks",
    columns: Cow::Borrowed(&[
        RUN_ID,
        column("block", INT, "the block, from 0"),
        column("first_episode", INT, "its first episode"),
        column("episodes", INT, "its episodes (`block_size`, or fewer in the last)"),
        column("success", INT, "those that succeeded"),
        column("collision", INT, "those that ended in a collision"),
        column("empty_handed", INT, "those that ended empty-handed"),
        column("timeout", INT, "those that timed out"),
        column("steps", INT, "the steps of its episodes"),
        column("mean_length", REAL, "the mean steps of its episodes"),
    ]),
    key: key(&[Cow::Borrowed("run_id"), Cow::Borrowed("block")]),
    without_rowid: true,
    width: 14,
};

/// `model_counts`: a model run's moves seen by local picture.
pub(crate) const MODEL_COUNTS: Table = Table {
    name: "model_counts",
    columns: Cow::Borrowed(&[
        RUN_ID,
        PICTURE,
        column("open", TEXT, "the same as words (`up left right`; empty for none)"),
        STAY,
        UP,
        DOWN,
        LEFT,
        RIGHT,
    ]),
    key: key(&[Cow::Borrowed("run_id"), Cow::Borrowed("picture")]),
    without_rowid: true,
    width: 8,
};

/// `plans`: the model learner's learning curve, one row a plan of a run.
pub(crate) const PLANS: Table = Table {
    name: "plans",
    columns: Cow::Borrowed(&[
        RUN_ID,
        column("plan", INT, "the plan, from 0"),
        column("episodes", INT, "the episodes of experience when it planned"),
        column("observations", REAL, "the obstacle turns counted so far"),
        column("sweeps", INT, "the sweeps of its value iteration"),
        column("seconds", REAL, "the seconds of its value iteration"),
        column("eval_episodes", INT, "the episodes of the planned policy's greedy evaluation"),
        column("success", REAL, "the fraction of them that succeeded"),
        column("collision", REAL, "the fraction that ended in a collision"),
        column("empty_handed", REAL, "the fraction that ended empty-handed"),
        column("timeout", REAL, "the fraction that timed out"),
        column("evaluation", TEXT, "that evaluation's counts, as JSON"),
    ]),
    key: key(&[Cow::Borrowed("run_id"), Cow::Borrowed("plan")]),
    without_rowid: true,
    width: 15,
};

/// The tables every file has before `q_values`, in the order of the schema's text.
const FIXED: [&Table; 5] = [&META, &RUNS, &BLOCKS, &MODEL_COUNTS, &PLANS];

/// `model_heading_counts`: on a house whose situations hold headings (SPEC §10), a
/// model run's moves seen by (picture, heading), of the steps one reading explains.
pub(crate) const MODEL_HEADING_COUNTS: Table = Table {
    name: "model_heading_counts",
    columns: Cow::Borrowed(&[RUN_ID, PICTURE, HEADING, STAY, UP, DOWN, LEFT, RIGHT]),
    key: key(&[Cow::Borrowed("run_id"), Cow::Borrowed("picture"), Cow::Borrowed("heading")]),
    without_rowid: true,
    width: 8,
};

/// `model_cell_counts`: the same by (cell, picture, heading), the rows of moves seen only.
pub(crate) const MODEL_CELL_COUNTS: Table = Table {
    name: "model_cell_counts",
    columns: Cow::Borrowed(&[
        RUN_ID,
        column("cell_x", INT, "the obstacle's free cell"),
        column("cell_y", INT, "the obstacle's free cell"),
        PICTURE,
        HEADING,
        STAY,
        UP,
        DOWN,
        LEFT,
        RIGHT,
    ]),
    key: key(&[
        Cow::Borrowed("run_id"),
        Cow::Borrowed("cell_x"),
        Cow::Borrowed("cell_y"),
        Cow::Borrowed("picture"),
        Cow::Borrowed("heading"),
    ]),
    without_rowid: true,
    width: 8,
};

/// `model_ambiguous_moves`: the steps several readings explain, in a file that keeps
/// them ([`keeps_ambiguous`]), one row an obstacle's turn of a reading.
pub(crate) const MODEL_AMBIGUOUS_MOVES: Table = Table {
    name: "model_ambiguous_moves",
    columns: Cow::Borrowed(&[
        RUN_ID,
        column("step", INT, "the distinct steps of a run, numbered from 0 in their order"),
        column("times", INT, "how often that step was seen (the same on each of its rows)"),
        column("reading", INT, "the reading, from 0"),
        column("obstacle", INT, "the obstacle's place in the order of moving (SPEC §9)"),
        column("cell_x", INT, "its cell before the step"),
        column("cell_y", INT, "its cell before the step"),
        PICTURE,
        HEADING,
        column("move", INT, "`-1` stay, else the action id"),
    ]),
    key: key(&[Cow::Borrowed("run_id"), Cow::Borrowed("step"), Cow::Borrowed("reading"), Cow::Borrowed("obstacle")]),
    without_rowid: true,
    width: 9,
};

// The key of a phase in tables `slices`, `phases` and `planning`: the run, the
// human's cell, and the ball's key (`-1` for the human's held phase).
const PHASE_HUMAN_X: Column = column("human_x", INT, "the human's cell");
const PHASE_HUMAN_Y: Column = column("human_y", INT, "the human's cell");
const PHASE_HOLDING: Column = column("holding", INT, "1 for the human's held phase, else 0");
const PHASE_BALL_KEY: Column = column("ball_key", INT, "`ball_y * width + ball_x`, `-1` for the held phase");
const PHASE_KEY: &[Cow<'static, str>] = &[
    Cow::Borrowed("run_id"),
    Cow::Borrowed("human_x"),
    Cow::Borrowed("human_y"),
    Cow::Borrowed("holding"),
    Cow::Borrowed("ball_key"),
];

/// `slices`: in a policy planned on demand, the phases of (human, ball) slices it
/// holds, one row a phase.
pub(crate) const SLICES: Table = Table {
    name: "slices",
    columns: Cow::Borrowed(&[
        RUN_ID,
        PHASE_HUMAN_X,
        PHASE_HUMAN_Y,
        PHASE_HOLDING,
        PHASE_BALL_KEY,
        column("ball_x", "INTEGER", "the ball's cell, NULL for the held phase"),
        column("ball_y", "INTEGER", "the ball's cell, NULL for the held phase"),
        column("rows", INT, "its live states: those of its phase a step starts from"),
    ]),
    key: key(PHASE_KEY),
    without_rowid: true,
    width: 9,
};

/// The query of whether table `slices` holds a phase (`?1` run, `?2 .. ?5` its key).
pub(crate) const PRESENT_SQL: &str =
    "SELECT 1 FROM slices WHERE run_id = ?1 AND human_x = ?2 AND human_y = ?3 AND holding = ?4 AND ball_key = ?5";

/// `phases`: in a policy planned on demand, the rows of each phase `slices` lists, one
/// row a phase, each state's greedy action and value in the order of the phase's
/// slice-local index (`free_index` of the robot + free cells x the obstacles' index).
pub(crate) const PHASES: Table = Table {
    name: "phases",
    columns: Cow::Borrowed(&[
        RUN_ID,
        PHASE_HUMAN_X,
        PHASE_HUMAN_Y,
        PHASE_HOLDING,
        PHASE_BALL_KEY,
        column(
            "actions",
            TEXT,
            "one letter a state: `u`, `d`, `l`, `r` its greedy action (ties to the first), `.` where no step starts",
        ),
        column(
            "q_best",
            "BLOB NOT NULL",
            "each state's greedy Q value, a 4-byte little-endian IEEE float, in the same order (0 where no step starts)",
        ),
    ]),
    key: key(PHASE_KEY),
    without_rowid: false,
    width: 9,
};

/// `cells`: in a policy planned on demand, the free cells and their indices (reading
/// order), which a phase's slice-local index counts in.
pub(crate) const CELLS: Table = Table {
    name: "cells",
    columns: Cow::Borrowed(&[
        column("x", INT, "the cell"),
        column("y", INT, "the cell"),
        column("free_index", INT, "its index among the free cells, by `y` then `x`"),
    ]),
    key: key(&[Cow::Borrowed("x"), Cow::Borrowed("y")]),
    without_rowid: true,
    width: 11,
};

/// `binomials`: in a policy planned on demand of two or more obstacles, the binomial
/// coefficients the index of the obstacles' set is a sum of.
pub(crate) const BINOMIALS: Table = Table {
    name: "binomials",
    columns: Cow::Borrowed(&[
        column("n", INT, "from 0 to the free cells less one"),
        column("k", INT, "from 1 to the obstacles"),
        column("value", INT, "`C(n, k)`"),
    ]),
    key: key(&[Cow::Borrowed("n"), Cow::Borrowed("k")]),
    without_rowid: true,
    width: 6,
};

/// `planning`: in a policy planned on demand, the phases a planner (`househelper plan`,
/// Python's `plan_slices`) is planning now, one row a phase, so that a planner beside
/// it waits for them instead of planning them twice. A planner adds its rows before it
/// plans and removes each with the phase's commit; a row whose process is gone (killed)
/// is taken over by the next planner. Created by the first planner that writes in a
/// file; empty whenever no planner runs.
pub(crate) const PLANNING: Table = Table {
    name: "planning",
    columns: Cow::Borrowed(&[
        RUN_ID,
        PHASE_HUMAN_X,
        PHASE_HUMAN_Y,
        PHASE_HOLDING,
        PHASE_BALL_KEY,
        column("host", TEXT, "the machine the planner runs on"),
        column("pid", INT, "its process id there"),
        column("planner", INT, "which of that process's planners (a number it drew)"),
        column("since", INT, "when it began, in seconds since 1970 (UTC)"),
    ]),
    key: key(PHASE_KEY),
    without_rowid: true,
    width: 9,
};

/// `exact_humans`: what an exact evaluation (`househelper eval`) of a run has done, one
/// row a human, so that an evaluation stopped part way goes on where it stopped.
/// Created by the first evaluation that keeps a human; rows of another house, horizon
/// or damaged bytes are not read (the human is evaluated again and its row replaced).
pub(crate) const EXACT_HUMANS: Table = Table {
    name: "exact_humans",
    columns: Cow::Borrowed(&[
        RUN_ID,
        column("house", TEXT, "the house evaluated in: the FNV-1a hash of its layout TOML, 16 hex digits"),
        column("max_steps", INT, "the horizon"),
        PHASE_HUMAN_X,
        PHASE_HUMAN_Y,
        column(
            "ends",
            "BLOB NOT NULL",
            "per ball of the human's slices, the valid starts' summed success, collision and empty-handed \
             probabilities and their weight, then each layout start's index and ends (`HumanEnds::to_bytes`)",
        ),
    ]),
    key: key(&[
        Cow::Borrowed("run_id"),
        Cow::Borrowed("house"),
        Cow::Borrowed("max_steps"),
        Cow::Borrowed("human_x"),
        Cow::Borrowed("human_y"),
    ]),
    without_rowid: true,
    width: 10,
};

/// The columns of `q_values` before the obstacles'.
const Q_VALUES_BEFORE: [Column; 3] =
    [RUN_ID, column("robot_x", INT, "the robot's cell"), column("robot_y", INT, "the robot's cell")];

/// The columns of the first obstacle in `q_values`, the heading's on a house whose
/// situations hold headings only; the `i`-th obstacle's are named `obstacle{i}_x`, ...
/// ([`obstacle_key_columns`]).
const Q_VALUES_OBSTACLE: [Column; 3] = [
    column("obstacle_x", INT, "the first obstacle's cell (by `y`, then `x`); `obstacle2_x`, ... for the others"),
    column("obstacle_y", INT, "the first obstacle's cell; `obstacle2_y`, ... for the others"),
    column(
        "obstacle_heading",
        INT,
        "only on a house whose obstacles walk with headings: `-1` none, else the action id of its last move; \
         `obstacle2_heading`, ... for the others",
    ),
];

/// The columns of `q_values` after the obstacles'.
const Q_VALUES_AFTER: [Column; 11] = [
    column("human_x", INT, "the human's cell"),
    column("human_y", INT, "the human's cell"),
    column("holding", INT, "1 when the robot holds the ball, else 0"),
    column("ball_key", INT, "`ball_y * width + ball_x`, `-1` when held"),
    column("ball_x", "INTEGER", "the ball's cell, NULL when held"),
    column("ball_y", "INTEGER", "the ball's cell, NULL when held"),
    column("state", INT, "the dense state index"),
    column("q_up", REAL, "the Q value of moving up"),
    column("q_down", REAL, "the Q value of moving down"),
    column("q_left", REAL, "the Q value of moving left"),
    column("q_right", REAL, "the Q value of moving right"),
];

/// `q_values` of a house of `k` obstacles, each with its heading when `headings`: one
/// row a visited state (none in a policy planned on demand: `phases` holds it). The key
/// runs over the coordinates up to `holding` and `ball_key`, so that a lookup by
/// coordinates is a search of it; the human comes first, so that one human's part of
/// the table (which never changes during an episode) is one range of it.
pub(crate) fn q_values(k: u32, headings: bool) -> Table {
    let per = if headings { 3 } else { 2 };
    let obstacles = obstacle_key_columns(k, headings);
    let template = Q_VALUES_OBSTACLE;
    let obstacle_columns = obstacles
        .iter()
        .zip(template.iter().take(per).cycle())
        .map(|(name, of)| Column { name: Cow::Owned(name.clone()), ..of.clone() });
    let columns: Vec<Column> =
        Q_VALUES_BEFORE.iter().cloned().chain(obstacle_columns).chain(Q_VALUES_AFTER.iter().cloned()).collect();
    let key = ["run_id", "human_x", "human_y", "robot_x", "robot_y"]
        .into_iter()
        .map(Cow::Borrowed)
        .chain(obstacles.into_iter().map(Cow::Owned))
        .chain(["holding", "ball_key"].map(Cow::Borrowed))
        .collect::<Vec<_>>();
    Table { name: "q_values", columns: Cow::Owned(columns), key: Cow::Owned(key), without_rowid: true, width: 11 }
}

impl Table {
    /// Its `CREATE TABLE` statement, as every file stores it.
    pub(crate) fn create_sql(&self) -> String {
        let width = self.width - 1;
        let mut lines: Vec<String> = self.columns.iter().map(|c| format!("    {:<width$} {}", c.name, c.sql)).collect();
        if !self.key.is_empty() {
            lines.push(format!("    PRIMARY KEY ({})", self.key.join(", ")));
        }
        let rowid = if self.without_rowid { " WITHOUT ROWID" } else { "" };
        format!("CREATE TABLE {} (\n{}\n){rowid};\n", self.name, lines.join(",\n"))
    }

    /// Its `CREATE TABLE IF NOT EXISTS` statement: for the tables made by the first
    /// writer that needs them (`planning`, `exact_humans`).
    pub(crate) fn create_if_missing_sql(&self) -> String {
        self.create_sql().replacen("CREATE TABLE", "CREATE TABLE IF NOT EXISTS", 1)
    }

    /// Its columns' names, comma-separated, in their order.
    pub(crate) fn names(&self) -> String {
        self.columns.iter().map(|c| c.name.as_ref()).collect::<Vec<_>>().join(", ")
    }

    /// The INSERT of one row, its values named after the columns (`:run_id`, ...): a
    /// row is given by name, in any order.
    pub(crate) fn insert_sql(&self) -> String {
        let marks: Vec<String> = self.columns.iter().map(|c| format!(":{}", c.name)).collect();
        format!("INSERT INTO {} ({}) VALUES ({})", self.name, self.names(), marks.join(", "))
    }

    /// The SELECT of all its columns, in their order, followed by `rest` (`WHERE ...`).
    pub(crate) fn select_sql(&self, rest: &str) -> String {
        format!("SELECT {} FROM {} {rest}", self.names(), self.name)
    }

    /// The place of column `name` among its columns (and in [`Table::select_sql`]'s
    /// rows); `None` for a name it does not declare.
    pub(crate) fn position(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// Its columns in the order of a record on disk: a `WITHOUT ROWID` table's key's
    /// columns first, then the others in their order.
    #[cfg(test)]
    pub(crate) fn record_columns(&self) -> Vec<&str> {
        let rest = self.columns.iter().map(|c| c.name.as_ref()).filter(|n| !self.key.iter().any(|k| k == n));
        self.key.iter().map(AsRef::as_ref).chain(rest).collect()
    }
}

/// The obstacle columns of `q_values` for `k` obstacles, in reading order:
/// `obstacle_x, obstacle_y` for the first, then `obstacle2_x, obstacle2_y`, ...
pub fn obstacle_columns(k: u32) -> Vec<[String; 2]> {
    (1..=k)
        .map(|i| {
            let name = if i == 1 { "obstacle".to_owned() } else { format!("obstacle{i}") };
            [format!("{name}_x"), format!("{name}_y")]
        })
        .collect()
}

/// The key columns of the obstacles in `q_values` for `k` obstacles, in reading order:
/// [`obstacle_columns`], each obstacle's followed by its heading's column
/// (`obstacle_heading`, `obstacle2_heading`, ...) when the house's situations hold
/// headings (SPEC §10's heading walk): `-1` for none, else the action id of the
/// obstacle's last move (`0 up, 1 down, 2 left, 3 right`).
pub fn obstacle_key_columns(k: u32, headings: bool) -> Vec<String> {
    obstacle_columns(k)
        .into_iter()
        .flat_map(|[x, y]| {
            let heading = headings.then(|| format!("{}_heading", x.trim_end_matches("_x")));
            [Some(x), Some(y), heading].into_iter().flatten()
        })
        .collect()
}

/// The tables, index and views of the policy file of a house of `k` obstacles: the
/// tables every file has, then `q_values` and its views. The `policy` view picks the
/// default run with a scalar subquery rather than a join, so that a lookup through it
/// stays a search of the key (a join makes SQLite scan the whole table). Coordinates
/// follow SPEC §1 (x left to right, y top to bottom); action ids are
/// `0 up, 1 down, 2 left, 3 right`.
pub fn schema_sql(k: u32) -> String {
    schema_sql_with(k, false)
}

/// [`schema_sql`] with each obstacle's heading in the key when `headings` (see
/// [`obstacle_key_columns`]).
pub fn schema_sql_with(k: u32, headings: bool) -> String {
    let fixed: String = FIXED.iter().flat_map(|t| ["\n".to_owned(), t.create_sql()]).collect();
    let names = obstacle_key_columns(k, headings).join(", ");
    format!(
        r"{fixed}
{}
CREATE VIEW best_actions AS
SELECT run_id, robot_x, robot_y, {names}, human_x, human_y, ball_x, ball_y, holding,
       CASE WHEN q_up >= q_down AND q_up >= q_left AND q_up >= q_right THEN 0
            WHEN q_down >= q_left AND q_down >= q_right THEN 1
            WHEN q_left >= q_right THEN 2
            ELSE 3 END AS action,
       CASE WHEN q_up >= q_down AND q_up >= q_left AND q_up >= q_right THEN 'up'
            WHEN q_down >= q_left AND q_down >= q_right THEN 'down'
            WHEN q_left >= q_right THEN 'left'
            ELSE 'right' END AS action_name,
       max(q_up, q_down, q_left, q_right) AS q_best
FROM q_values;

CREATE VIEW policy AS
SELECT * FROM best_actions WHERE run_id = (SELECT run_id FROM runs WHERE is_default = 1);
",
        q_values(k, headings).create_sql()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every declared table: those of every file, of a heading house, and `q_values`
    /// of one obstacle with its heading (the doc's table lists the first obstacle's).
    fn declared() -> Vec<Table> {
        let optional = [
            &MODEL_HEADING_COUNTS,
            &MODEL_CELL_COUNTS,
            &MODEL_AMBIGUOUS_MOVES,
            &SLICES,
            &PHASES,
            &CELLS,
            &BINOMIALS,
            &PLANNING,
            &EXACT_HUMANS,
        ];
        FIXED.into_iter().chain(optional).cloned().chain([q_values(1, true)]).collect()
    }

    /// The schema texts every earlier file stores, by the FNV-1a hash of each: the text
    /// of [`schema_sql_with`] for each (obstacles, headings), and of each table a file
    /// makes only when it needs it. They are the texts of the build before column
    /// declarations, which every file keeps in `sqlite_master`, so that a change is a
    /// new schema version (the texts themselves: `git show
    /// 2ca1676:crates/store/tests/data/schema.sql`).
    const STORED: [(&str, u64); 8] = [
        ("k=1 headings=false", 0x1e93_02d2_d49a_dada),
        ("k=2 headings=false", 0x43e7_774c_e991_5171),
        ("k=2 headings=true", 0x216b_e51a_a7fc_fcc1),
        ("k=4 headings=true", 0x70bc_166d_0a04_8476),
        ("model_heading_counts", 0x3fb4_3ed8_27da_9cae),
        ("model_cell_counts", 0xc4b9_8935_29bb_d9ce),
        ("model_ambiguous_moves", 0x506b_c730_819a_ad01),
        ("slices", 0x2d9c_0904_a2f9_5a6d),
    ];

    /// The 64-bit FNV-1a hash of `text`.
    fn fnv1a(text: &str) -> u64 {
        text.bytes().fold(0xcbf2_9ce4_8422_2325, |hash, byte| (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3))
    }

    #[test]
    fn the_schema_text_is_what_every_earlier_file_stores() {
        let cases = [(1, false), (2, false), (2, true), (4, true)];
        let schemas = cases.map(|(k, headings)| (format!("k={k} headings={headings}"), schema_sql_with(k, headings)));
        let tables = [&MODEL_HEADING_COUNTS, &MODEL_CELL_COUNTS, &MODEL_AMBIGUOUS_MOVES, &SLICES]
            .map(|table| (table.name.to_owned(), table.create_sql()));
        let made: Vec<(String, String)> = schemas.into_iter().chain(tables).collect();
        let names: Vec<&str> = made.iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(names, STORED.map(|(name, _)| name));
        for ((name, text), (_, stored)) in made.iter().zip(STORED) {
            assert_eq!(
                fnv1a(text),
                stored,
                "the schema text `{name}` is not what earlier files store; it reads:\n{text}"
            );
        }
    }

    #[test]
    fn the_doc_lists_each_tables_declared_columns() {
        let doc = include_str!("../../../docs/policy-file.md");
        let lines: Vec<&str> = doc.lines().collect();
        let header = |name: &str| format!("| `{name}` column | SQL type | meaning |");
        let tables = declared();
        for table in &tables {
            let expected: Vec<String> =
                table.columns.iter().map(|c| format!("| `{}` | {} | {} |", c.name, c.sql, c.doc)).collect();
            let table_text = format!("{}\n|---|---|---|\n{}", header(table.name), expected.join("\n"));
            let at = lines.iter().position(|l| *l == header(table.name));
            let at = at.unwrap_or_else(|| {
                panic!("docs/policy-file.md has no table of `{}`'s columns; it should read:\n{table_text}", table.name)
            });
            let rows: Vec<&str> = lines[at + 2..].iter().take_while(|l| l.starts_with('|')).copied().collect();
            assert_eq!(
                rows, expected,
                "docs/policy-file.md's table of `{}` is not its declared columns; it should read:\n{table_text}",
                table.name
            );
        }
        // And it has no table of a table this build does not declare.
        for line in lines.iter().filter(|l| l.ends_with(" column | SQL type | meaning |")) {
            assert!(tables.iter().any(|t| *line == header(t.name)), "docs/policy-file.md: `{line}` is of no table");
        }
    }

    #[test]
    fn a_records_columns_are_the_key_then_the_others() {
        let q = q_values(2, false);
        assert_eq!(
            q.record_columns().join(", "),
            "run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, holding, \
             ball_key, ball_x, ball_y, state, q_up, q_down, q_left, q_right"
        );
        assert_eq!(RUNS.record_columns().join(", "), RUNS.names());
        assert_eq!(
            SLICES.insert_sql(),
            "INSERT INTO slices (run_id, human_x, human_y, holding, ball_key, ball_x, ball_y, rows) VALUES (:run_id, \
             :human_x, :human_y, :holding, :ball_key, :ball_x, :ball_y, :rows)"
        );
        assert_eq!(q.position("robot_y"), Some(2));
        assert_eq!(q.position("obstacle2_y"), Some(6));
        assert_eq!(q.position("obstacle_heading"), None);
    }

    #[test]
    fn one_obstacle_keeps_the_columns_of_one_obstacle() {
        let sql = schema_sql(1);
        assert!(sql.contains(
            "PRIMARY KEY (run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, holding, ball_key)"
        ));
        let two = schema_sql(2);
        assert!(two.contains("obstacle2_y INTEGER NOT NULL,"), "{two}");
        assert!(two.contains("robot_y, obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, holding"), "{two}");
        let conn = rusqlite::Connection::open_in_memory().unwrap();
        conn.execute_batch(&schema_sql(4)).unwrap();
        assert_eq!(schema_sql(2), schema_sql_with(2, false));
        let headed = schema_sql_with(2, true);
        assert!(
            headed.contains("robot_y, obstacle_x, obstacle_y, obstacle_heading, obstacle2_x, obstacle2_y, obstacle2_heading, holding"),
            "{headed}"
        );
        rusqlite::Connection::open_in_memory().unwrap().execute_batch(&schema_sql_with(4, true)).unwrap();
    }
}
