//! `househelper train` under signals and races: Ctrl-C saves what was learned
//! (marked interrupted, resumable), SIGKILL at any moment leaves the old file or a
//! complete new one, and two writers of one path never mix their files.

use std::io::{BufRead as _, BufReader, Read as _};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use househelper_store::PolicyFile;
use rusqlite::Connection;

use crate::common::{househelper, layout_file, succeeds};
use crate::train::{Cell, dump, rows};

/// A 4x3 house without furniture: a small Q table, short episodes.
const SMALL: &str = "width = 4\nheight = 3\n";

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_househelper"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// Waits until the child says on stderr that training began (its signal handler is
/// then installed); returns the reader for the rest of stderr.
fn wait_for_training(child: &mut Child) -> BufReader<ChildStderr> {
    let mut err = BufReader::new(child.stderr.take().unwrap());
    wait_for_line(&mut err, "training ");
    err
}

/// Reads stderr up to and including a line that starts with `prefix`, failing if the
/// child closes stderr (exits) first; returns what it read.
fn wait_for_line(err: &mut BufReader<ChildStderr>, prefix: &str) -> String {
    let mut read = String::new();
    loop {
        let start = read.len();
        assert!(err.read_line(&mut read).unwrap() > 0, "train exited before a line `{prefix}...`: {read}");
        if read[start..].starts_with(prefix) {
            return read;
        }
    }
}

/// Waits until the child reports on stderr that it has played episodes; returns what
/// it read. Without a terminal, train prints a line `N/M episodes (...)` after a batch
/// of episodes once 5 s have passed since training began, N the episodes its runs
/// have played: they have then learned something, however slowly the child ran.
fn wait_for_episodes(err: &mut BufReader<ChildStderr>) -> String {
    let mut read = String::new();
    loop {
        let start = read.len();
        assert!(err.read_line(&mut read).unwrap() > 0, "train exited before reporting its episodes: {read}");
        let line = &read[start..];
        let played = line.split_once('/').and_then(|(n, rest)| rest.contains(" episodes (").then_some(n));
        if played.and_then(|n| n.parse::<u64>().ok()).is_some_and(|n| n > 0) {
            return read;
        }
    }
}

/// Kills the child if the guard is still alive after `limit`: a child that never prints
/// the line a test waits for fails the test (its stderr closes) instead of hanging it.
/// A generous guard only, not a timing: the test waits for lines, not for times.
fn kill_after(child: &Child, limit: Duration) -> std::sync::mpsc::Sender<()> {
    let (guard, dropped) = std::sync::mpsc::channel::<()>();
    let pid = child.id().to_string();
    std::thread::spawn(move || {
        if dropped.recv_timeout(limit) == Err(std::sync::mpsc::RecvTimeoutError::Timeout) {
            let _ = Command::new("kill").args(["-s", "KILL", &pid]).status();
        }
    });
    guard
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill").args(["-s", name, &child.id().to_string()]).status().unwrap().success();
    assert!(ok, "kill -s {name}");
}

/// Waits for the child to exit, at most `limit`; kills it and fails past that.
fn wait_at_most(child: &mut Child, limit: Duration) -> ExitStatus {
    let clock = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if clock.elapsed() > limit {
            child.kill().unwrap();
            panic!("train did not stop within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn integrity(path: &Path) -> String {
    let conn = Connection::open(path).unwrap();
    conn.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap()
}

/// A complete policy file: SQLite says it is intact, the reader opens it and reads
/// every run's Q table, and every run has all its Q rows.
fn assert_complete(path: &Path) -> PolicyFile {
    assert_eq!(integrity(path), "ok", "{}", path.display());
    let file = PolicyFile::open(path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(file.meta()["schema_version"], "5");
    for run in file.runs() {
        let q = file.q_table(run.run_id).unwrap();
        assert_eq!(q.visited() as u64, run.visited_states);
    }
    file
}

/// What a training learned (apart from times and dates, which differ between runs).
/// The Q rows come in the order of the table's key (one row a key): no sort.
fn learned(path: &Path) -> Vec<Vec<Vec<Cell>>> {
    [
        "SELECT * FROM q_values
         ORDER BY run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, holding, ball_key",
        "SELECT * FROM blocks ORDER BY run_id, block",
        "SELECT run_id, seed, episodes, steps, eval_success FROM runs ORDER BY run_id",
    ]
    .iter()
    .map(|sql| rows(path, sql))
    .collect()
}

fn temporary_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(".househelper-"))
        .collect()
}

#[test]
fn ctrl_c_saves_what_was_learned_marked_interrupted_and_resumable() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let path = out.to_str().unwrap();
    // A small house: its batches of episodes are quick, so the interrupt is seen soon,
    // and its policy file is quick to write, check and resume.
    let layout = layout_file(dir.path(), "small.toml", SMALL);
    let layout = layout.to_str().unwrap();
    let mut child = spawn(&[
        "train",
        "--layout",
        layout,
        "--episodes",
        "1e9",
        "--seeds",
        "2",
        "--eval-episodes",
        "2000",
        "--out",
        path,
    ]);
    let guard = kill_after(&child, Duration::from_secs(600));
    let mut err = wait_for_training(&mut child);
    let before = wait_for_episodes(&mut err);
    drop(guard);
    signal(&child, "INT");
    let status = wait_at_most(&mut child, Duration::from_secs(60));
    let mut rest = String::new();
    err.read_to_string(&mut rest).unwrap();
    assert_eq!(status.code(), Some(130), "{rest}");
    assert!(rest.contains("interrupted"), "{rest}");
    assert!(rest.contains("--resume"), "the message says how to continue: {rest}");
    assert!(!before.contains("panicked") && !rest.contains("panicked"), "{before}{rest}");

    let file = assert_complete(&out);
    let done: Vec<u64> = file.runs().iter().map(|r| r.episodes).collect();
    for run in file.runs() {
        assert!(run.interrupted, "run {} is marked interrupted", run.run_id);
        assert!(run.episodes < 1_000_000_000);
    }
    assert!(done.iter().any(|&e| e > 0), "something was learned: {done:?}");
    drop(file);
    // The headline says what was trained, not what was asked for.
    let mut summary = String::new();
    child.stdout.take().unwrap().read_to_string(&mut summary).unwrap();
    let total: u64 = done.iter().sum();
    let played: Vec<String> = done.iter().map(u64::to_string).collect();
    let headline = format!(
        "stopped by an interrupt: trained {total} of 2000000000 episodes (2 run(s) of 1000000000 asked, {} played)",
        played.join(", ")
    );
    assert!(summary.starts_with(&headline), "{headline}\n{summary}");

    succeeds(&["train", "--resume", path, "--episodes", "1000", "--eval-episodes", "100", "--quiet"]);
    let file = assert_complete(&out);
    for (run, before) in file.runs().iter().zip(&done) {
        assert!(!run.interrupted);
        assert_eq!(run.episodes, before + 1000);
    }
}

#[test]
fn a_second_ctrl_c_aborts_and_leaves_the_old_file_or_a_complete_new_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let path = out.to_str().unwrap();
    let o = househelper(&["train", "--episodes", "2000", "--eval-episodes", "10", "--quiet", "--out", path]);
    assert!(o.status.success());
    let old = std::fs::read(&out).unwrap();
    let mut child = spawn(&["train", "--episodes", "1e9", "--seed", "2", "--force", "--out", path]);
    let guard = kill_after(&child, Duration::from_secs(600));
    let mut err = wait_for_training(&mut child);
    signal(&child, "INT");
    // The first interrupt was taken (it is not merged with the second one): the
    // second one comes while the runs stop, evaluate or save.
    let mut rest = wait_for_line(&mut err, "interrupt: stopping the runs");
    drop(guard);
    signal(&child, "INT");
    let status = wait_at_most(&mut child, Duration::from_secs(60));
    err.read_to_string(&mut rest).unwrap();
    assert_eq!(status.code(), Some(130), "{rest}");
    assert!(!rest.contains("panicked"), "{rest}");
    if std::fs::read(&out).unwrap() != old {
        assert_complete(&out);
    }
}

#[test]
fn sigkill_at_any_moment_leaves_the_old_file_or_a_complete_new_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let path = out.to_str().unwrap();
    let train = |seed: &str| -> Vec<String> {
        ["train", "--episodes", "30000", "--eval-episodes", "2000", "--seed", seed, "--force", "--quiet", "--out", path]
            .iter()
            .map(|s| (*s).to_owned())
            .collect()
    };
    let o = househelper(&["train", "--episodes", "3000", "--eval-episodes", "10", "--quiet", "--out", path]);
    assert!(o.status.success());
    let old = std::fs::read(&out).unwrap();

    // One uninterrupted run gives the time a whole training takes here.
    let clock = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_househelper")).args(train("2")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = clock.elapsed();
    let new = learned(&out);
    std::fs::write(&out, &old).unwrap();

    let spawn_train = || {
        Command::new(env!("CARGO_BIN_EXE_househelper"))
            .args(train("2"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    // After each kill: the old file or the complete new one, and never a temporary
    // file in place of the target (a killed writer leaves its own behind, removed here).
    let settle = |when: &str| -> bool {
        let kept = std::fs::read(&out).unwrap() == old;
        if !kept {
            assert_complete(&out);
            assert!(learned(&out) == new, "after a kill {when} the file is the complete new one");
        }
        for tmp in temporary_files(dir.path()) {
            std::fs::remove_file(tmp).unwrap();
        }
        std::fs::write(&out, &old).unwrap();
        kept
    };

    // Ten kills spread over the whole command (the moments come from the clock; what
    // each kill must leave does not depend on where it lands).
    let (mut kept_old, mut got_new) = (0, 0);
    for i in 0..10 {
        let delay = whole.mul_f64(f64::from(i) / 10.0);
        let mut child = spawn_train();
        std::thread::sleep(delay);
        child.kill().unwrap();
        let status = child.wait().unwrap();
        if settle(&format!("at {delay:?} ({status})")) {
            kept_old += 1;
        } else {
            got_new += 1;
        }
    }

    // Kills in the middle of the write, for certain: the child is stopped (SIGSTOP) as
    // soon as its temporary file appears, and killed while stopped; where the file is
    // still there then, the rename had not happened and the target must be the old file
    // to the byte. A write that ends between the sighting and the stop is no such kill
    // (checked as any other); at most 20 tries to land 3.
    let mut mid_write = 0;
    for _ in 0..20 {
        if mid_write == 3 {
            break;
        }
        let mut child = spawn_train();
        let mut ended = false;
        while writes(dir.path()).is_empty() && !ended {
            ended = child.try_wait().unwrap().is_some();
            std::thread::sleep(Duration::from_millis(1));
        }
        if !ended {
            // A child that exits between the look and the stop stays unreaped: harmless.
            signal(&child, "STOP");
        }
        let writing = writes(dir.path()).len() == 1;
        let _ = child.kill();
        let status = child.wait().unwrap();
        if writing {
            assert_eq!(status.code(), None, "killed, not exited");
            assert_eq!(temporary_files(dir.path()), writes(dir.path()), "its temporary file left behind");
            assert!(settle("in the middle of the write"), "a kill in the middle of the write leaves the old file");
            mid_write += 1;
        } else {
            settle("just after the write");
        }
    }
    assert!(mid_write >= 1, "no kill landed in the middle of the write in 20 tries");

    // And left to finish, the command leaves the complete new file and no temporary one.
    let status = spawn_train().wait().unwrap();
    assert!(status.success());
    assert!(temporary_files(dir.path()).is_empty());
    assert!(!settle("after the command ended"), "the finished command leaves the new file");
    eprintln!("10 kills over the command: {kept_old} left the old file, {got_new} the new one; {mid_write} mid-write");
}

/// The temporary file of a policy file being written (not the one the output check
/// makes and removes before training).
fn writes(dir: &Path) -> Vec<PathBuf> {
    let mut found = temporary_files(dir);
    found.retain(|p| p.to_string_lossy().ends_with(".sqlite.tmp"));
    found
}

#[test]
fn two_writers_of_one_path_never_mix_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let path = out.to_str().unwrap();
    for force in [true, false] {
        let _ = std::fs::remove_file(&out);
        let children: Vec<Child> = ["5", "6"]
            .iter()
            .map(|seed| {
                let mut args = vec!["train", "--episodes", "30000", "--eval-episodes", "2000", "--json", "--quiet"];
                args.extend(["--seed", seed, "--out", path]);
                if force {
                    args.push("--force");
                }
                spawn(&args)
            })
            .collect();
        let outputs: Vec<_> = children.into_iter().map(|c| c.wait_with_output().unwrap()).collect();
        let file = assert_complete(&out);
        let run = file.default_run().clone();
        let winners: Vec<serde_json::Value> = outputs
            .iter()
            .filter(|o| o.status.success())
            .map(|o| serde_json::from_slice(&o.stdout).unwrap())
            .filter(|v: &serde_json::Value| v["runs"][0]["seed"].as_u64() == Some(run.seed))
            .collect();
        assert_eq!(winners.len(), 1, "the file is one writer's (force {force})");
        let w = &winners[0]["runs"][0];
        assert_eq!(w["steps"].as_u64(), Some(run.steps));
        assert_eq!(w["visited_states"].as_u64(), Some(run.visited_states));
        assert_eq!(dump(&out, "SELECT count(*) FROM q_values"), vec![format!("Integer({})", run.visited_states)]);
        if !force {
            let failed: Vec<_> = outputs.iter().filter(|o| !o.status.success()).collect();
            assert_eq!(failed.len(), 1, "without --force one writer is refused");
            assert!(String::from_utf8_lossy(&failed[0].stderr).contains("already exists"));
        }
        drop(file);
        assert!(temporary_files(dir.path()).is_empty());
    }
}
