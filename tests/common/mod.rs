//! What the end-to-end tests share: the binary run with arguments, its output, its
//! refusals, and a layout written into a test's folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

pub fn househelper(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_househelper")).args(args).output().expect("the binary runs")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failure: non-zero exit, the message on stderr, no panic.
pub fn assert_fails(o: &Output, message: &str) {
    assert!(!o.status.success(), "expected failure, got {}", stdout(o));
    let err = stderr(o);
    assert!(err.contains(message), "stderr lacks {message:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// The binary run with `args`, which must succeed (else the arguments and its stderr).
pub fn succeeds(args: &[&str]) -> Output {
    let o = househelper(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// The one JSON object a successful run with `args` prints.
pub fn json(args: &[&str]) -> Value {
    serde_json::from_slice(&succeeds(args).stdout).expect("one JSON object")
}

/// The arguments `train <options> --out <out>`.
pub fn train_args<'a>(out: &'a Path, options: &[&'a str]) -> Vec<&'a str> {
    [&["train"], options, &["--out", out.to_str().unwrap()]].concat()
}

/// `train <options> --out <out>`, which must succeed.
pub fn train_into(out: &Path, options: &[&str]) -> Output {
    succeeds(&train_args(out, options))
}

/// The names of the files in `dir`, sorted.
pub fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// The layout `text` written as `name` in `dir`.
pub fn layout_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A test's own folder and the file `make` writes into it, the file's path as the
/// binary takes it; the folder is removed when the first value is dropped.
pub fn in_new_folder(make: impl FnOnce(&Path) -> PathBuf) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = make(dir.path()).to_str().unwrap().to_owned();
    (dir, path)
}

/// `eval --policy <baseline> --layout <layout> <options> --json`: a baseline's
/// evaluation in the house of `layout`.
pub fn eval_baseline(baseline: &str, layout: &str, options: &[&str]) -> Value {
    json(&[&["eval", "--policy", baseline, "--layout", layout], options, &["--json"]].concat())
}
