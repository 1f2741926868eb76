//! Writing a policy file: everything into a temporary file next to the target, then
//! one rename, so that a crash or a kill leaves the old file or the complete new one.

use std::path::{Path, PathBuf};

use househelper_core::{Cell, Evaluation, House, Parts, QTable, Run, TrainConfig};
use rusqlite::{Connection, params};

use crate::btree::{TreeWriter, Value, encode_record, record_buffer};
use crate::schema::{FORMAT, SCHEMA_VERSION, schema_sql};
use crate::{Error, PolicyFile, Result};

/// One run as it goes into a policy file.
#[derive(Debug, Clone, Copy)]
pub struct RunRecord<'a> {
    /// The run: seed, Q table, blocks, generator.
    pub run: &'a Run,
    /// The settings it learned with.
    pub config: &'a TrainConfig,
    /// The master seed its seed came from.
    pub master_seed: u64,
    /// Its greedy evaluation.
    pub evaluation: Evaluation,
    /// The seed of that evaluation.
    pub eval_seed: u64,
    /// Whether it is the file's default policy (exactly one run should be).
    pub is_default: bool,
}

impl<'a> RunRecord<'a> {
    /// The records of one training: run `i` with `configs[i]`, `master_seeds[i]` and
    /// `evaluations[i]`, the default being the best evaluation
    /// ([`househelper_core::best_run`]).
    pub fn of_training(
        runs: &'a [Run],
        evaluations: &[Evaluation],
        configs: &'a [TrainConfig],
        master_seeds: &[u64],
        eval_seed: u64,
    ) -> Vec<RunRecord<'a>> {
        let best = househelper_core::best_run(evaluations);
        runs.iter()
            .zip(evaluations)
            .zip(configs)
            .zip(master_seeds)
            .enumerate()
            .map(|(i, (((run, &evaluation), config), &master_seed))| RunRecord {
                run,
                config,
                master_seed,
                evaluation,
                eval_seed,
                is_default: i == best,
            })
            .collect()
    }
}

/// Writes a policy file for `house` with `runs` at `path`, atomically.
///
/// An existing `path` is replaced only when `force` is set and it is itself a
/// househelper policy file; anything else there is left untouched and is an error.
pub fn save(path: &Path, house: &House, runs: &[RunRecord<'_>], force: bool) -> Result<()> {
    save_with_pages(path, house, runs, force, PAGE_SIZE)
}

/// SQLite's largest page: the fewest pages and B-tree levels. (Tests use the smallest,
/// 512 bytes, for deep trees of few rows.)
const PAGE_SIZE: u32 = 65536;

/// [`save`] with pages of `page_size` bytes.
pub(crate) fn save_with_pages(
    path: &Path,
    house: &House,
    runs: &[RunRecord<'_>],
    force: bool,
    page_size: u32,
) -> Result<()> {
    if path.exists() {
        if !force {
            return Err(Error::Exists(path.to_owned()));
        }
        // Refuses anything that is not one of ours, including future versions.
        PolicyFile::open(path)?;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".househelper-")
        .suffix(".sqlite.tmp")
        .tempfile_in(&dir)
        .map_err(|source| Error::Io { what: "cannot create a temporary file in", path: dir.clone(), source })?;
    let sql = |source| Error::Sqlite { path: path.to_owned(), source };
    let root = {
        let mut conn = Connection::open(tmp.path()).map_err(sql)?;
        let root = write_all(&mut conn, house, runs, page_size).map_err(sql)?;
        conn.close().map_err(|(_, e)| sql(e))?;
        root
    };
    write_q_values(tmp.as_file(), root, house, runs).map_err(|source| Error::Io {
        what: "cannot write the Q values of",
        path: path.to_owned(),
        source,
    })?;
    publish(tmp, path, &dir, force, "cannot move the new policy file to")
}

/// Makes the finished temporary file `tmp` (in folder `dir`) the file at `path`: an
/// ordinary file's permissions, flushed, renamed into place (over an existing file
/// only with `force`), the folder flushed so that the rename is durable (a power cut
/// could undo it before; where a folder cannot be opened for that, the rename stands
/// anyway). `moving` says what failed if the rename does (`cannot move the new policy
/// file to`).
pub(crate) fn publish(
    tmp: tempfile::NamedTempFile,
    path: &Path,
    dir: &Path,
    force: bool,
    moving: &'static str,
) -> Result<()> {
    // A temporary file is private (0600); the file it becomes is an ordinary one.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let perms = std::fs::Permissions::from_mode(0o644);
        tmp.as_file().set_permissions(perms).map_err(|source| Error::Io {
            what: "cannot set permissions of",
            path: tmp.path().to_owned(),
            source,
        })?;
    }
    tmp.as_file().sync_all().map_err(|source| Error::Io {
        what: "cannot flush",
        path: tmp.path().to_owned(),
        source,
    })?;
    let result = if force { tmp.persist(path).map(drop) } else { tmp.persist_noclobber(path).map(drop) };
    result.map_err(|e| {
        if e.error.kind() == std::io::ErrorKind::AlreadyExists {
            Error::Exists(path.to_owned())
        } else {
            Error::Io { what: moving, path: path.to_owned(), source: e.error }
        }
    })?;
    if let Ok(folder) = std::fs::File::open(dir) {
        let _ = folder.sync_all();
    }
    Ok(())
}

/// Fails when a policy file could not be written at `path` later: `path` is a
/// directory, its folder is missing or not writable, or it exists and `force` is not
/// set or it is not a househelper policy file. Training calls this first, so that a
/// long training never ends in an unwritable output.
pub fn check_output(path: &Path, force: bool) -> Result<()> {
    if path.is_dir() {
        return Err(Error::Output(format!("output `{}` is a directory; give a file name", path.display())));
    }
    if path.exists() {
        if !force {
            return Err(Error::Exists(path.to_owned()));
        }
        PolicyFile::open(path)?;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::Output(format!("output folder `{}` does not exist", dir.display())));
    }
    tempfile::Builder::new().prefix(".househelper-check-").tempfile_in(dir).map_err(|source| Error::Io {
        what: "cannot write in output folder",
        path: dir.to_owned(),
        source,
    })?;
    Ok(())
}

/// Writes everything but the rows of `q_values` (see [`write_q_values`]); returns the
/// page of that table's root.
fn write_all(conn: &mut Connection, house: &House, runs: &[RunRecord<'_>], page_size: u32) -> rusqlite::Result<u32> {
    // The file is private until the rename: no journal is needed for safety.
    conn.execute_batch(&format!(
        "PRAGMA page_size = {page_size}; PRAGMA auto_vacuum = NONE; PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF;"
    ))?;
    let tx = conn.transaction()?;
    tx.execute_batch(&schema_sql(house.obstacle_count()))?;
    {
        let mut meta = tx.prepare("INSERT INTO meta (key, value) VALUES (?1, ?2)")?;
        let default_run = runs.iter().find(|r| r.is_default).map_or(0, |r| r.run.index);
        for (k, v) in [
            ("format", FORMAT.to_owned()),
            ("schema_version", SCHEMA_VERSION.to_string()),
            ("househelper_version", env!("CARGO_PKG_VERSION").to_owned()),
            ("layout_toml", house.to_toml()),
            ("default_run", default_run.to_string()),
            ("states", house.state_count().to_string()),
            ("obstacles", house.obstacle_count().to_string()),
            ("stay", house.stay().to_string()),
        ] {
            meta.execute(params![k, v])?;
        }
        tx.execute("INSERT INTO meta (key, value) VALUES ('created_at', strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))", [])?;
    }
    for r in runs {
        write_run(&tx, r)?;
    }
    let root = tx.query_row("SELECT rootpage FROM sqlite_schema WHERE name = 'q_values'", [], |r| r.get(0))?;
    tx.commit()?;
    Ok(root)
}

fn write_run(tx: &rusqlite::Transaction<'_>, r: &RunRecord<'_>) -> rusqlite::Result<()> {
    let run = r.run;
    let c = r.config;
    let e = &r.evaluation;
    let config = serde_json::to_string(c).expect("a config serialises");
    tx.execute(
        "INSERT INTO runs VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19,
                                  ?20, ?21, ?22, ?23, ?24)",
        params![
            run.index,
            run.seed as i64,
            r.master_seed as i64,
            c.exploration.name(),
            c.start.name(),
            f64::from(c.alpha),
            f64::from(c.gamma),
            c.max_steps,
            c.block,
            config,
            run.episodes as i64,
            run.steps as i64,
            run.seconds,
            run.interrupted,
            run.q.visited() as i64,
            e.episodes as i64,
            r.eval_seed as i64,
            e.success_rate(),
            e.collision_rate(),
            e.empty_handed_rate(),
            e.timeout_rate(),
            e.mean_success_steps(),
            r.is_default,
            c.learner.name(),
        ],
    )?;
    if let Some(estimate) = &run.estimate {
        let mut row = tx.prepare("INSERT INTO model_counts VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)")?;
        for (picture, c) in estimate.counts().iter().enumerate() {
            let open: Vec<&str> =
                (0..4).filter(|d| picture & (1 << d) != 0).map(|d| househelper_core::MOVE_NAMES[1 + d]).collect();
            row.execute(params![run.index, picture as i64, open.join(" "), c[0], c[1], c[2], c[3], c[4]])?;
        }
    }
    let mut plan_row = tx.prepare("INSERT INTO plans VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)")?;
    for (i, p) in run.plans.iter().enumerate() {
        let e = &p.evaluation;
        plan_row.execute(params![
            run.index,
            i as i64,
            p.episodes as i64,
            p.observations,
            p.sweeps,
            p.seconds,
            e.episodes as i64,
            e.success_rate(),
            e.collision_rate(),
            e.empty_handed_rate(),
            e.timeout_rate(),
            serde_json::to_string(e).expect("an evaluation serialises"),
        ])?;
    }
    let mut block_row = tx.prepare("INSERT INTO blocks VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)")?;
    let mut first = 0u64;
    for (i, b) in run.blocks.iter().enumerate() {
        block_row.execute(params![
            run.index,
            i as i64,
            first as i64,
            b.episodes,
            b.success,
            b.collision,
            b.empty_handed,
            b.timeout,
            b.steps as i64,
            b.mean_length()
        ])?;
        first += u64::from(b.episodes);
    }
    Ok(())
}

/// Most key columns of a `q_values` row: the robot, four obstacles, the human,
/// `holding` and `ball_key`.
const MAX_KEY: usize = 14;

/// One `q_values` row but its `run_id`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KeyedRow {
    /// `robot_x, robot_y`, each obstacle's `x, y` in reading order, `human_x, human_y,
    /// holding, ball_key`: the first `key_len`.
    key: [i64; MAX_KEY],
    key_len: usize,
    /// `ball_x, ball_y`, NULL (`None`) when the ball is held.
    ball: Option<[i64; 2]>,
    state: i64,
    q: [f32; 4],
}

/// Fills the `q_values` table (empty, its root at page `root`) of the file SQLite has
/// just written with the rows of `runs`, in primary-key order: by run id, then as
/// [`rows_in_key_order`] gives them. A NaN or infinite Q value is refused, as the
/// reader would refuse it.
fn write_q_values(file: &std::fs::File, root: u32, house: &House, runs: &[RunRecord<'_>]) -> std::io::Result<()> {
    let mut runs: Vec<&Run> = runs.iter().map(|r| r.run).collect();
    runs.sort_by_key(|r| r.index);
    let mut tree = TreeWriter::new(file, root)?;
    let mut record = [0u8; record_buffer(MAX_KEY + 8)];
    let mut last = None;
    for run in runs {
        rows_in_key_order(house, &run.q, |row| {
            if let Some(v) = row.q.iter().find(|v| !v.is_finite()) {
                let (id, state) = (run.index, row.state);
                return Err(std::io::Error::other(format!("run {id} has the Q value `{v}` in state {state}")));
            }
            // A row out of order would make a B-tree that searches miss rows.
            let key = Some((run.index, row.key, row.key_len));
            if key <= last {
                return Err(std::io::Error::other(format!(
                    "run {} state {} is out of key order",
                    run.index, row.state
                )));
            }
            last = key;
            let len = encode_record(&row.values(run.index), &mut record);
            tree.push(&record[..len])
        })?;
    }
    tree.finish()
}

impl KeyedRow {
    /// The row's values in column order, for run `run`: `run_id`, the key, `ball_x,
    /// ball_y, state` and the four Q values.
    pub(crate) fn values(&self, run: u32) -> Vec<Value> {
        let [x, y] = self.ball.map_or([Value::Null; 2], |b| b.map(Value::Int));
        let mut values = Vec::with_capacity(self.key_len + 8);
        values.push(Value::Int(i64::from(run)));
        values.extend(self.key[..self.key_len].iter().map(|&k| Value::Int(k)));
        values.extend([x, y, Value::Int(self.state)]);
        values.extend(self.q.map(|v| Value::Real(f64::from(v))));
        values
    }
}

/// Calls `emit` with the row of each visited state of `q`, in primary-key order:
/// generated in that order (free cells by x then y; balls by `y * width + x`, which is
/// ball-index order, held last) rather than sorted.
///
/// Key order walks the Q table with strides of thousands of rows (the ball is the last
/// key column but a high digit of the state index), a cache miss per row (0.25 s for
/// the default house); so the states of one robot cell are first gathered in memory
/// order into a buffer (770 KB for the default house) that is then read in key order
/// (0.05 s).
pub(crate) fn rows_in_key_order<E>(
    house: &House,
    q: &QTable,
    mut emit: impl FnMut(&KeyedRow) -> Result<(), E>,
) -> Result<(), E> {
    let free = house.free_cells().len() as u32;
    let sets = house.set_count() as u32;
    let balls = house.held() + 1;
    let width = i64::from(house.width());
    let xy = |c: Cell| [i64::from(c.x), i64::from(c.y)];
    let mut by_column: Vec<(u32, Cell)> = house.free_cells().iter().copied().zip(0..).map(|(c, i)| (i, c)).collect();
    by_column.sort_by_key(|&(_, c)| (c.x, c.y));
    // The obstacle sets in key order: by their cells' (x, y), in reading order.
    let set_key = |set: u32| -> Vec<i64> {
        house.set_cells(set).iter().flat_map(|&f| xy(house.free_cells()[usize::from(f)])).collect()
    };
    let mut by_set: Vec<(u32, Vec<i64>)> = (0..sets).map(|s| (s, set_key(s))).collect();
    by_set.sort_by(|a, b| a.1.cmp(&b.1));
    // Per ball index: `holding`, `ball_key` and the ball's cell (none when held).
    let ball_columns: Vec<(i64, i64, Option<[i64; 2]>)> = house
        .ball_cells()
        .iter()
        .map(|b| (0, i64::from(b.y) * width + i64::from(b.x), Some([i64::from(b.x), i64::from(b.y)])))
        .chain(std::iter::once((1, -1, None)))
        .collect();
    // One robot cell's states, at `(set * free + human) * balls + ball`.
    let per_robot = (sets * free * balls) as usize;
    let mut values = vec![[0.0f32; 4]; per_robot];
    let mut visited = vec![false; per_robot];
    for &(robot, rc) in &by_column {
        let mut state = robot;
        for human in 0..free {
            for ball in 0..balls {
                for set in 0..sets {
                    debug_assert_eq!(state, house.index(Parts { robot, obstacle: set, human, ball }));
                    let at = ((set * free + human) * balls + ball) as usize;
                    visited[at] = q.is_visited(state);
                    values[at] = *q.row(state);
                    state += free;
                }
            }
        }
        for (set, obstacles) in &by_set {
            for &(human, hc) in &by_column {
                let first = ((set * free + human) * balls) as usize;
                for (ball, &(holding, ball_key, cell)) in (0..balls).zip(&ball_columns) {
                    let at = first + ball as usize;
                    if !visited[at] {
                        continue;
                    }
                    let mut key = [0i64; MAX_KEY];
                    let mut n = 0;
                    for v in xy(rc).iter().chain(obstacles).chain(&xy(hc)).chain(&[holding, ball_key]) {
                        key[n] = *v;
                        n += 1;
                    }
                    emit(&KeyedRow {
                        key,
                        key_len: n,
                        ball: cell,
                        state: i64::from(house.index(Parts { robot, obstacle: *set, human, ball })),
                        q: values[at],
                    })?;
                }
            }
        }
    }
    Ok(())
}
