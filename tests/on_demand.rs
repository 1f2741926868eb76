//! A policy planned on demand end to end: `train --on-demand`, `plan` of slices it
//! lacks, `eval` of it, and bad input that changes nothing.

use crate::common::{assert_fails, files_in, househelper, layout_file, succeeds, train_into};

#[test]
fn plan_adds_slices_and_bad_cells_leave_the_file_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let small = "width = 5\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[4, 2]]\n";
    let layout = layout_file(dir.path(), "small.toml", small);
    let out = dir.path().join("p.sqlite");
    let (layout, out_s) = (layout.to_str().unwrap(), out.to_str().unwrap());
    let train = [
        "train",
        "--learner",
        "model",
        "--on-demand",
        "--episodes",
        "200",
        "--eval-episodes",
        "30",
        "--layout",
        layout,
        "--out",
        out_s,
    ];
    assert!(househelper(&train).status.success());
    // Its 30 evaluation episodes planned some slices; `plan --all` adds the others.
    let o = succeeds(&["plan", out_s, "--all", "--json"]);
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(all["phases"].as_u64(), Some(14 * 14 + 14), "{all}");
    // Take one slice out (human (0,0), ball (3,1)), as a file of fewer slices would be.
    let conn = rusqlite::Connection::open(&out).unwrap();
    let cut = "human_x = 0 AND human_y = 0 AND holding = 0 AND ball_key = 1 * 5 + 3";
    conn.execute_batch(&format!(
        "DELETE FROM phases WHERE {cut}; DELETE FROM slices WHERE {cut}; \
         UPDATE runs SET visited_states = (SELECT sum(rows) FROM slices);"
    ))
    .unwrap();
    drop(conn);
    let before = std::fs::read(&out).unwrap();
    for (args, message) in [
        (&["--humans", "0,0", "--balls", "4,2"][..], ""),
        (&["--humans", "0,0", "--balls", "9,1"], "--balls: ball cell `(9,1)` is outside the 5x3 house"),
        (&["--humans", "4,2", "--balls", "3,1"], "--humans: cell (4,2) is on furniture `table`, not a free cell"),
        (&["--humans", "3,1", "--balls", "3,1"], "is on the human's cell"),
        (
            &["--humans", "0,0", "--balls", "3,1", "--max-memory", "1K"],
            "leaves 0 bytes for a slice cache beside what the process keeps for itself",
        ),
    ] {
        let mut all = vec!["plan", out_s];
        all.extend_from_slice(args);
        let o = househelper(&all);
        if message.is_empty() {
            // The table (4,2) is a ball cell: a slice the file holds, so nothing is written.
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        } else {
            assert_fails(&o, message);
        }
        assert_eq!(std::fs::read(&out).unwrap(), before, "{args:?}");
    }
    let o = succeeds(&["plan", out_s, "--humans", "0,0", "--balls", "3,1", "--json"]);
    let done: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((done["phases_added"].as_u64(), done["phases_present"].as_u64()), (Some(1), Some(1)), "{done}");
    let conn = rusqlite::Connection::open(&out).unwrap();
    let rows: i64 = conn.query_row(&format!("SELECT count(*) FROM phases WHERE {cut}"), [], |r| r.get(0)).unwrap();
    let check: String = conn.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert!(rows == 1 && check == "ok", "{rows} {check}");
    // eval of it samples and evaluates it exactly (the file holds every slice), every
    // slice read from the file, none planned.
    let o = succeeds(&["eval", out_s, "--episodes", "500", "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["phases_planned"].as_u64(), Some(0), "{e}");
    assert!(e["exact"]["success"].as_f64().is_some_and(|x| x > 0.5), "{e}");
    assert!(e["success"].as_f64().unwrap() > 0.5, "{e}");
}

#[test]
fn a_heading_house_is_planned_on_demand_and_sql_keys_its_rows_by_heading() {
    // SPEC §10's heading walk: trained on demand, every slice added by `plan`, each
    // row keyed by the obstacle's heading; `eval` then reads every slice.
    let dir = tempfile::tempdir().unwrap();
    let layout =
        layout_file(dir.path(), "heading.toml", "width = 4\nheight = 2\n[obstacles]\nwalk = \"heading\"\nkeep = 0.8\n");
    let out = dir.path().join("h.sqlite");
    let (layout, out_s) = (layout.to_str().unwrap(), out.to_str().unwrap());
    let train = ["train", "--learner", "model", "--on-demand", "--episodes", "500", "--eval-episodes", "30"];
    succeeds(&[&train[..], &["--layout", layout, "--out", out_s, "--json"]].concat());
    let o = succeeds(&["plan", out_s, "--all", "--json"]);
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(all["phases"].as_u64(), Some(8 * 7 + 8), "{all}");
    let conn = rusqlite::Connection::open(&out).unwrap();
    assert_eq!(phases_and_rows(&conn), (8 * 7 + 8, all["rows"].as_u64().unwrap()));
    let o = succeeds(&["eval", out_s, "--episodes", "300", "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["phases_planned"].as_u64(), Some(0), "{e}");
}

#[test]
fn a_goal_house_is_planned_on_demand_over_what_a_policy_sees() {
    // SPEC §10's goal walk: a slice of a policy is over cells and headings, never a
    // destination (the heading index of the map, `House::policy_house`), played on the
    // goal house through the view. The same slices as the heading house's, keyed alike.
    let dir = tempfile::tempdir().unwrap();
    let layout = dir.path().join("goal.toml");
    let goal =
        "width = 4\nheight = 2\n[obstacles]\nwalk = \"goal\"\ndestinations = [[0, 0], [3, 1]]\nrationality = 2.0\n";
    std::fs::write(&layout, goal).unwrap();
    let out = dir.path().join("g.sqlite");
    let (layout, out_s) = (layout.to_str().unwrap(), out.to_str().unwrap());
    let train = ["train", "--learner", "model", "--on-demand", "--episodes", "2000", "--eval-episodes", "2000"];
    let o = succeeds(&[&train[..], &["--layout", layout, "--out", out_s, "--json"]].concat());
    let trained: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let success = trained["runs"][0]["eval"]["success"].as_f64().unwrap_or_else(|| panic!("{trained}"));
    assert!(success > 0.8, "{trained}");
    let o = succeeds(&["plan", out_s, "--all", "--json"]);
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(all["phases"].as_u64(), Some(8 * 7 + 8), "{all}");
    let conn = rusqlite::Connection::open(&out).unwrap();
    crate::goal::assert_the_view_keys_headings_and_no_destination(&conn);
    assert_eq!(phases_and_rows(&conn), (8 * 7 + 8, all["rows"].as_u64().unwrap()));
    // The heading house of the map has as many live states: the rows hold no destination.
    let heading = dir.path().join("heading.toml");
    std::fs::write(&heading, "width = 4\nheight = 2\n[obstacles]\nwalk = \"heading\"\nkeep = 0.5\n").unwrap();
    let h_out = dir.path().join("h.sqlite");
    let o =
        househelper(&[&train[..], &["--layout", heading.to_str().unwrap(), "--out", h_out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = househelper(&["plan", h_out.to_str().unwrap(), "--all", "--json"]);
    let h_all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(h_all["rows"], all["rows"], "{h_all} {all}");
    // `eval` plays the goal house, each slice read from the file.
    let o = succeeds(&["eval", out_s, "--episodes", "300", "--json"]);
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["phases_planned"].as_u64(), Some(0), "{e}");
    assert!(e["success"].as_f64().unwrap() > 0.8, "{e}");
}

/// The rows of table `phases` and the live states `slices` counts for them (each phase
/// one row of 5 bytes a state: a letter and a 4-byte value).
fn phases_and_rows(conn: &rusqlite::Connection) -> (u64, u64) {
    let (phases, rows, letters, bytes): (i64, i64, i64, i64) = conn
        .query_row(
            "SELECT (SELECT count(*) FROM phases), (SELECT sum(rows) FROM slices), \
             (SELECT sum(length(actions)) FROM phases), (SELECT sum(length(q_best)) FROM phases)",
            [],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)),
        )
        .unwrap();
    assert_eq!(bytes, 4 * letters);
    (phases.cast_unsigned(), rows.cast_unsigned())
}

/// A policy planned on demand of `layout` (its text) trained from 200 episodes, at
/// `dir/p.sqlite`.
fn trained_on_demand(dir: &std::path::Path, layout: &str) -> std::path::PathBuf {
    let toml = dir.join("house.toml");
    std::fs::write(&toml, layout).unwrap();
    let out = dir.join("p.sqlite");
    let args = ["train", "--learner", "model", "--on-demand", "--episodes", "200", "--eval-episodes", "10"];
    succeeds(&[&args[..], &["--layout", toml.to_str().unwrap(), "--out", out.to_str().unwrap()]].concat());
    out
}

/// The phases of table `slices`.
fn slices_in(path: &std::path::Path) -> u64 {
    let conn = rusqlite::Connection::open_with_flags(path, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    conn.busy_timeout(std::time::Duration::from_secs(10)).unwrap();
    conn.query_row("SELECT count(*) FROM slices", [], |r| r.get::<_, i64>(0)).unwrap().cast_unsigned()
}

#[test]
fn two_plans_at_once_on_one_file_keep_every_slice_and_plan_none_twice() {
    // 20 free cells, two obstacles: 380 slices and 20 held phases.
    let dir = tempfile::tempdir().unwrap();
    let path = trained_on_demand(dir.path(), "width = 5\nheight = 4\n[obstacles]\ncount = 2\n");
    let before = slices_in(&path);
    let spawn = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_househelper"))
            .args(["plan", path.to_str().unwrap(), "--all", "--json"])
            .output()
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(spawn);
        let b = s.spawn(spawn);
        (a.join().unwrap().unwrap(), b.join().unwrap().unwrap())
    });
    let json = |o: &std::process::Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (a, b) = (json(&a), json(&b));
    let field = |v: &serde_json::Value, k: &str| v[k].as_u64().unwrap();
    assert_eq!(field(&a, "phases_added") + field(&b, "phases_added"), 400 - before, "{a} {b}");
    // Each phase planned once; a held phase the file held is planned again once by the
    // planner of its human's fetch phases (at most 20).
    let planned = field(&a, "phases_planned") + field(&b, "phases_planned");
    assert!(planned >= 400 - before && planned <= 400 - before + 20, "{a} {b}");
    assert_eq!(slices_in(&path), 400);
    let o = househelper(&["eval", path.to_str().unwrap(), "--episodes", "200", "--no-exact", "--json"]);
    let e = json(&o);
    assert_eq!(e["phases_planned"].as_u64(), Some(0), "every slice read from the file: {e}");
    assert_eq!(files_in(dir.path()), ["house.toml", "p.sqlite"]);
}

#[test]
fn a_killed_plan_keeps_every_slice_it_committed_and_the_next_plan_ends_it_within_its_cap() {
    // 30 free cells, two obstacles: 870 slices and 30 held phases of 13,050 states,
    // 64 KB each, 58 MB in all.
    let dir = tempfile::tempdir().unwrap();
    let path = trained_on_demand(dir.path(), "width = 6\nheight = 5\n[obstacles]\ncount = 2\n");
    let before = slices_in(&path);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_househelper"))
        .args(["plan", path.to_str().unwrap(), "--all"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed once it has committed some slices (a count, not a time, decides).
    let mut seen = before;
    for _ in 0..60_000 {
        seen = slices_in(&path);
        if seen >= before + 20 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    std::process::Command::new("kill").args(["-s", "KILL", &child.id().to_string()]).status().unwrap();
    child.wait().unwrap();
    let kept = slices_in(&path);
    assert!(kept >= seen && kept < 900, "{before} {seen} {kept}: the plan had not ended");
    // Every slice committed reads back whole; no temporary file is left.
    let file = househelper_store::PolicyFile::open(&path).unwrap();
    let listed = file.slices(0).unwrap();
    assert_eq!(listed.len() as u64, kept);
    let mut humans: Vec<u32> = listed.iter().map(|p| p.0).collect();
    humans.dedup();
    for human in humans {
        file.human_phases(0, human, &listed).unwrap();
    }
    drop(file);
    assert!(files_in(dir.path()).iter().all(|f| !f.contains(".tmp")), "{:?}", files_in(dir.path()));
    // The next plan takes over the dead planner's claims and adds the rest, within a
    // cap of 30 MiB at the process's peak (its resident set, as the kernel counts it
    // for a waited child) although the phases it plans take more.
    let o = std::process::Command::new("python3")
        .args([
            "-c",
            "import resource, subprocess, sys; o = subprocess.run(sys.argv[1:], capture_output=True); \
             sys.stdout.buffer.write(o.stdout); sys.stderr.buffer.write(o.stderr); \
             print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); sys.exit(o.returncode)",
            env!("CARGO_BIN_EXE_househelper"),
            "plan",
            path.to_str().unwrap(),
            "--all",
            "--json",
            "--max-memory",
            "30M",
        ])
        .output()
        .expect("python3 runs");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    let done: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((done["phases"].as_u64(), done["phases_added"].as_u64()), (Some(900), Some(900 - kept)), "{done}");
    assert_eq!(files_in(dir.path()), ["house.toml", "p.sqlite"]);
    // What the plan announced it would write, and the peak it kept to.
    let planned: u64 =
        err.split(" bytes) in all").next().unwrap().rsplit('(').next().unwrap().replace(',', "").parse().unwrap();
    let peak_kib: u64 = err.lines().last().unwrap().trim().parse().unwrap();
    assert!(planned > 30 << 20, "the phases planned ({planned} bytes) pass the cap: {err}");
    assert!(peak_kib << 10 <= 30 << 20, "peak {peak_kib} KiB over the cap of 30 MiB");
}

#[test]
fn a_model_training_that_turns_on_demand_says_so_and_its_summary_counts_the_evaluation() {
    // The default house's whole model plan (about 63 MB) passes a 32 MiB limit: the
    // policy is planned on demand, and the command says why.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.sqlite");
    let o =
        train_into(&out, &["--learner", "model", "--episodes", "200", "--eval-episodes", "10", "--max-memory", "32M"]);
    let (err, text) = (String::from_utf8_lossy(&o.stderr), String::from_utf8_lossy(&o.stdout));
    assert!(err.contains("does not fit the memory limit: its policy is planned on demand"), "{err}");
    assert!(text.contains("evaluated in") && text.contains("(planning the slices its episodes met)"), "{text}");
}
