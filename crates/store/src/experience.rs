//! Writing an experience log of simulated episodes (core's `simulate` and `frame_line`,
//! one JSON line a frame) into a temporary file next to the target, then one rename:
//! the one writer of `househelper simulate` and Python's `simulate`.

use std::io::{BufRead as _, BufReader, BufWriter, Read as _, Write as _};
use std::ops::Range;
use std::path::Path;

use househelper_core::{Controller, House, StartDistribution, frame_line, simulate};

use crate::write::{check_output_replacing, folder_of, temporary_in};
use crate::{Error, Result};

/// What an experience log's episodes are: played by `controller` in `house` from
/// `start`, at most `max_steps` steps each, episode `e` of `episodes` seeded from
/// `(seed, e)` (see [`househelper_core::simulate`]).
#[derive(Debug, Clone, Copy)]
pub struct Simulation<'a, 'q> {
    /// The house.
    pub house: &'a House,
    /// Who acts.
    pub controller: &'a Controller<'q>,
    /// Where episodes start.
    pub start: StartDistribution,
    /// Steps before an episode is truncated.
    pub max_steps: u32,
    /// The seed of the episodes' starts and generators.
    pub seed: u64,
}

/// What an experience log holds once written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    /// Episodes played.
    pub episodes: u64,
    /// Frames (lines) written.
    pub frames: u64,
}

/// Fails when an experience log could not be written at `path`: `path` is a directory,
/// its folder is missing or not writable, or it exists and `force` is not set or it is not an
/// experience log (an empty file, or one whose first line is a JSON object with the
/// keys `episode` and `step`). [`write_experience`] checks this first; a caller with
/// work to do before writing (solving for `optimal`) can check it sooner.
pub fn check_experience_output(path: &Path, force: bool) -> Result<()> {
    check_output_replacing(path, force, |path| {
        if is_experience_log(path)? {
            Ok(())
        } else {
            Err(Error::Output(format!(
                "`{}` exists and is not an experience log (its first line is not a frame): it is not replaced",
                path.display()
            )))
        }
    })
}

/// Plays the episodes numbered `episodes` of `simulation` and writes their frames at
/// `path` as an experience log, atomically: into a temporary file in the same folder,
/// then renamed, so that a failure leaves no half-written log (and an existing one, to
/// be replaced with `force`, untouched). The log reads back with
/// [`househelper_core::read_experience`] to the same frames.
pub fn write_experience(
    path: &Path,
    simulation: &Simulation<'_, '_>,
    episodes: Range<u64>,
    force: bool,
) -> Result<Written> {
    check_experience_output(path, force)?;
    let dir = folder_of(path);
    let tmp = temporary_in(&dir, ".jsonl.tmp")?;
    let write_error = |source| Error::Io { what: "cannot write the experience log", path: path.to_owned(), source };
    let mut out = BufWriter::new(tmp.as_file());
    let Simulation { house, controller, start, max_steps, seed } = *simulation;
    let mut failure = None;
    let mut written = Written { episodes: 0, frames: 0 };
    // One episode at a time, to stop at the first failure (a full disk).
    for e in episodes {
        simulate(house, controller, start, max_steps, seed, e..e + 1, &mut |episode, step, parts| {
            if failure.is_some() {
                return;
            }
            let mut line = frame_line(house, episode, step, parts);
            line.push('\n');
            match out.write_all(line.as_bytes()) {
                Ok(()) => written.frames += 1,
                Err(e) => failure = Some(e),
            }
        });
        if let Some(e) = failure {
            return Err(write_error(e));
        }
        written.episodes += 1;
    }
    out.flush().map_err(write_error)?;
    drop(out);
    crate::write::publish(tmp, path, &dir, force, "cannot move the new experience log to")?;
    Ok(written)
}

/// Whether the file at `path` is empty or its first line is a JSON object with the keys
/// `episode` and `step` (a frame, if perhaps a bad one): what `--force` may replace.
fn is_experience_log(path: &Path) -> Result<bool> {
    let file =
        std::fs::File::open(path).map_err(|source| Error::Io { what: "cannot read", path: path.to_owned(), source })?;
    let mut first = Vec::new();
    BufReader::new(file.take(1 << 16)).read_until(b'\n', &mut first).map_err(|source| Error::Io {
        what: "cannot read",
        path: path.to_owned(),
        source,
    })?;
    if first.is_empty() {
        return Ok(true);
    }
    let frame = serde_json::from_slice::<serde_json::Value>(&first).ok();
    Ok(frame.is_some_and(|v| v.get("episode").is_some() && v.get("step").is_some()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use househelper_core::{Baseline, read_experience};

    fn random() -> Controller<'static> {
        Controller::Baseline(Baseline::Random)
    }

    /// The episodes `controller` plays on `house` from `start`, `max_steps` steps at
    /// most, seeded `seed`.
    fn episodes<'a>(
        house: &'a House,
        controller: &'a Controller<'static>,
        start: StartDistribution,
        max_steps: u32,
        seed: u64,
    ) -> Simulation<'a, 'static> {
        Simulation { house, controller, start, max_steps, seed }
    }

    #[test]
    fn a_written_log_reads_back_and_is_not_replaced_without_force() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.jsonl");
        let house = House::default();
        let controller = random();
        let sim = episodes(&house, &controller, StartDistribution::Uniform, 100, 3);
        let written = write_experience(&path, &sim, 0..20, false).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(written, Written { episodes: 20, frames: text.lines().count() as u64 });
        let log = read_experience(&house, text.as_bytes(), true).unwrap();
        assert_eq!(log.segments.len(), 20);
        assert_eq!(log.frame_count() as u64, written.frames);
        let err = write_experience(&path, &sim, 0..1, false).unwrap_err();
        assert!(matches!(err, Error::Exists(_)), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "left as it was");
        let again = write_experience(&path, &sim, 0..1, true).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap().lines().count() as u64, again.frames);
        assert_eq!(crate::tests::files_in(dir.path()), ["log.jsonl"], "no temporary file is left");
    }

    #[test]
    fn force_replaces_only_an_experience_log() {
        let dir = tempfile::tempdir().unwrap();
        let house = House::default();
        let controller = random();
        let sim = episodes(&house, &controller, StartDistribution::Layout, 5, 1);
        let other = dir.path().join("policy.sqlite");
        std::fs::write(&other, b"SQLite format 3\0...").unwrap();
        let err = write_experience(&other, &sim, 0..1, true).unwrap_err();
        assert!(err.to_string().contains("is not an experience log"), "{err}");
        assert_eq!(std::fs::read(&other).unwrap(), b"SQLite format 3\0...");
        let empty = dir.path().join("empty.jsonl");
        std::fs::write(&empty, b"").unwrap();
        assert!(write_experience(&empty, &sim, 0..1, true).is_ok());
        let err = write_experience(dir.path(), &sim, 0..1, true).unwrap_err();
        assert!(err.to_string().contains("is a directory"), "{err}");
        let err = write_experience(&dir.path().join("no/such/log.jsonl"), &sim, 0..1, false).unwrap_err();
        assert!(err.to_string().contains("does not exist"), "{err}");
    }
}
