//! Every example of the workspace runs and prints what its documentation says, on a
//! small input: `cargo test` builds them into `target/<profile>/examples/`.

use std::path::PathBuf;
use std::process::Command;

use crate::common::{househelper, succeeds};

/// The path of example `name`, built by `cargo test` beside this test binary's folder.
fn example(name: &str) -> Command {
    let deps = std::env::current_exe().expect("the test binary's path");
    let path: PathBuf = deps.parent().and_then(|d| d.parent()).expect("target/<profile>/").join("examples").join(name);
    assert!(path.is_file(), "example `{}` is not built: run `cargo test --workspace`, which builds it", path.display());
    Command::new(path)
}

fn run(mut command: Command) -> String {
    let o = command.output().expect("the example runs");
    assert!(o.status.success(), "{command:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).expect("UTF-8 output")
}

/// The number after `label` in `text`.
fn number_after(text: &str, label: &str) -> f64 {
    let rest = &text[text.find(label).unwrap_or_else(|| panic!("no `{label}` in {text}")) + label.len()..];
    rest.split_whitespace().next().and_then(|w| w.trim_end_matches([',', 's']).parse().ok()).expect("a number")
}

const SMALL: &str = "width = 4\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[1, 1]]\n";

#[test]
fn ceiling_is_a_policy_so_it_reaches_at_most_the_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let layout = dir.path().join("small.toml");
    std::fs::write(&layout, SMALL).unwrap();
    let mut command = example("ceiling");
    command.env("LAYOUT", &layout).arg("0.99");
    let out = run(command);
    let success = number_after(&out, "exact success");
    let o = househelper(&["solve", "--layout", layout.to_str().unwrap(), "--json"]);
    let optimum = serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["success_uniform"].as_f64().unwrap();
    assert!(success <= optimum + 1e-9 && success > 0.5, "ceiling {success} against the optimum {optimum}");
}

#[test]
fn tune_trains_and_evaluates_as_the_command_line_does() {
    let mut command = example("tune");
    command.env("EVAL", "2000").env("FLOOR", "-0.25").args(["3000", "0.6", "0.99", "1", "0", "2400"]);
    let out = run(command);
    // The same settings through `househelper train` (seed 1, one run, its default
    // exploration floor): the same steps, visited states and greedy evaluation.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.sqlite");
    let args = [
        "train",
        "--episodes",
        "3000",
        "--alpha",
        "0.6",
        "--gamma",
        "0.99",
        "--exploration",
        "epsilon",
        "--epsilon-start",
        "1",
        "--epsilon-end",
        "0",
        "--epsilon-episodes",
        "2400",
        "--explore-floor",
        "-0.25",
        "--seed",
        "1",
        "--seeds",
        "1",
        "--eval-episodes",
        "2000",
        "--json",
        "--out",
        file.to_str().unwrap(),
    ];
    let o = succeeds(&args);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cli = &json["runs"][0];
    let steps = out.split(" steps ").next().and_then(|t| t.split_whitespace().last()).expect("the steps");
    assert_eq!(steps.parse::<u64>().ok(), cli["steps"].as_u64(), "{out}");
    assert_eq!(number_after(&out, "visited") as u64, cli["visited_states"].as_u64().unwrap(), "{out}");
    let success = number_after(&out, "eval success");
    assert!((success - cli["eval"]["success"].as_f64().unwrap()).abs() < 1e-4, "{out}");
}

#[test]
fn profile_phase_plays_its_measured_episodes() {
    let mut command = example("profile_phase");
    command.args(["1000", "2000"]);
    let out = run(command);
    assert!(out.starts_with("2000 episodes after 1000: "), "{out}");
    assert!(number_after(&out, "after 1000:") > 2000.0, "every episode takes a step: {out}");
}

#[test]
fn the_store_examples_read_and_write_a_policy_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.sqlite");
    let f = file.to_str().unwrap();
    let o = succeeds(&["train", "--episodes", "3000", "--eval-episodes", "100", "--out", f, "--quiet", "--json"]);
    let visited = serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["runs"][0]["visited_states"].clone();
    let mut read = example("read_time");
    read.arg(&file);
    let out = run(read);
    assert_eq!(number_after(&out, "read"), visited.as_f64().unwrap(), "{out}");
    let mut write = example("write_time");
    write.arg(&file).current_dir(dir.path());
    let out = run(write);
    assert_eq!(out.lines().filter(|l| l.starts_with("wrote ")).count(), 3, "{out}");
}
