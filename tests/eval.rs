//! `househelper eval` and `compare` end to end: baselines, exact against sampled,
//! reproducibility, and the refusals.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{
    assert_fails, eval_baseline, househelper, in_new_folder, json, layout_file, stdout, succeeds, train_into,
};

/// A 5x3 house with a table, a bed and a start: small enough to train and solve in
/// well under a second.
const SMALL: &str = "width = 5\nheight = 3\n[[furniture]]\nname = 'table'\ncells = [[4, 2], [2, 1]]\n\
[[furniture]]\nname = 'bed'\ncells = [[0, 0]]\n\
[start]\nrobot = [1, 0]\nobstacle = [3, 1]\nhuman = [0, 2]\nball = [4, 0]\n";

fn small_layout(dir: &Path) -> PathBuf {
    layout_file(dir, "small.toml", SMALL)
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// The row of `policy` from `start` in `compare --json`'s `rows`.
fn row<'a>(rows: &'a [Value], policy: &str, start: &str) -> &'a Value {
    rows.iter()
        .find(|r| r["policy"] == policy && r["start"] == start)
        .unwrap_or_else(|| panic!("no row {policy}/{start}"))
}

/// Asserts that `exact`, an exact success, lies in the sampled success interval of
/// `v` (an `eval --json`); `what` names the evaluation.
fn assert_in_interval(exact: f64, v: &Value, what: &str) {
    let [lo, hi] = [0, 1].map(|i| v["interval"]["success"][i].as_f64().unwrap());
    assert!(lo <= exact && exact <= hi, "{what}: exact {exact} outside [{lo}, {hi}]");
}

/// A policy trained on the small house.
fn trained(dir: &Path) -> PathBuf {
    let layout = small_layout(dir);
    let out = dir.join("small.sqlite");
    train_into(&out, &["--layout", layout.to_str().unwrap(), "--episodes", "60000", "--max-steps", "40", "--quiet"]);
    out
}

#[test]
fn the_optimal_policys_exact_success_is_the_solvers_figure() {
    let (_dir, layout) = in_new_folder(small_layout);
    let solved = json(&["solve", "--layout", &layout, "--max-steps", "40", "--json"]);
    for (start, key) in [("uniform", "success_uniform"), ("layout", "success_start")] {
        let e = eval_baseline("optimal", &layout, &["--max-steps", "40", "--start", start]);
        assert!((f(&e, "exact_success") - f(&solved, key)).abs() < 1e-9, "{start}: {e} vs {solved}");
        let total: f64 = ["success", "collision", "empty_handed", "timeout"].iter().map(|k| f(&e["exact"], k)).sum();
        assert!((total - 1.0).abs() < 1e-9);
    }
}

#[test]
fn astar_collides_more_often_than_astar_replan() {
    let eval = |name| json(&["eval", "--policy", name, "--episodes", "20000", "--no-exact", "--json"]);
    let (astar, replan) = (eval("astar"), eval("astar-replan"));
    assert!(f(&astar, "collision") > 10.0 * f(&replan, "collision"), "{astar} vs {replan}");
    assert!(astar["exact_success"].is_null(), "--no-exact skips the exact figure");
    // The plan-once planner takes shortest paths: path efficiency exactly 1.
    assert_eq!(f(&astar, "path_efficiency"), 1.0);
}

#[test]
fn a_learned_policy_exact_and_sampled_agree_and_eval_is_reproducible() {
    let (_dir, file) = in_new_folder(trained);
    let a = json(&["eval", &file, "--episodes", "40000", "--json"]);
    assert_in_interval(f(&a, "exact_success"), &a, "learned");
    assert_eq!(a["max_steps"], 40, "the run's own horizon by default");
    assert_eq!(a["policy"], "learned");
    assert!(a["unvisited"]["live_states"].as_u64().unwrap() >= a["unvisited"]["never_visited"].as_u64().unwrap());
    // Same file and seed: the same figures to the bit (timings aside).
    let b = json(&["eval", &file, "--episodes", "40000", "--json"]);
    let strip = |mut v: Value| {
        v["seconds"] = Value::Null;
        v
    };
    assert_eq!(strip(a.clone()), strip(b));
    let c = json(&["eval", &file, "--episodes", "40000", "--seed", "9", "--json"]);
    assert_ne!(strip(a.clone())["success"], Value::Null);
    assert_eq!(c["seed"], 9);
    // The first evaluation kept each human's share in the file (12 free cells); the
    // second read them all. Stopped part way (half the rows gone, one damaged), the
    // next evaluation does the rest again and gives the same bits.
    let conn = rusqlite::Connection::open(&file).unwrap();
    let rows = |conn: &rusqlite::Connection| -> i64 {
        conn.query_row("SELECT count(*) FROM exact_humans WHERE max_steps = 40", [], |r| r.get(0)).unwrap()
    };
    assert_eq!(rows(&conn), 12);
    conn.execute("DELETE FROM exact_humans WHERE human_x < 2", []).unwrap();
    conn.execute("UPDATE exact_humans SET ends = zeroblob(length(ends)) WHERE human_x = 3 AND human_y = 0", [])
        .unwrap();
    assert!(rows(&conn) < 12);
    let d = json(&["eval", &file, "--episodes", "40000", "--json"]);
    assert_eq!(strip(a.clone())["exact"], strip(d)["exact"]);
    assert_eq!(rows(&conn), 12, "every human kept again");
    // A read-only file is evaluated all the same, and said to keep nothing.
    conn.execute("DELETE FROM exact_humans", []).unwrap();
    drop(conn);
    let mut perms = std::fs::metadata(&file).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&file, perms.clone()).unwrap();
    let o = succeeds(&["eval", &file, "--episodes", "1000", "--json"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("keeps no human in it"));
    let e: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["exact"], a["exact"]);
    #[allow(clippy::permissions_set_readonly_false)]
    perms.set_readonly(false);
    std::fs::set_permissions(&file, perms).unwrap();
    let conn = rusqlite::Connection::open(file).unwrap();
    assert_eq!(rows(&conn), 0, "nothing kept in a read-only file");
}

#[test]
fn compare_lists_every_policy_and_the_optimum_is_best() {
    let (_dir, file) = in_new_folder(trained);
    let v = json(&["compare", &file, "--episodes", "5000", "--json"]);
    let rows = v["rows"].as_array().unwrap();
    let names: Vec<_> = rows.iter().map(|r| format!("{}/{}", r["policy"].as_str().unwrap(), r["start"])).collect();
    assert_eq!(rows.len(), 10, "{names:?}");
    for start in ["uniform", "layout"] {
        let best = f(row(rows, "optimal", start), "exact_success");
        for name in ["random", "astar", "astar-replan", "learned"] {
            assert!(f(row(rows, name, start), "exact_success") <= best + 1e-9, "{name} beats the optimum from {start}");
        }
    }
    let o = househelper(&["compare", &file, "--episodes", "2000"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("| astar-replan |") && text.contains("| learned"), "{text}");
}

#[test]
fn compare_gives_the_optimum_by_slices_where_its_whole_policy_does_not_fit() {
    // With 1 MB the exact evaluations (one slice a thread) fit and the optimum's whole
    // policy (its action at every step to go of every state: 3.5 MB) does not: its row
    // keeps the exact success, which is `solve`'s, and leaves the sampled figures out.
    let (_dir, layout) = in_new_folder(small_layout);
    let solved = json(&["solve", "--layout", &layout, "--json"]);
    let args = ["compare", "--layout", &layout, "--episodes", "500", "--max-memory", "1M"];
    let o = succeeds(&[&args[..], &["--json"]].concat());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("optimal: exact success only, no sampled episodes"), "{stderr}");
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    for (start, key) in [("uniform", "success_uniform"), ("layout", "success_start")] {
        let optimal = row(rows, "optimal", start);
        assert!((f(optimal, "exact_success") - f(&solved, key)).abs() < 1e-12, "{optimal} against {solved}");
        assert_eq!(optimal["success"], Value::Null, "{optimal}");
        let astar = row(rows, "astar-replan", start);
        assert!(f(astar, "exact_success") <= f(optimal, "exact_success") + 1e-9, "{astar}");
        assert!(astar["success"].is_f64(), "{astar}");
    }
    let text = stdout(&househelper(&args));
    let line = text.lines().find(|l| l.starts_with("| optimal      | uniform")).unwrap_or_else(|| panic!("{text}"));
    assert!(line.contains("0.980429") && line.contains(" - |"), "{line}");
}

#[test]
fn bad_eval_arguments_are_refused_clearly() {
    let (dir, file) = in_new_folder(trained);
    // A policy file from another layout.
    let default = dir.path().join("default.toml");
    let o = househelper(&["layout", "--default"]);
    std::fs::write(&default, &o.stdout).unwrap();
    assert_fails(&househelper(&["eval", &file, "--layout", default.to_str().unwrap()]), "another layout");
    assert_fails(&househelper(&["compare", &file, "--layout", default.to_str().unwrap()]), "another layout");
    assert_fails(&househelper(&["eval", "--policy", "dijkstra"]), "unknown policy `dijkstra`: the baselines are");
    assert_fails(&househelper(&["eval", &file, "--run", "7"]), "has no run 7");
    assert_fails(&househelper(&["eval", "--policy", "random", "--run", "1"]), "no policy file");
    assert_fails(&househelper(&["eval", "--policy", "astar", "--episodes", "0"]), "episodes");
    assert_fails(&househelper(&["eval", dir.path().join("none.sqlite").to_str().unwrap()]), "none.sqlite");
    let corridor = dir.path().join("corridor.toml");
    std::fs::write(&corridor, "width = 6\nheight = 2\n").unwrap();
    let corridor = corridor.to_str().unwrap();
    assert_fails(&househelper(&["eval", "--policy", "astar", "--layout", corridor, "--start", "layout"]), "[start]");
    assert_fails(&househelper(&["eval"]), "POLICY_FILE");
}

#[test]
fn baselines_on_obstacles_that_keep_their_heading_sample_the_exact_chain() {
    // SPEC §10 on the small house: the sampled episodes of each baseline agree with its
    // exact evaluation, and the optimal policy's exact success is `solve`'s optimum.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("heading.toml");
    std::fs::write(&path, SMALL.replace("[start]", "[obstacles]\nwalk = 'heading'\nkeep = 0.7\nstay = 0.1\n[start]"))
        .unwrap();
    let layout = path.to_str().unwrap();
    let solve = json(&["solve", "--layout", layout, "--max-steps", "20", "--json"]);
    assert_eq!(solve["walk"], "heading");
    for policy in ["astar", "astar-replan", "optimal"] {
        let v = eval_baseline(policy, layout, &["--max-steps", "20", "--episodes", "4000"]);
        let exact = f(&v, "exact_success");
        assert_in_interval(exact, &v, policy);
        if policy == "optimal" {
            assert!((exact - f(&solve, "success_uniform")).abs() < 1e-12, "{exact} vs {solve}");
        }
    }
}

/// The small house's map with `walk` (the keys of `[obstacles]`) as its walk, written
/// into `dir` as `name`.
fn small_walking(dir: &Path, name: &str, walk: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, SMALL.replace("[start]", &format!("[obstacles]\n{walk}[start]"))).unwrap();
    path
}

#[test]
fn a_policy_is_evaluated_exactly_in_another_walk_of_its_map() {
    // SPEC §10: the heading walk with keep 0 and the goal walk with rationality 0 move
    // the cells as the random walk does, so a policy of the cells scores there exactly
    // its own figure; with keep 0.7 it meets another walk.
    let (dir, file) = in_new_folder(trained);
    let exact = |layout: Option<&Path>, start: &str| {
        let mut args = vec!["eval", &file, "--episodes", "2000", "--start", start, "--json"];
        if let Some(layout) = layout {
            args.extend(["--layout", layout.to_str().unwrap()]);
        }
        json(&args)
    };
    let keep0 = small_walking(dir.path(), "keep0.toml", "walk = 'heading'\nkeep = 0.0\n");
    let b0 =
        small_walking(dir.path(), "b0.toml", "walk = 'goal'\ndestinations = [[0, 1], [3, 2]]\nrationality = 0.0\n");
    let keep7 = small_walking(dir.path(), "keep7.toml", "walk = 'heading'\nkeep = 0.7\n");
    for start in ["uniform", "layout"] {
        let own = exact(None, start);
        for other in [&keep0, &b0] {
            let there = exact(Some(other), start);
            for key in ["success", "collision", "empty_handed", "timeout"] {
                let (a, b) = (f(&own["exact"], key), f(&there["exact"], key));
                assert!((a - b).abs() < 1e-12, "{start} {key} in {}: {a} against {b}", other.display());
            }
            assert_eq!(there["elsewhere"]["sees"], "cells", "{there}");
        }
        let moved = exact(Some(&keep7), start);
        assert!((f(&moved, "exact_success") - f(&own, "exact_success")).abs() > 1e-6, "{moved} against {own}");
        assert!(own.get("elsewhere").is_none(), "its own house names no other");
    }
    // Another map is refused, naming the first difference.
    let moved_bed = dir.path().join("moved.toml");
    std::fs::write(&moved_bed, SMALL.replace("cells = [[0, 0]]", "cells = [[1, 2]]")).unwrap();
    let o = househelper(&["eval", &file, "--layout", moved_bed.to_str().unwrap()]);
    assert_fails(
        &o,
        "the houses' maps differ: cell `(0,0)` is furniture `bed` in the policy's house and free in the other",
    );
    // `simulate` plays a policy in its own house only.
    let log = dir.path().join("log.jsonl");
    let o = househelper(&[
        "simulate",
        "--policy",
        &file,
        "--layout",
        keep7.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
    ]);
    assert_fails(&o, "another layout");
}

#[test]
fn a_random_walk_policy_falls_below_the_heading_optimum_on_the_shared_heading_house() {
    // A policy trained on the map of `people-heading.toml` with the random walk, in the
    // house itself: below the optimum `solve` gives (SPEC §10's "best success"), and its
    // sampled episodes there agree with the exact figure.
    let dir = tempfile::tempdir().unwrap();
    let heading = "crates/core/layouts/people-heading.toml";
    let random = dir.path().join("random.toml");
    let text = std::fs::read_to_string(heading).unwrap();
    std::fs::write(&random, text.replace("walk = \"heading\"\nkeep = 0.7\n", "")).unwrap();
    let out = dir.path().join("p.sqlite");
    train_into(&out, &["--layout", random.to_str().unwrap(), "--episodes", "100000", "--max-steps", "20", "--quiet"]);
    let there = json(&["eval", out.to_str().unwrap(), "--layout", heading, "--episodes", "20000", "--json"]);
    let optimum = json(&["solve", "--layout", heading, "--max-steps", "20", "--json"]);
    let exact = f(&there, "exact_success");
    assert!(exact < f(&optimum, "success_uniform"), "{exact} against {optimum}");
    assert_in_interval(exact, &there, "in the heading house");
    assert_eq!(there["elsewhere"]["walk"], "heading (keep 0.7, stay 0)");
}

#[test]
fn compare_tabulates_a_policy_on_each_walk_of_its_map() {
    // The robustness table of the small house: the random column is the policy's own
    // figure, no policy beats a column's optimum, the goal column's is a bound, and the
    // row of the model learner trained on each house is there, not available.
    let (dir, file) = in_new_folder(trained);
    let v = json(&[
        "compare",
        &file,
        "--walks",
        "random,heading,goal",
        "--destinations",
        "0,1",
        "3,2",
        "--max-steps",
        "20",
        "--json",
    ]);
    let own = json(&["eval", &file, "--episodes", "1000", "--max-steps", "20", "--json"]);
    let columns = v["columns"].as_array().unwrap();
    assert_eq!(columns.len(), 3);
    assert_eq!(columns[1]["walk"], "heading (keep 0.6, stay 0)");
    assert_eq!(columns[2]["walk"], "goal (2 destinations, rationality 1.5, stay 0.1)");
    assert_eq!(columns[2]["destinations"], serde_json::json!([[0, 1], [3, 2]]));
    assert_eq!(columns.iter().map(|c| c["bound"].as_bool().unwrap()).collect::<Vec<_>>(), [false, false, true]);
    let rows = v["rows"].as_array().unwrap();
    let (learned, model, optimum) = (&rows[0], &rows[1], &rows[2]);
    assert_eq!((learned["policy"].as_str(), optimum["policy"].as_str()), (Some("q (random)"), Some("optimum")));
    let success = |row: &Value, j: usize| f(&row["cells"][j], "success");
    assert!((success(learned, 0) - f(&own, "exact_success")).abs() < 1e-12, "{v}");
    for j in 0..3 {
        assert!(success(learned, j) <= success(optimum, j) + 1e-9, "column {j}: {v}");
        assert!(model["cells"][j]["not_available"].is_string(), "{model}");
    }
    assert!(model["cells"][1]["not_available"].as_str().unwrap().contains("give --own-model EPISODES"), "{model}");
    // With --own-model, the model learner trained on each column's house itself: below
    // each column's optimum (or the goal walk's bound), and the same bits again.
    let own_model = |episodes: &str| {
        let args = ["compare", &file, "--walks", "random,heading,goal", "--destinations", "0,1", "3,2"];
        json(&[&args[..], &["--max-steps", "20", "--own-model", episodes, "--json"]].concat())
    };
    let trained_there = own_model("400");
    let row = &trained_there["rows"][1];
    assert_eq!(row["policy"], "model (each column's house)");
    for j in 0..3 {
        let s = success(row, j);
        assert!(s > 0.5 && s <= success(optimum, j) + 1e-9, "column {j}: {row}");
    }
    assert_eq!(own_model("400")["rows"][1]["cells"][2]["uniform"], row["cells"][2]["uniform"]);
    assert_eq!(v["loss_points"][0]["against_its_own_walk"][0], 0.0);
    // The same column from a layout file.
    let heading = small_walking(dir.path(), "heading.toml", "walk = 'heading'\nkeep = 0.6\n");
    let w = json(&["compare", &file, "--layouts", heading.to_str().unwrap(), "--max-steps", "20", "--json"]);
    assert_eq!(w["rows"][0]["cells"][0]["uniform"], learned["cells"][1]["uniform"]);
    assert_eq!(w["columns"][0]["name"], "heading");
    // The text table and its picture.
    let svg = dir.path().join("robust.svg");
    let o = househelper(&[
        "compare",
        &file,
        "--walks",
        "random,heading",
        "--max-steps",
        "20",
        "--baselines",
        "astar-replan",
        "--picture",
        svg.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("| q (random) | ") && text.contains("| optimum | "), "{text}");
    // A baseline's row is its own exact evaluation on each walk.
    let replan = eval_baseline("astar-replan", heading.to_str().unwrap(), &["--max-steps", "20"]);
    let row = text.lines().find(|l| l.starts_with("| astar-replan |")).unwrap_or_else(|| panic!("{text}"));
    let cell = format!("{:.6} / {:.6}", f(&replan["exact"], "success"), f(&replan["exact"], "collision"));
    assert!(row.contains(&cell), "{row} against {cell}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("q (random)"));
    // Refusals, naming the problem.
    let other = dir.path().join("other.toml");
    std::fs::write(&other, "width = 5\nheight = 3\n").unwrap();
    assert_fails(
        &househelper(&["compare", &file, "--layouts", other.to_str().unwrap()]),
        "is of another map than the policies': cell `(0,0)` is furniture `bed` in the policy's house and free in the other",
    );
    assert_fails(&househelper(&["compare", &file, "--walks", "drunk"]), "`drunk` is not a walk");
    assert_fails(
        &househelper(&["compare", &file, "--walks", "random", "--keep", "0.5"]),
        "--keep sets the `heading` column",
    );
    assert_fails(&househelper(&["compare", &file, &file]), "several files are the rows of the robustness table");
}

/// The online planner from the command line: on the small house its exact success (a
/// search in every state at every step) lies in its sampled interval and above
/// astar-replan's; a bad budget, the goal walk and a flag out of range are refused by
/// name.
#[test]
fn the_planner_evaluates_exactly_and_by_sampling_and_refuses_what_it_cannot_plan() {
    let (_dir, layout) = in_new_folder(small_layout);
    // The planner's exact pass (a search in every state at every step) runs once, in
    // compare; eval samples it, and evaluates astar-replan exactly by the same rule. A
    // budget of 1,000 expansions a decision (a quarter of the default) and a horizon of
    // 6 steps keep it short and still near the optimum here.
    let planner = json(&[
        "eval",
        "--policy",
        "planner",
        "--planner-budget",
        "1000",
        "--layout",
        &layout,
        "--max-steps",
        "6",
        "--episodes",
        "1000",
        "--no-exact",
        "--json",
    ]);
    let replan = eval_baseline("astar-replan", &layout, &["--max-steps", "6", "--episodes", "300"]);
    assert_eq!(planner["policy"], "planner");
    let table = json(&[
        "compare",
        "--layout",
        &layout,
        "--max-steps",
        "6",
        "--episodes",
        "300",
        "--planner",
        "--planner-budget",
        "1000",
        "--json",
    ]);
    let rows = table["rows"].as_array().unwrap();
    let exact_of = |name: &str| f(row(rows, name, "uniform"), "exact_success");
    let exact = exact_of("planner");
    assert_in_interval(exact, &planner, &table.to_string());
    assert!((exact_of("astar-replan") - f(&replan, "exact_success")).abs() < 1e-12, "{replan} {table}");
    assert!(exact > exact_of("astar-replan") + 0.02, "{table}");
    assert!(exact > exact_of("optimal") - 0.01, "{table}");
    assert_fails(&househelper(&["eval", "--policy", "planner", "--planner-budget", "2"]), "planner budget");
    assert_fails(
        &househelper(&["eval", "--policy", "planner", "--planner-ms", "0"]),
        "planner ms `0` must be a time in milliseconds",
    );
    assert_fails(&househelper(&["eval", "--policy", "planner", "--planner-ms", "soon"]), "--planner-ms");
    let goal = concat!(env!("CARGO_MANIFEST_DIR"), "/crates/core/layouts/people-goal.toml");
    assert_fails(&househelper(&["eval", "--policy", "planner", "--layout", goal]), "goal walk");
}
