//! The exact evaluation's ledger in the policy file: each human's share of a run's
//! evaluation committed as it ends (table `exact_humans`), so that an evaluation
//! stopped part way (Ctrl-C, a kill) goes on where it stopped, to the same bits.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Duration;

use househelper_core::{ExactLedger, House, HumanEnds, house_key};
use rusqlite::{Connection, OpenFlags, params};

use crate::read::PolicyFile;
use crate::schema::EXACT_HUMANS;
use crate::{Error, Result};

/// A run's exact evaluation in one house within one horizon, as its file keeps it.
pub struct ExactRecord {
    house: House,
    run: u32,
    key: String,
    max_steps: u32,
    /// The shares found in the file when it was opened, by human.
    found: HashMap<u32, Vec<u8>>,
    /// The connection that keeps new shares; `None` when the file cannot be written.
    writer: Option<Mutex<Connection>>,
    /// Why nothing is kept (a read-only file), or the first commit that failed.
    trouble: Mutex<Option<String>>,
    kept: std::sync::atomic::AtomicUsize,
}

impl PolicyFile {
    /// The ledger of run `run`'s exact evaluation in `house` (the house its chain is
    /// played in: the file's own, or another of its map) within `max_steps` steps: the
    /// humans an earlier evaluation kept, and a connection to keep the others in (none
    /// for a read-only file or folder: then nothing is kept, and [`ExactRecord::trouble`]
    /// says why).
    pub fn exact_record(&self, run: u32, house: &House, max_steps: u32) -> Result<ExactRecord> {
        let key = house_key(house);
        let path = self.path().to_owned();
        let sql = |e: rusqlite::Error| Error::Sqlite { path: path.clone(), source: e };
        let reader = Connection::open_with_flags(&path, OpenFlags::SQLITE_OPEN_READ_ONLY).map_err(&sql)?;
        reader.busy_timeout(Duration::from_secs(120)).map_err(&sql)?;
        let exists: bool = reader
            .query_row(
                "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
                [EXACT_HUMANS.name],
                |r| r.get::<_, i64>(0),
            )
            .map_err(&sql)?
            > 0;
        let mut found = HashMap::new();
        if exists {
            let index: HashMap<(i64, i64), u32> = house
                .grid()
                .free_cells()
                .iter()
                .enumerate()
                .map(|(i, c)| ((i64::from(c.x), i64::from(c.y)), i as u32))
                .collect();
            let mut query = reader
                .prepare(
                    "SELECT human_x, human_y, ends FROM exact_humans WHERE run_id = ?1 AND house = ?2 AND max_steps = ?3",
                )
                .map_err(&sql)?;
            let rows = query
                .query_map(params![i64::from(run), key, i64::from(max_steps)], |r| {
                    Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)?, r.get::<_, Vec<u8>>(2)?))
                })
                .map_err(&sql)?;
            for row in rows {
                let (x, y, ends) = row.map_err(&sql)?;
                if let Some(&human) = index.get(&(x, y)) {
                    found.insert(human, ends);
                }
            }
        }
        let (writer, trouble) = match crate::slice_writer::check_writable(&path) {
            Ok(()) => {
                let conn = Connection::open(&path).map_err(&sql)?;
                conn.busy_timeout(Duration::from_secs(120)).map_err(&sql)?;
                conn.execute_batch(&EXACT_HUMANS.create_if_missing_sql()).map_err(&sql)?;
                (Some(Mutex::new(conn)), None)
            }
            Err(_) => (
                None,
                Some(format!(
                    "`{}` cannot be written (a read-only file or folder): the exact evaluation keeps no human in it, \
                     and a stopped one starts again",
                    path.display()
                )),
            ),
        };
        Ok(ExactRecord {
            house: house.clone(),
            run,
            key,
            max_steps,
            found,
            writer,
            trouble: Mutex::new(trouble),
            kept: std::sync::atomic::AtomicUsize::new(0),
        })
    }
}

impl ExactRecord {
    /// Humans whose share the file holds (read back whole when used).
    pub fn found(&self) -> usize {
        self.found.len()
    }

    /// Humans kept by this evaluation so far.
    pub fn kept(&self) -> usize {
        self.kept.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Why shares are not kept: a read-only file, or the first commit that failed.
    pub fn trouble(&self) -> Option<String> {
        self.trouble.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone()
    }
}

impl ExactLedger for ExactRecord {
    fn done(&self, human: u32) -> Option<HumanEnds> {
        HumanEnds::from_bytes(self.found.get(&human)?, &self.house, human)
    }

    fn keep(&self, human: u32, ends: &HumanEnds) {
        let Some(writer) = &self.writer else { return };
        let cell = self.house.grid().free_cells()[human as usize];
        let conn = writer.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let done = conn.execute(
            "INSERT OR REPLACE INTO exact_humans (run_id, house, max_steps, human_x, human_y, ends) \
             VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![
                i64::from(self.run),
                self.key,
                i64::from(self.max_steps),
                i64::from(cell.x),
                i64::from(cell.y),
                ends.to_bytes()
            ],
        );
        match done {
            Ok(_) => {
                self.kept.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            Err(e) => {
                let mut trouble = self.trouble.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                trouble.get_or_insert_with(|| format!("cannot keep the evaluation's humans in the file: {e}"));
            }
        }
    }
}
