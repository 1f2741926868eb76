//! The SQL schema of the policy file (versions 5 and 6), kept in one place.

/// The value of `meta.format` in every policy file.
pub const FORMAT: &str = "househelper-policy";

/// The newest schema version this build writes and reads (`meta.schema_version`): a
/// file that keeps the steps several readings explain ([`keeps_ambiguous`]) is version
/// 6, every other file version 5, whose tables version 6 leaves as they were.
pub const SCHEMA_VERSION: u32 = 6;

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

/// The schema version of the policy file of `house`.
pub fn schema_version_of(house: &househelper_core::House) -> u32 {
    if keeps_ambiguous(house) { AMBIGUOUS_MOVES_VERSION } else { OLDEST_SCHEMA_VERSION }
}

/// The tables before `q_values`: `meta`, `runs`, `blocks`, and the model learner's
/// `model_counts` and `plans`, the same for every house.
const FIXED_SQL: &str = r"
CREATE TABLE meta (
    key   TEXT PRIMARY KEY NOT NULL,
    value TEXT NOT NULL
) WITHOUT ROWID;

CREATE TABLE runs (
    run_id            INTEGER PRIMARY KEY,
    seed              INTEGER NOT NULL,
    master_seed       INTEGER NOT NULL,
    exploration       TEXT NOT NULL,
    start             TEXT NOT NULL,
    alpha             REAL NOT NULL,
    gamma             REAL NOT NULL,
    max_steps         INTEGER NOT NULL,
    block_size        INTEGER NOT NULL,
    config            TEXT NOT NULL,
    episodes          INTEGER NOT NULL,
    steps             INTEGER NOT NULL,
    wall_seconds      REAL NOT NULL,
    interrupted       INTEGER NOT NULL,
    visited_states    INTEGER NOT NULL,
    eval_episodes     INTEGER NOT NULL,
    eval_seed         INTEGER NOT NULL,
    eval_success      REAL NOT NULL,
    eval_collision    REAL NOT NULL,
    eval_empty_handed REAL NOT NULL,
    eval_timeout      REAL NOT NULL,
    eval_mean_steps   REAL NOT NULL,
    is_default        INTEGER NOT NULL,
    learner           TEXT NOT NULL,
    evaluation        TEXT NOT NULL
);

CREATE TABLE blocks (
    run_id        INTEGER NOT NULL REFERENCES runs (run_id),
    block         INTEGER NOT NULL,
    first_episode INTEGER NOT NULL,
    episodes      INTEGER NOT NULL,
    success       INTEGER NOT NULL,
    collision     INTEGER NOT NULL,
    empty_handed  INTEGER NOT NULL,
    timeout       INTEGER NOT NULL,
    steps         INTEGER NOT NULL,
    mean_length   REAL NOT NULL,
    PRIMARY KEY (run_id, block)
) WITHOUT ROWID;

CREATE TABLE model_counts (
    run_id  INTEGER NOT NULL REFERENCES runs (run_id),
    picture INTEGER NOT NULL,
    open    TEXT NOT NULL,
    stay    REAL NOT NULL,
    up      REAL NOT NULL,
    down    REAL NOT NULL,
    left    REAL NOT NULL,
    right   REAL NOT NULL,
    PRIMARY KEY (run_id, picture)
) WITHOUT ROWID;

CREATE TABLE plans (
    run_id         INTEGER NOT NULL REFERENCES runs (run_id),
    plan           INTEGER NOT NULL,
    episodes       INTEGER NOT NULL,
    observations   REAL NOT NULL,
    sweeps         INTEGER NOT NULL,
    seconds        REAL NOT NULL,
    eval_episodes  INTEGER NOT NULL,
    success        REAL NOT NULL,
    collision      REAL NOT NULL,
    empty_handed   REAL NOT NULL,
    timeout        REAL NOT NULL,
    evaluation     TEXT NOT NULL,
    PRIMARY KEY (run_id, plan)
) WITHOUT ROWID;
";

/// The model learner's counts by (picture, heading) on a house whose situations hold
/// headings (SPEC §10): `heading` -1 for none, else the action id of the last move; by
/// (cell, picture, heading), the rows of moves seen only; both of the steps one reading
/// explains. The steps several readings explain are in `model_ambiguous_moves`
/// ([`AMBIGUOUS_MOVES_SQL`]): one row an obstacle's turn of a reading, `step` numbering
/// the distinct steps of a run in their order, `times` how often it was seen (the same
/// on each of its rows), `move` -1 for staying, else the action id.
pub const HEADING_COUNTS_SQL: &str = r"
CREATE TABLE model_heading_counts (
    run_id  INTEGER NOT NULL REFERENCES runs (run_id),
    picture INTEGER NOT NULL,
    heading INTEGER NOT NULL,
    stay    REAL NOT NULL,
    up      REAL NOT NULL,
    down    REAL NOT NULL,
    left    REAL NOT NULL,
    right   REAL NOT NULL,
    PRIMARY KEY (run_id, picture, heading)
) WITHOUT ROWID;

CREATE TABLE model_cell_counts (
    run_id  INTEGER NOT NULL REFERENCES runs (run_id),
    cell_x  INTEGER NOT NULL,
    cell_y  INTEGER NOT NULL,
    picture INTEGER NOT NULL,
    heading INTEGER NOT NULL,
    stay    REAL NOT NULL,
    up      REAL NOT NULL,
    down    REAL NOT NULL,
    left    REAL NOT NULL,
    right   REAL NOT NULL,
    PRIMARY KEY (run_id, cell_x, cell_y, picture, heading)
) WITHOUT ROWID;
";

/// The steps several readings explain, in a file that keeps them ([`keeps_ambiguous`]).
pub const AMBIGUOUS_MOVES_SQL: &str = r"
CREATE TABLE model_ambiguous_moves (
    run_id   INTEGER NOT NULL REFERENCES runs (run_id),
    step     INTEGER NOT NULL,
    times    INTEGER NOT NULL,
    reading  INTEGER NOT NULL,
    obstacle INTEGER NOT NULL,
    cell_x   INTEGER NOT NULL,
    cell_y   INTEGER NOT NULL,
    picture  INTEGER NOT NULL,
    heading  INTEGER NOT NULL,
    move     INTEGER NOT NULL,
    PRIMARY KEY (run_id, step, reading, obstacle)
) WITHOUT ROWID;
";

/// The table of a policy planned on demand that lists the phases of (human, ball)
/// slices it holds: one row a phase, the held phase of a human with `holding = 1` and
/// `ball_key = -1`, and the `q_values` rows it has (its live states).
pub const SLICES_SQL: &str = r"
CREATE TABLE slices (
    run_id   INTEGER NOT NULL REFERENCES runs (run_id),
    human_x  INTEGER NOT NULL,
    human_y  INTEGER NOT NULL,
    holding  INTEGER NOT NULL,
    ball_key INTEGER NOT NULL,
    ball_x   INTEGER,
    ball_y   INTEGER,
    rows     INTEGER NOT NULL,
    PRIMARY KEY (run_id, human_x, human_y, holding, ball_key)
) WITHOUT ROWID;
";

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

/// The tables, index and views of the policy file of a house of `k` obstacles. The
/// primary key of `q_values` runs over the coordinates up to `holding` and
/// `ball_key`, so that a lookup by coordinates is a search of it; the human comes
/// first, so that one human's part of the table (which never changes during an
/// episode) is one range of it. The `policy` view
/// picks the default run with a scalar subquery rather than a join, so that a lookup
/// through it stays a search of that key (a join makes SQLite scan the whole table).
/// Coordinates follow SPEC §1 (x left to right, y top to bottom); action ids are
/// `0 up, 1 down, 2 left, 3 right`.
pub fn schema_sql(k: u32) -> String {
    schema_sql_with(k, false)
}

/// [`schema_sql`] with each obstacle's heading in the key when `headings` (see
/// [`obstacle_key_columns`]).
pub fn schema_sql_with(k: u32, headings: bool) -> String {
    let columns = obstacle_key_columns(k, headings);
    let defs: Vec<String> = columns.iter().map(|c| format!("    {c:<10} INTEGER NOT NULL,\n")).collect();
    let defs = defs.concat();
    let names = columns.iter().map(String::as_str).collect::<Vec<_>>().join(", ");
    format!(
        r"{FIXED_SQL}
CREATE TABLE q_values (
    run_id     INTEGER NOT NULL REFERENCES runs (run_id),
    robot_x    INTEGER NOT NULL,
    robot_y    INTEGER NOT NULL,
{defs}    human_x    INTEGER NOT NULL,
    human_y    INTEGER NOT NULL,
    holding    INTEGER NOT NULL,
    ball_key   INTEGER NOT NULL,
    ball_x     INTEGER,
    ball_y     INTEGER,
    state      INTEGER NOT NULL,
    q_up       REAL NOT NULL,
    q_down     REAL NOT NULL,
    q_left     REAL NOT NULL,
    q_right    REAL NOT NULL,
    PRIMARY KEY (run_id, human_x, human_y, robot_x, robot_y, {names}, holding, ball_key)
) WITHOUT ROWID;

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
"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
