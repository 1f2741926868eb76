-- The schema text of the policy file as the build before column declarations wrote it (schema_sql_with, then the heading, ambiguous-move and slices tables): every file stores it, and schema::tests compares this build's text with it byte for byte.
-- k=1 headings=false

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

CREATE TABLE q_values (
    run_id     INTEGER NOT NULL REFERENCES runs (run_id),
    robot_x    INTEGER NOT NULL,
    robot_y    INTEGER NOT NULL,
    obstacle_x INTEGER NOT NULL,
    obstacle_y INTEGER NOT NULL,
    human_x    INTEGER NOT NULL,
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
    PRIMARY KEY (run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, holding, ball_key)
) WITHOUT ROWID;

CREATE VIEW best_actions AS
SELECT run_id, robot_x, robot_y, obstacle_x, obstacle_y, human_x, human_y, ball_x, ball_y, holding,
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
-- k=2 headings=false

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

CREATE TABLE q_values (
    run_id     INTEGER NOT NULL REFERENCES runs (run_id),
    robot_x    INTEGER NOT NULL,
    robot_y    INTEGER NOT NULL,
    obstacle_x INTEGER NOT NULL,
    obstacle_y INTEGER NOT NULL,
    obstacle2_x INTEGER NOT NULL,
    obstacle2_y INTEGER NOT NULL,
    human_x    INTEGER NOT NULL,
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
    PRIMARY KEY (run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, holding, ball_key)
) WITHOUT ROWID;

CREATE VIEW best_actions AS
SELECT run_id, robot_x, robot_y, obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, human_x, human_y, ball_x, ball_y, holding,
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
-- k=2 headings=true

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

CREATE TABLE q_values (
    run_id     INTEGER NOT NULL REFERENCES runs (run_id),
    robot_x    INTEGER NOT NULL,
    robot_y    INTEGER NOT NULL,
    obstacle_x INTEGER NOT NULL,
    obstacle_y INTEGER NOT NULL,
    obstacle_heading INTEGER NOT NULL,
    obstacle2_x INTEGER NOT NULL,
    obstacle2_y INTEGER NOT NULL,
    obstacle2_heading INTEGER NOT NULL,
    human_x    INTEGER NOT NULL,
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
    PRIMARY KEY (run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, obstacle_heading, obstacle2_x, obstacle2_y, obstacle2_heading, holding, ball_key)
) WITHOUT ROWID;

CREATE VIEW best_actions AS
SELECT run_id, robot_x, robot_y, obstacle_x, obstacle_y, obstacle_heading, obstacle2_x, obstacle2_y, obstacle2_heading, human_x, human_y, ball_x, ball_y, holding,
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
-- k=4 headings=true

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

CREATE TABLE q_values (
    run_id     INTEGER NOT NULL REFERENCES runs (run_id),
    robot_x    INTEGER NOT NULL,
    robot_y    INTEGER NOT NULL,
    obstacle_x INTEGER NOT NULL,
    obstacle_y INTEGER NOT NULL,
    obstacle_heading INTEGER NOT NULL,
    obstacle2_x INTEGER NOT NULL,
    obstacle2_y INTEGER NOT NULL,
    obstacle2_heading INTEGER NOT NULL,
    obstacle3_x INTEGER NOT NULL,
    obstacle3_y INTEGER NOT NULL,
    obstacle3_heading INTEGER NOT NULL,
    obstacle4_x INTEGER NOT NULL,
    obstacle4_y INTEGER NOT NULL,
    obstacle4_heading INTEGER NOT NULL,
    human_x    INTEGER NOT NULL,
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
    PRIMARY KEY (run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, obstacle_heading, obstacle2_x, obstacle2_y, obstacle2_heading, obstacle3_x, obstacle3_y, obstacle3_heading, obstacle4_x, obstacle4_y, obstacle4_heading, holding, ball_key)
) WITHOUT ROWID;

CREATE VIEW best_actions AS
SELECT run_id, robot_x, robot_y, obstacle_x, obstacle_y, obstacle_heading, obstacle2_x, obstacle2_y, obstacle2_heading, obstacle3_x, obstacle3_y, obstacle3_heading, obstacle4_x, obstacle4_y, obstacle4_heading, human_x, human_y, ball_x, ball_y, holding,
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
