//! Reading a policy file: checks that it is one (format, schema version, layout),
//! then its runs, their curves and their Q tables.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use househelper_core::{Block, Evaluation, House, InFlight, LANES, QTable, Run, RunRng, State, TrainConfig};
use rusqlite::{Connection, OpenFlags, OptionalExtension};

use crate::schema::{FORMAT, SCHEMA_VERSION};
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
    /// Its greedy evaluation (counts rebuilt from the stored rates).
    pub evaluation: Evaluation,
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
    runs: Vec<RunInfo>,
}

impl PolicyFile {
    /// Opens a policy file read-only and checks it: a SQLite database with this
    /// format, this schema version, a valid layout and a readable run table.
    pub fn open(path: &Path) -> Result<PolicyFile> {
        if !path.exists() {
            return Err(Error::Missing(path.to_owned()));
        }
        if path.is_dir() {
            return Err(Error::NotAPolicy { path: path.to_owned(), reason: "it is a directory".to_owned() });
        }
        let not = |reason: String| Error::NotAPolicy { path: path.to_owned(), reason };
        let conn =
            Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX)
                .map_err(|e| not(format!("cannot open it as SQLite ({e})")))?;
        let has_meta: Option<i64> = conn
            .query_row("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'meta'", [], |r| r.get(0))
            .optional()
            .map_err(|e| not(format!("not a SQLite database ({e})")))?;
        if has_meta.is_none() {
            return Err(not("it has no `meta` table".to_owned()));
        }
        let meta: BTreeMap<String, String> = conn
            .prepare("SELECT key, value FROM meta")
            .and_then(|mut st| st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?.collect())
            .map_err(|e| not(format!("its `meta` table is unreadable ({e})")))?;
        if meta.get("format").map(String::as_str) != Some(FORMAT) {
            return Err(not(format!("`meta.format` is not `{FORMAT}`")));
        }
        let version = meta.get("schema_version").cloned().unwrap_or_else(|| "missing".to_owned());
        if version != SCHEMA_VERSION.to_string() {
            let newer = version.parse::<u32>().is_ok_and(|v| v > SCHEMA_VERSION);
            return Err(Error::SchemaVersion {
                path: path.to_owned(),
                found: version,
                supported: SCHEMA_VERSION,
                hint: if newer { " (written by a newer househelper: upgrade to read it)" } else { "" },
            });
        }
        let layout = meta.get("layout_toml").ok_or_else(|| corrupt(path, "`meta.layout_toml` is missing"))?;
        let house = House::from_toml(layout).map_err(|source| Error::Layout { path: path.to_owned(), source })?;
        let mut file = PolicyFile { path: path.to_owned(), conn, meta, house, runs: Vec::new() };
        file.runs = file.read_runs()?;
        if file.runs.is_empty() {
            return Err(corrupt(path, "it has no runs"));
        }
        if file.runs.iter().filter(|r| r.is_default).count() != 1 {
            return Err(corrupt(path, "exactly one run must be marked `is_default`"));
        }
        Ok(file)
    }

    /// The path it was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The house the policy was trained on.
    pub fn house(&self) -> &House {
        &self.house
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

    fn sql(&self, source: rusqlite::Error) -> Error {
        Error::Sqlite { path: self.path.clone(), source }
    }

    fn read_runs(&self) -> Result<Vec<RunInfo>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT run_id, seed, master_seed, config, episodes, steps, wall_seconds, interrupted, visited_states,
                        eval_episodes, eval_seed, eval_success, eval_collision, eval_empty_handed, eval_timeout,
                        eval_mean_steps, is_default
                 FROM runs ORDER BY run_id",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, i64>(2)?,
                    r.get::<_, String>(3)?,
                    [r.get::<_, i64>(4)?, r.get::<_, i64>(5)?],
                    r.get::<_, f64>(6)?,
                    r.get::<_, bool>(7)?,
                    r.get::<_, i64>(8)?,
                    [r.get::<_, i64>(9)?, r.get::<_, i64>(10)?],
                    [r.get::<_, f64>(11)?, r.get::<_, f64>(12)?, r.get::<_, f64>(13)?, r.get::<_, f64>(14)?],
                    r.get::<_, f64>(15)?,
                    r.get::<_, bool>(16)?,
                ))
            })
            .map_err(|e| self.sql(e))?;
        let mut runs = Vec::new();
        for row in rows {
            let (
                id,
                seed,
                master,
                config,
                [episodes, steps],
                wall,
                interrupted,
                visited,
                [eval_n, eval_seed],
                rates,
                mean,
                is_default,
            ) = row.map_err(|e| self.sql(e))?;
            let run_id =
                u32::try_from(id).map_err(|_| corrupt(&self.path, &format!("run id `{id}` is out of range")))?;
            let config: TrainConfig = serde_json::from_str(&config)
                .map_err(|e| corrupt(&self.path, &format!("run {id} has an unreadable config ({e})")))?;
            config.check(&self.house).map_err(|e| corrupt(&self.path, &format!("run {id}: {e}")))?;
            let n = eval_n as u64;
            let count = |rate: f64| (rate * n as f64).round() as u64;
            let evaluation = Evaluation {
                episodes: n,
                success: count(rates[0]),
                collision: count(rates[1]),
                empty_handed: count(rates[2]),
                timeout: count(rates[3]),
                steps: 0,
                success_steps: (mean * count(rates[0]) as f64).round() as u64,
            };
            runs.push(RunInfo {
                run_id,
                seed: seed as u64,
                master_seed: master as u64,
                config,
                episodes: episodes as u64,
                steps: steps as u64,
                wall_seconds: wall,
                interrupted,
                visited_states: visited as u64,
                evaluation,
                eval_seed: eval_seed as u64,
                is_default,
            });
        }
        Ok(runs)
    }

    /// The per-block curves of a run.
    pub fn blocks(&self, id: u32) -> Result<Vec<Block>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT block, episodes, success, collision, empty_handed, timeout, steps FROM blocks
                 WHERE run_id = ?1 ORDER BY block",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([id], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    Block {
                        episodes: r.get(1)?,
                        success: r.get(2)?,
                        collision: r.get(3)?,
                        empty_handed: r.get(4)?,
                        timeout: r.get(5)?,
                        steps: r.get::<_, i64>(6)? as u64,
                    },
                ))
            })
            .map_err(|e| self.sql(e))?;
        let mut blocks = Vec::new();
        for (i, row) in rows.enumerate() {
            let (number, b) = row.map_err(|e| self.sql(e))?;
            if number != i as i64 || b.success + b.collision + b.empty_handed + b.timeout != b.episodes {
                return Err(corrupt(&self.path, &format!("block {number} of run {id} is inconsistent")));
            }
            blocks.push(b);
        }
        Ok(blocks)
    }

    /// The dense Q table of a run: its stored rows, zeros (unvisited) elsewhere.
    pub fn q_table(&self, id: u32) -> Result<QTable> {
        let states = self.house.state_count();
        let mut rows = vec![[0.0f32; 4]; states];
        let mut visited = Vec::new();
        let mut st = self
            .conn
            .prepare("SELECT state, q_up, q_down, q_left, q_right FROM q_values WHERE run_id = ?1")
            .map_err(|e| self.sql(e))?;
        let mut q = st.query([id]).map_err(|e| self.sql(e))?;
        while let Some(r) = q.next().map_err(|e| self.sql(e))? {
            let read = |i| r.get::<_, Option<f64>>(i);
            let state: i64 = r.get(0).map_err(|e| self.sql(e))?;
            let values = [read(1), read(2), read(3), read(4)];
            if state < 0 || state as usize >= states {
                return Err(corrupt(
                    &self.path,
                    &format!("q_values of run {id} has state `{state}` outside the house"),
                ));
            }
            let mut row = [0.0f32; 4];
            for (slot, v) in row.iter_mut().zip(values) {
                match v {
                    Ok(Some(v)) if v.is_finite() => *slot = v as f32,
                    _ => {
                        return Err(corrupt(
                            &self.path,
                            &format!("q_values of run {id} has a missing, NaN or infinite value at state {state}"),
                        ));
                    }
                }
            }
            rows[state as usize] = row;
            visited.push(state as State);
        }
        Ok(QTable::from_rows(rows, visited))
    }

    /// A whole run as training left it (Q table, curves, generator), to resume it.
    pub fn load_run(&self, id: u32) -> Result<Run> {
        let info = self.run(Some(i64::from(id)))?.clone();
        let (rng, pending, in_flight): (String, String, String) = self
            .conn
            .query_row("SELECT rng_state, pending_starts, in_flight FROM runs WHERE run_id = ?1", [id], |r| {
                Ok((r.get(0)?, r.get(1)?, r.get(2)?))
            })
            .map_err(|e| self.sql(e))?;
        let in_flight: Vec<InFlight> = serde_json::from_str(&in_flight)
            .map_err(|e| corrupt(&self.path, &format!("run {id} has unreadable episodes in flight ({e})")))?;
        self.check_in_flight(id, &info, &in_flight)?;
        let pending: Vec<u64> = serde_json::from_str(&pending)
            .map_err(|e| corrupt(&self.path, &format!("run {id} has unreadable pending starts ({e})")))?;
        let mut starts = Vec::with_capacity(pending.len());
        for s in pending {
            if s >= self.house.state_count() as u64 || !self.house.is_valid_start(self.house.parts_of(s as State)) {
                return Err(corrupt(
                    &self.path,
                    &format!("run {id} has a pending start `{s}` that is not a valid start"),
                ));
            }
            starts.push(self.house.parts_of(s as State));
        }
        let rng: RunRng = serde_json::from_str(&rng)
            .map_err(|e| corrupt(&self.path, &format!("run {id} has an unreadable generator state ({e})")))?;
        Ok(Run {
            index: id,
            seed: info.seed,
            q: self.q_table(id)?,
            blocks: self.blocks(id)?,
            episodes: info.episodes,
            steps: info.steps,
            seconds: info.wall_seconds,
            interrupted: info.interrupted,
            rng,
            pending: starts,
            in_flight,
        })
    }

    /// Episodes in flight must be live situations within the run's limits, begun
    /// after the ended ones, at most [`LANES`] of them.
    fn check_in_flight(&self, id: u32, info: &RunInfo, in_flight: &[InFlight]) -> Result<()> {
        let house = &self.house;
        let states = house.state_count() as u64;
        let live = |s: State| u64::from(s) < states && house.is_live(house.parts_of(s));
        let launched = info.episodes + in_flight.len() as u64;
        for f in in_flight {
            let update_ok = f.update.is_none_or(|(s, a, next)| a < 4 && live(s) && live(next));
            if !live(f.state) || f.steps >= info.config.max_steps || f.episode >= launched || !update_ok {
                return Err(corrupt(&self.path, &format!("run {id} has an impossible episode in flight: {f:?}")));
            }
        }
        if in_flight.len() > LANES {
            return Err(corrupt(&self.path, &format!("run {id} has more than {LANES} episodes in flight")));
        }
        Ok(())
    }
}

fn corrupt(path: &Path, reason: &str) -> Error {
    Error::Corrupt { path: path.to_owned(), reason: reason.to_owned() }
}
