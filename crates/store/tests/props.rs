//! Property tests of the policy-file reader: random bytes, random byte damage and
//! random changes to one `q_values` cell of a valid small file are read or refused
//! cleanly, never with a panic, and a table the reader accepts is a valid one.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

use househelper_core::{EVAL_SEED, EvalQuery, House, TrainConfig, train};
use househelper_store::{PolicyFile, RunRecord, save};
use proptest::prelude::*;
use rusqlite::types::Value;

/// A 3x3 house with a table: small enough that a file is a few pages.
const TINY: &str = "width = 3\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[2, 2]]\n";

/// A valid policy file of two runs on [`TINY`], with 512-byte pages so that byte
/// damage lands in every table; made once.
fn valid_file() -> &'static (tempfile::TempDir, PathBuf) {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    FILE.get_or_init(|| {
        let house = House::from_toml(TINY).unwrap();
        let config = TrainConfig { block: 100, ..TrainConfig::default() };
        let runs = train(&house, &config, 5, 2, 400, &AtomicBool::new(false), &|_| {}).unwrap();
        let records: Vec<RunRecord<'_>> = runs
            .iter()
            .map(|run| RunRecord {
                run,
                config: &config,
                master_seed: 5,
                evaluation: EvalQuery { episodes: 50, ..EvalQuery::of_config(&config) }
                    .run_policy(&house, |s, _| run.q.best_action(s)),
                eval_episodes: 50,
                eval_seed: EVAL_SEED,
                is_default: run.index == 1,
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("valid.sqlite");
        save(&path, &house, &records, false).unwrap();
        let conn = rusqlite::Connection::open(&path).unwrap();
        conn.execute_batch("PRAGMA journal_mode = DELETE; PRAGMA page_size = 512; VACUUM;").unwrap();
        drop(conn);
        (dir, path)
    })
}

/// Reads everything the reader offers. A file it accepts must hold only live
/// situations with finite values; anything else must be an error, not a panic.
fn read_all(path: &Path) -> Result<bool, TestCaseError> {
    let Ok(file) = PolicyFile::open(path) else { return Ok(false) };
    let mut all_ok = true;
    for run in file.runs().to_vec() {
        match file.q_table(run.run_id) {
            Ok(q) => {
                prop_assert_eq!(q.visited() as u64, run.visited_states);
                for state in q.visited_states() {
                    prop_assert!(file.house().situations().is_live(file.house().states().parts_of(state)));
                    prop_assert!(q.row(state).iter().all(|v| v.is_finite()));
                }
            }
            Err(e) => {
                prop_assert!(!e.to_string().is_empty());
                all_ok = false;
            }
        }
        all_ok &= file.blocks(run.run_id).is_ok();
        all_ok &= file.load_run(run.run_id).is_ok();
    }
    Ok(all_ok)
}

fn scratch_copy(bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.sqlite");
    std::fs::write(&path, bytes).unwrap();
    (dir, path)
}

/// The `q_values` columns one case may change, and whether any finite value within the
/// run's bound is valid there (the four Q values) or only the value it had (everything else, which must
/// agree with the row's state).
const COLUMNS: [(&str, bool); 15] = [
    ("robot_x", false),
    ("robot_y", false),
    ("obstacle_x", false),
    ("obstacle_y", false),
    ("human_x", false),
    ("human_y", false),
    ("holding", false),
    ("ball_key", false),
    ("ball_x", false),
    ("ball_y", false),
    ("state", false),
    ("q_up", true),
    ("q_down", true),
    ("q_left", true),
    ("q_right", true),
];

fn values() -> impl Strategy<Value = Value> {
    prop_oneof![
        (-3i64..12).prop_map(Value::Integer),
        any::<i64>().prop_map(Value::Integer),
        prop_oneof![-2.0..2.0f64, Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e300), Just(-1e39)]
            .prop_map(Value::Real),
        prop::sample::select(vec!["abc", "3", "0.5", "NaN", ""]).prop_map(|t| Value::Text(t.to_owned())),
        Just(Value::Null),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_are_refused(bytes in prop::collection::vec(any::<u8>(), 0..4096), header in any::<bool>()) {
        let bytes = if header { [b"SQLite format 3\0".as_slice(), &bytes].concat() } else { bytes };
        let (_dir, path) = scratch_copy(&bytes);
        prop_assert!(PolicyFile::open(&path).is_err());
    }

    #[test]
    fn byte_damage_is_read_or_refused_cleanly(
        damage in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in prop::option::weighted(0.2, any::<prop::sample::Index>()),
    ) {
        let mut bytes = std::fs::read(&valid_file().1).unwrap();
        for (at, byte) in damage {
            let i = at.index(bytes.len());
            bytes[i] = byte;
        }
        if let Some(cut) = cut {
            bytes.truncate(cut.index(bytes.len()));
        }
        let (_dir, path) = scratch_copy(&bytes);
        read_all(&path)?;
    }

    #[test]
    fn one_changed_q_values_cell_is_accepted_exactly_when_still_valid(
        row in any::<prop::sample::Index>(),
        column in 0..COLUMNS.len(),
        value in values(),
    ) {
        let (_dir, path) = scratch_copy(&std::fs::read(&valid_file().1).unwrap());
        let conn = rusqlite::Connection::open(&path).unwrap();
        let rows: i64 = conn.query_row("SELECT count(*) FROM q_values WHERE run_id = 0", [], |r| r.get(0)).unwrap();
        let (name, any_finite) = COLUMNS[column];
        let key = "run_id = 0 AND state = (SELECT state FROM q_values WHERE run_id = 0 ORDER BY state LIMIT 1 OFFSET ?1)";
        let offset = row.index(rows as usize) as i64;
        let read = |conn: &rusqlite::Connection| -> Value {
            conn.query_row(&format!("SELECT {name} FROM q_values WHERE {key}"), [offset], |r| r.get(0)).unwrap()
        };
        let before = read(&conn);
        // NOT NULL and the primary key may refuse the change: then there is nothing to test.
        let sql = format!("UPDATE q_values SET {name} = ?2 WHERE {key}");
        if conn.execute(&sql, rusqlite::params![offset, value]).is_err() {
            return Ok(());
        }
        let after = read(&conn);
        drop(conn);
        let file = PolicyFile::open(&path).unwrap();
        // No Q value of the run is larger in size than its rewards allow.
        let bound = file.runs()[0].config.value_bound();
        let valid = match after {
            Value::Integer(v) if any_finite => (v as f64).abs() <= bound,
            Value::Real(v) if any_finite => v.is_finite() && v.abs() <= bound,
            ref v => *v == before,
        };
        let result = file.q_table(0);
        prop_assert_eq!(result.is_ok(), valid, "{} = {:?} (was {:?}): {:?}", name, after, before, result.err());
    }
}
