//! The bad-input corpus: every case of `tests/corpus/cases.toml` is run, against the
//! real binary or the policy-file reader, and must fail cleanly: the expected exit
//! code, a message naming the problem, no panic, and no file changed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use househelper_store::PolicyFile;
use rand::{RngExt as _, SeedableRng as _};
use serde::Deserialize;

/// The manifest: one `[[case]]` table per bad input.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    case: Vec<Case>,
}

/// One bad input and what must happen (see the header of `cases.toml`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    #[serde(default)]
    args: Vec<String>,
    reader: Option<Reader>,
    run: Option<u32>,
    input: Option<String>,
    policy: Option<Fixture>,
    sql: Option<String>,
    truncate: Option<u64>,
    exit: Option<i32>,
    expect: Vec<String>,
}

/// A call of the policy-file reader.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Reader {
    Open,
    QTable,
    Blocks,
    LoadRun,
}

/// A generated policy-file input (binary files are made here, not committed).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Fixture {
    /// A valid small policy file written by `househelper train` (2 runs).
    Trained,
    /// A file of 0 bytes.
    Empty,
    /// 64 KiB of seeded random bytes.
    Random,
    /// The SQLite header followed by random bytes.
    SqliteHeader,
    /// A new, empty SQLite database (another program's, once `sql` has run).
    Foreign,
}

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus")
}

fn manifest() -> Manifest {
    let text = std::fs::read_to_string(corpus_dir().join("cases.toml")).expect("tests/corpus/cases.toml");
    toml::from_str(&text).expect("the corpus manifest parses")
}

/// The valid small policy file the `trained` fixture copies, made once per test run.
fn trained_policy() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("corpus");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("trained.sqlite");
        let _ = std::fs::remove_file(&path);
        let o = Command::new(env!("CARGO_BIN_EXE_househelper"))
            .args(["train", "--episodes", "3000", "--eval-episodes", "200", "--seeds", "2", "--block", "1000"])
            .args(["--quiet", "--out"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        path
    })
}

/// A folder this process cannot create files in. Root ignores permission bits, so
/// there it is `/sys`, which refuses new files to everyone.
fn readonly_dir() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("corpus-readonly");
        std::fs::create_dir_all(&dir).unwrap();
        set_mode(&dir, 0o555);
        let probe = dir.join("probe");
        if std::fs::write(&probe, b"").is_ok() {
            std::fs::remove_file(&probe).unwrap();
            return PathBuf::from("/sys");
        }
        dir
    })
}

#[cfg(unix)]
fn set_mode(path: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
}

#[cfg(not(unix))]
fn set_mode(_: &Path, _: u32) {}

/// Writes the case's input into `scratch` and returns its path.
fn write_input(case: &Case, scratch: &Path) -> Option<PathBuf> {
    if let Some(input) = &case.input {
        let from = corpus_dir().join(input);
        let to = scratch.join(from.file_name().unwrap());
        std::fs::copy(&from, &to).unwrap_or_else(|e| panic!("{}: {e}", from.display()));
        return Some(to);
    }
    let fixture = case.policy?;
    let path = scratch.join("policy.sqlite");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut random = |n: usize| (0..n).map(|_| rng.random::<u8>()).collect::<Vec<u8>>();
    let bytes = match fixture {
        Fixture::Trained => std::fs::read(trained_policy()).unwrap(),
        // SQLite makes a 0-byte file a database on first write: `foreign` is what the
        // case's `sql` makes of it.
        Fixture::Empty | Fixture::Foreign => Vec::new(),
        Fixture::Random => random(65536),
        Fixture::SqliteHeader => [b"SQLite format 3\0".as_slice(), &random(65520)].concat(),
    };
    std::fs::write(&path, bytes).unwrap();
    if let Some(sql) = &case.sql {
        let conn = rusqlite::Connection::open(&path).unwrap();
        // Damage is the point: the file's own foreign keys must not stop it.
        conn.execute_batch("PRAGMA foreign_keys = OFF").unwrap();
        conn.execute_batch(sql).unwrap_or_else(|e| panic!("case {}: its sql fails: {e}", case.name));
    }
    if let Some(len) = case.truncate {
        std::fs::File::options().write(true).open(&path).unwrap().set_len(len).unwrap();
    }
    Some(path)
}

/// Every file under `dir` with its bytes (a folder that cannot be read is skipped).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut todo = vec![dir.to_owned()];
    while let Some(d) = todo.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.is_dir() {
                todo.push(path);
            } else {
                files.insert(path.clone(), std::fs::read(&path).unwrap_or_default());
            }
        }
    }
    files
}

/// Runs one case; `Err` says how it broke its promise.
fn run_case(case: &Case) -> Result<(), String> {
    let scratch = tempfile::tempdir().unwrap();
    let input = write_input(case, scratch.path());
    let before = snapshot(scratch.path());
    let message = match case.reader {
        Some(reader) => read_policy(case, reader, input.as_deref().expect("a reader case has a policy"))?,
        None => run_cli(case, scratch.path(), input.as_deref())?,
    };
    for want in &case.expect {
        if !message.contains(want.as_str()) {
            return Err(format!("the message lacks {want:?}: {message}"));
        }
    }
    if message.contains("panicked at") {
        return Err(format!("it panicked: {message}"));
    }
    let after = snapshot(scratch.path());
    if after != before {
        let changed: Vec<_> = before
            .keys()
            .chain(after.keys())
            .filter(|p| before.get(*p) != after.get(*p))
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        return Err(format!("files changed or appeared: {changed:?}"));
    }
    Ok(())
}

/// Runs the binary in `scratch`; returns its stderr once the exit code is checked.
fn run_cli(case: &Case, scratch: &Path, input: Option<&Path>) -> Result<String, String> {
    let text = |p: &Path| p.to_str().unwrap().to_owned();
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| {
            a.replace("{input}", &input.map(text).unwrap_or_default())
                .replace("{scratch}", &text(scratch))
                .replace("{missing}", &text(&scratch.join("missing")))
                .replace("{readonly}", &text(readonly_dir()))
        })
        .collect();
    let o = Command::new(env!("CARGO_BIN_EXE_househelper")).args(&args).current_dir(scratch).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let want = case.exit.unwrap_or(1);
    if o.status.code() != Some(want) {
        return Err(format!("exit {:?}, expected {want}; stderr: {stderr}", o.status.code()));
    }
    Ok(stderr)
}

/// Calls the reader; returns its error message.
fn read_policy(case: &Case, reader: Reader, path: &Path) -> Result<String, String> {
    let call = || -> househelper_store::Result<()> {
        let file = PolicyFile::open(path)?;
        let run = case.run.unwrap_or_else(|| file.default_run().run_id);
        match reader {
            Reader::Open => {}
            Reader::QTable => drop(file.q_table(run)?),
            Reader::Blocks => drop(file.blocks(run)?),
            Reader::LoadRun => drop(file.load_run(run)?),
        }
        Ok(())
    };
    match std::panic::catch_unwind(call) {
        Ok(Ok(())) => Err("the reader accepted it".to_owned()),
        Ok(Err(e)) => Ok(e.to_string()),
        Err(_) => Err("the reader panicked at it".to_owned()),
    }
}

#[test]
fn every_bad_input_fails_cleanly() {
    let manifest = manifest();
    let mut names = std::collections::BTreeSet::new();
    for case in &manifest.case {
        assert!(names.insert(case.name.as_str()), "case name `{}` is used twice", case.name);
        assert!(!case.expect.is_empty(), "case `{}` expects no message", case.name);
        assert!(case.reader.is_some() == case.args.is_empty(), "case `{}` needs args or a reader", case.name);
    }
    assert!(manifest.case.len() >= 40, "{} cases", manifest.case.len());
    let failures: Vec<String> =
        manifest.case.iter().filter_map(|c| run_case(c).err().map(|e| format!("{}: {e}", c.name))).collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        manifest.case.len(),
        failures.join("\n")
    );
}

/// The trained fixture itself is a good file: each reader case fails because of its
/// corruption, not because the base was broken.
#[test]
fn the_trained_fixture_reads_back() {
    let file = PolicyFile::open(trained_policy()).unwrap();
    assert_eq!(file.runs().len(), 2);
    for run in file.runs() {
        let loaded = file.load_run(run.run_id).unwrap();
        assert_eq!(loaded.q.visited() as u64, run.visited_states);
    }
}
