//! `househelper simulate` end to end: the experience log it writes, read back by the
//! core's reader, and its refusals.

use std::path::Path;

use househelper_core::{Baseline, Controller, House, StartDistribution, frame_line, read_experience, simulate};

use crate::common::{assert_fails, files_in, househelper, succeeds};

fn run(args: &[&str]) -> String {
    let o = succeeds(args);
    String::from_utf8(o.stdout).unwrap()
}

fn text(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn the_log_has_a_line_a_frame_and_reads_back_one_segment_an_episode() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("log.jsonl");
    let summary = run(&["simulate", "--episodes", "2e2", "--seed", "9", "--out", text(&out)]);
    let log = std::fs::read_to_string(&out).unwrap();
    let lines = log.lines().count();
    assert_eq!(
        summary.trim(),
        format!(
            "wrote {} (200 episodes, {lines} frames): baseline random, seed 9, uniform starts, at most 100 steps",
            out.display()
        )
    );
    let read = read_experience(&House::default(), log.as_bytes(), true).unwrap();
    assert_eq!(read.lines, lines);
    assert_eq!(read.segments.len(), 200);
    let episodes: Vec<u64> = read.segments.iter().map(|s| s[0].episode).collect();
    assert_eq!(episodes, (0..200).collect::<Vec<_>>());
    assert!(read.segments.iter().all(|s| s[0].step == 0 && s.len() <= 101));
    // The same arguments write the same bytes, and they are the core's simulate.
    let again = dir.path().join("again.jsonl");
    run(&["simulate", "--episodes", "200", "--seed", "9", "--out", text(&again)]);
    assert_eq!(std::fs::read_to_string(&again).unwrap(), log);
    let house = House::default();
    let mut expect = String::new();
    let random = Controller::Baseline(Baseline::Random);
    simulate(&house, &random, StartDistribution::Uniform, 100, 9, 0..200, &mut |e, t, p| {
        expect.push_str(&frame_line(&house, e, t, p));
        expect.push('\n');
    });
    assert_eq!(log, expect);
}

#[test]
fn baselines_layouts_and_starts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("log.jsonl");
    let studio = concat!(env!("CARGO_MANIFEST_DIR"), "/crates/core/layouts/studio.toml");
    for policy in ["astar", "astar-replan", "optimal"] {
        let args = ["simulate", "--policy", policy, "--layout", studio, "--start", "layout", "--max-steps", "20"];
        run(&[&args[..], &["--episodes", "30", "--out", text(&out), "--force"]].concat());
        let house = House::from_toml(&std::fs::read_to_string(studio).unwrap()).unwrap();
        let log =
            read_experience(&house, std::fs::File::open(&out).map(std::io::BufReader::new).unwrap(), true).unwrap();
        assert_eq!(log.segments.len(), 30, "{policy}");
        for segment in &log.segments {
            assert_eq!(segment[0].parts, house.start_parts().unwrap(), "{policy}: the layout's start");
            assert!(segment.len() <= 21, "{policy}: at most 20 steps");
        }
    }
}

#[test]
fn a_policy_file_plays_in_its_own_house_and_another_layout_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let policy = dir.path().join("p.sqlite");
    let layout = dir.path().join("corridor.toml");
    std::fs::write(&layout, "width = 6\nheight = 2\n").unwrap();
    succeeds(&[
        "train",
        "--layout",
        text(&layout),
        "--episodes",
        "3000",
        "--eval-episodes",
        "10",
        "--quiet",
        "--out",
        text(&policy),
    ]);
    let out = dir.path().join("log.jsonl");
    let summary = run(&["simulate", "--policy", text(&policy), "--episodes", "50", "--out", text(&out)]);
    assert!(summary.contains(&format!("run 0 of `{}`", policy.display())), "{summary}");
    let house = House::from_toml("width = 6\nheight = 2\n").unwrap();
    let log = read_experience(&house, std::fs::read(&out).unwrap().as_slice(), true).unwrap();
    assert_eq!(log.segments.len(), 50);
    // Its own layout again is fine; another one is refused, and nothing is written.
    run(&["simulate", "--policy", text(&policy), "--layout", text(&layout), "--out", text(&out), "--force"]);
    let other = dir.path().join("other.jsonl");
    let default = concat!(env!("CARGO_MANIFEST_DIR"), "/crates/core/layouts/default.toml");
    let o = househelper(&["simulate", "--policy", text(&policy), "--layout", default, "--out", text(&other)]);
    assert_fails(&o, "was trained on another layout than");
    assert_fails(&o, "simulate it without --layout");
    assert!(!other.exists());
}

#[test]
fn an_existing_log_is_replaced_only_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("log.jsonl");
    run(&["simulate", "--episodes", "3", "--out", text(&out)]);
    let first = std::fs::read(&out).unwrap();
    let o = househelper(&["simulate", "--episodes", "5", "--seed", "2", "--out", text(&out)]);
    assert_fails(&o, "log.jsonl` already exists; pass --force to replace it");
    assert_eq!(std::fs::read(&out).unwrap(), first, "left as it was");
    run(&["simulate", "--episodes", "5", "--seed", "2", "--out", text(&out), "--force"]);
    let second = std::fs::read_to_string(&out).unwrap();
    assert_ne!(second.as_bytes(), first);
    assert_eq!(second.lines().filter(|l| l.contains("\"step\": 0,")).count(), 5);
    assert_eq!(files_in(dir.path()), ["log.jsonl"], "no temporary file is left");
}

#[test]
fn bad_arguments_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("log.jsonl");
    for (flag, value, message) in [
        ("--episodes", "-3", "episodes `-3` must be between 1 and 1000000000000"),
        ("--episodes", "2.5", "episodes `2.5` must be a whole number"),
        ("--episodes", "many", "not a number"),
        ("--max-steps", "0", "max steps `0` must be between 1 and 100000"),
        ("--start", "corner", "start `corner` must be one of uniform, layout"),
        ("--seed", "-1", "invalid value '-1'"),
    ] {
        let o = househelper(&["simulate", "--out", text(&out), flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(flag) && err.contains(message), "{flag} {value}: {err}");
    }
    let o = househelper(&["simulate", "--out", text(&out), "--policy", "dijkstra"]);
    assert_fails(&o, "--policy `dijkstra` is neither a baseline (random, astar, astar-replan, optimal, planner)");
    assert!(!out.exists());
}
