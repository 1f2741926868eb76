//! Writing a policy file: everything into a temporary file next to the target, then
//! one rename, so that a crash or a kill leaves the old file or the complete new one.

use std::path::{Path, PathBuf};

use househelper_core::{
    Block, Cell, Estimate, Evaluation, House, Humans, Parts, PhaseRows, PlanPoint, QTable, Run, SlicePolicy, SliceRows,
    State, TrainConfig, Until,
};
use rusqlite::{Connection, ToSql, named_params};

use crate::btree::{TreeWriter, Value, encode_record, record_buffer};
use crate::schema::{
    BINOMIALS, BLOCKS, CELLS, FORMAT, META, MODEL_AMBIGUOUS_MOVES, MODEL_CELL_COUNTS, MODEL_COUNTS,
    MODEL_HEADING_COUNTS, PHASES, PLANS, RUNS, SLICES, keeps_ambiguous, schema_sql_with, schema_version_of,
};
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
    /// The episodes that evaluation drew: `evaluation.episodes`, or more for a run of
    /// some humans, which plays only the episodes of its humans.
    pub eval_episodes: u64,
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
        eval_episodes: u64,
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
                eval_episodes,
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
pub(crate) const PAGE_SIZE: u32 = 65536;

/// [`save`] with pages of `page_size` bytes.
pub(crate) fn save_with_pages(
    path: &Path,
    house: &House,
    runs: &[RunRecord<'_>],
    force: bool,
    page_size: u32,
) -> Result<()> {
    let mut by_id: Vec<&RunRecord<'_>> = runs.iter().collect();
    by_id.sort_by_key(|r| r.run.index);
    // The rows are keyed by the index of the house's policy (SPEC §10: a goal house's
    // without destinations).
    let index = house.policy_house();
    let phases: Vec<Option<Vec<Phase>>> =
        runs.iter().map(|r| r.run.state.on_demand().map(SlicePolicy::cached)).collect();
    let rows: Vec<RunRow<'_>> = runs.iter().zip(&phases).map(|(r, phases)| r.row(&index, phases.as_deref())).collect();
    let humans = runs.iter().find_map(|r| r.run.humans.as_ref());
    let io = |source| Error::Io { what: "cannot write the Q values of", path: path.to_owned(), source };
    write_file(path, house, &rows, humans, force, page_size, |emit| {
        // A policy planned on demand keeps its phases in table `phases` (written with
        // the other tables), no row in `q_values`.
        for r in by_id.iter().filter(|r| r.run.state.on_demand().is_none()) {
            let run = r.run;
            rows_in_key_order(&index, &run.q, run.humans.as_ref(), |row| emit(run.index, row)).map_err(io)?;
        }
        Ok(())
    })
}

/// Writes a policy file of `house` with the runs `runs` (a part of a training when
/// `humans` is some but not all) at `path`, atomically: the `q_values` rows are those
/// `q_rows` gives `emit`, by run id and in key order within each, keyed by the index
/// of the house's policy ([`House::policy_house`]).
pub(crate) fn write_file<F>(
    path: &Path,
    house: &House,
    runs: &[RunRow<'_>],
    humans: Option<&Humans>,
    force: bool,
    page_size: u32,
    q_rows: F,
) -> Result<()>
where
    F: FnOnce(&mut dyn FnMut(u32, &KeyedRow) -> std::io::Result<()>) -> Result<()>,
{
    if path.exists() {
        if !force {
            return Err(Error::Exists(path.to_owned()));
        }
        // Refuses anything that is not one of ours, including future versions.
        PolicyFile::open_part(path)?;
    }
    let dir = folder_of(path);
    let tmp = temporary_in(&dir, ".sqlite.tmp")?;
    let sql = |source| Error::Sqlite { path: path.to_owned(), source };
    let root = {
        let mut conn = Connection::open(tmp.path()).map_err(sql)?;
        let humans = humans.filter(|h| !h.is_all());
        let root = write_all(&mut conn, house, runs, humans, page_size).map_err(sql)?;
        conn.close().map_err(|(_, e)| sql(e))?;
        root
    };
    let io = |source| Error::Io { what: "cannot write the Q values of", path: path.to_owned(), source };
    let mut tree = TreeWriter::new(tmp.as_file(), root).map_err(io)?;
    let mut record = [0u8; record_buffer(MAX_KEY + 8)];
    let mut last = None;
    q_rows(&mut |run, row| {
        if let Some(v) = row.q.iter().find(|v| !v.is_finite()) {
            return Err(std::io::Error::other(format!("run {run} has the Q value `{v}` in state {}", row.state)));
        }
        // A row out of order would make a B-tree that searches miss rows.
        let key = Some((run, row.key, row.key_len));
        if key <= last {
            return Err(std::io::Error::other(format!("run {run} state {} is out of key order", row.state)));
        }
        last = key;
        let len = encode_record(&row.values(run), &mut record);
        tree.push(&record[..len])
    })?;
    tree.finish().map_err(io)?;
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
    check_output_replacing(path, force, |path| PolicyFile::open_part(path).map(drop))
}

/// Fails when a file could not be written at `path` later: `path` is a directory, its
/// folder is missing or not writable, or it exists and `force` is not set or
/// `replaceable` refuses it (the kind of file a writer may replace).
pub(crate) fn check_output_replacing(
    path: &Path,
    force: bool,
    replaceable: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    if path.is_dir() {
        return Err(Error::Output(format!("output `{}` is a directory; give a file name", path.display())));
    }
    if path.exists() {
        if !force {
            return Err(Error::Exists(path.to_owned()));
        }
        replaceable(path)?;
    }
    let dir = folder_of(path);
    if !dir.is_dir() {
        return Err(Error::Output(format!("output folder `{}` does not exist", dir.display())));
    }
    tempfile::Builder::new().prefix(".househelper-check-").tempfile_in(&dir).map_err(|source| Error::Io {
        what: "cannot write in output folder",
        path: dir.clone(),
        source,
    })?;
    Ok(())
}

/// A new temporary file in `dir`, named `.househelper-...` ending in `suffix`: a file
/// written there whole before it is published in its place.
pub(crate) fn temporary_in(dir: &Path, suffix: &str) -> Result<tempfile::NamedTempFile> {
    tempfile::Builder::new().prefix(".househelper-").suffix(suffix).tempfile_in(dir).map_err(|source| Error::Io {
        what: "cannot create a temporary file in",
        path: dir.to_owned(),
        source,
    })
}

/// The folder a file at `path` is written in (`.` for a bare file name).
pub(crate) fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    }
}

/// Writes everything but the rows of `q_values` (see [`write_q_values`]); returns the
/// page of that table's root.
fn write_all(
    conn: &mut Connection,
    house: &House,
    runs: &[RunRow<'_>],
    humans: Option<&Humans>,
    page_size: u32,
) -> rusqlite::Result<u32> {
    // The file is private until the rename: no journal is needed for safety.
    conn.execute_batch(&format!(
        "PRAGMA page_size = {page_size}; PRAGMA auto_vacuum = NONE; PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF;"
    ))?;
    let tx = conn.transaction()?;
    // The key columns are those of the house's policy: the cells, and the headings
    // where the walk has them, never a destination (SPEC §10).
    let index = house.policy_house();
    let headings = index.walk().has_headings();
    tx.execute_batch(&schema_sql_with(index.obstacle_count(), headings))?;
    if headings {
        tx.execute_batch(&MODEL_HEADING_COUNTS.create_sql())?;
        tx.execute_batch(&MODEL_CELL_COUNTS.create_sql())?;
    }
    if keeps_ambiguous(house) {
        tx.execute_batch(&MODEL_AMBIGUOUS_MOVES.create_sql())?;
    }
    {
        let mut st = tx.prepare(&META.insert_sql())?;
        let mut meta = |key: &str, value: String| insert(&mut st, named_params! { ":key": key, ":value": value });
        let created_at: String = tx.query_row("SELECT strftime('%Y-%m-%dT%H:%M:%SZ', 'now')", [], |r| r.get(0))?;
        let default_run = runs.iter().find(|r| r.is_default).map_or(0, |r| r.index);
        for (k, v) in [
            ("format", FORMAT.to_owned()),
            ("schema_version", schema_version_of(house, runs.iter().any(|r| r.on_demand.is_some())).to_string()),
            ("househelper_version", env!("CARGO_PKG_VERSION").to_owned()),
            ("layout_toml", house.to_toml()),
            ("default_run", default_run.to_string()),
            ("states", index.states().count().to_string()),
            ("obstacles", house.obstacle_count().to_string()),
            ("stay", house.stay().to_string()),
            ("created_at", created_at),
        ] {
            meta(k, v)?;
        }
        // SPEC §10: the walk, and whether each model run planned with headings.
        if headings {
            meta("walk", house.walk().name().to_owned())?;
            for (key, value) in house.walk().file_keys(house.grid().free_cells()) {
                meta(key, value)?;
            }
            let tests: Vec<serde_json::Value> = runs
                .iter()
                .filter_map(|r| Some((r.index, r.estimate?.heading_test()?, r.estimate?.cell_test()?)))
                .map(|(run, t, c)| {
                    serde_json::json!({
                        "run_id": run,
                        "statistic": t.statistic,
                        "degrees_of_freedom": t.degrees_of_freedom,
                        "p_value": t.p_value,
                        "turns": t.turns,
                        "sees_headings": t.headings_matter(),
                        "cell_statistic": c.statistic,
                        "cell_degrees_of_freedom": c.degrees_of_freedom,
                        "cell_p_value": c.p_value,
                        "law_per_cell": t.headings_matter() && c.headings_matter(),
                    })
                })
                .collect();
            if !tests.is_empty() {
                meta("heading_test", serde_json::Value::Array(tests).to_string())?;
            }
        }
        // A part of a training (see `merge`) names its humans; a whole file does not.
        if let Some(humans) = humans {
            meta("humans", humans.to_string())?;
        }
        // A policy planned on demand says so, with its planner's stopping rule, and
        // lists the phases it holds.
        if let Some(on_demand) = runs.iter().find_map(|r| r.on_demand) {
            meta("on_demand", "1".to_owned())?;
            meta("plan_tolerance", on_demand.until.tolerance.to_string())?;
            meta("plan_max_sweeps", on_demand.until.max_sweeps.to_string())?;
            meta("action_sql", crate::lookup::action_sql(&index))?;
            tx.execute_batch(&SLICES.create_sql())?;
            tx.execute_batch(&PHASES.create_sql())?;
            write_cells(&tx, &index)?;
        }
    }
    // A phase's live states are counted in the policy's index (a goal house's without
    // destinations).
    let index = runs.iter().any(|r| r.on_demand.is_some()).then(|| house.policy_house());
    for r in runs {
        write_run(&tx, house, r)?;
        if let (Some(on_demand), Some(index)) = (&r.on_demand, &index) {
            write_slices(&tx, index, r.index, on_demand.phases)?;
        }
    }
    let root = tx.query_row("SELECT rootpage FROM sqlite_schema WHERE name = 'q_values'", [], |r| r.get(0))?;
    tx.commit()?;
    Ok(root)
}

/// What one run puts in the tables but `q_values`: a [`RunRecord`]'s figures, or
/// the sums of the parts of a merged training.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RunRow<'a> {
    pub index: u32,
    pub seed: u64,
    pub master_seed: u64,
    pub config: &'a TrainConfig,
    pub episodes: u64,
    pub steps: u64,
    pub seconds: f64,
    pub interrupted: bool,
    pub visited: u64,
    pub evaluation: Evaluation,
    pub eval_episodes: u64,
    pub eval_seed: u64,
    pub is_default: bool,
    pub estimate: Option<&'a Estimate>,
    pub plans: &'a [PlanPoint],
    pub blocks: &'a [Block],
    /// Planned on demand: its stopping rule and phases.
    pub on_demand: Option<OnDemandRow<'a>>,
}

impl<'a> RunRecord<'a> {
    /// Its row of the `runs` table and the tables of its curves; planned on demand, the
    /// phases it holds (`phases`).
    fn row<'p>(&self, house: &House, phases: Option<&'p [Phase]>) -> RunRow<'p>
    where
        'a: 'p,
    {
        let run = self.run;
        let visited = phases.map_or(run.q.visited() as u64, |p| live_rows(house, p));
        RunRow {
            index: run.index,
            seed: run.seed,
            master_seed: self.master_seed,
            config: self.config,
            episodes: run.episodes,
            steps: run.steps,
            seconds: run.seconds,
            interrupted: run.interrupted,
            visited,
            evaluation: self.evaluation,
            eval_episodes: self.eval_episodes,
            eval_seed: self.eval_seed,
            is_default: self.is_default,
            estimate: run.state.estimate(),
            plans: run.state.plans(),
            blocks: &run.blocks,
            on_demand: run.state.on_demand().map(|p| OnDemandRow { until: p.until(), phases: phases.unwrap_or(&[]) }),
        }
    }
}

/// One phase of a (human, ball) slice planned on demand: (human, ball) and its Q rows,
/// slice-local ([`StateIndex::slice_index`]).
pub(crate) type Phase = ((u32, u32), SliceRows);

/// What a run planned on demand adds to the file: its planner's stopping rule and the
/// phases it holds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OnDemandRow<'a> {
    pub until: Until,
    pub phases: &'a [Phase],
}

/// The `q_values` rows of `phases`: their live states.
pub(crate) fn live_rows(house: &House, phases: &[Phase]) -> u64 {
    phases.iter().map(|&((human, ball), _)| house.situations().phase_live_states(human, ball)).sum()
}

fn write_run(tx: &rusqlite::Transaction<'_>, house: &House, r: &RunRow<'_>) -> rusqlite::Result<()> {
    let run = r;
    let c = r.config;
    let e = &r.evaluation;
    let config = serde_json::to_string(c).expect("a config serialises");
    insert(
        &mut tx.prepare(&RUNS.insert_sql())?,
        named_params! {
            ":run_id": run.index,
            ":seed": run.seed as i64,
            ":master_seed": r.master_seed as i64,
            ":exploration": c.exploration.name(),
            ":start": c.start.name(),
            ":alpha": f64::from(c.alpha),
            ":gamma": f64::from(c.gamma),
            ":max_steps": c.max_steps,
            ":block_size": c.block,
            ":config": config,
            ":episodes": run.episodes as i64,
            ":steps": run.steps as i64,
            ":wall_seconds": run.seconds,
            ":interrupted": run.interrupted,
            ":visited_states": run.visited as i64,
            ":eval_episodes": r.eval_episodes as i64,
            ":eval_seed": r.eval_seed as i64,
            ":eval_success": e.success_rate(),
            ":eval_collision": e.collision_rate(),
            ":eval_empty_handed": e.empty_handed_rate(),
            ":eval_timeout": e.timeout_rate(),
            ":eval_mean_steps": e.mean_success_steps(),
            ":is_default": r.is_default,
            ":learner": c.learner.name(),
            ":evaluation": serde_json::to_string(e).expect("an evaluation serialises"),
        },
    )?;
    if let Some(estimate) = run.estimate {
        let mut row = tx.prepare(&MODEL_COUNTS.insert_sql())?;
        for (picture, c) in estimate.counts().iter().enumerate() {
            let open: Vec<&str> =
                (0..4).filter(|d| picture & (1 << d) != 0).map(|d| househelper_core::MOVE_NAMES[1 + d]).collect();
            let [stay, up, down, left, right] = c;
            insert(
                &mut row,
                named_params! {
                    ":run_id": run.index, ":picture": picture as i64, ":open": open.join(" "),
                    ":stay": stay, ":up": up, ":down": down, ":left": left, ":right": right,
                },
            )?;
        }
        if let Some(headed) = estimate.headed_counts() {
            let mut row = tx.prepare(&MODEL_HEADING_COUNTS.insert_sql())?;
            for (picture, table) in headed.iter().enumerate() {
                for (heading, [stay, up, down, left, right]) in table.iter().enumerate() {
                    let code = heading as i64 - 1;
                    insert(
                        &mut row,
                        named_params! {
                            ":run_id": run.index, ":picture": picture as i64, ":heading": code,
                            ":stay": stay, ":up": up, ":down": down, ":left": left, ":right": right,
                        },
                    )?;
                }
            }
        }
        if let Some(celled) = estimate.cell_counts() {
            let mut row = tx.prepare(&MODEL_CELL_COUNTS.insert_sql())?;
            let per_cell = househelper_core::PICTURES * househelper_core::HEADINGS;
            for (i, c) in celled.iter().enumerate().filter(|(_, c)| c.iter().sum::<f64>() > 0.0) {
                let cell = house.grid().free_cells()[i / per_cell];
                let (picture, code) =
                    ((i / househelper_core::HEADINGS) % househelper_core::PICTURES, (i % 5) as i64 - 1);
                let [stay, up, down, left, right] = c;
                insert(
                    &mut row,
                    named_params! {
                        ":run_id": run.index, ":cell_x": cell.x, ":cell_y": cell.y, ":picture": picture as i64,
                        ":heading": code, ":stay": stay, ":up": up, ":down": down, ":left": left, ":right": right,
                    },
                )?;
            }
        }
        if keeps_ambiguous(house) {
            let mut row = tx.prepare(&MODEL_AMBIGUOUS_MOVES.insert_sql())?;
            for (step, (readings, times)) in estimate.ambiguous().iter().enumerate() {
                for (reading, turns) in readings.iter().enumerate() {
                    for (obstacle, t) in turns.iter().enumerate() {
                        let cell = house.grid().free_cells()[t.cell as usize];
                        let (heading, moved) = (i64::from(t.heading) - 1, i64::from(t.outcome) - 1);
                        insert(
                            &mut row,
                            named_params! {
                                ":run_id": run.index,
                                ":step": step as i64,
                                ":times": times as i64,
                                ":reading": reading as i64,
                                ":obstacle": obstacle as i64,
                                ":cell_x": cell.x,
                                ":cell_y": cell.y,
                                ":picture": i64::from(t.picture),
                                ":heading": heading,
                                ":move": moved,
                            },
                        )?;
                    }
                }
            }
        }
    }
    let mut plan_row = tx.prepare(&PLANS.insert_sql())?;
    for (i, p) in run.plans.iter().enumerate() {
        let e = &p.evaluation;
        insert(
            &mut plan_row,
            named_params! {
                ":run_id": run.index,
                ":plan": i as i64,
                ":episodes": p.episodes as i64,
                ":observations": p.observations,
                ":sweeps": p.sweeps,
                ":seconds": p.seconds,
                ":eval_episodes": e.episodes as i64,
                ":success": e.success_rate(),
                ":collision": e.collision_rate(),
                ":empty_handed": e.empty_handed_rate(),
                ":timeout": e.timeout_rate(),
                ":evaluation": serde_json::to_string(e).expect("an evaluation serialises"),
            },
        )?;
    }
    let mut block_row = tx.prepare(&BLOCKS.insert_sql())?;
    for (i, b) in run.blocks.iter().enumerate() {
        insert(
            &mut block_row,
            named_params! {
                ":run_id": run.index,
                ":block": i as i64,
                ":first_episode": (i as u64 * u64::from(c.block)) as i64,
                ":episodes": b.episodes,
                ":success": b.ends.success,
                ":collision": b.ends.collision,
                ":empty_handed": b.ends.empty_handed,
                ":timeout": b.ends.timeout,
                ":steps": b.steps as i64,
                ":mean_length": b.mean_length(),
            },
        )?;
    }
    Ok(())
}

/// Tables `cells` and (for two obstacles or more) `binomials` of a policy planned on
/// demand of `house` (its index house): what [`crate::lookup::action_sql`] counts with.
fn write_cells(tx: &rusqlite::Transaction<'_>, house: &House) -> rusqlite::Result<()> {
    tx.execute_batch(&CELLS.create_sql())?;
    let mut row = tx.prepare(&CELLS.insert_sql())?;
    for (i, c) in house.grid().free_cells().iter().enumerate() {
        insert(&mut row, named_params! { ":x": c.x, ":y": c.y, ":free_index": i as i64 })?;
    }
    let k = house.obstacle_count();
    if k >= 2 {
        tx.execute_batch(&BINOMIALS.create_sql())?;
        let mut row = tx.prepare(&BINOMIALS.insert_sql())?;
        for n in 0..house.grid().free_cells().len() as u64 {
            for j in 1..=u64::from(k) {
                let value = binomial(n, j);
                insert(&mut row, named_params! { ":n": n as i64, ":k": j as i64, ":value": value as i64 })?;
            }
        }
    }
    Ok(())
}

/// `C(n, k)`, exact in `u128` for every house (at most 4 obstacles).
fn binomial(n: u64, k: u64) -> u128 {
    if k > n {
        return 0;
    }
    (0..k).fold(1u128, |c, i| c * u128::from(n - i) / u128::from(i + 1))
}

/// A phase's columns `actions` and `q_best` of table `phases`.
pub(crate) fn phase_columns(rows: &PhaseRows) -> (String, Vec<u8>) {
    let actions =
        rows.actions().iter().map(|&a| char::from(*ACTION_LETTERS.get(usize::from(a)).unwrap_or(&b'.'))).collect();
    let values = rows.values().iter().flat_map(|v| v.to_le_bytes()).collect();
    (actions, values)
}

/// The letters of column `phases.actions`, by action id.
pub(crate) const ACTION_LETTERS: [u8; 4] = *b"udlr";

/// The rows of tables `slices` and `phases` of run `run`: one a phase of `phases`.
fn write_slices(tx: &rusqlite::Transaction<'_>, house: &House, run: u32, phases: &[Phase]) -> rusqlite::Result<()> {
    let mut slice = tx.prepare(&SLICES.insert_sql())?;
    let mut data = tx.prepare(&PHASES.insert_sql())?;
    for (phase, rows) in phases {
        insert_phase((&mut slice, &mut data), house, run, *phase, rows)?;
    }
    Ok(())
}

/// The key columns of the phase of `human` and `ball` (a ball cell, or
/// [`househelper_core::Grid::held`]) in tables `slices`, `phases` and `planning`: `human_x, human_y,
/// holding, ball_key`.
pub(crate) fn phase_key(house: &House, (human, ball): (u32, u32)) -> [i64; 4] {
    let h = house.grid().free_cells()[human as usize];
    let (holding, ball_key) = match house.grid().ball_cells().get(ball as usize) {
        Some(b) => (0, i64::from(b.y) * i64::from(house.grid().width()) + i64::from(b.x)),
        None => (1, -1),
    };
    [i64::from(h.x), i64::from(h.y), holding, ball_key]
}

/// Inserts the phase `phase` of run `run` with its rows `rows`: its row of `slices`
/// through the first statement and of `phases` through the second (their
/// [`crate::schema::Table::insert_sql`]). Every writer of phases (a new file, `plan`,
/// a policy keeping what it plans) goes through here.
pub(crate) fn insert_phase(
    (slice, data): (&mut rusqlite::Statement<'_>, &mut rusqlite::Statement<'_>),
    house: &House,
    run: u32,
    phase: (u32, u32),
    rows: &PhaseRows,
) -> rusqlite::Result<()> {
    let [hx, hy, holding, key] = phase_key(house, phase);
    let cell = house.grid().ball_cells().get(phase.1 as usize).map(|b| (b.x, b.y));
    let live = house.situations().phase_live_states(phase.0, phase.1) as i64;
    insert(
        slice,
        named_params! {
            ":run_id": run, ":human_x": hx, ":human_y": hy, ":holding": holding, ":ball_key": key,
            ":ball_x": cell.map(|c| c.0), ":ball_y": cell.map(|c| c.1), ":rows": live,
        },
    )?;
    let (actions, values) = phase_columns(rows);
    insert(
        data,
        named_params! {
            ":run_id": run, ":human_x": hx, ":human_y": hy, ":holding": holding, ":ball_key": key,
            ":actions": actions, ":q_best": values,
        },
    )
}

/// Inserts one row through `st` (a table's [`crate::schema::Table::insert_sql`]), its
/// values by column name (`":run_id"`): refused unless it names each column once, so
/// that a column the declaration adds and the writer forgets (or misspells) is an
/// error, not a NULL.
fn insert(st: &mut rusqlite::Statement<'_>, row: &[(&str, &dyn ToSql)]) -> rusqlite::Result<()> {
    let mut named = vec![false; st.parameter_count()];
    for (name, _) in row {
        match st.parameter_index(name)? {
            Some(i) if !named[i - 1] => named[i - 1] = true,
            _ => return Err(rusqlite::Error::InvalidParameterName((*name).to_owned())),
        }
    }
    if named.contains(&false) {
        return Err(rusqlite::Error::InvalidParameterCount(row.len(), named.len()));
    }
    st.execute(row).map(drop)
}

/// Most key columns of a `q_values` row: the human, the robot, four obstacles with
/// their headings, `holding` and `ball_key`.
const MAX_KEY: usize = 18;

/// One `q_values` row but its `run_id`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KeyedRow {
    /// `human_x, human_y, robot_x, robot_y`, each obstacle's `x, y` (and heading, on a
    /// house with headings) in reading order, `holding, ball_key`: the first `key_len`.
    key: [i64; MAX_KEY],
    key_len: usize,
    /// `ball_x, ball_y`, NULL (`None`) when the ball is held.
    ball: Option<[i64; 2]>,
    state: i64,
    q: [f32; 4],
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

/// Calls `emit` with the row of each visited state of `q` among the parts of `humans`
/// (all with `None`), in primary-key order: generated in that order (free cells by x
/// then y; balls by `y * width + x`, which is ball-index order, held last) rather than
/// sorted. The human comes first in the key and each human's part of the table is
/// contiguous, so a human's rows come from its part alone (750 KB for the default
/// house); the other humans' parts are never read.
pub(crate) fn rows_in_key_order<E>(
    house: &House,
    q: &QTable,
    humans: Option<&Humans>,
    mut emit: impl FnMut(&KeyedRow) -> Result<(), E>,
) -> Result<(), E> {
    let order = KeyOrder::new(house);
    for &(human, _) in &order.by_column {
        if humans.is_some_and(|h| !h.contains(human)) {
            continue;
        }
        order.human(house, human, |s| q.is_visited(s).then(|| *q.row(s)), &mut emit)?;
    }
    Ok(())
}

/// The order of the key columns' values: free cells, obstacle sets and balls.
pub(crate) struct KeyOrder {
    /// The free cells by x, then y, with their indices: the humans' order too.
    pub(crate) by_column: Vec<(u32, Cell)>,
    /// The obstacle configurations by their cells' (x, y) (and headings' codes, on a
    /// house with headings: `-1` none, else an action id), in reading order, with their
    /// keys.
    by_set: Vec<(u32, Vec<i64>)>,
    /// Per ball index: `holding`, `ball_key` and the ball's cell (none when held).
    ball_columns: Vec<(i64, i64, Option<[i64; 2]>)>,
}

impl KeyOrder {
    pub(crate) fn new(house: &House) -> KeyOrder {
        let sets = house.sets().set_count() as u32;
        let width = i64::from(house.grid().width());
        let headings = house.walk().has_headings();
        let set_key = |set: u32| -> Vec<i64> {
            let seen = house.situations().situation(Parts {
                robot: 0,
                obstacle: u64::from(set),
                human: 0,
                ball: house.grid().held(),
            });
            let o = &seen.obstacles;
            o.cells()
                .iter()
                .zip(o.headings())
                .flat_map(|(&c, h)| {
                    let code = h.map_or(-1, |a| i64::from(a.id()));
                    let [x, y] = xy(c);
                    [Some(x), Some(y), headings.then_some(code)].into_iter().flatten()
                })
                .collect()
        };
        let mut by_set: Vec<(u32, Vec<i64>)> = (0..sets).map(|s| (s, set_key(s))).collect();
        by_set.sort_by(|a, b| a.1.cmp(&b.1));
        let ball_columns = house
            .grid()
            .ball_cells()
            .iter()
            .map(|b| (0, i64::from(b.y) * width + i64::from(b.x), Some([i64::from(b.x), i64::from(b.y)])))
            .chain(std::iter::once((1, -1, None)))
            .collect();
        KeyOrder { by_column: cells_by_column(house), by_set, ball_columns }
    }

    /// Calls `emit` with the rows `rows` (states of human `human`, in any order) in
    /// primary-key order, through `buffer` (one human's part of the table).
    pub(crate) fn human_rows<E>(
        &self,
        house: &House,
        human: u32,
        rows: &[(State, [f32; 4])],
        buffer: &mut Vec<Option<[f32; 4]>>,
        mut emit: impl FnMut(&KeyedRow) -> Result<(), E>,
    ) -> Result<(), E> {
        let part = house.states().count() / house.grid().free_cells().len();
        let first = human as usize * part;
        buffer.clear();
        buffer.resize(part, None);
        for &(state, q) in rows {
            buffer[state as usize - first] = Some(q);
        }
        self.human(house, human, |s| buffer[s as usize - first], &mut emit)
    }

    /// Calls `emit` with the row of each state of human `human` that `row` gives
    /// values for, in key order.
    fn human<E>(
        &self,
        house: &House,
        human: u32,
        row: impl Fn(State) -> Option<[f32; 4]>,
        emit: &mut impl FnMut(&KeyedRow) -> Result<(), E>,
    ) -> Result<(), E> {
        let hc = house.grid().free_cells()[human as usize];
        for &(robot, rc) in &self.by_column {
            for (set, obstacles) in &self.by_set {
                for ball in 0..self.ball_columns.len() as u32 {
                    let state = house.states().index(Parts { robot, obstacle: u64::from(*set), human, ball });
                    let Some(q) = row(state) else { continue };
                    emit(&self.keyed(hc, rc, obstacles, ball, i64::from(state), q))?;
                }
            }
        }
        Ok(())
    }

    /// The row of the human at `hc`, the robot at `rc`, the obstacles' key columns
    /// `obstacles` and ball index `ball`.
    fn keyed(&self, hc: Cell, rc: Cell, obstacles: &[i64], ball: u32, state: i64, q: [f32; 4]) -> KeyedRow {
        let (holding, ball_key, cell) = self.ball_columns[ball as usize];
        let mut key = [0i64; MAX_KEY];
        let mut n = 0;
        for v in xy(hc).iter().chain(&xy(rc)).chain(obstacles).chain(&[holding, ball_key]) {
            key[n] = *v;
            n += 1;
        }
        KeyedRow { key, key_len: n, ball: cell, state, q }
    }
}

fn xy(c: Cell) -> [i64; 2] {
    [i64::from(c.x), i64::from(c.y)]
}

/// The free cells with their indices, in key order: by x, then y.
fn cells_by_column(house: &House) -> Vec<(u32, Cell)> {
    let mut by_column: Vec<(u32, Cell)> =
        house.grid().free_cells().iter().copied().zip(0..).map(|(c, i)| (i, c)).collect();
    by_column.sort_by_key(|&(_, c)| (c.x, c.y));
    by_column
}

#[cfg(test)]
mod tests {
    use rusqlite::{Connection, named_params};

    use crate::schema::{RUNS, SLICES};

    #[test]
    fn a_row_is_refused_unless_it_names_each_declared_column_once() {
        let conn = Connection::open_in_memory().unwrap();
        // The table its rows refer to, left empty: its key is not what is tested.
        let tables = format!("PRAGMA foreign_keys = OFF; {}{}", RUNS.create_sql(), SLICES.create_sql());
        conn.execute_batch(&tables).unwrap();
        let mut st = conn.prepare(&SLICES.insert_sql()).unwrap();
        let count = |conn: &Connection| conn.query_row("SELECT count(*) FROM slices", [], |r| r.get::<_, i64>(0));
        // `ball_x` and `ball_y` may be NULL: left out, SQLite alone would make them so.
        let short =
            named_params! { ":run_id": 0, ":human_x": 1, ":human_y": 2, ":holding": 1, ":ball_key": -1, ":rows": 5 };
        let err = super::insert(&mut st, short).unwrap_err();
        assert!(matches!(err, rusqlite::Error::InvalidParameterCount(6, 8)), "{err}");
        let twice = named_params! {
            ":run_id": 0, ":human_x": 1, ":human_y": 2, ":holding": 1, ":ball_key": -1, ":ball_x": None::<i64>,
            ":ball_x": None::<i64>, ":rows": 5,
        };
        assert!(
            matches!(super::insert(&mut st, twice), Err(rusqlite::Error::InvalidParameterName(n)) if n == ":ball_x")
        );
        let misspelt = named_params! {
            ":run_id": 0, ":human_x": 1, ":human_y": 2, ":holding": 1, ":ball_key": -1, ":ball_x": None::<i64>,
            ":bal_y": None::<i64>, ":rows": 5,
        };
        assert!(
            matches!(super::insert(&mut st, misspelt), Err(rusqlite::Error::InvalidParameterName(n)) if n == ":bal_y")
        );
        assert_eq!(count(&conn).unwrap(), 0);
        let whole = named_params! {
            ":rows": 5, ":run_id": 0, ":human_x": 1, ":human_y": 2, ":holding": 1, ":ball_key": -1,
            ":ball_x": None::<i64>, ":ball_y": None::<i64>,
        };
        super::insert(&mut st, whole).unwrap();
        assert_eq!(count(&conn).unwrap(), 1);
    }
}
