//! A policy planned on demand end to end: `train --on-demand`, `plan` of slices it
//! lacks, `eval` of it, and bad input that changes nothing.

use crate::cli::{assert_fails, househelper};

#[test]
fn plan_adds_slices_and_bad_cells_leave_the_file_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let layout = dir.path().join("small.toml");
    std::fs::write(&layout, "width = 5\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[4, 2]]\n").unwrap();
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
    let o = househelper(&["plan", out_s, "--all", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(all["phases"].as_u64(), Some(14 * 14 + 14), "{all}");
    // Take one slice out (human (0,0), ball (3,1)), as a file of fewer slices would be.
    let conn = rusqlite::Connection::open(&out).unwrap();
    let cut = "human_x = 0 AND human_y = 0 AND ball_x IS 3 AND ball_y IS 1";
    conn.execute_batch(&format!(
        "DELETE FROM q_values WHERE {cut}; DELETE FROM slices WHERE {cut}; \
         UPDATE runs SET visited_states = (SELECT count(*) FROM q_values);"
    ))
    .unwrap();
    drop(conn);
    let before = std::fs::read(&out).unwrap();
    for (args, message) in [
        (&["--humans", "0,0", "--balls", "4,2"][..], ""),
        (&["--humans", "0,0", "--balls", "9,1"], "--balls: ball cell `(9,1)` is outside the 5x3 house"),
        (&["--humans", "4,2", "--balls", "3,1"], "--humans: cell (4,2) is on furniture `table`, not a free cell"),
        (&["--humans", "3,1", "--balls", "3,1"], "is on the human's cell"),
        (&["--humans", "0,0", "--balls", "3,1", "--max-memory", "1K"], "the slice cache of a policy planned on demand"),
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
    let o = househelper(&["plan", out_s, "--humans", "0,0", "--balls", "3,1", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let done: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((done["phases_added"].as_u64(), done["phases_present"].as_u64()), (Some(1), Some(1)), "{done}");
    let conn = rusqlite::Connection::open(&out).unwrap();
    let rows: i64 = conn.query_row(&format!("SELECT count(*) FROM q_values WHERE {cut}"), [], |r| r.get(0)).unwrap();
    let check: String = conn.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert!(rows > 0 && check == "ok", "{rows} {check}");
    // eval of it samples, every slice read from the file, none planned.
    let o = househelper(&["eval", out_s, "--episodes", "500", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((e["phases_planned"].as_u64(), e["exact"].is_null()), (Some(0), true), "{e}");
    assert!(e["success"].as_f64().unwrap() > 0.5, "{e}");
}

#[test]
fn a_heading_house_is_planned_on_demand_and_sql_keys_its_rows_by_heading() {
    // SPEC §10's heading walk: trained on demand, every slice added by `plan`, each
    // row keyed by the obstacle's heading; `eval` then reads every slice.
    let dir = tempfile::tempdir().unwrap();
    let layout = dir.path().join("heading.toml");
    std::fs::write(&layout, "width = 4\nheight = 2\n[obstacles]\nwalk = \"heading\"\nkeep = 0.8\n").unwrap();
    let out = dir.path().join("h.sqlite");
    let (layout, out_s) = (layout.to_str().unwrap(), out.to_str().unwrap());
    let train = ["train", "--learner", "model", "--on-demand", "--episodes", "500", "--eval-episodes", "30"];
    let o = househelper(&[&train[..], &["--layout", layout, "--out", out_s, "--json"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = househelper(&["plan", out_s, "--all", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(all["phases"].as_u64(), Some(8 * 7 + 8), "{all}");
    let conn = rusqlite::Connection::open(&out).unwrap();
    let (headings, rows): (i64, i64) = conn
        .query_row("SELECT count(DISTINCT obstacle_heading), count(*) FROM policy", [], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap();
    assert_eq!((headings, rows.cast_unsigned()), (5, all["rows"].as_u64().unwrap()));
    let o = househelper(&["eval", out_s, "--episodes", "300", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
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
    let o = househelper(&[&train[..], &["--layout", layout, "--out", out_s, "--json"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trained: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let success = trained["runs"][0]["eval"]["success"].as_f64().unwrap_or_else(|| panic!("{trained}"));
    assert!(success > 0.8, "{trained}");
    let o = househelper(&["plan", out_s, "--all", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let all: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(all["phases"].as_u64(), Some(8 * 7 + 8), "{all}");
    let conn = rusqlite::Connection::open(&out).unwrap();
    crate::goal::assert_the_view_keys_headings_and_no_destination(&conn);
    let (headings, rows): (i64, i64) = conn
        .query_row("SELECT count(DISTINCT obstacle_heading), count(*) FROM policy", [], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap();
    assert_eq!((headings, rows.cast_unsigned()), (5, all["rows"].as_u64().unwrap()));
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
    let o = househelper(&["eval", out_s, "--episodes", "300", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["phases_planned"].as_u64(), Some(0), "{e}");
    assert!(e["success"].as_f64().unwrap() > 0.8, "{e}");
}
