//! The `househelper` binary end to end: `layout` and `solve`.

use std::process::Command;

use crate::common::{assert_fails, househelper, stderr, stdout, succeeds, train_into};

#[test]
fn solve_reproduces_the_spec_reference_figures() {
    let o = succeeds(&["solve", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["max_steps"], 100);
    let uniform = v["success_uniform"].as_f64().unwrap();
    let start = v["success_start"].as_f64().unwrap();
    assert_eq!(format!("{uniform:.4}"), "0.9958");
    assert_eq!(format!("{start:.4}"), "1.0000");
    assert_eq!(v["valid_starts"], 1_309_440);
}

#[test]
fn solve_text_and_a_layout_without_start() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("corridor.toml");
    std::fs::write(&path, "width = 6\nheight = 2\n[[furniture]]\nname = \"wall\"\ncells = [[2, 0]]\n").unwrap();
    let o = succeeds(&["solve", "--layout", path.to_str().unwrap(), "--max-steps", "30", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(v["success_start"].is_null());
    assert!(v["success_uniform"].as_f64().unwrap() > 0.5);
    let o = househelper(&["solve", "--max-steps", "5"]);
    assert!(stdout(&o).contains("best success from uniform starts"), "{}", stdout(&o));
}

#[test]
fn solve_rejects_bad_arguments() {
    for bad in ["--max-steps=0", "--max-steps=-3", "--max-steps=1e9", "--max-steps=x", "--max-steps=100001"] {
        let o = househelper(&["solve", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(stderr(&o).contains("--max-steps"), "{}", stderr(&o));
    }
}

#[test]
fn layout_default_prints_the_shipped_file() {
    let o = househelper(&["layout", "--default"]);
    assert!(o.status.success());
    assert_eq!(stdout(&o), include_str!("../crates/core/layouts/default.toml"));
    let o = househelper(&["layout", "--default", "--plan"]);
    assert!(stdout(&o).starts_with("R . . . . . . . T\n"), "{}", stdout(&o));
    assert!(stdout(&o).contains("1309440 valid starts"));
}

#[test]
fn layout_file_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("house.toml");
    std::fs::write(&path, include_str!("../crates/core/layouts/default.toml")).unwrap();
    let o = succeeds(&["layout", path.to_str().unwrap()]);
    let again = dir.path().join("again.toml");
    std::fs::write(&again, stdout(&o)).unwrap();
    let o2 = househelper(&["layout", again.to_str().unwrap()]);
    assert_eq!(stdout(&o), stdout(&o2));
}

#[test]
fn bad_layouts_are_named_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[u8], &str)] = &[
        (b"width = 9\nheight = 5\ncolour = \"red\"\n", "colour"),
        (b"width = 9\nheight = ", "layout is not a valid house"),
        (b"width = 0\nheight = 5\n", "`0x5` is empty"),
        (b"width = 1000000000\nheight = 5\n", "too large"),
        (
            b"width = 9\nheight = 5\n[[furniture]]\nname = \"bed\"\ncells = [[9, 0]]\n",
            "furniture `bed` cell `(9,0)` is outside",
        ),
        (
            b"width = 9\nheight = 5\n[start]\nrobot=[0,0]\nobstacle=[0,0]\nhuman=[1,1]\nball=[2,2]\n",
            "robot and obstacle are both at cell `(0,0)`",
        ),
        (b"width = 9\nheight = 5\n\xff\xfe\n", "not UTF-8"),
        // SPEC §11: a body's size and pace, and a start whose body covers the human.
        (b"width = 9\nheight = 5\n[obstacles]\nsize = 4\n", "size = `4`: a body is an odd number of cells a side"),
        (b"width = 9\nheight = 5\n[obstacles]\npace = 9\n", "pace = `9`: an obstacle makes 1 to 4 moves"),
        (
            b"width = 9\nheight = 5\n[obstacles]\nsize = 3\n[start]\nrobot=[8,4]\nobstacle=[2,2]\nhuman=[3,3]\nball=[6,0]\n",
            "start: the body of the obstacle at `(2,2)` covers the human at `(3,3)`",
        ),
    ];
    for (i, (text, message)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let o = househelper(&["solve", "--layout", path.to_str().unwrap()]);
        assert_fails(&o, message);
        assert!(stderr(&o).contains(path.to_str().unwrap()), "the file is named: {}", stderr(&o));
    }
    assert_fails(&househelper(&["layout", dir.path().to_str().unwrap()]), "cannot read layout file");
}

#[test]
fn layout_derives_lazy_and_refined_houses() {
    let o = succeeds(&["layout", "--default", "--refine", "2", "--plan"]);
    let plan = stdout(&o);
    assert!(plan.contains("18x10 house, 1 obstacle(s)") && plan.contains("132 free cells, 158 ball cells"), "{plan}");
    assert!(plan.contains("365694912 states") && plan.contains("a Q table: 5.45 GiB"), "{plan}");
    assert!(plan.starts_with("R . . . . . . . . . . . . . . . T T\n"), "the start's robot at (0,0): {plan}");
    let o = househelper(&["layout", "--default", "--stay", "0.25"]);
    let toml = stdout(&o);
    assert!(toml.contains("\n[obstacles]\nstay = 0.25\n"), "{toml}");
    // What `layout` prints reads back to the same house: the shipped lazy house.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lazy.toml");
    std::fs::write(&path, &toml).unwrap();
    let lazy = househelper_core::House::from_toml(include_str!("../crates/core/layouts/lazy-obstacle.toml")).unwrap();
    let again = househelper_core::House::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(again.layout(), lazy.layout());
}

#[test]
fn solve_gives_the_lazy_houses_optimum() {
    let o = succeeds(&["solve", "--layout", "crates/core/layouts/lazy-obstacle.toml", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // The default house's optimum is 0.995849 (SPEC §7): a lazy obstacle's differs.
    assert_eq!(format!("{:.6}", v["success_uniform"].as_f64().unwrap()), "0.995834");
    assert_eq!(format!("{:.6}", v["success_start"].as_f64().unwrap()), "0.999990");
}

#[test]
fn solve_gives_the_studios_reference_figures() {
    // SPEC §9: the studio (5 x 4, two obstacles), figures of an independent implementation.
    for (steps, uniform, start) in [("20", "0.939457", "0.960809"), ("100", "0.954399", "0.975190")] {
        let o = succeeds(&["solve", "--layout", "crates/core/layouts/studio.toml", "--max-steps", steps, "--json"]);
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert_eq!(format!("{:.6}", v["success_uniform"].as_f64().unwrap()), uniform, "{steps} steps");
        assert_eq!(format!("{:.6}", v["success_start"].as_f64().unwrap()), start, "{steps} steps");
    }
}

#[test]
fn solve_plans_a_house_past_the_whole_table_by_slices() {
    // The default house refined by 3: 8,907,344,820 states, past the dense index. Its
    // counts print, its start's optimum comes from one slice, its uniform figure from
    // drawn slices; a whole table of it is refused, pointing to the slices.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fine.toml");
    let o = househelper(&["layout", "--default", "--refine", "3"]);
    std::fs::write(&path, stdout(&o)).unwrap();
    let fine = path.to_str().unwrap();
    let o = succeeds(&["layout", fine, "--plan"]);
    let plan = stdout(&o);
    assert!(plan.contains("297 free cells, 339 ball cells, 8907344820 states"), "{plan}");
    assert!(plan.contains("100,386 (human, ball) slices of 88,209 states a phase"), "{plan}");
    assert!(
        plan.contains("the house has 8,907,344,820 states, and a whole table indexes at most 4,294,967,295"),
        "{plan}"
    );
    let o = succeeds(&["solve", "--layout", fine, "--max-steps", "12", "--slices", "3", "--seed", "5", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!((v["slices_drawn"].as_u64(), v["states"].as_u64()), (Some(3), Some(8_907_344_820)));
    // Within 12 steps some starts succeed (ball and human near the robot), most cannot:
    // a figure strictly between, with a standard error, the same bits on one thread.
    let uniform = v["success_uniform"].as_f64().unwrap();
    assert!(uniform > 0.0 && uniform < 0.5 && v["success_uniform_se"].as_f64().unwrap() > 0.0, "{v}");
    let one = Command::new(env!("CARGO_BIN_EXE_househelper"))
        .args(["solve", "--layout", fine, "--max-steps", "12", "--slices", "3", "--seed", "5", "--json"])
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let w: serde_json::Value = serde_json::from_str(&stdout(&one)).unwrap();
    assert_eq!(w["success_uniform"], v["success_uniform"], "{w}");
    // Twelve steps cannot cross the refined house: the start's optimum is 0.
    assert_eq!(v["success_start"].as_f64(), Some(0.0));
    // A baseline's episodes play there; the exact evaluation, a whole table, is left out.
    let o = succeeds(&["eval", "--policy", "astar", "--layout", fine, "--episodes", "20", "--json"]);
    assert!(stderr(&o).contains("no exact evaluation, sampled episodes only: the exact evaluation: the house has"));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["episodes"].as_u64(), Some(20), "{v}");
    let o = househelper(&[
        "train",
        "--layout",
        fine,
        "--episodes",
        "10",
        "--out",
        dir.path().join("p.db").to_str().unwrap(),
    ]);
    assert_fails(&o, "the house has 8,907,344,820 states, and a whole table indexes at most 4,294,967,295");
    assert!(!dir.path().join("p.db").exists());
}

#[test]
fn solve_estimates_the_uniform_optimum_from_drawn_slices() {
    let studio = "crates/core/layouts/studio.toml";
    let exact = househelper(&["solve", "--layout", studio, "--max-steps", "20", "--json"]);
    let exact: serde_json::Value = serde_json::from_str(&stdout(&exact)).unwrap();
    assert!(exact["success_uniform_se"].is_null() && exact["slices_drawn"].is_null(), "{exact}");
    let o = househelper(&["solve", "--layout", studio, "--max-steps", "20", "--slices", "200", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let (mean, se) = (v["success_uniform"].as_f64().unwrap(), v["success_uniform_se"].as_f64().unwrap());
    let truth = exact["success_uniform"].as_f64().unwrap();
    assert!(se > 0.0 && (mean - truth).abs() < 4.0 * se, "{mean} ± {se} vs {truth}");
    assert_eq!(v["success_start"], exact["success_start"]);
    let o = househelper(&["solve", "--layout", studio, "--slices", "200"]);
    assert!(stdout(&o).contains("estimated from 200 slices drawn"), "{}", stdout(&o));
    let o = househelper(&["solve", "--slices", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("invalid value '0' for '--slices <N>': slices `0` must be between 1 and"),
        "{}",
        stderr(&o)
    );
    let o = househelper(&["solve", "--seed", "3"]);
    assert_eq!(o.status.code(), Some(2), "--seed without --slices: {}", stderr(&o));
}

#[test]
fn baselines_play_houses_of_several_obstacles() {
    let o = succeeds(&[
        "compare",
        "--layout",
        "crates/core/layouts/studio.toml",
        "--episodes",
        "20000",
        "--max-steps",
        "20",
        "--json",
    ]);
    let rows: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rows = rows["rows"].as_array().or(rows.as_array()).expect("rows").clone();
    let optimal = rows.iter().find(|r| r["policy"] == "optimal" && r["start"] == "uniform").expect("the optimum's row");
    assert_eq!(format!("{:.6}", optimal["exact_success"].as_f64().unwrap()), "0.939457");
    for r in &rows {
        // Each sampled rate lies near its exact figure, and no baseline beats the optimum.
        let (sampled, exact) = (r["success"].as_f64().unwrap(), r["exact_success"].as_f64().unwrap());
        assert!((sampled - exact).abs() < 0.015, "{r}");
        let optimum = if r["start"] == "uniform" { 0.939_457 } else { 0.960_809 };
        assert!(exact <= optimum + 5e-7, "{r}");
    }
}

#[test]
fn replays_mark_every_obstacle_and_train_takes_several() {
    let two = "crates/core/layouts/two-obstacles.toml";
    let o = succeeds(&["replay", "--policy", "astar-replan", "--layout", two, "--start", "layout", "--seed", "4"]);
    let text = stdout(&o);
    assert!(
        text.contains("start (at most 100 steps)\nrobot (0,0)  obstacles (3,0) (5,1)  human (4,4)  ball (8,4)\n"),
        "{text}"
    );
    let grids: Vec<&str> = text.split("\n\n").collect();
    let frames: Vec<&&str> = grids.iter().filter(|g| g.contains("   0 1 2 3")).collect();
    assert!(frames.len() > 5 && frames.iter().all(|g| g.matches('O').count() >= 1), "every frame marks the obstacles");
    assert_eq!(grids[0].lines().nth(4).unwrap(), "0  R . . O . . . . T", "{}", grids[0]);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("studio.sqlite");
    train_into(
        &out,
        &["--layout", "crates/core/layouts/studio.toml", "--episodes", "20000", "--eval-episodes", "500", "--quiet"],
    );
    let o = succeeds(&["eval", out.to_str().unwrap(), "--episodes", "2000", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let (sampled, exact) = (v["success"].as_f64().unwrap(), v["exact_success"].as_f64().unwrap());
    assert!((sampled - exact).abs() < 0.05, "{v}");
}

#[test]
fn layout_derives_a_house_of_two_obstacles() {
    let o = succeeds(&["layout", "--default", "--obstacles", "2", "--plan"]);
    assert!(stderr(&o).contains("the start has 1 obstacle(s), not 2: the derived house has no start"));
    let plan = stdout(&o);
    assert!(plan.contains("2 obstacle(s)") && plan.contains("25299648 states, 19150560 valid starts"), "{plan}");
    assert!(plan.contains("a Q table: 386.04 MiB"), "{plan}");
    let o = househelper(&["layout", "--default", "--obstacles", "5"]);
    assert_fails(&o, "obstacle count `5` must be between 1 and 4");
}

#[test]
fn output_into_a_closed_pipe_ends_quietly() {
    // A pipe whose reading end is closed before the command writes: its first line fails.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_househelper"))
        .args(["layout", "--default"])
        .stdout(writer)
        .output()
        .expect("the binary runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(141), "{err}");
}

#[test]
fn solve_labels_the_goal_walks_figure_an_upper_bound() {
    // SPEC §10: with the goal walk the optimum sees the destinations, an upper bound
    // for every policy; the heading walk's is the optimum. (The figures themselves are
    // the core's test, `the_people_houses_reach_the_reference_figures`.)
    let goal = "crates/core/layouts/people-goal.toml";
    let o = succeeds(&["solve", "--layout", goal, "--max-steps", "4", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!((v["walk"].as_str(), v["upper_bound"].as_bool()), (Some("goal"), Some(true)));
    let text = stdout(&househelper(&["solve", "--layout", goal, "--max-steps", "4"]));
    assert!(text.contains("obstacles walk: goal (3 destinations, rationality 2, stay 0.1)"), "{text}");
    assert!(text.contains("an upper bound for every policy"), "{text}");
    assert!(text.contains("bound on success from uniform starts:"), "{text}");
    let plan = stdout(&househelper(&["layout", goal, "--plan"]));
    assert!(plan.contains("obstacles walk: goal (3 destinations, rationality 2, stay 0.1)"), "{plan}");
    assert!(plan.contains("(obstacle sets with their headings and destinations x robot cells)"), "{plan}");
    let heading = "crates/core/layouts/people-heading.toml";
    let o = househelper(&["solve", "--layout", heading, "--max-steps", "4", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!((v["walk"].as_str(), v["upper_bound"].as_bool()), (Some("heading"), Some(false)));
    // A random walk's output names no walk, as it always did.
    let v: serde_json::Value =
        serde_json::from_str(&stdout(&househelper(&["solve", "--max-steps", "2", "--json"]))).unwrap();
    assert!(v.get("walk").is_none() && v.get("upper_bound").is_none(), "{v}");
}

#[test]
fn the_goal_walks_optimum_is_no_policy_to_play() {
    // It would see the destinations, which no policy may (SPEC §10).
    let o = househelper(&["eval", "--policy", "optimal", "--layout", "crates/core/layouts/people-goal.toml"]);
    assert_fails(&o, "the `optimal` baseline of the `goal` walk would see the obstacles' destinations");
}

#[test]
fn a_house_past_every_table_loads_plays_and_refuses_only_the_tables() {
    // Three walkers with a heading and a 3 x 3 body on 24 x 24 free cells: 576 cells make
    // 3.96 G configurations, past the 4 M of a set table, so no plan and no Q table; the
    // house still loads, draws, simulates and evaluates its A* baselines.
    let dir = tempfile::tempdir().unwrap();
    let layout = dir.path().join("big.toml");
    std::fs::write(&layout, "width = 24\nheight = 24\n[obstacles]\ncount = 3\nwalk = 'heading'\nsize = 3\npace = 2\n")
        .unwrap();
    let layout = layout.to_str().unwrap();
    let plan = succeeds(&["layout", layout, "--plan"]);
    assert!(stdout(&plan).contains("576 free cells"), "{}", stdout(&plan));
    let log = dir.path().join("log.jsonl");
    succeeds(&[
        "simulate",
        "--layout",
        layout,
        "--policy",
        "astar-replan",
        "--episodes",
        "20",
        "--out",
        log.to_str().unwrap(),
    ]);
    let frames = std::fs::read_to_string(&log).unwrap();
    assert!(frames.lines().count() >= 20, "{frames}");
    let eval =
        househelper(&["eval", "--layout", layout, "--policy", "astar-replan", "--no-exact", "--episodes", "200"]);
    assert!(eval.status.success(), "{}", stderr(&eval));
    assert!(stdout(&eval).contains("success"), "{}", stdout(&eval));
    for args in
        [vec!["solve", "--layout", layout], vec!["train", "--layout", layout, "--episodes", "10", "--out", "x.sqlite"]]
    {
        let o = househelper(&args);
        assert!(!o.status.success(), "{args:?}: {}", stdout(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}
