//! Round trips and refusals of the policy file.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use househelper_core::{EVAL_SEED, EvalQuery, House, Run, TrainConfig, train};
use rusqlite::{Connection, OptionalExtension as _};

use crate::{Error, PolicyFile, RunRecord, save};

fn trained(house: &House, config: &TrainConfig, seeds: u32) -> Vec<Run> {
    train(house, config, 42, seeds, 3000, &AtomicBool::new(false), &|_| {}).unwrap()
}

/// A policy file of `seeds` runs trained on `house` with `config`, saved as `name` in
/// `dir`: its path and the runs.
fn saved(dir: &Path, name: &str, house: &House, config: &TrainConfig, seeds: u32) -> (PathBuf, Vec<Run>) {
    let runs = trained(house, config, seeds);
    let path = dir.join(name);
    save(&path, house, &records(house, &runs, config), false).unwrap();
    (path, runs)
}

/// A policy file of one run, in a folder of its own ([`one_run`]).
struct OneRun {
    /// The folder, removed when dropped: bind it (`dir: _dir`) for as long as the file
    /// is used.
    dir: tempfile::TempDir,
    /// The house trained in.
    house: House,
    /// The file, `p.sqlite` in the folder.
    path: PathBuf,
    /// The run.
    runs: Vec<Run>,
}

/// One run trained with `config` in the house of `layout`, saved in a folder of its
/// own.
fn one_run(layout: &str, config: &TrainConfig) -> OneRun {
    let house = House::from_toml(layout).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (path, runs) = saved(dir.path(), "p.sqlite", &house, config, 1);
    OneRun { dir, house, path, runs }
}

/// The settings of the model learner, `episodes` of them, the others the defaults.
fn model_config(episodes: u64) -> TrainConfig {
    househelper_core::Settings { learner: househelper_core::LearnerKind::Model, ..Default::default() }.config(episodes)
}

fn records<'a>(house: &House, runs: &'a [Run], config: &'a TrainConfig) -> Vec<RunRecord<'a>> {
    runs.iter()
        .map(|run| RunRecord {
            run,
            config,
            master_seed: 42,
            evaluation: EvalQuery { episodes: 500, ..EvalQuery::of_config(config) }
                .run_policy(house, |_, p| run.q.best_action(house.policy_view().state(p))),
            eval_episodes: 500,
            eval_seed: EVAL_SEED,
            is_default: run.index as usize + 1 == runs.len(),
        })
        .collect()
}

#[test]
fn a_saved_file_reads_back_bit_for_bit() {
    round_trip(&House::default());
}

#[test]
fn houses_of_several_obstacles_read_back_bit_for_bit() {
    let studio = House::from_toml(include_str!("../../core/layouts/studio.toml")).unwrap();
    round_trip(&studio);
    let three = "width = 4\nheight = 3\n[obstacles]\ncount = 3\nstay = 0.25\n";
    round_trip(&House::from_toml(three).unwrap());
    // The rows SQLite itself writes are the rows the store writes, page for page.
    let runs = trained(&studio, &TrainConfig::default(), 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("studio.sqlite");
    save(&path, &studio, &records(&studio, &runs, &TrainConfig::default()), false).unwrap();
    let ours = Connection::open(&path).unwrap();
    let theirs = inserted_by_sqlite(&studio, &runs);
    let rows = |c: &Connection| -> Vec<String> {
        let mut st = c.prepare("SELECT * FROM q_values ORDER BY run_id, robot_x, robot_y, obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, human_x, human_y, holding, ball_key").unwrap();
        st.query_map([], |r| {
            Ok(format!("{:?}", (0..18).map(|i| r.get::<_, rusqlite::types::Value>(i).unwrap()).collect::<Vec<_>>()))
        })
        .unwrap()
        .map(Result::unwrap)
        .collect()
    };
    assert_eq!(rows(&ours), rows(&theirs));
    let meta: String = ours.query_row("SELECT value FROM meta WHERE key = 'obstacles'", [], |r| r.get(0)).unwrap();
    assert_eq!(meta, "2");
}

/// Saves two runs trained in `house`, reads them back and compares every bit.
fn round_trip(house: &House) {
    let house = house.clone();
    let config = TrainConfig { block: 1300, ..TrainConfig::default() };
    let dir = tempfile::tempdir().unwrap();
    let (path, runs) = saved(dir.path(), "p.sqlite", &house, &config, 2);
    let file = PolicyFile::open(&path).unwrap();
    assert_eq!(file.runs().len(), 2);
    assert_eq!(file.default_run().run_id, 1);
    assert_eq!(file.house().to_toml(), house.to_toml());
    for run in &runs {
        let back = file.load_run(run.index).unwrap();
        assert_eq!(back.q, run.q);
        assert_eq!(back.blocks, run.blocks);
        assert_eq!((back.seed, back.episodes, back.steps), (run.seed, run.episodes, run.steps));
        let info = file.run(Some(i64::from(run.index))).unwrap();
        assert_eq!(info.config, config);
        assert_eq!(info.visited_states, run.q.visited() as u64);
    }
    assert!(matches!(file.run(Some(7)), Err(Error::UnknownRun { id: 7, .. })));
    assert_eq!(file.meta()["schema_version"], "5");
    assert_eq!(file.meta()["obstacles"], house.obstacle_count().to_string());
}

#[test]
fn plain_sql_picks_a_move_in_one_select() {
    let house = House::default();
    let dir = tempfile::tempdir().unwrap();
    let (path, runs) = saved(dir.path(), "p.sqlite", &house, &TrainConfig::default(), 2);
    let conn = Connection::open(&path).unwrap();
    let default = &runs[1];
    let mut checked = 0;
    for state in default.q.visited_states().step_by(101) {
        let s = house.situations().situation(house.states().parts_of(state));
        let action = policy_action(&conn, &s, None);
        assert_eq!(action, default.q.best_action(state).id(), "state {state}");
        checked += 1;
    }
    assert!(checked > 100);
}

/// The action plain SQL's `policy` view gives situation `s` of a house of one
/// obstacle, looked up by its cells and, on a heading house, by the obstacle's
/// `heading` (the action id of its last move, `-1` for none).
fn policy_action(conn: &Connection, s: &househelper_core::Situation, heading: Option<i64>) -> u8 {
    let by_heading = if heading.is_some() { " AND obstacle_heading = ?10" } else { "" };
    let sql = format!(
        "SELECT action FROM policy WHERE robot_x = ?1 AND robot_y = ?2 AND obstacle_x = ?3 AND obstacle_y = ?4
         AND human_x = ?5 AND human_y = ?6 AND holding = ?7 AND ball_x IS ?8 AND ball_y IS ?9{by_heading}"
    );
    let (obstacle, ball) = (s.obstacles.first(), s.ball);
    let cells: [rusqlite::types::Value; 9] = [
        s.robot.x.into(),
        s.robot.y.into(),
        obstacle.x.into(),
        obstacle.y.into(),
        s.human.x.into(),
        s.human.y.into(),
        ball.is_none().into(),
        ball.map(|b| b.x).into(),
        ball.map(|b| b.y).into(),
    ];
    let values = cells.into_iter().chain(heading.map(rusqlite::types::Value::from));
    conn.prepare_cached(&sql).unwrap().query_row(rusqlite::params_from_iter(values), |r| r.get(0)).unwrap()
}

#[test]
fn existing_files_are_protected() {
    let house = House::default();
    let config = TrainConfig::default();
    let runs = trained(&house, &config, 1);
    let recs = records(&house, &runs, &config);
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("notes.txt");
    std::fs::write(&other, "my notes").unwrap();
    assert!(matches!(save(&other, &house, &recs, false), Err(Error::Exists(_))));
    assert!(matches!(save(&other, &house, &recs, true), Err(Error::NotAPolicy { .. })));
    assert_eq!(std::fs::read_to_string(&other).unwrap(), "my notes");

    let path = dir.path().join("p.sqlite");
    save(&path, &house, &recs, false).unwrap();
    let before = std::fs::read(&path).unwrap();
    assert!(matches!(save(&path, &house, &recs, false), Err(Error::Exists(_))));
    assert_eq!(std::fs::read(&path).unwrap(), before);
    save(&path, &house, &recs, true).unwrap();
    PolicyFile::open(&path).unwrap();
    // No temporary files are left behind.
    let names = files_in(dir.path());
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn wrong_files_are_refused_with_reasons() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.sqlite");
    assert!(matches!(PolicyFile::open(&missing), Err(Error::Missing(_))));
    let junk = dir.path().join("junk.sqlite");
    std::fs::write(&junk, [7u8; 5000]).unwrap();
    let err = PolicyFile::open(&junk).unwrap_err();
    assert!(matches!(err, Error::NotAPolicy { .. }), "{err}");
    let empty = dir.path().join("empty.sqlite");
    std::fs::write(&empty, b"").unwrap();
    assert!(PolicyFile::open(&empty).unwrap_err().to_string().contains("no `meta` table"));
    let foreign = dir.path().join("foreign.sqlite");
    Connection::open(&foreign).unwrap().execute_batch("CREATE TABLE meta (key TEXT, value TEXT);").unwrap();
    assert!(PolicyFile::open(&foreign).unwrap_err().to_string().contains("meta.format"));
    assert!(matches!(PolicyFile::open(dir.path()), Err(Error::NotAPolicy { .. })));

    let (future, _) = saved(dir.path(), "future.sqlite", &House::default(), &TrainConfig::default(), 1);
    Connection::open(&future).unwrap().execute("UPDATE meta SET value = '9' WHERE key = 'schema_version'", []).unwrap();
    let err = PolicyFile::open(&future).unwrap_err().to_string();
    assert!(err.contains("schema version 9") && err.contains("newer"), "{err}");
}

#[test]
fn damaged_q_values_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path(), "p.sqlite", &House::default(), &TrainConfig::default(), 1);
    let conn = Connection::open(&path).unwrap();
    conn.execute("UPDATE q_values SET q_up = 1e999 WHERE state = (SELECT min(state) FROM q_values)", []).unwrap();
    let err = PolicyFile::open(&path).unwrap().q_table(0).unwrap_err().to_string();
    assert!(err.contains("infinite"), "{err}");
    conn.execute("UPDATE q_values SET q_up = 0, state = 99999999 WHERE state = (SELECT min(state) FROM q_values)", [])
        .unwrap();
    let err = PolicyFile::open(&path).unwrap().q_table(0).unwrap_err().to_string();
    assert!(err.contains("outside the house"), "{err}");
}

/// The names of the files in `dir`, sorted.
pub(crate) fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// A 3x3 house with a table: a few thousand states, a file of a few pages.
const TINY: &str = "width = 3\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[2, 2]]\n";

/// Every row of `q_values`, in key order, as SQLite reads it.
fn all_q_rows(conn: &Connection) -> Vec<Vec<rusqlite::types::Value>> {
    let mut st = conn.prepare("SELECT * FROM q_values").unwrap();
    let n = st.column_count();
    st.query_map([], |r| (0..n).map(|i| r.get(i)).collect()).unwrap().map(Result::unwrap).collect()
}

/// The bytes of all `q_values` records: equal when the records are encoded alike.
fn payload_bytes(conn: &Connection) -> i64 {
    conn.query_row("SELECT sum(payload) FROM dbstat WHERE name = 'q_values'", [], |r| r.get(0)).unwrap()
}

fn integrity(conn: &Connection) -> String {
    conn.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap()
}

/// The rows SQLite itself makes of `runs` when they are INSERTed into the schema.
fn inserted_by_sqlite(house: &House, runs: &[Run]) -> Connection {
    let conn = Connection::open_in_memory().unwrap();
    conn.execute_batch(&crate::schema_sql(house.obstacle_count())).unwrap();
    conn.execute_batch("PRAGMA foreign_keys = OFF").unwrap();
    // The values of a record: the key's columns in key order, then the others.
    let table = crate::schema::q_values(house.obstacle_count(), false);
    let columns = table.record_columns();
    let marks = vec!["?"; columns.len()].join(",");
    let columns = columns.join(", ");
    let mut st = conn.prepare(&format!("INSERT INTO q_values ({columns}) VALUES ({marks})")).unwrap();
    for run in runs {
        crate::write::rows_in_key_order::<()>(house, &run.q, None, |row| {
            let values = row.values(run.index).into_iter().map(|v| match v {
                crate::btree::Value::Null => rusqlite::types::Value::Null,
                crate::btree::Value::Int(i) => rusqlite::types::Value::Integer(i),
                crate::btree::Value::Real(r) => rusqlite::types::Value::Real(r),
            });
            st.execute(rusqlite::params_from_iter(values)).unwrap();
            Ok(())
        })
        .unwrap();
    }
    drop(st);
    conn
}

#[test]
fn the_q_values_tree_is_the_table_sqlite_builds_and_searches() {
    let house = House::default();
    let config = TrainConfig::default();
    let runs = trained(&house, &config, 2);
    let reference = inserted_by_sqlite(&house, &runs);
    let expected = all_q_rows(&reference);
    assert!(expected.len() > 20_000, "{}", expected.len());
    let dir = tempfile::tempdir().unwrap();
    // 512-byte pages give a B-tree of five levels, 64 KiB ones of two.
    for page_size in [512, 65536] {
        let path = dir.path().join(format!("p{page_size}.sqlite"));
        crate::write::save_with_pages(&path, &house, &records(&house, &runs, &config), false, page_size).unwrap();
        let conn = Connection::open(&path).unwrap();
        assert_eq!(integrity(&conn), "ok");
        let dangling: Option<i64> = conn.query_row("PRAGMA foreign_key_check", [], |r| r.get(1)).optional().unwrap();
        assert_eq!(dangling, None);
        let size: u32 = conn.query_row("PRAGMA page_size", [], |r| r.get(0)).unwrap();
        assert_eq!(size, page_size);
        let interior: i64 = conn
            .query_row("SELECT count(*) FROM dbstat WHERE name = 'q_values' AND pagetype = 'internal'", [], |r| {
                r.get(0)
            })
            .unwrap();
        assert!(interior >= if page_size == 512 { 200 } else { 1 }, "{interior}");
        let rows = all_q_rows(&conn);
        assert_eq!(rows, expected);
        assert_eq!(payload_bytes(&conn), payload_bytes(&reference));
        // Every row is found by a search of its key from the root.
        let mut find = conn
            .prepare(
                "SELECT state FROM q_values WHERE run_id = ?1 AND robot_x = ?2 AND robot_y = ?3 AND obstacle_x = ?4
                 AND obstacle_y = ?5 AND human_x = ?6 AND human_y = ?7 AND holding = ?8 AND ball_key = ?9",
            )
            .unwrap();
        for row in &rows {
            let state: rusqlite::types::Value =
                find.query_row(rusqlite::params_from_iter(&row[..9]), |r| r.get(0)).unwrap();
            assert_eq!(state, row[11]);
        }
        let mut types = conn.prepare("SELECT DISTINCT typeof(q_up) FROM q_values").unwrap();
        let typed: Vec<String> = types.query_map([], |r| r.get(0)).unwrap().map(Result::unwrap).collect();
        assert_eq!(typed, ["real"]);
    }
}

/// A run on [`TINY`] whose Q table has exactly the first `n` live states visited,
/// with values of every kind a record stores differently.
fn run_with_rows(house: &House, template: &Run, n: usize) -> Run {
    // SQLite stores a REAL that is an integer as one, but -0.0 and from 2^47 on.
    let kinds =
        [0.0, -0.0, 1.0, -1.0, 0.5, -0.123_456_79, 3.0e38, 1.0e-38, 7.0, -300.25, 1.407_374_9e14, -1.407_374_9e14];
    let live = (0..house.states().count() as u32).filter(|&s| house.situations().is_live(house.states().parts_of(s)));
    let visited: Vec<u32> = live.take(n).collect();
    assert_eq!(visited.len(), n, "the house has fewer live states");
    let mut rows = vec![[0.0f32; 4]; house.states().count()];
    for (i, &s) in visited.iter().enumerate() {
        rows[s as usize] = std::array::from_fn(|a| kinds[(i * 3 + a * 7) % kinds.len()]);
    }
    Run { q: househelper_core::QTable::from_rows(rows, visited), ..template.clone() }
}

#[test]
fn every_row_count_gives_a_valid_tree_that_reads_back_bit_for_bit() {
    let house = House::from_toml(TINY).unwrap();
    let config = TrainConfig { block: 100, ..TrainConfig::default() };
    let template = train(&house, &config, 3, 1, 200, &AtomicBool::new(false), &|_| {}).unwrap().remove(0);
    let dir = tempfile::tempdir().unwrap();
    // With 512-byte pages a leaf holds about 11 of these rows and an interior page 9:
    // the counts up to 700 fill one leaf exactly, overflow it by a row, and end levels
    // of one to seven interior pages in every way; 1500 and every live state make trees
    // of four levels.
    let live =
        (0..house.states().count() as u32).filter(|&s| house.situations().is_live(house.states().parts_of(s))).count();
    let counts: Vec<usize> = (0..=700).chain([1500, live]).collect();
    // Each count is a file of its own, written and flushed to disk (twice: the file and
    // its folder): four threads take every fourth count, so that the flushes' waits
    // overlap. A failed assertion fails the test when the scope joins its thread.
    let check = |n: usize| {
        let run = run_with_rows(&house, &template, n);
        let path = dir.path().join(format!("n{n}.sqlite"));
        crate::write::save_with_pages(&path, &house, &records(&house, std::slice::from_ref(&run), &config), false, 512)
            .unwrap();
        let conn = Connection::open(&path).unwrap();
        assert_eq!(integrity(&conn), "ok", "{n} rows");
        if n > 0 {
            let reference = inserted_by_sqlite(&house, std::slice::from_ref(&run));
            assert_eq!(payload_bytes(&conn), payload_bytes(&reference), "{n} rows");
        }
        // The values read back as SQLite gives them, bit for bit; the reader refuses a
        // file with a value beyond what its rewards allow (`TrainConfig::value_bound`).
        let mut st = conn.prepare("SELECT state, q_up, q_down, q_left, q_right FROM q_values ORDER BY state").unwrap();
        let back: Vec<(u32, [u32; 4])> = st
            .query_map([], |r| {
                let q = |i| r.get::<_, f64>(i).map(|v| (v as f32).to_bits());
                Ok((r.get(0)?, [q(1)?, q(2)?, q(3)?, q(4)?]))
            })
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let stored: Vec<(u32, [u32; 4])> =
            run.q.visited_states().map(|s| (s, run.q.row(s).map(f32::to_bits))).collect();
        assert_eq!(back, stored, "{n} rows");
        let read = PolicyFile::open(&path).unwrap().q_table(0);
        let beyond =
            run.q.visited_states().any(|s| run.q.row(s).iter().any(|v| f64::from(v.abs()) > config.value_bound()));
        match read {
            Ok(q) => assert!(!beyond && q.visited_states().eq(run.q.visited_states()), "{n} rows"),
            Err(e) => assert!(beyond && e.to_string().contains("no Q value of this run is beyond"), "{n}: {e}"),
        }
    };
    std::thread::scope(|scope| {
        for first in 0..4 {
            let (check, counts) = (&check, &counts);
            scope.spawn(move || counts.iter().skip(first).step_by(4).for_each(|&n| check(n)));
        }
    });
}

#[test]
fn a_nan_q_value_is_refused_and_nothing_is_left_behind() {
    let house = House::from_toml(TINY).unwrap();
    let config = TrainConfig { block: 100, ..TrainConfig::default() };
    let template = train(&house, &config, 3, 1, 200, &AtomicBool::new(false), &|_| {}).unwrap().remove(0);
    let mut run = run_with_rows(&house, &template, 50);
    let state = run.q.visited_states().nth(20).unwrap();
    run.q.row_mut(state)[2] = f32::NAN;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.sqlite");
    let err = save(&path, &house, &records(&house, std::slice::from_ref(&run), &config), false).unwrap_err();
    assert!(err.to_string().contains(&format!("Q value `NaN` in state {state}")), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_model_run_reads_back_with_its_estimate_and_plans() {
    let OneRun { dir: _dir, path, runs, .. } =
        one_run("width = 4\nheight = 3\n[obstacles]\nstay = 0.25\n", &model_config(700));
    assert!(runs[0].state.estimate().is_some() && runs[0].state.plans().len() == 6, "plans at 100 ... 2000, 3000");
    let file = PolicyFile::open(&path).unwrap();
    let back = file.load_run(0).unwrap();
    assert_eq!((&back.q, &back.state), (&runs[0].q, &runs[0].state));
    assert_eq!(file.run(None).unwrap().config.learner, househelper_core::LearnerKind::Model);
    let conn = Connection::open(&path).unwrap();
    let learner: String = conn.query_row("SELECT learner FROM runs", [], |r| r.get(0)).unwrap();
    let (pictures, open): (i64, String) = conn
        .query_row("SELECT count(*), (SELECT open FROM model_counts WHERE picture = 13) FROM model_counts", [], |r| {
            Ok((r.get(0)?, r.get(1)?))
        })
        .unwrap();
    assert_eq!((learner.as_str(), pictures, open.as_str()), ("model", 16, "up left right"));
    // A count that cannot be is refused by name.
    conn.execute("UPDATE model_counts SET up = 5 WHERE picture = 0", []).unwrap();
    drop(conn);
    let err = PolicyFile::open(&path).unwrap().load_run(0).unwrap_err().to_string();
    assert!(err.contains("model_counts") && err.contains("closed side"), "{err}");
}

#[test]
fn the_steps_two_readings_explain_are_kept_in_the_file_and_read_back_to_the_same_law() {
    // Two heading walkers (SPEC §10): a step that two readings explain is written one
    // row a turn of each reading, and read back to the same estimate, tests and law.
    // A 3x2 house: its 22,500 visited states make each of the ten reads below quick
    // (4x3's 1.6 million took a second each), and its 3000 episodes still see 28 such
    // steps, 223 times in all.
    let layout = "width = 3\nheight = 2\n[obstacles]\ncount = 2\nwalk = \"heading\"\nkeep = 0.6\n";
    let OneRun { dir, path, runs, .. } = one_run(layout, &model_config(400));
    let estimate = runs[0].state.estimate().unwrap();
    let steps: u64 = estimate.ambiguous().iter().map(|(_, times)| times).sum();
    assert!(estimate.ambiguous().len() > 5 && steps > estimate.ambiguous().len() as u64, "{steps}");
    let file = PolicyFile::open(&path).unwrap();
    let back = file.load_run(0).unwrap();
    assert_eq!(back.state.estimate(), Some(estimate));
    assert_eq!(back.state.estimate().unwrap().plan_law(), estimate.plan_law());
    assert_eq!(file.meta()["schema_version"], "6");
    drop(file);
    // A version 5 file (written before the table) reads with no such step.
    let older = dir.path().join("v5.sqlite");
    std::fs::copy(&path, &older).unwrap();
    Connection::open(&older)
        .unwrap()
        .execute_batch("DROP TABLE model_ambiguous_moves; UPDATE meta SET value = '5' WHERE key = 'schema_version';")
        .unwrap();
    let without = PolicyFile::open(&older).unwrap().load_run(0).unwrap();
    assert!(without.state.estimate().unwrap().ambiguous().is_empty());
    // Plain SQL: each step two readings of two turns, `times` on every row.
    let conn = Connection::open(&path).unwrap();
    let (rows, distinct, seen): (i64, i64, i64) = conn
        .query_row(
            "SELECT count(*), count(DISTINCT step), (SELECT sum(times) FROM (SELECT DISTINCT step, times FROM \
             model_ambiguous_moves)) FROM model_ambiguous_moves",
            [],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
        )
        .unwrap();
    assert_eq!((rows, distinct as usize, seen as u64), (distinct * 4, estimate.ambiguous().len(), steps));
    drop(conn);
    let cases = [
        ("times.sqlite", "UPDATE model_ambiguous_moves SET times = 0 WHERE step = 0;", "`times` is not one count"),
        (
            "short.sqlite",
            "DELETE FROM model_ambiguous_moves WHERE step = 0 AND reading = 1 AND obstacle = 1;",
            "fewer than 2 obstacles",
        ),
        ("one.sqlite", "DELETE FROM model_ambiguous_moves WHERE step = 0 AND reading = 1;", "fewer than two readings"),
        (
            "closed.sqlite",
            "UPDATE model_ambiguous_moves SET picture = 0, move = 0 WHERE step = 0 AND reading = 0 AND obstacle = 0;",
            "closed side",
        ),
        ("gap.sqlite", "DELETE FROM model_ambiguous_moves WHERE step = 0;", "step 1 where step 0 is next"),
        (
            "twice.sqlite",
            "DELETE FROM model_ambiguous_moves WHERE step = 1; INSERT INTO model_ambiguous_moves SELECT run_id, 1, \
             times, reading, obstacle, cell_x, cell_y, picture, heading, move FROM model_ambiguous_moves WHERE step = 0;",
            "not after step 0",
        ),
        (
            "wall.sqlite",
            "UPDATE model_ambiguous_moves SET cell_x = 0, cell_y = 0, picture = 1, move = -1 WHERE step = 0 AND \
             reading = 0 AND obstacle = 0;",
            "opens `up` from (0,0), onto no free cell",
        ),
    ];
    for (name, sql, want) in cases {
        let copy = dir.path().join(name);
        std::fs::copy(&path, &copy).unwrap();
        Connection::open(&copy).unwrap().execute_batch(sql).unwrap();
        let err = PolicyFile::open(&copy).unwrap().load_run(0).unwrap_err().to_string();
        assert!(err.contains("model_ambiguous_moves") && err.contains(want), "{name}: {err}");
    }
}

#[test]
fn a_model_run_on_a_heading_house_reads_back_and_plain_sql_looks_headings_up() {
    // SPEC §10's heading walk on a small house: the obstacle keeps going with 0.8. In
    // 3x3 every state is looked up below (20,160 of them; 4x3's 72,600 took 2 s), and
    // the heading test still finds headings (G = 3,719 on 48 degrees of freedom).
    let layout = "width = 3\nheight = 3\n[obstacles]\nwalk = \"heading\"\nkeep = 0.8\n";
    let OneRun { dir: _dir, house, path, runs } = one_run(layout, &model_config(700));
    let test = runs[0].state.estimate().and_then(househelper_core::Estimate::heading_test).unwrap();
    assert!(test.headings_matter(), "{test}");
    let file = PolicyFile::open(&path).unwrap();
    let back = file.load_run(0).unwrap();
    assert_eq!((&back.q, &back.state), (&runs[0].q, &runs[0].state));
    assert_eq!((file.meta()["walk"].as_str(), file.meta()["keep"].as_str()), ("heading", "0.8"));
    // One walker: no step has two readings, and the file is of version 5, without
    // `model_ambiguous_moves`.
    assert_eq!(file.meta()["schema_version"], "5");
    let tables: i64 = Connection::open(&path)
        .unwrap()
        .query_row("SELECT count(*) FROM sqlite_master WHERE name = 'model_ambiguous_moves'", [], |r| r.get(0))
        .unwrap();
    assert_eq!(tables, 0);
    let tests: serde_json::Value = serde_json::from_str(&file.meta()["heading_test"]).unwrap();
    assert_eq!(tests[0]["sees_headings"], true);
    assert_eq!(tests[0]["degrees_of_freedom"], test.degrees_of_freedom);
    let cells = runs[0].state.estimate().and_then(househelper_core::Estimate::cell_test).unwrap();
    assert_eq!(tests[0]["cell_degrees_of_freedom"], cells.degrees_of_freedom);
    assert_eq!(tests[0]["law_per_cell"], cells.headings_matter());
    // A controller's lookup in plain SQL, the heading as the action id of the
    // obstacle's last move (-1 for none): the table's greedy move, and moves that
    // differ by heading alone.
    let conn = Connection::open(&path).unwrap();
    let (mut checked, mut by_heading) = (0, std::collections::HashMap::new());
    for state in runs[0].q.visited_states() {
        let p = house.states().parts_of(state);
        let s = house.situations().situation(p);
        let heading = s.obstacles.headings()[0].map_or(-1, |a| i64::from(a.id()));
        let action = policy_action(&conn, &s, Some(heading));
        assert_eq!(action, runs[0].q.best_action(state).id(), "state {state}");
        assert_eq!(file.q_row(0, p).unwrap(), Some(*runs[0].q.row(state)));
        let cells = (s.robot, s.obstacles.first(), s.human, s.ball);
        by_heading.entry(cells).or_insert_with(std::collections::HashSet::new).insert(action);
        checked += 1;
    }
    assert_eq!(checked, runs[0].q.visited());
    assert!(by_heading.values().any(|actions| actions.len() > 1), "no move depends on the heading");
    let headings: i64 =
        conn.query_row("SELECT count(DISTINCT obstacle_heading) FROM policy", [], |r| r.get(0)).unwrap();
    assert_eq!(headings, 5);
}

#[test]
fn a_q_run_on_a_goal_house_reads_back_over_the_heading_index_of_its_map() {
    // SPEC §10's goal walk: the file's table is the policy house's (headings, no
    // destination), read back bit for bit and looked up through that index.
    let layout =
        "width = 4\nheight = 3\n[obstacles]\nwalk = \"goal\"\ndestinations = [[0, 0], [3, 2]]\nrationality = 2.0\n";
    let OneRun { dir: _dir, house, path, runs } = one_run(layout, &TrainConfig::default());
    let file = PolicyFile::open(&path).unwrap();
    let index = file.index_house();
    assert_eq!(index.layout(), house.policy_house().layout());
    assert_eq!(file.house().layout(), house.layout());
    let back = file.load_run(0).unwrap();
    assert_eq!(back.q, runs[0].q);
    assert_eq!(back.q.len() * 2, house.states().count());
    let meta = |k: &str| file.meta()[k].as_str();
    assert_eq!((meta("walk"), meta("destinations"), meta("rationality")), ("goal", "[[0,0],[3,2]]", "2"));
    assert!(!file.meta().contains_key("keep"));
    for state in runs[0].q.visited_states().step_by(101) {
        assert_eq!(file.q_row(0, index.states().parts_of(state)).unwrap(), Some(*runs[0].q.row(state)));
    }
}
