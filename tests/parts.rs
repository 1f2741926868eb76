//! `househelper train --humans`, `merge` and `eval --humans` end to end: parts trained
//! apart and merged give the whole training's file; a part's humans evaluate alone.

use crate::common::succeeds;
use crate::train::rows;

#[test]
fn parts_trained_apart_and_merged_give_the_whole_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let train = |out: &str, extra: &[&str]| {
        let mut args = vec!["train", "--episodes", "15000", "--eval-episodes", "5000", "--seeds", "2", "--json"];
        args.extend_from_slice(&["--out", out]);
        args.extend_from_slice(extra);
        let o = succeeds(&args);
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let whole = train(&path("whole.sqlite"), &[]);
    let a = train(&path("a.sqlite"), &["--humans", "0-9,20-32"]);
    let b = train(&path("b.sqlite"), &["--humans", "10-19"]);
    assert_eq!((a["humans"].as_str(), whole["humans"].as_str()), (Some("0-9,20-32"), None));
    let counted = |s: &serde_json::Value| s["runs"][0]["eval"]["episodes"].as_u64().unwrap();
    assert_eq!(counted(&a) + counted(&b), counted(&whole), "each evaluation episode counts in one part");
    let o = succeeds(&["merge", &path("b.sqlite"), &path("a.sqlite"), "--out", &path("merged.sqlite"), "--json"]);
    let merged: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(merged["parts"], 2);
    for sql in [
        "SELECT * FROM q_values
         ORDER BY run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, holding, ball_key",
        "SELECT * FROM blocks",
        "SELECT run_id, seed, episodes, steps, visited_states, eval_episodes, eval_success, eval_collision,
                eval_mean_steps, is_default, evaluation FROM runs",
    ] {
        assert!(rows(path("whole.sqlite").as_ref(), sql) == rows(path("merged.sqlite").as_ref(), sql), "{sql}");
    }
    // Each run's evaluation summary is the whole training's, key for key: the rates and
    // the mean steps of the successes, of the parts' counts together (not of either
    // part, whose successes differ in number and length).
    for run in 0..2 {
        let (m, w) = (&merged["runs"][run]["eval"], &whole["runs"][run]["eval"]);
        assert_eq!(m, w, "run {run}");
        let steps = |s: &serde_json::Value| s["runs"][run]["eval"]["mean_steps"].as_f64().unwrap();
        assert!(steps(&whole) > 1.0, "{w}");
        assert_ne!(steps(&a), steps(&b), "parts whose mean steps differ: a mean of one part would not do");
    }

    // One human's part of the whole file, evaluated alone: its episodes only.
    let o = succeeds(&["eval", &path("whole.sqlite"), "--humans", "10-19", "--episodes", "5000", "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["episodes"].as_u64(), Some(counted(&b)));
    assert_eq!(e["humans"], "10-19");
    assert!(e["exact"].is_null(), "the exact evaluation needs every human");
}
