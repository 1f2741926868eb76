//! Writing a policy file: everything into a temporary file next to the target, then
//! one rename, so that a crash or a kill leaves the old file or the complete new one.

use std::path::{Path, PathBuf};

use househelper_core::{Cell, Evaluation, House, Parts, Run, TrainConfig};
use rusqlite::{Connection, params};

use crate::schema::{FORMAT, SCHEMA_SQL, SCHEMA_VERSION};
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
    {
        let mut conn = Connection::open(tmp.path()).map_err(sql)?;
        write_all(&mut conn, house, runs).map_err(sql)?;
        conn.close().map_err(|(_, e)| sql(e))?;
    }
    // A temporary file is private (0600); a policy file is an ordinary file.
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
            Error::Io { what: "cannot move the new policy file to", path: path.to_owned(), source: e.error }
        }
    })?;
    // The rename is durable once the folder is flushed (a power cut could undo it
    // before); where a folder cannot be opened for that, the rename stands anyway.
    if let Ok(folder) = std::fs::File::open(&dir) {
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

fn write_all(conn: &mut Connection, house: &House, runs: &[RunRecord<'_>]) -> rusqlite::Result<()> {
    // The file is private until the rename: no journal is needed for safety.
    conn.execute_batch(
        "PRAGMA page_size = 65536; PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF; PRAGMA cache_size = -262144;
         PRAGMA temp_store = MEMORY; PRAGMA threads = 2;",
    )?;
    let tx = conn.transaction()?;
    tx.execute_batch(SCHEMA_SQL)?;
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
        ] {
            meta.execute(params![k, v])?;
        }
        tx.execute("INSERT INTO meta (key, value) VALUES ('created_at', strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))", [])?;
    }
    for r in runs {
        write_run(&tx, house, r)?;
    }
    tx.commit()
}

fn write_run(tx: &rusqlite::Transaction<'_>, house: &House, r: &RunRecord<'_>) -> rusqlite::Result<()> {
    let run = r.run;
    let c = r.config;
    let e = &r.evaluation;
    let config = serde_json::to_string(c).expect("a config serialises");
    tx.execute(
        "INSERT INTO runs VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19,
                                  ?20, ?21, ?22, ?23)",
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
        ],
    )?;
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
    write_q_values(tx, house, run)?;
    Ok(())
}

/// Rows of `q_values` per INSERT statement: one statement per row cost 2 us a row,
/// 256 per statement 1.5 us.
const ROWS_PER_INSERT: usize = 256;
/// Columns of `q_values`.
const Q_COLUMNS: usize = 16;

/// The visited states of a run, in primary-key order so that the B-tree only appends:
/// generated in that order (free cells by x then y; balls by `y * width + x`, which is
/// ball-index order, held last) rather than sorted.
fn write_q_values(tx: &rusqlite::Transaction<'_>, house: &House, run: &Run) -> rusqlite::Result<()> {
    let width = i64::from(house.width());
    let mut by_column: Vec<(u32, Cell)> = house.free_cells().iter().copied().zip(0..).map(|(c, i)| (i, c)).collect();
    by_column.sort_by_key(|&(_, c)| (c.x, c.y));
    let held = house.held();
    let mut rows: Vec<([i64; 12], [f64; 4])> = Vec::with_capacity(run.q.visited());
    for &(robot, rc) in &by_column {
        for &(obstacle, oc) in &by_column {
            for &(human, hc) in &by_column {
                // Not holding (balls in key order), then holding.
                for ball in (0..held).chain(std::iter::once(held)) {
                    let state = house.index(Parts { robot, obstacle, human, ball });
                    if !run.q.is_visited(state) {
                        continue;
                    }
                    let cell = (ball != held).then(|| house.ball_cells()[ball as usize]);
                    let (bx, by) = cell.map_or((-1, -1), |b| (i64::from(b.x), i64::from(b.y)));
                    let key = [
                        i64::from(run.index),
                        i64::from(rc.x),
                        i64::from(rc.y),
                        i64::from(oc.x),
                        i64::from(oc.y),
                        i64::from(hc.x),
                        i64::from(hc.y),
                        i64::from(cell.is_none()),
                        if cell.is_none() { -1 } else { by * width + bx },
                        bx,
                        by,
                        i64::from(state),
                    ];
                    rows.push((key, run.q.row(state).map(f64::from)));
                }
            }
        }
    }
    let placeholders = |n: usize| {
        let one = format!("({})", vec!["?"; Q_COLUMNS].join(","));
        format!("INSERT INTO q_values VALUES {}", vec![one; n].join(","))
    };
    let mut full = tx.prepare(&placeholders(ROWS_PER_INSERT))?;
    for chunk in rows.chunks(ROWS_PER_INSERT) {
        let mut partial;
        let st = if chunk.len() == ROWS_PER_INSERT {
            &mut full
        } else {
            partial = tx.prepare(&placeholders(chunk.len()))?;
            &mut partial
        };
        let mut i = 1;
        for (ints, q) in chunk {
            for (c, &v) in ints.iter().enumerate() {
                // Held balls have NULL coordinates (columns 9 and 10).
                if (c == 9 || c == 10) && v < 0 {
                    st.raw_bind_parameter(i, rusqlite::types::Null)?;
                } else {
                    st.raw_bind_parameter(i, v)?;
                }
                i += 1;
            }
            for &v in q {
                st.raw_bind_parameter(i, v)?;
                i += 1;
            }
        }
        st.raw_execute()?;
    }
    Ok(())
}
