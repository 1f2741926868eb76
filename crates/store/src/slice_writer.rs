//! Phases written into a policy file planned on demand in place: each slice committed
//! in its own SQLite transaction (WAL, one writer at a time, a busy timeout), with the
//! phases being planned claimed in table `planning` so that planners side by side
//! plan none twice and lose nothing, and a kill keeps every slice committed before it.

use std::path::{Path, PathBuf};
use std::time::Duration;

use househelper_core::House;
use rusqlite::{Connection, OpenFlags, OptionalExtension as _, TransactionBehavior, params};

use crate::schema::{PHASES, PLANNING, PRESENT_SQL, SLICES};
use crate::write::{Phase, insert_phase, phase_key};
use crate::{Error, Result};

/// How long a writer waits for another to finish its commit (one slice's rows) before
/// it gives up.
const BUSY_TIMEOUT: Duration = Duration::from_secs(120);

/// How often a planner looks again at phases another planner is planning.
pub(crate) const WAIT: Duration = Duration::from_millis(100);

/// Where a phase stands for a planner that asked to plan it ([`SliceWriter::claim`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Claim {
    /// The file holds it: nothing to plan.
    Present,
    /// Another planner (a live process) is planning it: wait for its commit.
    Busy,
    /// It is this planner's to plan and commit.
    Mine,
}

/// Who claims a phase: a planner of a process on a machine.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Owner {
    host: String,
    pid: i64,
    /// Tells the planners of one process apart (two threads each planning).
    planner: i64,
}

/// The planners of this process that are writing now, by [`Owner::planner`].
static WRITING: std::sync::Mutex<Vec<i64>> = std::sync::Mutex::new(Vec::new());

/// The number of the next planner of this process.
static NEXT: std::sync::atomic::AtomicI64 = std::sync::atomic::AtomicI64::new(1);

impl Owner {
    /// A new planner of this process, counted as writing until [`Owner::done`].
    fn start() -> Owner {
        let planner = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        WRITING.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(planner);
        Owner { host: host_name(), pid: i64::from(std::process::id()), planner }
    }

    /// This planner stops writing.
    fn done(&self) {
        WRITING.lock().unwrap_or_else(std::sync::PoisonError::into_inner).retain(|&p| p != self.planner);
    }

    /// Whether the planner that claimed a phase may still commit it: one of another
    /// machine is taken to (its claims wait for it); one of this machine while its
    /// process runs, and of this process while it writes (an earlier process of this
    /// process's id is gone).
    fn alive(&self, me: &Owner) -> bool {
        if self.host != me.host {
            return true;
        }
        if self.pid == me.pid {
            return WRITING.lock().unwrap_or_else(std::sync::PoisonError::into_inner).contains(&self.planner);
        }
        if cfg!(target_os = "linux") { Path::new("/proc").join(self.pid.to_string()).exists() } else { true }
    }
}

/// This machine's name, as the kernel gives it (`unknown` where it cannot be read).
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|h| h.trim().to_owned())
        .ok()
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".to_owned())
}

/// A policy file planned on demand open for adding the phases of one run, in place.
pub(crate) struct SliceWriter {
    path: PathBuf,
    conn: Connection,
    /// The house of the file's index ([`crate::PolicyFile::index_house`]).
    house: House,
    run: u32,
    me: Owner,
}

impl SliceWriter {
    /// Opens the policy file at `path` (a policy planned on demand, `house` the house of
    /// its index) for a planner adding phases of run `run`: refused at once, naming it, when the file or its folder is
    /// read-only (SQLite's journal goes beside it); the file is switched to WAL for the
    /// writes, and table `planning` made for the claims.
    pub(crate) fn open(path: &Path, house: &House, run: u32) -> Result<SliceWriter> {
        let writer = SliceWriter::connect(path, house, run)?;
        let sql = writer.sql();
        // WAL: readers go on reading while a slice is committed, and a commit appends
        // its pages rather than copying the old ones aside first.
        let mode: String = writer.conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0)).map_err(&sql)?;
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(Error::Output(format!(
                "cannot write slices into `{}`: SQLite keeps it in journal mode `{mode}`, not WAL (is it on a \
                 network file system? plan into a copy on a local disk)",
                writer.path.display()
            )));
        }
        // A commit is flushed at the next checkpoint rather than at once: a killed
        // process loses nothing committed (a power cut may lose the last commits, never
        // the file).
        writer.conn.execute_batch("PRAGMA synchronous = NORMAL;").map_err(&sql)?;
        writer.conn.execute_batch(&PLANNING.create_if_missing_sql()).map_err(&sql)?;
        drop(sql);
        Ok(writer)
    }

    /// Opens the policy file at `path` for keeping the phases a policy plans as it plays
    /// ([`crate::PolicyFile::slice_policy_keeping`]): refused as [`SliceWriter::open`] refuses
    /// it; the file left in its rollback mode (each commit a short transaction, the
    /// file whole between them, for any reader or copy) and unchanged until a commit.
    pub(crate) fn keeper(path: &Path, house: &House, run: u32) -> Result<SliceWriter> {
        SliceWriter::connect(path, house, run)
    }

    /// A connection to write in the file at `path`, once it and its folder are found
    /// writable.
    fn connect(path: &Path, house: &House, run: u32) -> Result<SliceWriter> {
        let path = path.to_owned();
        check_writable(&path)?;
        let sql = |source| Error::Sqlite { path: path.clone(), source };
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = Connection::open_with_flags(&path, flags).map_err(sql)?;
        conn.busy_timeout(BUSY_TIMEOUT).map_err(sql)?;
        let house = house.clone();
        Ok(SliceWriter { path, conn, house, run, me: Owner::start() })
    }

    fn sql(&self) -> impl Fn(rusqlite::Error) -> Error + '_ {
        |source| Error::Sqlite { path: self.path.clone(), source }
    }

    /// The key columns of a phase in tables `slices` and `planning`.
    fn key(&self, phase: (u32, u32)) -> [i64; 4] {
        phase_key(&self.house, phase)
    }

    /// Claims the phases `phases` for this planner, in one transaction: each is
    /// [`Claim::Present`] when the file holds it, [`Claim::Busy`] when a planner that
    /// still runs claimed it, else [`Claim::Mine`] (claimed now, a dead planner's claim
    /// taken over).
    pub(crate) fn claim(&mut self, phases: &[(u32, u32)]) -> Result<Vec<Claim>> {
        let keys: Vec<[i64; 4]> = phases.iter().map(|&p| self.key(p)).collect();
        let (run, me, path) = (self.run, self.me.clone(), self.path.clone());
        let sql = |source| Error::Sqlite { path: path.clone(), source };
        let tx = self.conn.transaction_with_behavior(TransactionBehavior::Immediate).map_err(sql)?;
        let mut out = Vec::with_capacity(keys.len());
        {
            let mut present = tx.prepare(PRESENT_SQL).map_err(sql)?;
            let mut claimed = tx
                .prepare(
                    "SELECT host, pid, planner FROM planning WHERE run_id = ?1 AND human_x = ?2 AND human_y = ?3 \
                     AND holding = ?4 AND ball_key = ?5",
                )
                .map_err(sql)?;
            let mut claim = tx
                .prepare(
                    "INSERT OR REPLACE INTO planning (run_id, human_x, human_y, holding, ball_key, host, pid, planner, \
                     since) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, CAST(strftime('%s', 'now') AS INTEGER))",
                )
                .map_err(sql)?;
            for [hx, hy, holding, ball_key] in keys {
                let key = params![run, hx, hy, holding, ball_key];
                if present.query_row(key, |_| Ok(())).optional().map_err(sql)?.is_some() {
                    out.push(Claim::Present);
                    continue;
                }
                let owner = claimed
                    .query_row(key, |r| Ok(Owner { host: r.get(0)?, pid: r.get(1)?, planner: r.get(2)? }))
                    .optional()
                    .map_err(sql)?;
                if owner.is_some_and(|o| o.alive(&me)) {
                    out.push(Claim::Busy);
                    continue;
                }
                claim.execute(params![run, hx, hy, holding, ball_key, me.host, me.pid, me.planner]).map_err(sql)?;
                out.push(Claim::Mine);
            }
        }
        tx.commit().map_err(sql)?;
        Ok(out)
    }

    /// Commits the phases `phases` of the writer's run in one transaction (a slice: its
    /// fetch phase, with its human's held phase when that is new): their rows of
    /// `phases` and `slices`, `runs.visited_states`, and their claims released. A phase
    /// the file holds already (another planner's) is skipped. Returns the phases added.
    pub(crate) fn commit(&mut self, phases: &[Phase]) -> Result<u64> {
        let keys: Vec<[i64; 4]> = phases.iter().map(|p| self.key(p.0)).collect();
        let (run, path) = (self.run, self.path.clone());
        let sql = |source| Error::Sqlite { path: path.clone(), source };
        let tx = self.conn.transaction_with_behavior(TransactionBehavior::Immediate).map_err(sql)?;
        let mut added = 0u64;
        let mut rows_added = 0u64;
        {
            let mut present = tx.prepare(PRESENT_SQL).map_err(sql)?;
            let mut data = tx.prepare(&PHASES.insert_sql()).map_err(sql)?;
            let mut slice = tx.prepare(&SLICES.insert_sql()).map_err(sql)?;
            // A keeper's file may have no table `planning` (no planner ever claimed in it).
            let mut release = tx
                .prepare(
                    "DELETE FROM planning WHERE run_id = ?1 AND human_x = ?2 AND human_y = ?3 AND holding = ?4 AND \
                     ball_key = ?5",
                )
                .ok();
            for ((phase, rows), [hx, hy, holding, ball_key]) in phases.iter().zip(keys) {
                let key = params![run, hx, hy, holding, ball_key];
                if let Some(release) = release.as_mut() {
                    release.execute(key).map_err(sql)?;
                }
                if present.query_row(key, |_| Ok(())).optional().map_err(sql)?.is_some() {
                    continue;
                }
                if let Some(v) = rows.values().iter().find(|v| !v.is_finite()) {
                    return Err(Error::Output(format!(
                        "cannot write `{}`: run {run} has the Q value `{v}` in a phase of human {}",
                        path.display(),
                        phase.0
                    )));
                }
                insert_phase((&mut slice, &mut data), &self.house, run, *phase, rows).map_err(sql)?;
                added += 1;
                rows_added += self.house.situations().phase_live_states(phase.0, phase.1);
            }
        }
        if added > 0 {
            tx.execute(
                "UPDATE runs SET visited_states = visited_states + ?1 WHERE run_id = ?2",
                params![rows_added as i64, run],
            )
            .map_err(sql)?;
        }
        tx.commit().map_err(sql)?;
        Ok(added)
    }

    /// The phases of the writer's run the file holds, and their rows.
    pub(crate) fn totals(&self) -> Result<(u64, u64)> {
        let (phases, rows): (i64, i64) = self
            .conn
            .query_row(
                "SELECT count(*), coalesce(sum(rows), 0) FROM slices WHERE run_id = ?1",
                params![self.run],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .map_err(self.sql())?;
        Ok((phases as u64, rows as u64))
    }

    /// Ends the writing: this planner's claims left (an error's) released, and the
    /// file back in the rollback journal mode every reader opens without writing
    /// beside it, when no other connection has it open (the last planner to finish
    /// does it).
    pub(crate) fn finish(self) -> Result<()> {
        let SliceWriter { conn, path, me, .. } = self;
        me.done();
        let sql = |source| Error::Sqlite { path: path.clone(), source };
        if let Ok(mut claims) = conn.prepare("DELETE FROM planning WHERE host = ?1 AND pid = ?2 AND planner = ?3") {
            claims.execute(params![me.host, me.pid, me.planner]).map_err(sql)?;
        }
        conn.busy_timeout(Duration::ZERO).map_err(sql)?;
        // Busy when another connection has the file open: it stays in WAL until the
        // last one finishes.
        let _ = conn.query_row("PRAGMA journal_mode = DELETE", [], |r| r.get::<_, String>(0));
        conn.close().map_err(|(_, e)| sql(e))
    }
}

/// Refuses a read-only policy file, or one in a read-only folder, naming it and what
/// to do.
pub(crate) fn check_writable(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|_| Error::Missing(path.to_owned()))?;
    if meta.permissions().readonly() {
        return Err(Error::Output(format!(
            "policy file `{}` is read-only: slices are written into it; make it writable (`chmod u+w {}`) or plan \
             into a copy",
            path.display(),
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    if std::fs::metadata(&dir).is_ok_and(|m| m.permissions().readonly()) {
        return Err(Error::Output(format!(
            "the folder `{}` of policy file `{}` is read-only: SQLite writes its journal beside the file; make the \
             folder writable or plan into a copy elsewhere",
            dir.display(),
            path.display()
        )));
    }
    Ok(())
}
