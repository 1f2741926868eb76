//! Parts of a training (`TrainRequest::humans`) merged into one policy file equal the
//! whole training's file, row for row; parts that do not make one whole are refused.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use househelper_core::{House, Humans, LearnerKind, Settings, TrainSpec};
use househelper_store::{Error, OnStop, PolicyFile, Silent, TrainRequest, merge};

fn spec(learner: LearnerKind) -> TrainSpec {
    TrainSpec {
        episodes: 6000,
        seeds: 2,
        eval_episodes: 3000,
        settings: Settings { block: 700, learner, ..Settings::DEFAULT },
        ..TrainSpec::DEFAULT
    }
}

fn train(house: &House, spec: &TrainSpec, humans: Option<Humans>, out: &Path) {
    let request = TrainRequest { humans, out: Some(out.to_owned()), ..TrainRequest::of_spec(house.clone(), spec) };
    let pipeline = request.check().unwrap();
    pipeline.run(&AtomicBool::new(false), &Silent, OnStop::Discard).unwrap();
}

/// A value as SQLite stores it, a REAL by its bits (so that `-0.0` is not `0.0`).
#[derive(Debug, PartialEq)]
enum Cell {
    Null,
    Integer(i64),
    Real(u64),
    Text(Vec<u8>),
    Blob(Vec<u8>),
}

/// Every row of `table`, in key order, value for value (compared without printing
/// them: the Q values are a few hundred thousand rows a file).
fn rows(path: &Path, sql: &str) -> Vec<Vec<Cell>> {
    use rusqlite::types::ValueRef;
    let conn = rusqlite::Connection::open(path).unwrap();
    let mut st = conn.prepare(sql).unwrap();
    let n = st.column_count();
    st.query_map([], |r| {
        Ok((0..n)
            .map(|i| match r.get_ref(i).unwrap() {
                ValueRef::Null => Cell::Null,
                ValueRef::Integer(v) => Cell::Integer(v),
                ValueRef::Real(v) => Cell::Real(v.to_bits()),
                ValueRef::Text(t) => Cell::Text(t.to_vec()),
                ValueRef::Blob(b) => Cell::Blob(b.to_vec()),
            })
            .collect())
    })
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap()
}

/// The tables two files must agree on: every row but the seconds.
const TABLES: [&str; 5] = [
    "SELECT * FROM q_values",
    "SELECT * FROM blocks ORDER BY run_id, block",
    "SELECT run_id, seed, master_seed, config, episodes, steps, interrupted, visited_states, eval_episodes,
            eval_seed, eval_success, eval_collision, eval_empty_handed, eval_timeout, eval_mean_steps,
            is_default, learner, evaluation FROM runs ORDER BY run_id",
    "SELECT * FROM model_counts ORDER BY run_id, picture",
    "SELECT run_id, plan, episodes, observations, sweeps, eval_episodes, success, collision, evaluation
     FROM plans ORDER BY run_id, plan",
];

/// The rows of each of [`TABLES`] in `path`, read once for every file compared with it.
fn tables(path: &Path) -> Vec<Vec<Vec<Cell>>> {
    TABLES.iter().map(|sql| rows(path, sql)).collect()
}

/// `b` agrees with the file whose [`tables`] are `a` on every row but the seconds.
fn same_files(a: &[Vec<Vec<Cell>>], b: &Path) {
    for (sql, x) in TABLES.iter().zip(a) {
        let y = rows(b, sql);
        assert!(*x == y, "{sql}: {} rows against {}", x.len(), y.len());
    }
}

/// The parts of `cuts` (humans `cuts[i]..cuts[i + 1]`), trained and merged.
fn merged(house: &House, spec: &TrainSpec, dir: &Path, cuts: &[u64]) -> PathBuf {
    let free = house.grid().free_cells().len();
    let mut parts = Vec::new();
    for w in cuts.windows(2) {
        let path = dir.join(format!("part-{}-{}.sqlite", cuts.len() - 1, w[0]));
        train(house, spec, Some(Humans::from_indices(free, w[0]..w[1]).unwrap()), &path);
        parts.push(path);
    }
    let out = dir.join(format!("merged-{}.sqlite", cuts.len() - 1));
    let m = merge(&parts, &out, false).unwrap();
    assert_eq!((m.parts, m.runs), (cuts.len() - 1, spec.seeds as usize));
    out
}

/// A house with a table: `width` x `height` (5x3: 43,904 states; 6x4: 304,175), a
/// fraction of the default house's 1.6 million, whose dense tables each part allocates,
/// fills and writes (and a model run plans, its 3 million rows read and compared). The
/// default house is merged in `a_part_that_played_no_evaluation_episode_merges`.
fn small_house(width: u32, height: u32) -> House {
    let table = format!("[[furniture]]\nname = \"table\"\ncells = [[{}, {}]]\n", width - 1, height - 1);
    House::from_toml(&format!("width = {width}\nheight = {height}\n{table}")).unwrap()
}

#[test]
fn parts_merged_equal_the_whole_training() {
    // 23 free cells; the second of the two runs is the better one (as in the default
    // house), so a merge that kept the first as the default would differ.
    let house = small_house(6, 4);
    let dir = tempfile::tempdir().unwrap();
    let spec = spec(LearnerKind::Q);
    let whole = dir.path().join("whole.sqlite");
    train(&house, &spec, None, &whole);
    let whole = tables(&whole);
    // Two parts, three uneven ones, and one a human.
    for cuts in [vec![0, 11, 23], vec![0, 4, 14, 23], (0..=23).collect()] {
        let out = merged(&house, &spec, dir.path(), &cuts);
        same_files(&whole, &out);
        assert!(PolicyFile::open(&out).unwrap().humans().is_none());
    }
}

#[test]
fn model_parts_merged_equal_the_whole_training() {
    // Cut at human 9, the first part plans with more sweeps than the second at some
    // plan, so a merge that kept the last part's sweeps in place of the most would
    // differ.
    let house = small_house(5, 3);
    let dir = tempfile::tempdir().unwrap();
    let spec = TrainSpec { episodes: 300, seeds: 1, ..spec(LearnerKind::Model) };
    let whole = dir.path().join("whole.sqlite");
    train(&house, &spec, None, &whole);
    let out = merged(&house, &spec, dir.path(), &[0, 9, 14]);
    same_files(&tables(&whole), &out);
    let plans = rows(&out, "SELECT count(*) FROM plans");
    assert_eq!(plans, [[Cell::Integer(3)]], "plans after 100, 200 and 300 episodes");
}

#[test]
fn parts_that_are_not_one_whole_are_refused_by_name() {
    let house = House::default();
    let dir = tempfile::tempdir().unwrap();
    let spec = TrainSpec { episodes: 500, seeds: 1, eval_episodes: 100, ..spec(LearnerKind::Q) };
    let part = |name: &str, from: u64, to: u64, spec: &TrainSpec| {
        let path = dir.path().join(name);
        train(&house, spec, Some(Humans::from_indices(33, from..to).unwrap()), &path);
        path
    };
    let a = part("a.sqlite", 0, 20, &spec);
    let b = part("b.sqlite", 20, 33, &spec);
    let overlap = part("overlap.sqlite", 15, 33, &spec);
    let foreign = part("foreign.sqlite", 20, 33, &TrainSpec { seed: 2, ..spec });
    let out = dir.path().join("out.sqlite");
    let refused = |parts: &[&PathBuf]| {
        let parts: Vec<PathBuf> = parts.iter().map(|p| (*p).clone()).collect();
        let err = merge(&parts, &out, false).unwrap_err();
        assert!(matches!(err, Error::Merge(_)), "{err}");
        assert!(!out.exists(), "nothing is written");
        err.to_string()
    };
    assert!(refused(&[&a]).contains("humans 20-32 are in no part"), "{}", refused(&[&a]));
    let repeated = refused(&[&a, &overlap]);
    assert!(
        repeated.contains("overlap.sqlite` repeats humans 15-19 of `") && repeated.contains("a.sqlite"),
        "{repeated}"
    );
    let other = refused(&[&a, &foreign]);
    assert!(other.contains("foreign.sqlite` is a part of another training") && other.contains("seeds"), "{other}");
    let twice = refused(&[&a, &a, &b]);
    assert!(twice.contains("a.sqlite` is given twice"), "{twice}");
    let one = refused(&[&a, &part("most.sqlite", 20, 32, &spec)]);
    assert!(one.ends_with("human 32 is in no part (the house has 33 free cells)"), "{one}");
    let err = merge(&[a.clone(), b.clone()], &a, true).unwrap_err().to_string();
    assert!(err.contains("the output `") && err.contains("a.sqlite` is one of the parts"), "{err}");
    // Parts whose rows and counts disagree (their humans' lists changed by hand) leave
    // an existing output as it was.
    let (ta, tb) = (dir.path().join("ta.sqlite"), dir.path().join("tb.sqlite"));
    std::fs::copy(&a, &ta).unwrap();
    std::fs::copy(&b, &tb).unwrap();
    for (path, humans) in [(&ta, "0-18"), (&tb, "19-32")] {
        let db = rusqlite::Connection::open(path).unwrap();
        db.execute("UPDATE meta SET value = ?1 WHERE key = 'humans'", [humans]).unwrap();
    }
    let keep = dir.path().join("keep.sqlite");
    std::fs::write(&keep, b"").unwrap();
    merge(&[a.clone(), b.clone()], &keep, true).unwrap_err(); // not a policy file: refused
    merge(&[a.clone(), b.clone()], &out, false).unwrap();
    let before = std::fs::read(&out).unwrap();
    let err = merge(&[ta, tb], &out, true).unwrap_err().to_string();
    assert!(err.contains("rows of their humans but count"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), before, "the output is untouched");
    std::fs::remove_file(&out).unwrap();
    // A part is not a policy file until merged.
    let err = PolicyFile::open(&a).unwrap_err().to_string();
    assert!(err.contains("is a part of a training (humans 0-19)") && err.contains("househelper merge"), "{err}");
    merge(&[a, b], &out, false).unwrap();
    assert!(PolicyFile::open(&out).is_ok());
}

#[test]
fn a_part_that_played_no_evaluation_episode_merges() {
    // One evaluation episode: one of the two parts plays it, the other none.
    let house = House::default();
    let dir = tempfile::tempdir().unwrap();
    let spec = TrainSpec { episodes: 300, seeds: 1, eval_episodes: 1, ..spec(LearnerKind::Q) };
    let whole = dir.path().join("whole.sqlite");
    train(&house, &spec, None, &whole);
    let out = merged(&house, &spec, dir.path(), &[0, 1, 33]);
    same_files(&tables(&whole), &out);
}

#[test]
fn a_part_is_loaded_alone_and_in_memory_for_its_parts() {
    let house = House::default();
    let dir = tempfile::tempdir().unwrap();
    let spec = TrainSpec { episodes: 3000, seeds: 1, ..spec(LearnerKind::Q) };
    let whole = dir.path().join("whole.sqlite");
    train(&house, &spec, None, &whole);
    let file = PolicyFile::open(&whole).unwrap();
    let all = file.q_table(0).unwrap();
    let some = Humans::parse(&house, "3,7-8").unwrap();
    let part = file.q_table_of(0, &some).unwrap();
    let per = house.states().count() / 33;
    for s in 0..house.states().count() as u32 {
        let loaded = some.contains(s / per as u32);
        assert_eq!(part.row(s), if loaded { all.row(s) } else { &[0.0; 4] }, "state {s}");
        assert_eq!(part.is_visited(s), loaded && all.is_visited(s));
    }
    // The memory guard counts the parts learned.
    let one = Humans::from_indices(33, [0]).unwrap();
    let bytes = househelper_core::training_bytes(&house, 1, LearnerKind::Q, Some(&one));
    let whole_bytes = househelper_core::training_bytes(&house, 1, LearnerKind::Q, None);
    // Its tables are a 33rd of the whole's; a batch of drawn starts is the same.
    let batch = househelper_core::BATCH * 32;
    assert_eq!((bytes - batch) * 33, (whole_bytes - batch).div_ceil(33) * 33, "{bytes} of {whole_bytes}");
    let tight = TrainSpec { max_memory: Some(bytes), ..spec };
    let request = TrainRequest::of_spec(house.clone(), &tight);
    assert!(TrainRequest { humans: Some(one.clone()), ..request.clone() }.check().is_ok());
    let err = request.check().err().unwrap().to_string();
    assert!(err.contains("more than the memory limit"), "{err}");
}
