//! `househelper train --resume`: continuing the runs of a policy file is the same
//! bits as training them in one go, and resuming keeps the file's safety rules.

use std::path::Path;

use crate::common::{assert_fails, househelper, json, train_args};
use crate::train::{Cell, dump, rows};

/// Settings whose cut at 6,500 episodes falls inside a block (of 3,000) and inside a
/// batch of drawn starts, with epsilon still falling (until 10,000).
const SETTINGS: &[&str] = &["--seeds", "2", "--seed", "21", "--block", "3000", "--epsilon-episodes", "10000"];

fn train(out: &Path, episodes: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["train", "--episodes", episodes, "--eval-episodes", "3000", "--json", "--quiet"];
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    json(&args)
}

fn resume(file: &Path, episodes: &str, extra: &[&str]) -> serde_json::Value {
    let mut args =
        vec!["train", "--resume", file.to_str().unwrap(), "--episodes", episodes, "--eval-episodes", "3000", "--json"];
    args.push("--quiet");
    args.extend_from_slice(extra);
    json(&args)
}

/// Everything a run learned and will continue from: Q rows (in the order of the
/// table's key, one row a key: no sort), curves, counts, evaluation.
fn learned(path: &Path) -> Vec<Vec<Vec<Cell>>> {
    [
        "SELECT run_id, state, robot_x, robot_y, obstacle_x, obstacle_y, human_x, human_y, holding, ball_x, ball_y,
                q_up, q_down, q_left, q_right FROM q_values
         ORDER BY run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, holding, ball_key",
        "SELECT * FROM blocks ORDER BY run_id, block",
        "SELECT run_id, seed, master_seed, config, episodes, steps, interrupted, visited_states, eval_success,
                eval_collision, eval_timeout, is_default FROM runs ORDER BY run_id",
    ]
    .iter()
    .map(|sql| rows(path, sql))
    .collect()
}

#[test]
fn two_halves_with_a_resume_equal_one_go_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let once = dir.path().join("once.sqlite");
    let halves = dir.path().join("halves.sqlite");
    train(&once, "13000", SETTINGS);
    let first = train(&halves, "6500", SETTINGS);
    assert_eq!(first["runs"][0]["episodes"], 6500);
    let partial = dump(&halves, "SELECT episodes FROM blocks WHERE run_id = 0 ORDER BY block DESC LIMIT 1");
    assert_eq!(partial, vec!["Integer(500)"], "the cut falls inside a block");
    let second = resume(&halves, "6500", &[]);
    assert_eq!(second["resumed_from"], halves.to_str().unwrap());
    assert_eq!(second["out"], halves.to_str().unwrap(), "written back to the resumed file");
    assert_eq!(second["runs"][1]["episodes"], 13000);
    let (a, b) = (learned(&once), learned(&halves));
    assert!(a[0].len() > 10_000, "q_values has rows");
    assert_eq!(a[0], b[0], "Q values");
    assert_eq!(a[1], b[1], "learning curves");
    assert_eq!(a[2], b[2], "runs");
}

#[test]
fn resume_writes_elsewhere_only_as_the_overwrite_rules_allow() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base.sqlite");
    train(&base, "4000", &["--seed", "3"]);
    let before = std::fs::read(&base).unwrap();
    // A new --out leaves the resumed file alone.
    let more = dir.path().join("more.sqlite");
    let v = resume(&base, "2000", &["--out", more.to_str().unwrap()]);
    assert_eq!(v["runs"][0]["episodes"], 6000);
    assert_eq!(std::fs::read(&base).unwrap(), before);
    // An existing other file needs --force, and must be a policy file.
    let o = househelper(&train_args(&more, &["--resume", base.to_str().unwrap(), "--episodes", "10"]));
    assert_fails(&o, "already exists; pass --force");
    let notes = dir.path().join("notes.txt");
    std::fs::write(&notes, "mine").unwrap();
    let args = ["train", "--resume", base.to_str().unwrap(), "--episodes", "10", "--force", "--out"];
    let o = househelper(&[&args[..], &[notes.to_str().unwrap()]].concat());
    assert_fails(&o, "is not a househelper policy file");
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "mine");
    assert_eq!(std::fs::read(&base).unwrap(), before);
}

#[test]
fn resume_refuses_new_settings_and_files_that_are_not_policies() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base.sqlite");
    train(&base, "2000", &[]);
    let before = std::fs::read(&base).unwrap();
    let file = base.to_str().unwrap();
    for flag in ["--alpha=0.5", "--seeds=3", "--seed=4", "--block=10", "--exploration=paper", "--max-steps=5"] {
        let o = househelper(&["train", "--resume", file, "--episodes", "10", flag]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("cannot be used with"), "{flag}");
    }
    let junk = dir.path().join("junk.sqlite");
    std::fs::write(&junk, b"SQLite format 3\0 but not really").unwrap();
    let o = househelper(&["train", "--resume", junk.to_str().unwrap(), "--episodes", "10"]);
    assert_fails(&o, "cannot resume from");
    let o = househelper(&["train", "--resume", "/nonexistent/p.sqlite", "--episodes", "10"]);
    assert_fails(&o, "does not exist");
    assert_eq!(std::fs::read(&base).unwrap(), before);
}
