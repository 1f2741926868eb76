//! Round trips and refusals of the policy file.

use std::sync::atomic::AtomicBool;

use househelper_core::{EVAL_SEED, House, Run, TrainConfig, evaluate, train};
use rusqlite::Connection;

use crate::{Error, PolicyFile, RunRecord, save};

fn trained(house: &House, config: &TrainConfig, seeds: u32) -> Vec<Run> {
    train(house, config, 42, seeds, 3000, &AtomicBool::new(false), &|_| {}).unwrap()
}

fn records<'a>(house: &House, runs: &'a [Run], config: &'a TrainConfig) -> Vec<RunRecord<'a>> {
    runs.iter()
        .map(|run| RunRecord {
            run,
            config,
            master_seed: 42,
            evaluation: evaluate(house, config.start, config.max_steps, 500, EVAL_SEED, |s, _| run.q.best_action(s)),
            eval_seed: EVAL_SEED,
            is_default: run.index as usize + 1 == runs.len(),
        })
        .collect()
}

#[test]
fn a_saved_file_reads_back_bit_for_bit() {
    let house = House::default();
    let config = TrainConfig { block: 1300, ..TrainConfig::default() };
    let runs = trained(&house, &config, 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.sqlite");
    save(&path, &house, &records(&house, &runs, &config), false).unwrap();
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
    assert_eq!(file.meta()["schema_version"], "2");
}

#[test]
fn plain_sql_picks_a_move_in_one_select() {
    let house = House::default();
    let config = TrainConfig::default();
    let runs = trained(&house, &config, 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.sqlite");
    save(&path, &house, &records(&house, &runs, &config), false).unwrap();
    let conn = Connection::open(&path).unwrap();
    let default = &runs[1];
    let mut checked = 0;
    let mut st = conn
        .prepare(
            "SELECT action FROM policy WHERE robot_x = ?1 AND robot_y = ?2 AND obstacle_x = ?3 AND obstacle_y = ?4
             AND human_x = ?5 AND human_y = ?6 AND holding = ?7 AND ball_x IS ?8 AND ball_y IS ?9",
        )
        .unwrap();
    for state in default.q.visited_states().step_by(101) {
        let s = house.situation(house.parts_of(state));
        let action: u8 = st
            .query_row(
                rusqlite::params![
                    s.robot.x,
                    s.robot.y,
                    s.obstacle.x,
                    s.obstacle.y,
                    s.human.x,
                    s.human.y,
                    s.ball.is_none(),
                    s.ball.map(|b| b.x),
                    s.ball.map(|b| b.y)
                ],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(action, default.q.best_action(state).id(), "state {state}");
        checked += 1;
    }
    assert!(checked > 100);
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
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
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

    let house = House::default();
    let config = TrainConfig::default();
    let runs = trained(&house, &config, 1);
    let future = dir.path().join("future.sqlite");
    save(&future, &house, &records(&house, &runs, &config), false).unwrap();
    Connection::open(&future).unwrap().execute("UPDATE meta SET value = '9' WHERE key = 'schema_version'", []).unwrap();
    let err = PolicyFile::open(&future).unwrap_err().to_string();
    assert!(err.contains("schema version 9") && err.contains("newer"), "{err}");
}

#[test]
fn damaged_q_values_are_refused() {
    let house = House::default();
    let config = TrainConfig::default();
    let runs = trained(&house, &config, 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.sqlite");
    save(&path, &house, &records(&house, &runs, &config), false).unwrap();
    let conn = Connection::open(&path).unwrap();
    conn.execute("UPDATE q_values SET q_up = 1e999 WHERE state = (SELECT min(state) FROM q_values)", []).unwrap();
    let err = PolicyFile::open(&path).unwrap().q_table(0).unwrap_err().to_string();
    assert!(err.contains("infinite"), "{err}");
    conn.execute("UPDATE q_values SET q_up = 0, state = 99999999 WHERE state = (SELECT min(state) FROM q_values)", [])
        .unwrap();
    let err = PolicyFile::open(&path).unwrap().q_table(0).unwrap_err().to_string();
    assert!(err.contains("outside the house"), "{err}");
}
