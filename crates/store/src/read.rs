//! Reading a policy file: checks that it is one (format, schema version, layout),
//! then its runs, their curves and their Q tables.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use househelper_core::{
    Ambiguous, Block, Criterion, Estimate, Evaluation, House, HumanPhases, Humans, LearnerKind, PICTURES, PhaseRows,
    PlanPoint, QTable, ReadTurn, Readings, Run, SlicePolicy, SliceSource, State, TrainConfig, Until,
};
use rusqlite::{Connection, OpenFlags, OptionalExtension};

use crate::check::{BlockRow, QRow, QRowCheck, RunNumbers, check_block, check_default, check_run_numbers};
use crate::schema::{
    AMBIGUOUS_MOVES_VERSION, BLOCKS, FORMAT, META, MODEL_AMBIGUOUS_MOVES, MODEL_CELL_COUNTS, MODEL_COUNTS,
    MODEL_HEADING_COUNTS, OLDEST_SCHEMA_VERSION, PHASES, PHASES_VERSION, PLANS, PRESENT_SQL, RUNS, SCHEMA_VERSION,
    SLICES, Table, obstacle_key_columns, q_values,
};
use crate::{Error, Result};

/// One run of a policy file, without its Q table.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// Its id (`runs.run_id`).
    pub run_id: u32,
    /// Its generator seed.
    pub seed: u64,
    /// The master seed of the training.
    pub master_seed: u64,
    /// Its settings.
    pub config: TrainConfig,
    /// Episodes played.
    pub episodes: u64,
    /// Steps taken.
    pub steps: u64,
    /// Seconds spent learning.
    pub wall_seconds: f64,
    /// Whether learning was stopped early.
    pub interrupted: bool,
    /// States with a row in `q_values`.
    pub visited_states: u64,
    /// Its greedy evaluation.
    pub evaluation: Evaluation,
    /// The episodes that evaluation drew (`runs.eval_episodes`): `evaluation.episodes`,
    /// or more in a part of a training, which counts only the episodes of its humans.
    pub eval_episodes: u64,
    /// The evaluation's seed.
    pub eval_seed: u64,
    /// Whether it is the file's default policy.
    pub is_default: bool,
}

/// An open policy file.
#[derive(Debug)]
pub struct PolicyFile {
    path: PathBuf,
    conn: Connection,
    meta: BTreeMap<String, String>,
    house: House,
    /// The house whose index the Q tables use ([`House::policy_house`] of `house`).
    index: House,
    runs: Vec<RunInfo>,
    /// The humans of a part of a training (`meta.humans`); `None` for a whole file.
    humans: Option<Humans>,
    /// A policy planned on demand: its planner's stopping rule (`meta.plan_tolerance`,
    /// `meta.plan_max_sweeps`).
    on_demand: Option<Until>,
}

/// The most steps of one kind a file may count: the counts stay exact in `f64`.
const MAX_TIMES: i64 = 1 << 53;

impl PolicyFile {
    /// Opens a policy file read-only and checks it: a SQLite database with this
    /// format, this schema version, a valid layout and a readable run table. A part of
    /// a training (`train --humans`) is refused: it is read by [`PolicyFile::open_part`]
    /// until [`crate::merge`] makes it whole.
    pub fn open(path: &Path) -> Result<PolicyFile> {
        let file = PolicyFile::open_part(path)?;
        if let Some(humans) = &file.humans {
            return Err(Error::Part { path: path.to_owned(), humans: humans.to_string() });
        }
        Ok(file)
    }

    /// Opens a policy file or a part of a training ([`PolicyFile::humans`] tells
    /// which), read-only, checked as [`PolicyFile::open`] checks.
    pub fn open_part(path: &Path) -> Result<PolicyFile> {
        if !path.exists() {
            return Err(Error::Missing(path.to_owned()));
        }
        if path.is_dir() {
            return Err(Error::NotAPolicy { path: path.to_owned(), reason: "it is a directory".to_owned() });
        }
        let not = |reason: String| Error::NotAPolicy { path: path.to_owned(), reason };
        let conn = connect(path).map_err(|e| not(format!("cannot open it as SQLite ({e})")))?;
        let has_meta: Option<i64> = conn
            .query_row("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'meta'", [], |r| r.get(0))
            .optional()
            .map_err(|e| not(format!("SQLite cannot read it ({e})")))?;
        if has_meta.is_none() {
            return Err(not("it has no `meta` table".to_owned()));
        }
        let meta: BTreeMap<String, String> = conn
            .prepare(&META.select_sql(""))
            .and_then(|mut st| st.query_map([], |r| Ok((r.get("key")?, r.get("value")?)))?.collect())
            .map_err(|e| not(format!("its `meta` table is unreadable ({e})")))?;
        if meta.get("format").map(String::as_str) != Some(FORMAT) {
            return Err(not(format!("`meta.format` is not `{FORMAT}`")));
        }
        let version = meta.get("schema_version").cloned().unwrap_or_else(|| "missing".to_owned());
        let readable = (OLDEST_SCHEMA_VERSION..=SCHEMA_VERSION).any(|v| v.to_string() == version);
        if !readable {
            let newer = version.parse::<u32>().is_ok_and(|v| v > SCHEMA_VERSION);
            let older = version.parse::<u32>().is_ok_and(|v| v < OLDEST_SCHEMA_VERSION);
            return Err(Error::SchemaVersion {
                path: path.to_owned(),
                found: version,
                supported: SCHEMA_VERSION,
                hint: if newer {
                    " (written by a newer househelper: upgrade to read it)"
                } else if older {
                    " (written by an older househelper: train again)"
                } else {
                    ""
                },
            });
        }
        let layout = meta.get("layout_toml").ok_or_else(|| corrupt(path, "`meta.layout_toml` is missing"))?;
        let house = House::from_toml(layout).map_err(|source| Error::Layout { path: path.to_owned(), source })?;
        // The tables' index: the house's own, but a goal house's without destinations.
        let index = house.policy_house();
        if let Some(states) = meta.get("states")
            && *states != index.states().count().to_string()
        {
            // A goal house's table is of its policy's index (SPEC §10: no destination).
            let of = if house.policy_view().is_identity() { "its layout" } else { "its layout's policy" };
            let reason = format!("`meta.states` is `{states}` but {of} has {} states", index.states().count());
            return Err(corrupt(path, &reason));
        }
        let humans = match meta.get("humans") {
            Some(text) => Some(Humans::parse(&house, text).map_err(|e| corrupt(path, &format!("`meta.humans`: {e}")))?),
            None => None,
        };
        let on_demand = match meta.get("on_demand").map(String::as_str) {
            None => None,
            Some("1") => {
                let number = |key: &str| {
                    meta.get(key).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| {
                        corrupt(path, &format!("it is planned on demand and `meta.{key}` is missing or not a number"))
                    })
                };
                let tolerance = number("plan_tolerance")?;
                let sweeps = number("plan_max_sweeps")?;
                if !(tolerance.is_finite() && sweeps >= 1.0 && sweeps <= f64::from(u32::MAX) && sweeps.fract() == 0.0) {
                    return Err(corrupt(
                        path,
                        "its planner's `meta.plan_tolerance` or `meta.plan_max_sweeps` is out of range",
                    ));
                }
                Some(Until { tolerance, max_sweeps: sweeps as u32 })
            }
            Some(other) => return Err(corrupt(path, &format!("`meta.on_demand` is `{other}`, not `1`"))),
        };
        if on_demand.is_some() && version.parse::<u32>().is_ok_and(|v| v < PHASES_VERSION) {
            return Err(Error::SchemaVersion {
                path: path.to_owned(),
                found: version,
                supported: SCHEMA_VERSION,
                hint: " but a policy planned on demand only from version 7 on (version 6 kept a row a state, 13 \
                       times the bytes): train it again with this househelper (`househelper train --learner model \
                       --on-demand ...`), then `househelper plan` the slices it needs",
            });
        }
        let mut file =
            PolicyFile { path: path.to_owned(), conn, meta, house, index, runs: Vec::new(), humans, on_demand };
        file.runs = file.read_runs()?;
        if file.runs.is_empty() {
            return Err(corrupt(path, "its `runs` table has no runs"));
        }
        let marked: Vec<u32> = file.runs.iter().filter(|r| r.is_default).map(|r| r.run_id).collect();
        check_default(&marked, file.meta.get("default_run").map(String::as_str))
            .map_err(|reason| corrupt(path, &reason))?;
        Ok(file)
    }

    /// The humans of a part of a training; `None` for a whole policy file.
    pub fn humans(&self) -> Option<&Humans> {
        self.humans.as_ref()
    }

    /// The stopping rule of the planner of a policy planned on demand (`None` for a
    /// whole-table policy).
    pub fn on_demand(&self) -> Option<Until> {
        self.on_demand
    }

    /// Refuses a whole Q table (`what`) of a policy planned on demand, which has none.
    fn check_whole(&self, what: &str) -> Result<()> {
        match self.on_demand {
            Some(_) => Err(Error::OnDemand { path: self.path.clone(), what: what.to_owned() }),
            None => Ok(()),
        }
    }

    /// The phases of (human, ball) slices that run `id` of a policy planned on demand
    /// holds (table `slices`), as (human, ball) indices, the held phase with the ball
    /// [`househelper_core::Grid::held`]; in key order.
    pub fn slices(&self, id: u32) -> Result<Vec<(u32, u32)>> {
        self.run(Some(i64::from(id)))?;
        if self.on_demand.is_none() {
            return Ok(Vec::new());
        }
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} in table `slices`: {reason}"));
        let mut st = self.select(&SLICES, "WHERE run_id = ?1 ORDER BY human_x, human_y, holding, ball_key")?;
        let rows = st
            .query_map([id], |r| {
                Ok((
                    [r.get::<_, i64>("human_x")?, r.get("human_y")?],
                    r.get::<_, i64>("holding")?,
                    [r.get::<_, Option<i64>>("ball_x")?, r.get("ball_y")?],
                ))
            })
            .map_err(|e| self.table_error("slices", &e))?;
        let mut out = Vec::new();
        for row in rows {
            let ([hx, hy], holding, ball) = row.map_err(|e| bad(format!("a row is unreadable ({e})")))?;
            let human = self.house.grid().cell_at("human", hx, hy).ok().and_then(|c| self.house.grid().free_index(c));
            let human = human.ok_or_else(|| bad(format!("human ({hx},{hy}) is not a free cell of the house")))?;
            let ball = match (holding, ball) {
                (1, [None, None]) => self.house.grid().held(),
                (0, [Some(x), Some(y)]) => {
                    let cell =
                        self.house.grid().cell_at("ball", x, y).ok().and_then(|c| self.house.grid().ball_index(c));
                    cell.ok_or_else(|| bad(format!("ball ({x},{y}) is not a ball cell of the house")))?
                }
                _ => return Err(bad(format!("`holding` {holding} does not go with ball {ball:?}"))),
            };
            out.push((human, ball));
        }
        Ok(out)
    }

    /// The rows of the phase of `human` and `ball` of run `id` of a policy planned on
    /// demand, slice-local ([`StateIndex::slice_index`](househelper_core::StateIndex::slice_index)), checked as
    /// [`PolicyFile::human_phases`] checks them; `None` when the file does not hold it.
    pub fn slice_rows(&self, id: u32, human: u32, ball: u32) -> Result<Option<PhaseRows>> {
        let listed = self.slices(id)?;
        if !listed.contains(&(human, ball)) {
            return Ok(None);
        }
        let phases = self.human_phases(id, human, &listed)?;
        Ok(phases.into_iter().find(|p| p.0 == ball).map(|p| p.1))
    }

    /// The phases of human `human` that run `id` of a policy planned on demand holds
    /// (`listed`: its table `slices`, [`PolicyFile::slices`]), by ball, with their rows
    /// slice-local: one range of table `phases` read, every phase listed there once
    /// and checked (a letter and a value a state of the phase, `.` exactly where no
    /// step starts, each value finite and within the run's largest value in size).
    pub fn human_phases(&self, id: u32, human: u32, listed: &[(u32, u32)]) -> Result<HumanPhases> {
        // The phases' states are of the policy's index (a goal house's without
        // destinations, SPEC §10).
        let house = &self.index;
        let bound = self.run(Some(i64::from(id)))?.config.value_bound();
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} in table `phases`: {reason}"));
        let mut balls: Vec<u32> = listed.iter().filter(|p| p.0 == human).map(|p| p.1).collect();
        balls.sort_unstable();
        let mut found: Vec<Option<PhaseRows>> = vec![None; balls.len()];
        let h = house.grid().free_cells()[human as usize];
        let sql = PHASES.select_sql("WHERE run_id = ?1 AND human_x = ?2 AND human_y = ?3");
        let unreadable = |e: rusqlite::Error| bad(format!("a row is unreadable ({e})"));
        let mut st = self.conn.prepare_cached(&sql).map_err(|e| self.table_error("phases", &e))?;
        let mut q = st.query(rusqlite::params![id, h.x, h.y]).map_err(unreadable)?;
        while let Some(r) = q.next().map_err(unreadable)? {
            let (holding, key): (i64, i64) =
                (r.get("holding").map_err(unreadable)?, r.get("ball_key").map_err(unreadable)?);
            let ball = phase_ball(house, holding, key).ok_or_else(|| {
                bad(format!("human {h}: `holding` {holding} and `ball_key` {key} are no ball of the house"))
            })?;
            let of = phase_name(house, h, ball);
            let Ok(at) = balls.binary_search(&ball) else {
                // A phase committed after `listed` was read (by a planner beside this
                // reader) is listed now: not asked for, not damage.
                let now: Option<i64> = self
                    .conn
                    .query_row(PRESENT_SQL, rusqlite::params![id, h.x, h.y, holding, key], |r| r.get(0))
                    .optional()
                    .map_err(|e| self.table_error("slices", &e))?;
                if now.is_some() {
                    continue;
                }
                return Err(bad(format!("{of} is not listed in table `slices`")));
            };
            let actions = r.get_ref("actions").map_err(unreadable)?;
            let values = r.get_ref("q_best").map_err(unreadable)?;
            let (Ok(actions), Ok(values)) = (actions.as_str(), values.as_blob()) else {
                return Err(bad(format!("{of}: `actions` must be text and `q_best` a blob")));
            };
            let rows = crate::check::check_phase(house, human, ball, actions.as_bytes(), values, bound)
                .map_err(|reason| bad(format!("{of}: {reason}")))?;
            found[at] = Some(rows);
        }
        balls
            .into_iter()
            .zip(found)
            .map(|(ball, rows)| {
                let of = phase_name(house, h, ball);
                rows.map(|r| (ball, r)).ok_or_else(|| bad(format!("{of} is listed in `slices` but has no row here")))
            })
            .collect()
    }

    /// The policy planned on demand of run `id`: its plan law (rebuilt from tables
    /// `model_counts`, and on a house whose obstacles walk with headings
    /// `model_heading_counts` and `model_cell_counts`, as training built it:
    /// [`Estimate::plan_law`]), its
    /// rewards and discount, its planner's stopping rule and a cache for a process of
    /// at most `budget` bytes ([`househelper_core::cache_budget`] of it), which reads a
    /// phase the file holds when a decision first needs it (with the human's other
    /// phases, one range of the key) and plans the others, to the same bits. Refused
    /// for a whole-table policy, a run without a law, or a budget below one slice.
    pub fn slice_policy(&self, id: u32, budget: u64) -> Result<SlicePolicy> {
        let policy = self.slice_planner(id, budget)?;
        let listed = self.slices(id)?;
        let holds = listed.iter().copied().collect();
        let file = PolicyFile::open(&self.path)?;
        Ok(policy.with_source(Box::new(FileSlices { file: std::sync::Mutex::new(file), id, listed, holds })))
    }

    /// [`PolicyFile::slice_policy`] that also commits each phase it plans into the file
    /// (one short transaction a phase, the file left in its rollback mode), so that the
    /// next policy loaded from it reads the phase instead of planning it again.
    /// Refused, as `plan` refuses it, for a read-only file or folder.
    pub fn slice_policy_keeping(&self, id: u32, budget: u64) -> Result<SlicePolicy> {
        let writer = crate::slice_writer::SliceWriter::keeper(self.path(), self.index_house(), id)?;
        let sink = FileSink { writer: std::sync::Mutex::new(Some(writer)) };
        Ok(self.slice_policy(id, budget)?.with_sink(Box::new(sink)))
    }

    /// [`PolicyFile::slice_policy`] with an empty cache: every slice planned when it is
    /// needed, none read from the file.
    pub fn slice_planner(&self, id: u32, limit: u64) -> Result<SlicePolicy> {
        // The cache's bound: the process's `limit`, the rest of the process set aside.
        let slice = SlicePolicy::slice_bytes(&self.index);
        let budget = househelper_core::check_cache_room(limit, slice)
            .map_err(|cause| Error::Cache { path: self.path.clone(), cause })?;
        let info = self.run(Some(i64::from(id)))?;
        let until = self.on_demand.ok_or_else(|| Error::NotOnDemand(self.path.clone()))?;
        let estimate = self.estimate(id)?.ok_or_else(|| {
            corrupt(&self.path, &format!("it is planned on demand but run {id} is not a model run and has no law"))
        })?;
        let criterion = Criterion::discounted(&info.config.rewards, info.config.gamma);
        // Its slices are of the policy's index (a goal house's without destinations,
        // SPEC §10), played on the house through its view.
        SlicePolicy::new(&self.index, estimate.plan_law(), criterion, until, budget)
            .map_err(|cause| Error::Cache { path: self.path.clone(), cause })
    }

    /// The path it was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The house the policy was trained on.
    pub fn house(&self) -> &House {
        &self.house
    }

    /// The house whose index the file's Q tables and `q_values` rows use
    /// ([`House::policy_house`] of [`PolicyFile::house`]: the house itself, but for the
    /// goal walk the heading index of its map, with no destination, SPEC §10). A table
    /// is played on [`PolicyFile::house`] through [`House::policy_view`].
    pub fn index_house(&self) -> &House {
        &self.index
    }

    /// The `meta` table.
    pub fn meta(&self) -> &BTreeMap<String, String> {
        &self.meta
    }

    /// The runs, by id.
    pub fn runs(&self) -> &[RunInfo] {
        &self.runs
    }

    /// The default run.
    pub fn default_run(&self) -> &RunInfo {
        self.runs.iter().find(|r| r.is_default).expect("checked on open")
    }

    /// The run with this id, or the default run for `None`.
    pub fn run(&self, id: Option<i64>) -> Result<&RunInfo> {
        let Some(id) = id else { return Ok(self.default_run()) };
        self.runs.iter().find(|r| i64::from(r.run_id) == id).ok_or_else(|| Error::UnknownRun {
            id,
            known: self.runs.iter().map(|r| r.run_id.to_string()).collect::<Vec<_>>().join(", "),
        })
    }

    fn read_runs(&self) -> Result<Vec<RunInfo>> {
        let mut st = self.select(&RUNS, "ORDER BY run_id")?;
        let rows = st
            .query_map([], |r| {
                let numbers = RunNumbers {
                    episodes: r.get("episodes")?,
                    steps: r.get("steps")?,
                    wall_seconds: r.get("wall_seconds")?,
                    visited_states: r.get("visited_states")?,
                    eval_episodes: r.get("eval_episodes")?,
                    eval_rates: columns(r, ["eval_success", "eval_collision", "eval_empty_handed", "eval_timeout"])?,
                    eval_mean_steps: r.get("eval_mean_steps")?,
                };
                Ok((
                    r.get::<_, i64>("run_id")?,
                    columns::<i64, 3>(r, ["seed", "master_seed", "eval_seed"])?,
                    r.get::<_, String>("config")?,
                    numbers,
                    r.get::<_, bool>("interrupted")?,
                    r.get::<_, bool>("is_default")?,
                    r.get::<_, String>("evaluation")?,
                ))
            })
            .map_err(|e| self.table_error("runs", &e))?;
        let mut runs: Vec<RunInfo> = Vec::new();
        for (i, row) in rows.enumerate() {
            let (id, [seed, master, eval_seed], config, n, interrupted, is_default, evaluation) =
                row.map_err(|e| corrupt(&self.path, &format!("row {} of table `runs` is unreadable ({e})", i + 1)))?;
            let bad = |reason: &str| corrupt(&self.path, &format!("run {id} (table `runs`): {reason}"));
            let run_id = u32::try_from(id).map_err(|_| bad("the run id is out of range"))?;
            if runs.last().is_some_and(|r| r.run_id == run_id) {
                return Err(bad("the run id appears twice"));
            }
            check_run_numbers(&n, self.index.states().count(), self.humans.is_some()).map_err(|e| bad(&e))?;
            let config: TrainConfig =
                serde_json::from_str(&config).map_err(|e| bad(&format!("its `config` is unreadable ({e})")))?;
            config.check(&self.house).map_err(|e| bad(&format!("its `config` is refused: {e}")))?;
            let evaluation: Evaluation =
                serde_json::from_str(&evaluation).map_err(|e| bad(&format!("its `evaluation` is unreadable ({e})")))?;
            let drawn = n.eval_episodes as u64;
            if evaluation.episodes > drawn || (self.humans.is_none() && evaluation.episodes != drawn) {
                return Err(bad(&format!(
                    "its `evaluation` counts {} episodes but `eval_episodes` is {drawn}",
                    evaluation.episodes
                )));
            }
            runs.push(RunInfo {
                run_id,
                seed: seed as u64,
                master_seed: master as u64,
                config,
                episodes: n.episodes as u64,
                steps: n.steps as u64,
                wall_seconds: n.wall_seconds,
                interrupted,
                visited_states: n.visited_states as u64,
                evaluation,
                eval_episodes: drawn,
                eval_seed: eval_seed as u64,
                is_default,
            });
        }
        Ok(runs)
    }

    /// A SQLite failure on a whole table, named.
    /// The statement of `SELECT` of `table`'s columns with `clause` (`WHERE ...`,
    /// `ORDER BY ...`), the table named as unreadable when it cannot be prepared.
    fn select(&self, table: &Table, clause: &str) -> Result<rusqlite::Statement<'_>> {
        self.conn.prepare(&table.select_sql(clause)).map_err(|e| self.table_error(table.name, &e))
    }

    fn table_error(&self, table: &str, e: &rusqlite::Error) -> Error {
        corrupt(&self.path, &format!("table `{table}` is unreadable ({e})"))
    }

    /// The per-block curves of a run.
    pub fn blocks(&self, id: u32) -> Result<Vec<Block>> {
        self.run(Some(i64::from(id)))?;
        let mut st = self.select(&BLOCKS, "WHERE run_id = ?1 ORDER BY block")?;
        let rows = st
            .query_map([id], |r| {
                Ok(BlockRow {
                    block: r.get("block")?,
                    counts: columns(r, ["episodes", "success", "collision", "empty_handed", "timeout"])?,
                    steps: r.get("steps")?,
                })
            })
            .map_err(|e| self.table_error("blocks", &e))?;
        let mut blocks = Vec::new();
        for (i, row) in rows.enumerate() {
            let bad =
                |reason: String| corrupt(&self.path, &format!("row {} of run {id} in table `blocks`: {reason}", i + 1));
            let row = row.map_err(|e| bad(format!("unreadable ({e})")))?;
            blocks.push(check_block(&row, i).map_err(bad)?);
        }
        Ok(blocks)
    }

    /// The dense Q table of a run: its stored rows, zeros (unvisited) elsewhere.
    ///
    /// Every row is checked (see `check.rs`): a row outside the house, on furniture,
    /// of a situation no step starts from, with a `state` that does not match its
    /// coordinates, repeated, or with a NaN or infinite value is an error naming the
    /// run and the row; so is a row count other than the run's `visited_states`.
    pub fn q_table(&self, id: u32) -> Result<QTable> {
        self.check_whole("a whole Q table")?;
        let info = self.run(Some(i64::from(id)))?;
        let bad = |reason: &str| corrupt(&self.path, &format!("run {id} in table `q_values`: {reason}"));
        // The two halves below are key ranges of `human_x`, which a NULL is in neither of.
        let null: Option<i64> = self
            .conn
            .query_row("SELECT 1 FROM q_values WHERE run_id = ?1 AND human_x IS NULL LIMIT 1", [id], |r| r.get(0))
            .optional()
            .map_err(|e| self.table_error("q_values", &e))?;
        if null.is_some() {
            return Err(bad("a row has a NULL `human_x`"));
        }
        // Checking every column costs about as much as reading it, so the rows are read
        // and checked in two halves (human left or right of a middle column) on two
        // threads, each with its own connection.
        let split = self.middle_column();
        let (path, house) = (&self.path, &self.index);
        let bound = info.config.value_bound();
        let (left, right) = std::thread::scope(|scope| {
            let right = scope.spawn(move || {
                let conn = connect(path).map_err(|e| format!("cannot open the file a second time ({e})"))?;
                read_q_rows(&conn, house, id, bound, "human_x >= ?2", &[split])
            });
            let left = read_q_rows(&self.conn, house, id, bound, "human_x < ?2", &[split]);
            (left, right.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
        });
        let (left, right) = (left.map_err(|e| bad(&e))?, right.map_err(|e| bad(&e))?);
        let mut rows = vec![[0.0f32; 4]; house.states().count()];
        let mut visited = Vec::with_capacity(left.len() + right.len());
        for &(state, values) in left.iter().chain(&right) {
            rows[state as usize] = values;
            visited.push(state);
        }
        if visited.len() as u64 != info.visited_states {
            return Err(corrupt(
                &self.path,
                &format!(
                    "run {id} has {} rows in table `q_values` but `runs.visited_states` says {}",
                    visited.len(),
                    info.visited_states
                ),
            ));
        }
        let q = QTable::from_rows(rows, visited);
        // A damaged page that SQLite reads twice gives some state's row twice and leaves
        // another's out, with the count of rows still right.
        if q.visited() as u64 != info.visited_states {
            return Err(bad(&format!(
                "a state has two rows ({} states for {} rows)",
                q.visited(),
                info.visited_states
            )));
        }
        Ok(q)
    }

    /// The Q table of run `id` with the parts of `humans` only, read through the
    /// primary key's human prefix (one range a human, every row checked as
    /// [`PolicyFile::q_table`] checks); the other parts hold zeros, in memory never
    /// touched, and are not visited.
    pub fn q_table_of(&self, id: u32, humans: &Humans) -> Result<QTable> {
        self.check_whole("the Q table of some humans")?;
        self.run(Some(i64::from(id)))?;
        let mut rows = vec![[0.0f32; 4]; self.index.states().count()];
        let mut visited = Vec::new();
        for h in humans.indices() {
            for (state, values) in self.human_rows(id, h)? {
                rows[state as usize] = values;
                visited.push(state);
            }
        }
        Ok(QTable::from_rows(rows, visited))
    }

    /// The Q values of run `id` in the situation `parts` read from the file itself, by
    /// one search of `q_values`'s primary key (as a robot's controller looks its move
    /// up in SQL): `None` for a situation training never visited (all its values 0).
    /// For a policy too large to load; [`PolicyFile::q_table`] is far faster per
    /// lookup. `parts` are indices of [`PolicyFile::index_house`]. Refused for a
    /// policy planned on demand, which keeps its phases in table `phases`
    /// ([`PolicyFile::slice_rows`]).
    pub fn q_row(&self, id: u32, parts: househelper_core::Parts) -> Result<Option<[f32; 4]>> {
        self.check_whole("a row of `q_values`")?;
        let house = &self.index;
        let headings = house.walk().has_headings();
        let table = q_values(house.obstacle_count(), headings);
        // The values below are the key's, in key order.
        let key: Vec<String> = table.key.iter().enumerate().map(|(i, c)| format!("{c} = ?{}", i + 1)).collect();
        let sql = table.select_sql(&format!("WHERE {}", key.join(" AND ")));
        let xy = |c: househelper_core::Cell| [i64::from(c.x), i64::from(c.y)];
        let free = house.grid().free_cells();
        let mut values: Vec<i64> = vec![i64::from(id)];
        values.extend(xy(free[parts.human as usize]));
        values.extend(xy(free[parts.robot as usize]));
        let seen = house.situations().situation(parts);
        for (&c, h) in seen.obstacles.cells().iter().zip(seen.obstacles.headings()) {
            values.extend(xy(c));
            if headings {
                values.push(h.map_or(-1, |a| i64::from(a.id())));
            }
        }
        match house.grid().ball_cells().get(parts.ball as usize) {
            Some(b) => values.extend([0, i64::from(b.y) * i64::from(house.grid().width()) + i64::from(b.x)]),
            None => values.extend([1, -1]),
        }
        let mut st = self.conn.prepare_cached(&sql).map_err(|e| self.table_error("q_values", &e))?;
        let row = st
            .query_row(rusqlite::params_from_iter(values), |r| {
                Ok(columns::<f64, 4>(r, ["q_up", "q_down", "q_left", "q_right"])?.map(|v| v as f32))
            })
            .optional()
            .map_err(|e| self.table_error("q_values", &e))?;
        Ok(row)
    }

    /// The checked rows of run `id` (which must exist) whose human is free cell
    /// `human`: one range of the primary key.
    pub(crate) fn human_rows(&self, id: u32, human: u32) -> Result<Vec<(State, [f32; 4])>> {
        let c = self.house.grid().free_cells()[human as usize];
        let filter = "human_x = ?2 AND human_y = ?3";
        let bound = self.run(Some(i64::from(id)))?.config.value_bound();
        read_q_rows(&self.conn, &self.index, id, bound, filter, &[i64::from(c.x), i64::from(c.y)])
            .map_err(|e| corrupt(&self.path, &format!("run {id} in table `q_values`: {e}")))
    }

    /// The column that splits the free cells most evenly into those left of it and
    /// those from it on.
    fn middle_column(&self) -> i64 {
        let free = self.house.grid().free_cells();
        let left = |x: u32| free.iter().filter(|c| c.x < x).count();
        let best = (0..=self.house.grid().width()).min_by_key(|&x| left(x).abs_diff(free.len() - left(x))).unwrap_or(0);
        i64::from(best)
    }

    /// A whole run as training left it (Q table, curves, counts), to resume it: every
    /// episode of a run is a function of its seed and number, so nothing else is needed
    /// to continue it exactly.
    pub fn load_run(&self, id: u32) -> Result<Run> {
        let info = self.run(Some(i64::from(id)))?.clone();
        Ok(Run {
            index: id,
            seed: info.seed,
            q: self.q_table(id)?,
            blocks: self.blocks(id)?,
            episodes: info.episodes,
            steps: info.steps,
            seconds: info.wall_seconds,
            interrupted: info.interrupted,
            state: info.config.learner.learner().restore(self.estimate(id)?, self.plans(id)?),
            humans: self.humans.clone(),
        })
    }

    /// The model learner's estimate of run `id` (table `model_counts`), `None` for a
    /// run of another learner.
    pub fn estimate(&self, id: u32) -> Result<Option<Estimate>> {
        let info = self.run(Some(i64::from(id)))?;
        if info.config.learner != LearnerKind::Model {
            return Ok(None);
        }
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} (table `model_counts`): {reason}"));
        let mut st = self.select(&MODEL_COUNTS, "WHERE run_id = ?1 ORDER BY picture")?;
        let rows = st
            .query_map([id], |r| Ok((r.get::<_, i64>("picture")?, moves(r)?)))
            .map_err(|e| self.table_error("model_counts", &e))?;
        let mut counts = [[0.0f64; 5]; PICTURES];
        let mut seen = 0;
        for row in rows {
            let (picture, c): (i64, [f64; 5]) = row.map_err(|e| bad(format!("a row is unreadable ({e})")))?;
            let slot = usize::try_from(picture).ok().filter(|&p| p < PICTURES);
            let slot = slot.ok_or_else(|| bad(format!("picture `{picture}` is not between 0 and 15")))?;
            counts[slot] = c;
            seen += 1;
        }
        if seen != PICTURES {
            return Err(bad(format!("{seen} pictures instead of {PICTURES}")));
        }
        let refused = || bad("a count is negative, not a number, or a move to a closed side".to_owned());
        let estimate = Estimate::from_counts(counts).ok_or_else(refused)?;
        if !self.house.walk().has_headings() {
            return Ok(Some(estimate));
        }
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} (table `model_heading_counts`): {reason}"));
        let mut st = self.select(&MODEL_HEADING_COUNTS, "WHERE run_id = ?1 ORDER BY picture, heading")?;
        let rows = st
            .query_map([id], |r| Ok(([r.get::<_, i64>("picture")?, r.get("heading")?], moves(r)?)))
            .map_err(|e| self.table_error("model_heading_counts", &e))?;
        let mut headed = [[[0.0f64; 5]; househelper_core::HEADINGS]; PICTURES];
        let mut seen = 0;
        for row in rows {
            let ([picture, heading], c): ([i64; 2], [f64; 5]) =
                row.map_err(|e| bad(format!("a row is unreadable ({e})")))?;
            if !(0..PICTURES as i64).contains(&picture) || !(-1..=3).contains(&heading) {
                return Err(bad(format!(
                    "picture `{picture}` heading `{heading}` is not a picture 0 to 15 and a heading -1 to 3"
                )));
            }
            headed[picture as usize][(heading + 1) as usize] = c;
            seen += 1;
        }
        if seen == 0 {
            // A run that saw no move yet counted none by heading (nor by cell); one that
            // saw moves on this house counted them by heading too (every row, zeros
            // included), and plans by them.
            if estimate.observations() > 0.0 {
                return Err(bad(format!(
                    "it is missing: the run counts {} obstacle turns (table `model_counts`) but none by heading",
                    estimate.observations()
                )));
            }
            return Ok(Some(estimate));
        }
        if seen != PICTURES * househelper_core::HEADINGS {
            return Err(bad(format!("{seen} rows instead of {}", PICTURES * househelper_core::HEADINGS)));
        }
        let estimate = estimate
            .with_headed_counts(headed)
            .ok_or_else(|| bad("a count is negative, not a number, or a move to a closed side".to_owned()))?;
        let estimate = self.cell_counts(id, estimate)?;
        let estimate = self.ambiguous_moves(id, estimate)?;
        // The plan law is read from all four tables: they must be one training's.
        if let Some(reason) = estimate.inconsistency() {
            return Err(corrupt(
                &self.path,
                &format!(
                    "run {id}: tables `model_counts`, `model_heading_counts`, `model_cell_counts` and \
                     `model_ambiguous_moves` disagree \
                     ({reason})"
                ),
            ));
        }
        Ok(Some(estimate))
    }

    /// `estimate` with run `id`'s counts by (cell, picture, heading) (table
    /// `model_cell_counts`, its rows of moves seen; the others are 0).
    fn cell_counts(&self, id: u32, estimate: Estimate) -> Result<Estimate> {
        let house = &self.house;
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} (table `model_cell_counts`): {reason}"));
        let mut st = self.select(&MODEL_CELL_COUNTS, "WHERE run_id = ?1")?;
        let rows = st
            .query_map([id], |r| Ok((columns::<i64, 4>(r, ["cell_x", "cell_y", "picture", "heading"])?, moves(r)?)))
            .map_err(|e| self.table_error("model_cell_counts", &e))?;
        let (pictures, headings) = (PICTURES, househelper_core::HEADINGS);
        let mut celled = vec![[0.0f64; 5]; house.grid().free_cells().len() * pictures * headings];
        for row in rows {
            let ([x, y, picture, heading], c): ([i64; 4], [f64; 5]) =
                row.map_err(|e| bad(format!("a row is unreadable ({e})")))?;
            let cell = house.grid().cell_at("cell", x, y).ok().and_then(|c| house.grid().free_index(c));
            let cell = cell.ok_or_else(|| bad(format!("cell ({x},{y}) is not a free cell of the house")))?;
            if !(0..pictures as i64).contains(&picture) || !(-1..=3).contains(&heading) {
                return Err(bad(format!(
                    "picture `{picture}` heading `{heading}` is not a picture 0 to 15 and a heading -1 to 3"
                )));
            }
            celled[(cell as usize * pictures + picture as usize) * headings + (heading + 1) as usize] = c;
        }
        estimate
            .with_cell_counts(house.grid().free_cells().len(), celled)
            .ok_or_else(|| bad("a count is negative, not a number, or a move to a closed side".to_owned()))
    }

    /// `estimate` with run `id`'s steps that several readings explain (table
    /// `model_ambiguous_moves`; none in a version 5 file, whose counts by heading and by
    /// cell split such a step equally). Refused unless they are whole steps, distinct,
    /// in their order, each of two or more distinct readings of `K` turns whose
    /// pictures open only onto free cells, seen at most 2^53 times.
    fn ambiguous_moves(&self, id: u32, estimate: Estimate) -> Result<Estimate> {
        let house = &self.house;
        // Version 5 has no such table (its counts split such a step in equal parts), nor
        // has a later file of a house whose steps have one reading each.
        let version = self.meta.get("schema_version").and_then(|v| v.parse::<u32>().ok());
        if version.is_none_or(|v| v < AMBIGUOUS_MOVES_VERSION) || !crate::schema::keeps_ambiguous(house) {
            return Ok(estimate);
        }
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} (table `model_ambiguous_moves`): {reason}"));
        let mut st = self.select(&MODEL_AMBIGUOUS_MOVES, "WHERE run_id = ?1 ORDER BY step, reading, obstacle")?;
        // The columns the loop below takes apart, in its order.
        let names = ["step", "times", "reading", "obstacle", "cell_x", "cell_y", "picture", "heading", "move"];
        let rows = st
            .query_map([id], |r| {
                let mut v = [0i64; 9];
                for (x, name) in v.iter_mut().zip(names) {
                    *x = r.get(name)?;
                }
                Ok(v)
            })
            .map_err(|e| self.table_error("model_ambiguous_moves", &e))?;
        let rows = rows.collect::<rusqlite::Result<Vec<[i64; 9]>>>();
        let rows = rows.map_err(|e| bad(format!("a row is unreadable ({e})")))?;
        let k = house.obstacle_count() as usize;
        let mut steps: Vec<(Readings, u64)> = Vec::new();
        // The rows of step `s` (numbered 0, 1, ...): reading `j / K`, obstacle `j % K`
        // for its `j`-th row, `times` the same on each.
        for (s, group) in rows.chunk_by(|a, b| a[0] == b[0]).enumerate() {
            let (step, times) = (group[0][0], group[0][1]);
            if step != s as i64 {
                return Err(bad(format!("step {step} where step {s} is next (the steps are numbered 0, 1, ...)")));
            }
            if !(1..=MAX_TIMES).contains(&times) || group.iter().any(|row| row[1] != times) {
                return Err(bad(format!("step {step}: `times` is not one count of steps, 1 to 2^53, on each row")));
            }
            let mut readings: Readings = Vec::new();
            for (j, &[_, _, reading, obstacle, x, y, picture, heading, moved]) in group.iter().enumerate() {
                let at = format!("step {step} reading {reading} obstacle {obstacle}");
                if (reading, obstacle) != ((j / k) as i64, (j % k) as i64) {
                    return Err(bad(format!(
                        "{at}: a step's rows are readings 0, 1, ..., each of its {k} obstacles 0 to {}",
                        k - 1
                    )));
                }
                let cell = house.grid().cell_at("cell", x, y).ok().and_then(|c| house.grid().free_index(c));
                let cell = cell.ok_or_else(|| bad(format!("{at}: cell ({x},{y}) is not a free cell of the house")))?;
                if !(0..PICTURES as i64).contains(&picture)
                    || !(-1..=3).contains(&heading)
                    || !(-1..=3).contains(&moved)
                {
                    return Err(bad(format!(
                        "{at}: picture `{picture}`, heading `{heading}`, move `{moved}` are not a picture 0 to 15, a \
                         heading and a move -1 to 3"
                    )));
                }
                let free = |d: usize| {
                    let c = house.grid().free_cells()[cell as usize];
                    let (dx, dy) = [(0, -1), (0, 1), (-1, 0), (1, 0)][d];
                    house
                        .grid()
                        .cell_at("cell", i64::from(c.x) + dx, i64::from(c.y) + dy)
                        .ok()
                        .and_then(|n| house.grid().free_index(n))
                };
                if let Some(d) = (0..4).find(|&d| picture & (1 << d) != 0 && free(d).is_none()) {
                    return Err(bad(format!(
                        "{at}: picture `{picture}` opens `{}` from ({x},{y}), onto no free cell",
                        househelper_core::MOVE_NAMES[1 + d]
                    )));
                }
                if obstacle == 0 {
                    readings.push(Vec::with_capacity(k));
                }
                let (picture, heading, outcome) = (picture as u8, (heading + 1) as u8, (moved + 1) as u8);
                readings.last_mut().expect("obstacle 0 began it").push(ReadTurn { cell, picture, heading, outcome });
            }
            if group.len() % k != 0 {
                return Err(bad(format!("step {step}: its last reading has fewer than {k} obstacles")));
            }
            if (1..readings.len()).any(|j| readings[..j].contains(&readings[j])) {
                return Err(bad(format!("step {step}: two of its readings are the same")));
            }
            if steps.last().is_some_and(|(before, _)| *before >= readings) {
                return Err(bad(format!("step {step}: not after step {} in the steps' order (each step once)", s - 1)));
            }
            steps.push((readings, times as u64));
        }
        let refused = || bad("a step has fewer than two readings, or a move goes to a closed side".to_owned());
        estimate.with_ambiguous(Ambiguous::from(steps)).ok_or_else(refused)
    }

    /// The model learner's plans of run `id`, in order (table `plans`; none for a run
    /// of another learner).
    pub fn plans(&self, id: u32) -> Result<Vec<PlanPoint>> {
        self.run(Some(i64::from(id)))?;
        let bad = |reason: String| corrupt(&self.path, &format!("run {id} (table `plans`): {reason}"));
        let mut st = self.select(&PLANS, "WHERE run_id = ?1 ORDER BY plan")?;
        let rows = st
            .query_map([id], |r| {
                Ok((
                    r.get::<_, i64>("episodes")?,
                    r.get::<_, f64>("observations")?,
                    r.get::<_, u32>("sweeps")?,
                    r.get::<_, f64>("seconds")?,
                    r.get::<_, String>("evaluation")?,
                ))
            })
            .map_err(|e| self.table_error("plans", &e))?;
        let mut plans = Vec::new();
        for row in rows {
            let (episodes, observations, sweeps, seconds, evaluation) =
                row.map_err(|e| bad(format!("a row is unreadable ({e})")))?;
            let evaluation =
                serde_json::from_str(&evaluation).map_err(|e| bad(format!("an evaluation is unreadable ({e})")))?;
            let episodes = u64::try_from(episodes).map_err(|_| bad(format!("episodes `{episodes}` is negative")))?;
            plans.push(PlanPoint { episodes, observations, sweeps, seconds, evaluation });
        }
        Ok(plans)
    }
}

/// The phases of run `id` of a policy file planned on demand (`listed`, its table
/// `slices`), which its [`SlicePolicy`] reads when a decision first needs them.
struct FileSlices {
    file: std::sync::Mutex<PolicyFile>,
    id: u32,
    listed: Vec<(u32, u32)>,
    holds: std::collections::HashSet<(u32, u32)>,
}

impl SliceSource for FileSlices {
    fn holds(&self, human: u32, ball: u32) -> bool {
        self.holds.contains(&(human, ball))
    }

    fn phases(&self, human: u32) -> std::result::Result<HumanPhases, String> {
        let file = self.file.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        file.human_phases(self.id, human, &self.listed).map_err(|e| e.to_string())
    }
}

/// The file a [`SlicePolicy`] keeps the phases it plans in
/// ([`PolicyFile::slice_policy_keeping`]): each committed as it is planned, in the
/// file's rollback mode.
struct FileSink {
    writer: std::sync::Mutex<Option<crate::slice_writer::SliceWriter>>,
}

impl househelper_core::SliceSink for FileSink {
    fn planned(&self, human: u32, ball: u32, rows: &PhaseRows) -> std::result::Result<(), String> {
        let mut writer = self.writer.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let writer = writer.as_mut().ok_or("the file was closed")?;
        writer.commit(&[((human, ball), std::sync::Arc::new(rows.clone()))]).map(drop).map_err(|e| e.to_string())
    }
}

impl Drop for FileSink {
    fn drop(&mut self) {
        let writer = self.writer.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
        if let Some(writer) = writer {
            let _ = writer.finish();
        }
    }
}

/// Opens a file read-only, as every reader connection is.
fn connect(path: &Path) -> rusqlite::Result<Connection> {
    Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX)
}

/// The checked rows of run `id` that pass `filter`, an SQL condition on the columns
/// with `?2, ?3, ...` for `values` (`human_x < ?2` and `human_x >= ?2` hold every
/// non-NULL row between them: text and blobs sort above numbers).
fn read_q_rows(
    conn: &Connection,
    house: &House,
    id: u32,
    bound: f64,
    filter: &str,
    values: &[i64],
) -> Result<Vec<(State, [f32; 4])>, String> {
    let (sql, columns) = q_rows_sql(house, filter);
    let unreadable = |e: rusqlite::Error| format!("a row is unreadable ({e})");
    let mut st = conn.prepare(&sql).map_err(|e| format!("the table is unreadable ({e})"))?;
    let params: Vec<&dyn rusqlite::ToSql> =
        std::iter::once(&id as &dyn rusqlite::ToSql).chain(values.iter().map(|v| v as &dyn rusqlite::ToSql)).collect();
    let mut q = st.query(params.as_slice()).map_err(unreadable)?;
    let mut check = QRowCheck::new(house, bound);
    let mut out = Vec::new();
    while let Some(r) = q.next().map_err(unreadable)? {
        let row = columns.read(r).map_err(unreadable)?;
        out.push(check.check(&row).map_err(|reason| format!("the row of {}: {reason}", row.describe()))?);
    }
    Ok(out)
}

/// The query of the `q_values` rows of run `?1` that pass `filter`, and the places of
/// its columns.
fn q_rows_sql(house: &House, filter: &str) -> (String, QColumns) {
    let (k, headings) = (house.obstacle_count(), house.walk().has_headings());
    let table = q_values(k, headings);
    let columns = QColumns::of(&table, k, headings);
    (table.select_sql(&format!("WHERE run_id = ?1 AND {filter}")), columns)
}

/// The places of the columns of a [`q_values`] table in the rows of its
/// [`Table::select_sql`], looked up once a query (a row's columns are read by place:
/// a lookup by name for each of a million rows would cost more than reading them).
struct QColumns {
    robot: [usize; 2],
    /// Each obstacle's `x, y`, in reading order.
    obstacles: Vec<[usize; 2]>,
    /// Each obstacle's heading, on a house with headings.
    headings: Option<Vec<usize>>,
    human: [usize; 2],
    holding: usize,
    ball_key: usize,
    ball: [usize; 2],
    state: usize,
    q: [usize; 4],
}

impl QColumns {
    /// The places in `table`, [`q_values`]`(k, headings)`.
    fn of(table: &Table, k: u32, headings: bool) -> QColumns {
        // Every name below is one `q_values` declares.
        let at = |name: &str| table.position(name).unwrap_or_else(|| panic!("`q_values` declares no `{name}`"));
        let pair = |name: &str| [at(&format!("{name}_x")), at(&format!("{name}_y"))];
        // Each obstacle's key columns: `x, y` and, with headings, its heading.
        let obstacles = obstacle_key_columns(k, headings);
        let per = if headings { 3 } else { 2 };
        let obstacles: Vec<Vec<usize>> =
            obstacles.chunks(per).map(|c| c.iter().map(|name| at(name)).collect()).collect();
        QColumns {
            robot: pair("robot"),
            headings: headings.then(|| obstacles.iter().map(|o| o[2]).collect()),
            obstacles: obstacles.iter().map(|o| [o[0], o[1]]).collect(),
            human: pair("human"),
            holding: at("holding"),
            ball_key: at("ball_key"),
            ball: pair("ball"),
            state: at("state"),
            q: ["q_up", "q_down", "q_left", "q_right"].map(at),
        }
    }

    /// One row of the query.
    fn read(&self, r: &rusqlite::Row<'_>) -> rusqlite::Result<QRow> {
        let mut obstacles = [[0i64; 2]; 4];
        let mut heading_codes = [-1i64; 4];
        for (i, [x, y]) in self.obstacles.iter().enumerate() {
            obstacles[i] = [r.get(*x)?, r.get(*y)?];
        }
        if let Some(headings) = &self.headings {
            for (i, &h) in headings.iter().enumerate() {
                heading_codes[i] = r.get(h)?;
            }
        }
        let pair = |[x, y]: [usize; 2]| -> rusqlite::Result<[i64; 2]> { Ok([r.get(x)?, r.get(y)?]) };
        let q = self.q;
        Ok(QRow {
            robot: pair(self.robot)?,
            obstacles,
            headings: self.headings.as_ref().map(|_| heading_codes),
            obstacle_count: self.obstacles.len(),
            human: pair(self.human)?,
            holding: r.get(self.holding)?,
            ball_key: r.get(self.ball_key)?,
            ball: [r.get(self.ball[0])?, r.get(self.ball[1])?],
            state: r.get(self.state)?,
            q: [r.get(q[0])?, r.get(q[1])?, r.get(q[2])?, r.get(q[3])?],
        })
    }
}

/// The moves of a row of a table of counts (`stay, up, down, left, right`).
fn moves(r: &rusqlite::Row<'_>) -> rusqlite::Result<[f64; 5]> {
    columns(r, ["stay", "up", "down", "left", "right"])
}

/// The values of the columns `names` of row `r`, in their order (the first that
/// cannot be read is the error).
fn columns<T: rusqlite::types::FromSql + Default + Copy, const N: usize>(
    r: &rusqlite::Row<'_>,
    names: [&str; N],
) -> rusqlite::Result<[T; N]> {
    let mut values = [T::default(); N];
    for (value, name) in values.iter_mut().zip(names) {
        *value = r.get(name)?;
    }
    Ok(values)
}

fn corrupt(path: &Path, reason: &str) -> Error {
    Error::Corrupt { path: path.to_owned(), reason: reason.to_owned() }
}

/// The ball of a phase of table `phases` or `slices` (`holding`, `ball_key`):
/// [`househelper_core::Grid::held`] for the held phase; `None` for no ball cell of `house`.
fn phase_ball(house: &House, holding: i64, key: i64) -> Option<u32> {
    let width = i64::from(house.grid().width());
    match holding {
        1 if key == -1 => Some(house.grid().held()),
        0 if key >= 0 => {
            let (x, y) = (key % width, key / width);
            let cell = house.grid().cell_at("ball", x, y).ok()?;
            house.grid().ball_index(cell)
        }
        _ => None,
    }
}

/// "the phase of human (x,y) and ball (x,y)" (or "held"), for messages.
fn phase_name(house: &House, human: househelper_core::Cell, ball: u32) -> String {
    let of = house.grid().ball_cells().get(ball as usize).map_or_else(|| "held".to_owned(), ToString::to_string);
    format!("the phase of human {human} and ball {of}")
}
