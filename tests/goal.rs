//! A goal-walk house (SPEC §10) end to end: both learners' policy files (cells and
//! headings, never a destination), evaluated exactly on the goal chain through the
//! view, and every command that takes a policy file.

use std::path::{Path, PathBuf};

use househelper_core::{Controller, Sees, exact_evaluate_elsewhere};
use househelper_store::PolicyFile;

use crate::common::{assert_fails, eval_baseline, househelper, json, layout_file, stdout, succeeds};

/// A 4x3 room, one person walking between three places, a start.
const ROOM: &str = "width = 4\nheight = 3\n[[furniture]]\nname = 'table'\ncells = [[1, 1]]\n\
[obstacles]\nwalk = 'goal'\ndestinations = [[0, 0], [3, 0], [3, 2]]\nrationality = 2.0\nstay = 0.1\n\
[start]\nrobot = [0, 2]\nobstacle = [2, 1]\nhuman = [3, 2]\nball = [1, 0]\n";

fn room(dir: &Path) -> PathBuf {
    layout_file(dir, "goal.toml", ROOM)
}

fn run(args: &[&str]) -> String {
    stdout(&succeeds(args))
}

/// `train` of `learner` on the room for `episodes`, into `name` in `dir`.
fn trained(dir: &Path, learner: &str, episodes: &str, name: &str) -> PathBuf {
    let (layout, out) = (room(dir), dir.join(name));
    let (layout, out_s) = (layout.to_str().unwrap(), out.to_str().unwrap());
    run(&["train", "--learner", learner, "--layout", layout, "--episodes", episodes, "--quiet", "--out", out_s]);
    out
}

#[test]
fn a_goal_houses_policy_file_holds_headings_and_no_destination() {
    let dir = tempfile::tempdir().unwrap();
    let out = trained(dir.path(), "model", "2000", "model.sqlite");
    let file = PolicyFile::open(&out).unwrap();
    let index = file.house().policy_house();
    assert_eq!(file.index_house().layout(), index.layout());
    let db = rusqlite::Connection::open(&out).unwrap();
    let meta =
        |key: &str| -> String { db.query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0)).unwrap() };
    assert_eq!(meta("walk"), "goal");
    assert_eq!(meta("destinations"), "[[0,0],[3,0],[3,2]]");
    assert_eq!((meta("rationality"), meta("stay")), ("2".to_owned(), "0.1".to_owned()));
    assert_eq!(meta("states"), index.states().count().to_string());
    assert_eq!(meta("schema_version"), "5");
    // The key and the view: each obstacle's cell and heading, as a heading file's.
    assert_the_view_keys_headings_and_no_destination(&db);
    // The model learner's table is the policy house's whole index, read back as it is.
    let q = file.q_table(0).unwrap();
    assert_eq!(q.len(), index.states().count());
    let rows: i64 = db.query_row("SELECT count(*) FROM q_values", [], |r| r.get(0)).unwrap();
    assert_eq!(rows as usize, q.visited());
}

#[test]
fn eval_of_a_goal_file_is_its_exact_evaluation_through_the_view_beside_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = trained(dir.path(), "model", "2000", "model.sqlite");
    let path = out.to_str().unwrap();
    let v = json(&["eval", path, "--episodes", "2000", "--max-steps", "30", "--json"]);
    let file = PolicyFile::open(&out).unwrap();
    let q = file.q_table(0).unwrap();
    let house = file.house();
    let exact = exact_evaluate_elsewhere(file.index_house(), &Controller::Greedy(&q), Sees::Headings, house, 30)
        .unwrap()
        .uniform;
    assert_eq!(v["exact"]["success"].as_f64(), Some(exact.success), "{v}");
    assert_eq!(v["exact"]["collision"].as_f64(), Some(exact.collision), "{v}");
    // The full-information optimum beside it, labelled an upper bound, and above it.
    assert_eq!(v["bound"]["upper_bound"], true, "{v}");
    let bound = v["bound"]["success"].as_f64().unwrap();
    assert!(bound >= exact.success - 1e-12 && exact.success > 0.8, "{bound} {exact:?}");
    let text = run(&["eval", path, "--episodes", "200", "--max-steps", "30"]);
    assert!(text.contains("an upper bound: the full-information optimum"), "{text}");
    // The layout's start too.
    let v = json(&["eval", path, "--episodes", "200", "--start", "layout", "--json"]);
    assert!(v["bound"]["success"].as_f64().unwrap() >= v["exact"]["success"].as_f64().unwrap() - 1e-12, "{v}");
}

#[test]
fn q_learning_on_a_goal_house_writes_a_policy_that_beats_the_random_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let out = trained(dir.path(), "q", "100000", "q.sqlite");
    let learned = json(&["eval", out.to_str().unwrap(), "--episodes", "2000", "--max-steps", "30", "--json"]);
    let layout = room(dir.path());
    let random = eval_baseline("random", layout.to_str().unwrap(), &["--episodes", "2000", "--max-steps", "30"]);
    let (learned, random) =
        (learned["exact"]["success"].as_f64().unwrap(), random["exact"]["success"].as_f64().unwrap());
    assert!(learned > 0.8 && learned > random + 0.5, "{learned} against {random}");
}

#[test]
fn every_command_that_takes_a_policy_file_takes_a_goal_houses() {
    let dir = tempfile::tempdir().unwrap();
    let out = trained(dir.path(), "model", "1000", "model.sqlite");
    let path = out.to_str().unwrap();
    let text = run(&["replay", path, "--seed", "2"]);
    assert!(text.contains("run 0, seed 2"), "{text}");
    let gif = dir.path().join("r.gif");
    run(&["replay", path, "--out", gif.to_str().unwrap()]);
    let log = dir.path().join("log.jsonl");
    run(&["simulate", "--policy", path, "--out", log.to_str().unwrap(), "--episodes", "3"]);
    let first = std::fs::read_to_string(&log).unwrap();
    assert!(!first.contains("destination"), "a camera's log holds cells only: {first}");
    let map = run(&["render", path, "--policy-map"]);
    assert_eq!(map.lines().count(), 5, "{map}");
    let v = json(&["compare", path, "--episodes", "500", "--max-steps", "30", "--json"]);
    let rows = v["rows"].as_array().unwrap();
    assert!(rows.iter().any(|r| r["policy"] == "learned"), "{v}");
    assert!(rows.iter().all(|r| r["policy"] != "optimal"), "the goal walk's optimum is no policy: {v}");
    assert_eq!(v["bound"]["upper_bound"], true, "{v}");
    // Resumed, it continues on the goal house.
    let resumed = dir.path().join("resumed.sqlite");
    run(&["train", "--resume", path, "--episodes", "500", "--quiet", "--out", resumed.to_str().unwrap()]);
    assert_eq!(PolicyFile::open(&resumed).unwrap().runs()[0].episodes, 1500);
    // In a heading house of its map: evaluated there through its view.
    let heading = dir.path().join("heading.toml");
    let text = ROOM.replace(
        "walk = 'goal'\ndestinations = [[0, 0], [3, 0], [3, 2]]\nrationality = 2.0\n",
        "walk = 'heading'\nkeep = 0.6\n",
    );
    std::fs::write(&heading, text).unwrap();
    let v = json(&["eval", path, "--layout", heading.to_str().unwrap(), "--episodes", "200", "--json"]);
    assert_eq!(v["elsewhere"]["sees"], "headings", "{v}");
    assert!(v.get("bound").is_none(), "a heading house's figure is no bound: {v}");
    // A damaged `meta.states` is refused by name, not read as another index.
    let db = rusqlite::Connection::open(&out).unwrap();
    db.execute("UPDATE meta SET value = '7' WHERE key = 'states'", []).unwrap();
    drop(db);
    assert_fails(&househelper(&["eval", path]), "`meta.states` is `7` but its layout's policy has");
}

/// Asserts that the `policy` view of the file open in `db` keys each obstacle by its
/// heading and names no destination (SPEC §10: a policy never sees one).
pub(crate) fn assert_the_view_keys_headings_and_no_destination(db: &rusqlite::Connection) {
    let mut names = db.prepare("SELECT name FROM pragma_table_info('policy')").unwrap();
    let columns: Vec<String> = names.query_map([], |r| r.get(0)).unwrap().map(Result::unwrap).collect();
    assert!(columns.contains(&"obstacle_heading".to_owned()), "{columns:?}");
    assert!(!columns.iter().any(|c| c.contains("destination")), "{columns:?}");
}
