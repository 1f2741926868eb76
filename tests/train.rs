//! `househelper train` end to end: the policy file it writes, read with plain SQL.

use std::path::Path;

use rusqlite::Connection;

use crate::common::{assert_fails, files_in, househelper, layout_file, succeeds, train_args, train_into};

fn train(out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args =
        vec!["train", "--episodes", "20000", "--eval-episodes", "2000", "--json", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = succeeds(&args);
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

/// Every row of a query as text, to compare files.
pub fn dump(path: &Path, sql: &str) -> Vec<String> {
    let conn = Connection::open(path).unwrap();
    let mut st = conn.prepare(sql).unwrap();
    let n = st.column_count();
    st.query_map([], |r| {
        let mut row = Vec::with_capacity(n);
        for i in 0..n {
            let v: rusqlite::types::Value = r.get(i)?;
            row.push(format!("{v:?}"));
        }
        Ok(row.join("|"))
    })
    .unwrap()
    .map(Result::unwrap)
    .collect()
}

/// A value of a row, compared bit for bit (a float by its bits).
#[derive(PartialEq, Eq, Debug)]
pub enum Cell {
    Null,
    Integer(i64),
    Real(u64),
    Text(Vec<u8>),
    Blob(Vec<u8>),
}

/// Every row of a query as values, to compare files: quicker than [`dump`]'s text
/// for tables of a million Q rows, and as exact.
pub fn rows(path: &Path, sql: &str) -> Vec<Vec<Cell>> {
    use rusqlite::types::ValueRef;
    let conn = Connection::open(path).unwrap();
    let mut st = conn.prepare(sql).unwrap();
    let n = st.column_count();
    st.query_map([], |r| {
        (0..n)
            .map(|i| {
                Ok(match r.get_ref(i)? {
                    ValueRef::Null => Cell::Null,
                    ValueRef::Integer(v) => Cell::Integer(v),
                    ValueRef::Real(v) => Cell::Real(v.to_bits()),
                    ValueRef::Text(v) => Cell::Text(v.to_vec()),
                    ValueRef::Blob(v) => Cell::Blob(v.to_vec()),
                })
            })
            .collect()
    })
    .unwrap()
    .map(Result::unwrap)
    .collect()
}

#[test]
fn the_policy_file_follows_the_documented_schema() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let summary = train(&out, &["--seeds", "2"]);
    assert_eq!(summary["runs"].as_array().unwrap().len(), 2);
    let default = summary["default_run"].as_u64().unwrap();
    let conn = Connection::open(&out).unwrap();
    let meta =
        |k: &str| -> String { conn.query_row("SELECT value FROM meta WHERE key = ?1", [k], |r| r.get(0)).unwrap() };
    assert_eq!(meta("format"), "househelper-policy");
    assert_eq!(meta("schema_version"), "5");
    assert_eq!(meta("layout_toml"), househelper_core::House::default().to_toml());
    assert!(meta("created_at").ends_with('Z'));
    let columns: Vec<String> = dump(&out, "SELECT name FROM pragma_table_info('q_values')")
        .into_iter()
        .map(|c| c.trim_start_matches("Text(\"").trim_end_matches("\")").to_owned())
        .collect();
    for want in [
        "run_id",
        "robot_x",
        "robot_y",
        "obstacle_x",
        "obstacle_y",
        "human_x",
        "human_y",
        "ball_x",
        "ball_y",
        "holding",
        "q_up",
        "q_down",
        "q_left",
        "q_right",
    ] {
        assert!(columns.iter().any(|c| c == want), "q_values lacks {want}: {columns:?}");
    }
    let defaults: i64 = conn.query_row("SELECT count(*) FROM runs WHERE is_default = 1", [], |r| r.get(0)).unwrap();
    assert_eq!(defaults, 1);
    let run: i64 = conn.query_row("SELECT run_id FROM runs WHERE is_default = 1", [], |r| r.get(0)).unwrap();
    assert_eq!(run as u64, default);
    let blocks: i64 = conn.query_row("SELECT count(*) FROM blocks", [], |r| r.get(0)).unwrap();
    assert_eq!(blocks, 4, "2 runs x 20,000 episodes / 10,000");
    let count = |sql: &str| -> i64 { conn.query_row(sql, [], |r| r.get(0)).unwrap() };
    let bad = count("SELECT count(*) FROM blocks WHERE success + collision + empty_handed + timeout != episodes");
    assert_eq!(bad, 0);
    let held_with_coords =
        count("SELECT count(*) FROM q_values WHERE holding = 1 AND (ball_x IS NOT NULL OR ball_y IS NOT NULL)");
    assert_eq!(held_with_coords, 0);
    let visited: i64 = conn.query_row("SELECT visited_states FROM runs WHERE run_id = 0", [], |r| r.get(0)).unwrap();
    let rows: i64 = conn.query_row("SELECT count(*) FROM q_values WHERE run_id = 0", [], |r| r.get(0)).unwrap();
    assert_eq!(visited, rows);
    // The robot controller's one SELECT, for situations of the default run: the
    // greedy action of its Q values, ties to the lowest id.
    let mut rows = conn
        .prepare(&format!(
            "SELECT robot_x, robot_y, obstacle_x, obstacle_y, human_x, human_y, holding, ball_x, ball_y,
                    q_up, q_down, q_left, q_right FROM q_values WHERE run_id = {default} AND state % 97 = 0"
        ))
        .unwrap();
    // (coordinates and holding, ball x and y, Q values)
    type Row = ([i64; 7], [Option<i64>; 2], [f64; 4]);
    let situations: Vec<Row> = rows
        .query_map([], |r| {
            Ok((
                [r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?, r.get(5)?, r.get(6)?],
                [r.get(7)?, r.get(8)?],
                [r.get(9)?, r.get(10)?, r.get(11)?, r.get(12)?],
            ))
        })
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert!(situations.len() > 100);
    for (c, ball, q) in situations {
        let action: i64 = conn
            .query_row(
                "SELECT action FROM policy WHERE robot_x = ?1 AND robot_y = ?2 AND obstacle_x = ?3 AND obstacle_y = ?4
                 AND human_x = ?5 AND human_y = ?6 AND holding = ?7 AND ball_x IS ?8 AND ball_y IS ?9",
                rusqlite::params![c[0], c[1], c[2], c[3], c[4], c[5], c[6], ball[0], ball[1]],
                |r| r.get(0),
            )
            .unwrap();
        let best = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(action, q.iter().position(|&v| v == best).unwrap() as i64, "{c:?} {ball:?} {q:?}");
    }
}

#[test]
fn results_are_bit_identical_whatever_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one.sqlite");
    let two = dir.path().join("two.sqlite");
    train(&one, &["--seeds", "3", "--threads", "1", "--seed", "9"]);
    train(&two, &["--seeds", "3", "--threads", "2", "--seed", "9"]);
    for sql in [
        // In the order of the table's key (one row a key): no sort.
        "SELECT run_id, state, q_up, q_down, q_left, q_right FROM q_values
         ORDER BY run_id, human_x, human_y, robot_x, robot_y, obstacle_x, obstacle_y, holding, ball_key",
        "SELECT * FROM blocks ORDER BY run_id, block",
        "SELECT run_id, seed, episodes, steps, eval_success, is_default FROM runs",
    ] {
        assert_eq!(rows(&one, sql), rows(&two, sql), "{sql}");
    }
    let other = dir.path().join("other.sqlite");
    train(&other, &["--seeds", "1", "--seed", "10"]);
    assert_ne!(
        dump(&one, "SELECT * FROM blocks WHERE run_id = 0"),
        dump(&other, "SELECT * FROM blocks WHERE run_id = 0")
    );
}

#[test]
fn existing_files_are_never_lost() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    train(&out, &[]);
    let before = std::fs::read(&out).unwrap();
    let o = househelper(&["train", "--episodes", "1000", "--out", out.to_str().unwrap()]);
    assert_fails(&o, "already exists; pass --force");
    assert_eq!(std::fs::read(&out).unwrap(), before);
    train(&out, &["--force", "--seed", "5"]);
    assert_ne!(std::fs::read(&out).unwrap(), before, "--force replaces a policy file");

    let notes = dir.path().join("notes.sqlite");
    std::fs::write(&notes, "not a policy").unwrap();
    let o = househelper(&["train", "--episodes", "1000", "--force", "--out", notes.to_str().unwrap()]);
    assert_fails(&o, "is not a househelper policy file");
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "not a policy");
    let names = files_in(dir.path());
    assert_eq!(names.len(), 2, "no temporary files left: {names:?}");
}

#[test]
fn episode_counts_are_read_as_people_write_them() {
    let dir = tempfile::tempdir().unwrap();
    for (i, text) in ["3e3", "3000", "3_000"].iter().enumerate() {
        let out = dir.path().join(format!("p{i}.sqlite"));
        let o = train_into(&out, &["--episodes", text, "--eval-episodes", "10", "--json"]);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["runs"][0]["episodes"], 3000, "{text}");
    }
}

#[test]
fn bad_arguments_are_refused_before_training() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let out = out.to_str().unwrap();
    let no_start = layout_file(dir.path(), "no_start.toml", "width = 5\nheight = 4\n");
    // Values out of range, each with the core's message: tests/bad-settings.toml
    // (tests/settings.rs); here, the rest.
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--episodes=NaN"], "episodes `NaN` must be a whole number between 1 and"),
        (vec!["--episodes=1e30"], "episodes `1e30` must be between 1 and"),
        (vec!["--reward-step=inf"], "step reward `inf`"),
        (vec!["--start=layout", "--layout", no_start.to_str().unwrap()], "[start]"),
        (vec!["--out", "/nonexistent-dir/p.sqlite"], "does not exist"),
        (vec!["--out", dir.path().to_str().unwrap()], "is a directory"),
        (vec!["--layout", "/nonexistent.toml"], "cannot read layout file"),
        (vec!["--on-demand"], "is the model learner's: Q-learning learns a whole table; add --learner model"),
    ];
    for (extra, message) in cases {
        let mut args = vec!["train"];
        if !extra[0].starts_with("--episodes") {
            args.extend(["--episodes", "1000"]);
        }
        if extra[0] != "--out" {
            args.extend(["--out", out]);
        }
        args.extend(extra.iter().copied());
        let o = househelper(&args);
        assert_fails(&o, message);
    }
    assert!(!Path::new(out).exists(), "nothing was written");
}

/// FNV-1a over the bits of every Q value of every run, in run and state order (the
/// dense table, zeros included), then over each run's block counts.
fn q_table_hash(path: &Path) -> u64 {
    let file = househelper_store::PolicyFile::open(path).unwrap();
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    let mut eat = |word: u64| {
        for byte in word.to_le_bytes() {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for run in file.runs() {
        for v in file.q_table(run.run_id).unwrap().rows().iter().flatten() {
            eat(u64::from(v.to_bits()));
        }
        for b in file.blocks(run.run_id).unwrap() {
            for c in [b.episodes, b.ends.success, b.ends.collision, b.ends.empty_handed, b.ends.timeout] {
                eat(u64::from(c));
            }
            eat(b.steps);
        }
    }
    hash
}

/// The golden bits of the default house: the Q tables and curves two seeded runs
/// learn, pinned by a hash. The trainer of commit 5b184a5 writes the same `q_values`
/// and `blocks` rows for these arguments (compared row by row with SQL). A change to
/// the state index, the step, the draws or the update that alters one bit fails here.
#[test]
fn the_default_house_learns_the_pinned_bits() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("golden.sqlite");
    let args = ["--episodes", "200000", "--seeds", "2", "--seed", "5", "--block", "7000", "--eval-episodes", "2000"];
    succeeds(&[&["train", "--quiet", "--out", out.to_str().unwrap()], &args[..]].concat());
    assert_eq!(format!("{:#018x}", q_table_hash(&out)), "0xa0cd3861b5ae735b");
}

#[test]
fn train_ends_by_saying_what_to_run_next() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("my policy.sqlite");
    let o = train_into(&out, &["--episodes", "2000", "--eval-episodes", "100", "--quiet"]);
    let text = String::from_utf8(o.stdout).unwrap();
    let next = &text[text.find("\nnext:\n").expect("a `next:` part") + 7..];
    let quoted = format!("'{}'", out.display());
    for command in ["eval", "compare", "plot", "replay"] {
        assert!(next.contains(&format!("househelper {command} {quoted}")), "{command}: {next}");
    }
    assert!(next.contains(&format!("househelper.Policy.load({:?})", out.display().to_string())), "{next}");
}

#[test]
fn a_model_training_says_what_it_does_while_it_plans_evaluates_and_writes() {
    // Without a terminal: a line as each plan begins and as it ends, then the
    // evaluation and the writing, in this order.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.sqlite");
    let o = train_into(&out, &["--learner", "model", "--episodes", "300", "--eval-episodes", "100"]);
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().collect();
    let planning: Vec<&str> = lines.iter().copied().filter(|l| l.contains(": planning on the estimate of")).collect();
    assert_eq!(
        planning,
        [
            "run 0: planning on the estimate of 100 episodes",
            "run 0: planning on the estimate of 200 episodes",
            "run 0: planning on the estimate of 300 episodes"
        ],
        "{err}"
    );
    let planned =
        lines.iter().filter(|l| l.starts_with("run 0: planned in ") && l.ends_with("; evaluating it")).count();
    assert_eq!(planned, 3, "{err}");
    let tail = &lines[lines.len() - 2..];
    assert_eq!(tail, ["evaluating each run greedily on 100 episodes", &format!("writing {}", out.display())], "{err}");
}

#[test]
fn train_help_lists_every_setting_with_its_default() {
    let o = househelper(&["train", "--help"]);
    let help = String::from_utf8(o.stdout).unwrap();
    for (flag, default) in [
        ("--explore-floor", "-0.25"),
        ("--alpha", "0.6"),
        ("--gamma", "0.99"),
        ("--episodes", "5000000"),
        ("--max-steps", "100"),
        ("--eval-episodes", "100000"),
        ("--epsilon-start", "1"),
    ] {
        let at = help.find(&format!("      {flag} <")).unwrap_or_else(|| panic!("{flag} missing: {help}"));
        let section = &help[at..];
        let end = section[1..].find("\n      --").map_or(section.len(), |e| e + 1);
        // A default that depends on the house says its common value first.
        let said = |close: &str| section[..end].contains(&format!("[default: {default}{close}"));
        assert!(said("]") || said(";"), "{flag}: {}", &section[..end]);
    }
}

#[test]
fn the_model_learner_writes_a_policy_file_that_every_command_reads() {
    let dir = tempfile::tempdir().unwrap();
    let layout = layout_file(dir.path(), "small.toml", "width = 4\nheight = 3\n[obstacles]\nstay = 0.25\n");
    let (layout, out) = (layout.to_str().unwrap(), dir.path().join("m.sqlite"));
    let summary = train(&out, &["--learner", "model", "--layout", layout]);
    assert!(summary["runs"][0]["eval"]["success"].as_f64().unwrap() > 0.9, "{summary}");
    let conn = Connection::open(&out).unwrap();
    let learner: String = conn.query_row("SELECT learner FROM runs", [], |r| r.get(0)).unwrap();
    assert_eq!(learner, "model");
    let plans = dump(&out, "SELECT episodes FROM plans ORDER BY plan");
    let at = [100, 200, 500, 1000, 2000, 5000, 10_000, 20_000].map(|e| format!("Integer({e})"));
    assert_eq!(plans, at, "plans at 1, 2 and 5 times the powers of ten and at the end");
    // The lazy obstacle's stay rate, read from the counts with plain SQL.
    let stay: f64 = conn
        .query_row(
            "SELECT sum(stay) / sum(stay + up + down + left + right) FROM model_counts WHERE picture > 0",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert!((stay - 0.25).abs() < 0.01, "{stay}");
    let file = out.to_str().unwrap();
    for args in [vec!["eval", file, "--episodes", "500"], vec!["compare", file, "--episodes", "300"]] {
        succeeds(&args);
    }
    let plot = dir.path().join("versus.png");
    let o = househelper(&["plot", "--versus", file, "--out", plot.to_str().unwrap()]);
    assert!(o.status.success() && plot.exists(), "{}", String::from_utf8_lossy(&o.stderr));
    // Resumed, it goes on counting and plans again at the end.
    succeeds(&["train", "--resume", file, "--episodes", "500", "--quiet"]);
    assert_eq!(dump(&out, "SELECT max(episodes), count(*) FROM plans"), ["Integer(20500)|Integer(9)"]);
    // From a log: the same episodes as the run's own give the same counts.
    let log = dir.path().join("log.jsonl");
    let seed: i64 = conn.query_row("SELECT seed FROM runs", [], |r| r.get(0)).unwrap();
    let seed = (seed as u64).to_string();
    succeeds(&["simulate", "--layout", layout, "--episodes", "20500", "--seed", &seed, "--out", log.to_str().unwrap()]);
    let from_log = dir.path().join("log.sqlite");
    let log = log.to_str().unwrap();
    train_into(&from_log, &["--experience", log, "--layout", layout, "--quiet"]);
    let counts = "SELECT picture, stay, up, down, left, right FROM model_counts ORDER BY picture";
    assert_eq!(dump(&from_log, counts), dump(&out, counts));
    assert_fails(&househelper(&["train", "--experience", log, "--episodes", "5"]), "--episodes");
    assert_fails(&househelper(&["train", "--strict"]), "--experience");
    std::fs::write(dir.path().join("bad.jsonl"), "{\"episode\": 0}\n").unwrap();
    let bad = dir.path().join("bad.jsonl");
    let o = househelper(&["train", "--experience", bad.to_str().unwrap(), "--strict", "--layout", layout]);
    assert_fails(&o, "line 1");
}

#[test]
fn a_log_with_bad_lines_is_learned_without_them_each_named_by_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.jsonl");
    succeeds(&["simulate", "--episodes", "30", "--out", log.to_str().unwrap()]);
    let mut lines: Vec<String> = std::fs::read_to_string(&log).unwrap().lines().map(str::to_owned).collect();
    lines[4] = "{\"episode\": 0, \"step\": 4".to_owned();
    lines[9] = lines[9].replace("\"robot\": [", "\"robot\": [40, ");
    std::fs::write(&log, lines.join("\n") + "\n").unwrap();
    let out = dir.path().join("p.sqlite");
    let o = househelper(&["train", "--experience", log.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("skipped line 5: ") && err.contains("skipped line 10: "), "{err}");
    assert!(err.contains("learning from 30 episode(s)") && err.contains("2 bad line(s) skipped"), "{err}");
    // The summary says what it learned from, without block figures it has none of.
    let summary = String::from_utf8_lossy(&o.stdout);
    let headline = format!("learned from 30 episode(s) of the experience log `{}` on the 9x5 house", log.display());
    assert!(summary.starts_with(&headline), "{summary}");
    assert!(summary.contains("model learner: the experience log's episodes, value iteration"), "{summary}");
    assert!(!summary.contains("random-action") && !summary.contains("last block"), "{summary}");
    assert_fails(&househelper(&["train", "--experience", log.to_str().unwrap(), "--strict"]), "line 5");
}

#[test]
fn a_log_without_a_step_and_an_undiscounted_model_learner_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    let out = dir.path().join("p.sqlite");
    let o = househelper(&["train", "--experience", empty.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_fails(&o, "holds no step of this house");
    // A log of another house: every line bad, named in the refusal.
    let two = dir.path().join("two.jsonl");
    let layout = "crates/core/layouts/two-obstacles.toml";
    let layout = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(layout);
    succeeds(&["simulate", "--layout", layout.to_str().unwrap(), "--episodes", "3", "--out", two.to_str().unwrap()]);
    let o = househelper(&["train", "--experience", two.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_fails(&o, "the first bad one: line 1");
    assert!(!out.exists(), "nothing written");
    let o = househelper(&train_args(&out, &["--learner", "model", "--gamma", "1", "--episodes", "10"]));
    assert_fails(&o, "gamma `1` must be below 1 for the model learner");
}

#[test]
fn a_policy_file_or_a_missing_file_is_no_experience_log() {
    let dir = tempfile::tempdir().unwrap();
    let policy = dir.path().join("p.sqlite");
    train_into(&policy, &["--episodes", "100", "--quiet"]);
    // Refused whole, naming the file, rather than read as lines of bad frames.
    let o = househelper(&["train", "--experience", policy.to_str().unwrap()]);
    assert_fails(&o, &format!("`{}`: not an experience log: it is a SQLite database", policy.display()));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("bad"), "{}", String::from_utf8_lossy(&o.stderr));
    let missing = dir.path().join("missing.jsonl");
    let o = househelper(&["train", "--experience", missing.to_str().unwrap()]);
    assert_fails(&o, &format!("cannot read the experience log `{}`: No such file", missing.display()));
}

#[test]
fn on_a_heading_house_the_model_learner_tests_headings_and_its_file_is_read_by_every_command() {
    // SPEC §10's heading walk: the learner finds that headings change the moves, says
    // so with its statistic, and its file holds the obstacle's heading in its key.
    let dir = tempfile::tempdir().unwrap();
    let heading = "width = 4\nheight = 3\n[obstacles]\nwalk = \"heading\"\nkeep = 0.8\n";
    let layout = layout_file(dir.path(), "heading.toml", heading);
    let (layout, out) = (layout.to_str().unwrap(), dir.path().join("h.sqlite"));
    let summary = train(&out, &["--learner", "model", "--layout", layout]);
    let test = &summary["runs"][0]["heading_test"];
    assert_eq!(test["sees_headings"], true, "{summary}");
    assert!(test["statistic"].as_f64().unwrap() > 100.0 && test["p_value"].as_f64().unwrap() < 1e-6, "{test}");
    let meta = dump(&out, "SELECT value FROM meta WHERE key IN ('walk', 'keep') ORDER BY key");
    assert_eq!(meta, ["Text(\"0.8\")", "Text(\"heading\")"]);
    let headings = dump(&out, "SELECT DISTINCT obstacle_heading FROM policy ORDER BY 1");
    assert_eq!(headings, ["Integer(-1)", "Integer(0)", "Integer(1)", "Integer(2)", "Integer(3)"]);
    let file = out.to_str().unwrap();
    for args in [vec!["eval", file, "--episodes", "500"], vec!["replay", file]] {
        succeeds(&args);
    }
    succeeds(&["train", "--resume", file, "--episodes", "100", "--quiet"]);
    // From a camera's log of cells only: the same moves by picture, fewer by heading
    // (each episode's first move has no heading a frame shows).
    let log = dir.path().join("log.jsonl");
    succeeds(&["simulate", "--layout", layout, "--episodes", "300", "--out", log.to_str().unwrap()]);
    let from_log = dir.path().join("log.sqlite");
    let args = ["train", "--experience", log.to_str().unwrap(), "--layout", layout, "--quiet", "--json"];
    succeeds(&[&args[..], &["--out", from_log.to_str().unwrap()]].concat());
    let total = |table: &str| {
        dump(&from_log, &format!("SELECT sum(stay + up + down + left + right) FROM {table}"))[0]
            .trim_start_matches("Real(")
            .trim_end_matches(')')
            .parse::<f64>()
            .unwrap()
    };
    let (all, headed) = (total("model_counts"), total("model_heading_counts"));
    assert!(headed < all && headed > all - 300.5, "{all} {headed}");
}
