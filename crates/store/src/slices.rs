//! Adding (human, ball) slices to a policy planned on demand (`househelper plan`,
//! Python's `plan_slices` and `add_slices`): the missing ones planned by its own law
//! and settings and committed into the file one slice at a time ([`SliceWriter`]), so
//! that planners side by side lose nothing and plan nothing twice, and a kill or an
//! error keeps every slice committed before it.

use std::collections::HashSet;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use househelper_core::{PhaseRows, SlicePolicy};
use rayon::prelude::*;

use crate::merge::{RunsDiffer, first_difference};
use crate::read::PolicyFile;
use crate::slice_writer::{Claim, SliceWriter, WAIT};
use crate::write::Phase;
use crate::{Error, Result};

/// What [`plan_slices`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlicesPlanned {
    /// The run whose slices were planned.
    pub run: u32,
    /// Phases planned and added by this call (a slice's fetch phase, and its human's
    /// held phase when the file did not hold it).
    pub added: u64,
    /// Phases asked for that the file held already, or that another planner beside
    /// this one added meanwhile.
    pub present: u64,
    /// Phases this call planned: those it added, and the held phases their fetch
    /// phases were planned against that the file held already (read from a file as Q
    /// rows, a held phase is planned again to plan against).
    pub planned: u64,
    /// Phases the run holds now.
    pub phases: u64,
    /// Its `q_values` rows now.
    pub rows: u64,
}

/// Plans the (human, ball) slices `slices` (free-cell index of the human, ball-cell
/// index of the ball) of run `run` (the default run with `None`) of the policy planned
/// on demand at `path` that it does not hold yet, each with its human's held phase, in
/// a cache of about `budget` bytes, the humans in parallel on the current rayon pool,
/// and commits each slice into the file in its own transaction as soon as it is
/// planned. A phase another planner is planning (table `planning`) is waited for, not
/// planned again; one whose planner died is taken over. When it returns, the file
/// holds every slice asked. Nothing is written when nothing is missing; a read-only
/// file or folder is refused before anything is planned; an error keeps the slices
/// committed before it.
pub fn plan_slices(path: &Path, run: Option<i64>, slices: &[(u32, u32)], budget: u64) -> Result<SlicesPlanned> {
    plan_slices_watched(path, run, slices, budget, &|_| {})
}

/// Where a [`plan_slices_watched`] stands: told once when the phases to plan are known
/// (`added` 0), then after each commit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlanProgress {
    /// Phases the file lacked of those asked (each slice's fetch phase, and its human's
    /// held phase where the file lacked it).
    pub missing: u64,
    /// Phases added so far, by this planner or another beside it.
    pub added: u64,
    /// States a phase.
    pub phase_states: u64,
    /// Bytes a phase adds to the file, about.
    pub phase_bytes: u64,
}

/// [`plan_slices`], telling `watch` where it stands ([`PlanProgress`]). Before anything
/// is planned, a disk without room for the phases missing (their bytes and 64 MiB for
/// SQLite's journal) is refused with the numbers.
pub fn plan_slices_watched(
    path: &Path,
    run: Option<i64>,
    slices: &[(u32, u32)],
    budget: u64,
    watch: &(dyn Fn(PlanProgress) + Sync),
) -> Result<SlicesPlanned> {
    let file = PolicyFile::open(path)?;
    file.on_demand().ok_or_else(|| Error::NotOnDemand(path.to_owned()))?;
    let held = file.index_house().grid().held();
    let chosen = file.run(run)?.run_id;
    let policy = file.slice_planner(chosen, budget)?;
    let mut wanted: Vec<(u32, u32)> = slices.iter().flat_map(|&(h, b)| [(h, b), (h, held)]).collect();
    wanted.sort_unstable();
    wanted.dedup();
    let holds: HashSet<(u32, u32)> = file.slices(chosen)?.into_iter().collect();
    let missing: Vec<(u32, u32)> = wanted.iter().copied().filter(|key| !holds.contains(key)).collect();
    if missing.is_empty() {
        return unchanged(&file, chosen, wanted.len() as u64);
    }
    // A human whose phases in the file are damaged gets none added (the damage
    // named), before anything is written.
    let mut humans: Vec<u32> = missing.iter().map(|p| p.0).collect();
    humans.dedup();
    let listed: Vec<(u32, u32)> = holds.iter().copied().collect();
    for &human in humans.iter().filter(|&&h| listed.iter().any(|p| p.0 == h)) {
        file.human_phases(chosen, human, &listed)?;
    }
    let house = file.index_house();
    let phase_bytes = PhaseRows::bytes(house.states().slice_states()) + PHASE_OVERHEAD;
    check_room(path, missing.len() as u64 * phase_bytes)?;
    let writer = Mutex::new(SliceWriter::open(file.path(), file.index_house(), chosen)?);
    let progress = |added| PlanProgress {
        missing: missing.len() as u64,
        added,
        phase_states: house.states().slice_states() as u64,
        phase_bytes,
    };
    watch(progress(0));
    let added = AtomicU64::new(0);
    let told = |n: u64| watch(progress(added.fetch_add(n, Ordering::Relaxed) + n));
    // In parallel by human (each human's phases on one thread, so that its held phase is
    // planned once): a phase is a function of the law, the settings and the slice
    // alone, the same bits on any thread and in any order of commits.
    let humans: Vec<&[(u32, u32)]> = missing.chunk_by(|a, b| a.0 == b.0).collect();
    let done: Result<Vec<u64>> = humans.par_iter().map(|mine| plan_human(&writer, &policy, mine, &told)).collect();
    // Closed first: the last connection to the file may put it back in rollback mode.
    drop(file);
    finish(writer, done, chosen, wanted.len() as u64, policy.planned())
}

/// Plans and commits the phases `mine` (of one human, the held phase among them when it
/// is missing) that no other planner is planning, then waits for those others are,
/// taking over any whose planner dies. Returns the phases this call added.
fn plan_human(
    writer: &Mutex<SliceWriter>,
    policy: &SlicePolicy,
    mine: &[(u32, u32)],
    told: &(dyn Fn(u64) + Sync),
) -> Result<u64> {
    let lock = || writer.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let human = mine[0].0;
    let held = policy.house().grid().held();
    let mut pending: Vec<(u32, u32)> = mine.to_vec();
    let mut added = 0;
    loop {
        let claims = lock().claim(&pending)?;
        let ours = |c: Claim| pending.iter().zip(&claims).filter(move |p| *p.1 == c).map(|p| *p.0);
        let mut held_ours = ours(Claim::Mine).any(|p| p.1 == held);
        for (_, ball) in ours(Claim::Mine).filter(|p| p.1 != held) {
            // A slice: its fetch phase, with its human's held phase the first time.
            let mut phases: Vec<Phase> = vec![((human, ball), policy.rows(human, ball))];
            if std::mem::take(&mut held_ours) {
                phases.push(((human, held), policy.rows(human, held)));
            }
            let n = lock().commit(&phases)?;
            told(n);
            added += n;
        }
        if held_ours {
            let n = lock().commit(&[((human, held), policy.rows(human, held))])?;
            told(n);
            added += n;
        }
        let busy: Vec<(u32, u32)> = ours(Claim::Busy).collect();
        if busy.is_empty() {
            return Ok(added);
        }
        std::thread::sleep(WAIT);
        pending = busy;
    }
}

/// About the bytes of a row of `phases` and `slices` beside a phase's own.
const PHASE_OVERHEAD: u64 = 256;

/// Room SQLite's journal may take beside the file while a slice is committed.
const JOURNAL_ROOM: u64 = 64 << 20;

/// Refuses to add `bytes` to the file at `path` when its disk has less room than that
/// and [`JOURNAL_ROOM`], naming both (where the room cannot be read, nothing is refused).
fn check_room(path: &Path, bytes: u64) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(stat) = rustix::fs::statvfs(dir) else { return Ok(()) };
    let room = stat.f_bavail.saturating_mul(stat.f_frsize);
    let need = bytes.saturating_add(JOURNAL_ROOM);
    if room < need {
        return Err(Error::Output(format!(
            "cannot plan into `{}`: the phases missing take about {} and its disk has {} free (and {} is kept for \
             SQLite's journal); plan fewer slices (--humans, --balls) or free room",
            path.display(),
            househelper_core::bytes_text(bytes),
            househelper_core::bytes_text(room),
            househelper_core::bytes_text(JOURNAL_ROOM)
        )));
    }
    Ok(())
}

/// What a call that wrote nothing reports: the file's phases and rows as they are.
fn unchanged(file: &PolicyFile, run: u32, present: u64) -> Result<SlicesPlanned> {
    let info = file.run(Some(i64::from(run)))?;
    let phases = file.slices(run)?.len() as u64;
    Ok(SlicesPlanned { run, added: 0, present, planned: 0, phases, rows: info.visited_states })
}

/// Ends a writing whose parts returned `done`: its claims released and the file's
/// journal mode restored either way, then the error returned, or the file's phases and
/// rows counted.
fn finish(
    writer: Mutex<SliceWriter>,
    done: Result<Vec<u64>>,
    run: u32,
    asked: u64,
    planned: u64,
) -> Result<SlicesPlanned> {
    let writer = writer.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    let totals = done.as_ref().map_or(Ok((0, 0)), |_| writer.totals());
    // Claims released and the journal mode restored on an error too.
    let finished = writer.finish();
    let added: u64 = done?.iter().sum();
    let (phases, rows) = totals?;
    finished?;
    Ok(SlicesPlanned { run, added, present: asked.saturating_sub(added), planned, phases, rows })
}

/// Adds to the policy planned on demand at `path` the phases of run `run` (the default
/// run with `None`) that the files `sources` hold and it does not: copies of it in
/// which other processes planned slices (`househelper.distributed.plan_slices` plans
/// them as Ray tasks). Each source must be a copy of the same policy (the same meta,
/// house, law and settings, and the same runs); a phase is the planner's function of
/// those alone, so the file holds what [`plan_slices`] gives for the same slices, bit
/// for bit. Each human's phases are committed in one transaction; nothing is written
/// when nothing is missing, and a source that is not a copy is refused before
/// anything is written.
pub fn add_slices(path: &Path, run: Option<i64>, sources: &[std::path::PathBuf]) -> Result<SlicesPlanned> {
    let file = PolicyFile::open(path)?;
    file.on_demand().ok_or_else(|| Error::NotOnDemand(path.to_owned()))?;
    let chosen = file.run(run)?.run_id;
    let mut known: HashSet<(u32, u32)> = file.slices(chosen)?.into_iter().collect();
    let others = sources
        .iter()
        .map(|source| {
            let other = PolicyFile::open(source)?;
            same_policy(&file, &other)?;
            Ok(other)
        })
        .collect::<Result<Vec<PolicyFile>>>()?;
    let mut writer = None;
    let mut added = 0u64;
    let mut present = 0u64;
    for other in &others {
        let listed = other.slices(chosen)?;
        let mut humans: Vec<u32> = listed.iter().map(|p| p.0).collect();
        humans.dedup();
        for human in humans {
            let mut phases: Vec<Phase> = Vec::new();
            for (ball, rows) in other.human_phases(chosen, human, &listed)? {
                if known.insert((human, ball)) {
                    phases.push(((human, ball), std::sync::Arc::new(rows)));
                } else {
                    present += 1;
                }
            }
            if phases.is_empty() {
                continue;
            }
            let writer = match &mut writer {
                Some(w) => w,
                None => writer.insert(SliceWriter::open(file.path(), file.index_house(), chosen)?),
            };
            added += writer.commit(&phases)?;
        }
    }
    let Some(writer) = writer else { return unchanged(&file, chosen, present) };
    drop(file);
    let (phases, rows) = writer.totals()?;
    writer.finish()?;
    Ok(SlicesPlanned { run: chosen, added, present, planned: 0, phases, rows })
}

/// Refuses `other` unless it is a copy of the policy of `file` (slices aside).
fn same_policy(file: &PolicyFile, other: &PolicyFile) -> Result<()> {
    if other.on_demand().is_none() {
        return Err(Error::NotOnDemand(other.path().to_owned()));
    }
    // Every key but the time each was written.
    let keys = file.meta().keys().chain(other.meta().keys()).filter(|k| *k != "created_at");
    let what = if let Some(key) = keys.into_iter().find(|k| file.meta().get(*k) != other.meta().get(*k)) {
        format!("their `meta.{key}`")
    } else {
        match first_difference(file, other)? {
            None => return Ok(()),
            Some(RunsDiffer::Count) => "their numbers of runs".to_owned(),
            Some(RunsDiffer::Estimates(run)) => format!("the laws of their runs {run}"),
            Some(
                RunsDiffer::Seeds(run)
                | RunsDiffer::Episodes { run, .. }
                | RunsDiffer::Settings(run)
                | RunsDiffer::Evaluations(run),
            ) => format!("their runs {run}"),
        }
    };
    Err(Error::Merge(format!(
        "`{}` is not a copy of the policy `{}`: {what} differ",
        other.path().display(),
        file.path().display()
    )))
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use househelper_core::{House, LearnerKind, Parts, Settings, SlicePolicy, State};

    use super::*;

    /// A small house of two obstacles: 132 (human, ball) slices of 792 states a phase.
    fn small() -> House {
        House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\n").unwrap()
    }

    /// A policy file planned on demand of a model run of `house` that saw nothing yet
    /// (its law the prior), with the slices of `slices` only in it.
    fn with_slices(house: &House, dir: &Path, slices: &[(u32, u32)]) -> PathBuf {
        let config = Settings { learner: LearnerKind::Model, on_demand: true, ..Settings::DEFAULT }.config(300);
        let estimate = househelper_core::Estimate::new();
        let criterion = househelper_core::Criterion::discounted(&config.rewards, config.gamma);
        let until = househelper_core::Until::MODEL;
        let policy = SlicePolicy::new(house, estimate.law(), criterion, until, u64::MAX).unwrap();
        for &(h, b) in slices {
            policy.rows(h, b);
        }
        let mut run = househelper_core::Run::on_demand(1, 0);
        let model =
            househelper_core::ModelState { estimate, plans: Vec::new(), on_demand: Some(std::sync::Arc::new(policy)) };
        run.state = househelper_core::LearnerState::Model(Box::new(model));
        let record = crate::RunRecord {
            run: &run,
            config: &config,
            master_seed: 1,
            evaluation: househelper_core::Evaluation::default(),
            eval_episodes: 0,
            eval_seed: 0,
            is_default: true,
        };
        let out = dir.join("p.sqlite");
        crate::save(&out, house, &[record], false).unwrap();
        out
    }

    /// [`small`] and, in a folder of its own, its file [`with_slices`] of the one slice
    /// (3, 7).
    fn small_file() -> (House, tempfile::TempDir, PathBuf) {
        let house = small();
        let dir = tempfile::tempdir().unwrap();
        let path = with_slices(&house, dir.path(), &[(3, 7)]);
        (house, dir, path)
    }

    #[test]
    fn a_policy_planned_on_demand_holds_what_it_planned_and_plan_adds_the_rest() {
        let house = small();
        let dir = tempfile::tempdir().unwrap();
        let path = with_slices(&house, dir.path(), &[(3, 7), (3, 9), (10, 0)]);
        let file = PolicyFile::open(&path).unwrap();
        let listed = file.slices(0).unwrap();
        // Key order: human (3) is (3,0), human (10) is (2,2).
        assert_eq!(listed, [(10, 0), (10, house.grid().held()), (3, 7), (3, 9), (3, house.grid().held())]);
        // Each phase in the file is the planner's, bit for bit, from the file's law and
        // settings alone.
        let fresh = file.slice_planner(0, u64::MAX).unwrap();
        for &(h, b) in &listed {
            assert_eq!(file.slice_rows(0, h, b).unwrap().unwrap(), *fresh.rows(h, b), "({h}, {b})");
        }
        let loaded = file.slice_policy(0, u64::MAX).unwrap();
        for &(h, b) in &listed {
            assert_eq!(loaded.rows(h, b), fresh.rows(h, b), "({h}, {b})");
        }
        assert_eq!(loaded.planned(), 0, "the file's phases are read when needed, not planned");
        assert!(matches!(file.q_table(0), Err(Error::OnDemand { .. })));
        drop(file);
        // Asked again for a slice it holds: nothing is planned and the file stays as it was.
        let before = std::fs::read(&path).unwrap();
        let (h, b) = *listed.iter().find(|p| p.1 != house.grid().held()).unwrap();
        let done = plan_slices(&path, None, &[(h, b)], u64::MAX).unwrap();
        assert_eq!((done.added, done.present), (0, 2));
        assert_eq!(std::fs::read(&path).unwrap(), before);
        // Every slice planned: the file answers for every situation a whole-table file
        // does, each with the action the planner gives it, in plain SQL too.
        let every: Vec<(u32, u32)> = (0..house.grid().free_cells().len() as u32)
            .flat_map(|h| house.situations().slice_balls(h).map(move |b| (h, b)))
            .collect();
        let done = plan_slices(&path, None, &every, u64::MAX).unwrap();
        assert_eq!((done.added, done.phases), (132 + 12 - 5, 132 + 12));
        let file = PolicyFile::open(&path).unwrap();
        let live = (0..house.states().count() as State)
            .filter(|&s| house.situations().is_live(house.states().parts_of(s)))
            .count();
        assert_eq!(file.runs()[0].visited_states, live as u64);
        let loaded = file.slice_policy(0, u64::MAX).unwrap();
        let conn = rusqlite::Connection::open(&path).unwrap();
        let sql = &file.meta()["action_sql"];
        let mut asked = 0;
        for s in 0..house.states().count() as State {
            let p: Parts = house.states().parts_of(s);
            if house.situations().is_live(p) {
                assert_eq!(loaded.best_action(p), fresh.best_action(p), "state {s}");
                assert_eq!(loaded.value(p).to_bits(), fresh.value(p).to_bits(), "state {s}");
            }
            // Plain SQL on every 11th state (every robot cell, obstacle set and phase
            // comes up: 11 is prime to the index's radices), a query each.
            if s % 11 != 0 {
                continue;
            }
            asked += 1;
            let answer = crate::lookup::sql_action(&conn, sql, &house, p);
            if house.situations().is_live(p) {
                assert_eq!(answer, Ok(Some(i64::from(fresh.best_action(p).id()))), "state {s}");
            } else if p.ball == house.grid().held() || house.situations().slice_balls(p.human).any(|b| b == p.ball) {
                assert_eq!(answer, Ok(None), "state {s}: no step starts");
            } else {
                assert_eq!(answer, Err(()), "state {s}: the ball on the human's cell, in no slice");
            }
        }
        assert_eq!(asked, house.states().count().div_ceil(11), "the query asked of every 11th state");
        // A slice the file lacks has no answer.
        let mut one = house.states().parts_of(0);
        one.human = 5;
        let cut = "DELETE FROM phases WHERE human_x = 1 AND human_y = 1";
        rusqlite::Connection::open(dir.path().join("p.sqlite")).unwrap().execute_batch(cut).unwrap();
        assert_eq!(house.grid().free_cells()[5], househelper_core::Cell::new(1, 1));
        assert_eq!(crate::lookup::sql_action(&conn, sql, &house, one), Err(()));
    }

    #[test]
    fn a_file_whose_law_or_settings_are_missing_is_refused_and_a_bad_plan_changes_nothing() {
        let (house, dir, path) = small_file();
        let before = std::fs::read(&path).unwrap();
        let file = PolicyFile::open(&path).unwrap();
        // A limit that leaves no room for one slice beside the process's reserve.
        let slice = SlicePolicy::slice_bytes(&house);
        let Err(househelper_core::Error::CacheRoom { least, .. }) = househelper_core::check_cache_room(0, slice) else {
            panic!("a limit of 0 holds no slice");
        };
        let too_small = least - 1;
        let err = file.slice_policy(0, too_small).unwrap_err().to_string();
        let least_text = househelper_core::bytes_text(least);
        assert!(err.contains("for a slice cache beside what the process keeps") && err.contains(&least_text), "{err}");
        assert!(file.slice_policy(0, least).is_ok(), "the least limit it names holds a slice");
        drop(file);
        assert!(plan_slices(&path, None, &[(0, 5)], too_small).is_err());
        assert!(plan_slices(&path, Some(7), &[(0, 5)], u64::MAX).unwrap_err().to_string().contains("no run 7"));
        assert_eq!(std::fs::read(&path).unwrap(), before, "nothing written");
        let broken = |name: &str, sql: &str| {
            let copy = dir.path().join(name);
            std::fs::copy(&path, &copy).unwrap();
            rusqlite::Connection::open(&copy).unwrap().execute_batch(sql).unwrap();
            copy
        };
        let no_law = broken("no-law.sqlite", "DELETE FROM model_counts;");
        let err = PolicyFile::open(&no_law).unwrap().slice_policy(0, u64::MAX).unwrap_err().to_string();
        assert!(err.contains("table `model_counts`") && err.contains("0 pictures instead of 16"), "{err}");
        let bad_law = broken("bad-law.sqlite", "UPDATE model_counts SET up = 3 WHERE picture = 0;");
        let err = PolicyFile::open(&bad_law).unwrap().slice_policy(0, u64::MAX).unwrap_err().to_string();
        assert!(err.contains("a move to a closed side"), "{err}");
        // A policy planned on demand of version 6 kept a row a state: refused, saying what to do.
        let old = broken("old.sqlite", "UPDATE meta SET value = '6' WHERE key = 'schema_version';");
        let err = PolicyFile::open(&old).unwrap_err().to_string();
        assert!(err.contains("has schema version 6; this househelper reads versions 5 to 7"), "{err}");
        assert!(
            err.contains("but a policy planned on demand only from version 7 on") && err.contains("train it again")
        );
        let no_rule = broken("no-rule.sqlite", "DELETE FROM meta WHERE key = 'plan_tolerance';");
        let err = PolicyFile::open(&no_rule).unwrap_err().to_string();
        assert!(err.contains("`meta.plan_tolerance` is missing"), "{err}");
        // A damaged phase is found when a decision first needs it: planned again, to the
        // bits the file should have held, and the damage named; `plan` adds nothing to
        // such a file's human and writes nothing.
        let fresh = PolicyFile::open(&path).unwrap().slice_planner(0, u64::MAX).unwrap();
        let phase = "WHERE human_x = 3 AND human_y = 0 AND holding = 0";
        for (name, sql, want) in [
            // 5.0 at state 1 (no value of this task is beyond 1 in size).
            (
                "too-big.sqlite",
                format!(
                    "UPDATE phases SET q_best = CAST(substr(q_best, 1, 4) || X'0000A040' || substr(q_best, 9) AS BLOB) \
                     {phase}"
                ),
                "has the value `5`: no value of this policy is beyond 1.000010 in size",
            ),
            (
                "nan.sqlite",
                format!("UPDATE phases SET q_best = CAST(X'0000C07F' || substr(q_best, 5) AS BLOB) {phase}"),
                "`NaN`",
            ),
            ("short.sqlite", format!("UPDATE phases SET actions = substr(actions, 2) {phase}"), "791 letters"),
            (
                "letter.sqlite",
                format!("UPDATE phases SET actions = 'x' || substr(actions, 2) {phase}"),
                "the letter `x`, not one of `udlr.`",
            ),
            (
                "no-step.sqlite",
                format!("UPDATE phases SET actions = replace(actions, 'u', '.') {phase}"),
                "has the letter `.` but a step starts from it",
            ),
            ("lost.sqlite", format!("DELETE FROM phases {phase}"), "is listed in `slices` but has no row here"),
        ] {
            let copy = broken(name, &sql);
            let policy = PolicyFile::open(&copy).unwrap().slice_policy(0, u64::MAX).unwrap();
            assert_eq!(policy.rows(3, 7), fresh.rows(3, 7), "{name}");
            let err = policy.source_error().unwrap_or_else(|| panic!("{name}: no damage found"));
            assert!(err.contains(want) && err.contains("the phase of human `(3,0)` and ball"), "{name}: {err}");
            let before = std::fs::read(&copy).unwrap();
            let err = plan_slices(&copy, None, &[(3, 9)], u64::MAX).unwrap_err().to_string();
            assert!(err.contains(want), "{name}: {err}");
            assert_eq!(std::fs::read(&copy).unwrap(), before, "{name}");
        }
    }

    /// A small house whose obstacle keeps going the way it went (SPEC §10): 11 free
    /// cells, 121 (human, ball) slices of 605 states a phase.
    fn heading_house() -> House {
        let text = "width = 4\nheight = 3\n[[furniture]]\nname = 't'\ncells = [[3, 2]]\n\
                    [obstacles]\nwalk = \"heading\"\nkeep = 0.8\n";
        House::from_toml(text).unwrap()
    }

    /// A model run of `house` planned on demand from 700 episodes, its evaluation of 200
    /// episodes (which plans the slices it meets) saved at `dir/h.sqlite`.
    fn heading_file(house: &House, dir: &Path) -> (PathBuf, househelper_core::Run) {
        let config = Settings { learner: LearnerKind::Model, on_demand: true, ..Settings::DEFAULT }.config(700);
        let stop = std::sync::atomic::AtomicBool::new(false);
        let runs = househelper_core::train(house, &config, 42, 1, 700, &stop, &|_| {}).unwrap();
        let query = househelper_core::EvalQuery { episodes: 200, ..househelper_core::EvalQuery::of_config(&config) };
        let evaluation = query.run_on_demand(house, runs[0].state.on_demand().unwrap());
        let record = crate::RunRecord {
            run: &runs[0],
            config: &config,
            master_seed: 42,
            evaluation,
            eval_episodes: 200,
            eval_seed: query.seed,
            is_default: true,
        };
        let out = dir.join("h.sqlite");
        crate::save(&out, house, &[record], false).unwrap();
        (out, runs.into_iter().next().unwrap())
    }

    #[test]
    fn a_heading_policy_planned_on_demand_plans_by_its_plan_law_wherever_it_is_planned() {
        let house = heading_house();
        let dir = tempfile::tempdir().unwrap();
        let (path, run) = heading_file(&house, dir.path());
        // Training planned with the law its whole-table plan uses: by (picture, heading).
        let estimate = run.state.estimate().unwrap();
        let trained = run.state.on_demand().unwrap();
        assert!(estimate.heading_test().unwrap().headings_matter());
        assert!(matches!(trained.law(), househelper_core::PlanLaw::Heading(_)), "{:?}", estimate.heading_test());
        assert_eq!(trained.law(), &estimate.plan_law());
        // The file rebuilds that law from its counts: the phases training planned, read
        // back and planned again from the file, are the same bits.
        let file = PolicyFile::open(&path).unwrap();
        let fresh = file.slice_planner(0, u64::MAX).unwrap();
        assert_eq!(fresh.law(), trained.law());
        // The file lists them in the key's order (`human_x` first), the cache by index.
        let mut listed = file.slices(0).unwrap();
        listed.sort_unstable();
        assert!(listed.len() > 20 && listed.len() == trained.cached().len(), "{} phases", listed.len());
        for ((key, rows), &(h, b)) in trained.cached().iter().zip(&listed) {
            assert_eq!(*key, (h, b));
            assert_eq!(file.slice_rows(0, h, b).unwrap().as_ref(), Some(&**rows), "({h}, {b})");
            assert_eq!(fresh.rows(h, b), *rows, "({h}, {b}) planned from the file");
        }
        drop(file);
        // `plan --all`: every slice, each the training law's.
        let every: Vec<(u32, u32)> = (0..house.grid().free_cells().len() as u32)
            .flat_map(|h| house.situations().slice_balls(h).map(move |b| (h, b)))
            .collect();
        let done = plan_slices(&path, None, &every, u64::MAX).unwrap();
        assert_eq!(done.phases, 121 + 11);
        let file = PolicyFile::open(&path).unwrap();
        let loaded = file.slice_policy(0, u64::MAX).unwrap();
        // Plain SQL (`meta.action_sql`) answers each situation by the obstacle's heading
        // too, as the policy does, and some moves differ by the heading alone.
        let conn = rusqlite::Connection::open(&path).unwrap();
        let sql = &file.meta()["action_sql"];
        let mut asked = 0;
        let mut by_cells = std::collections::HashMap::<Vec<u32>, std::collections::HashSet<i64>>::new();
        for s in 0..house.states().count() as State {
            let p: Parts = house.states().parts_of(s);
            if house.situations().is_live(p) {
                let action = trained.best_action(p);
                assert_eq!(loaded.best_action(p), action, "state {s}");
                // Plain SQL on every 7th state, a query each (7 is prime to the radices).
                if s % 7 == 0 {
                    let answer = crate::lookup::sql_action(&conn, sql, &house, p);
                    assert_eq!(answer, Ok(Some(i64::from(action.id()))), "state {s}");
                    asked += 1;
                }
                let cells = house
                    .situations()
                    .situation(p)
                    .obstacles
                    .cells()
                    .iter()
                    .map(|c| c.y * 10 + c.x)
                    .collect::<Vec<_>>();
                let key = [vec![p.robot, p.human, p.ball], cells].concat();
                by_cells.entry(key).or_default().insert(i64::from(action.id()));
            }
        }
        assert_eq!(loaded.planned(), 0);
        assert!(asked > 5000, "the query asked of {asked} live states");
        assert!(by_cells.values().any(|a| a.len() > 1), "no move depends on the heading");
    }

    #[test]
    fn a_heading_file_whose_heading_counts_are_missing_or_disagree_is_refused_naming_them() {
        let house = heading_house();
        let dir = tempfile::tempdir().unwrap();
        let (path, _) = heading_file(&house, dir.path());
        let broken = |name: &str, sql: &str| {
            let copy = dir.path().join(name);
            std::fs::copy(&path, &copy).unwrap();
            rusqlite::Connection::open(&copy).unwrap().execute_batch(sql).unwrap();
            (copy.clone(), std::fs::read(&copy).unwrap())
        };
        let cases = [
            ("no-headings.sqlite", "DELETE FROM model_heading_counts;", "`model_heading_counts`): it is missing"),
            (
                "more-headings.sqlite",
                "UPDATE model_heading_counts SET up = up + 5 WHERE picture = 15 AND heading = 0;",
                "(picture 15 counts",
            ),
            ("no-cells.sqlite", "DELETE FROM model_cell_counts;", "`model_ambiguous_moves` disagree (picture"),
            (
                "moved-cells.sqlite",
                "UPDATE model_cell_counts SET up = up + 1 WHERE (cell_x, cell_y, picture, heading) = \
                 (SELECT cell_x, cell_y, picture, heading FROM model_cell_counts WHERE up > 0 LIMIT 1);",
                "but its cells",
            ),
            ("no-table.sqlite", "DROP TABLE model_heading_counts;", "table `model_heading_counts` is unreadable"),
        ];
        for (name, sql, want) in cases {
            let (copy, before) = broken(name, sql);
            // The file opens (its law is read when a slice is to be planned) and is
            // refused then, naming the table; `plan` writes nothing.
            let err = PolicyFile::open(&copy).unwrap().slice_planner(0, u64::MAX).unwrap_err().to_string();
            assert!(err.contains(want) && err.contains(name), "{name}: {err}");
            let err = plan_slices(&copy, None, &[(0, 5)], u64::MAX).unwrap_err().to_string();
            assert!(err.contains(want), "{name}: {err}");
            assert_eq!(std::fs::read(&copy).unwrap(), before, "{name}: nothing written");
            let err = add_slices(&path, None, &[copy]).unwrap_err().to_string();
            assert!(err.contains(want), "{name}: {err}");
        }
    }

    /// Every row of every table of a policy file, the time it was written aside.
    fn contents(path: &Path) -> Vec<String> {
        let conn = rusqlite::Connection::open(path).unwrap();
        let tables: Vec<String> = conn
            .prepare("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        let mut rows = Vec::new();
        for table in tables {
            let only = if table == "meta" { " WHERE key != 'created_at'" } else { "" };
            let mut st = conn.prepare(&format!("SELECT * FROM {table}{only}")).unwrap();
            let n = st.column_count();
            let read = st
                .query_map([], |r| {
                    Ok((0..n).map(|i| format!("{:?}", r.get_ref(i).unwrap())).collect::<Vec<_>>().join("|"))
                })
                .unwrap();
            rows.extend(read.map(|row| format!("{table}: {}", row.unwrap())));
        }
        assert!(rows.len() > 100, "{} rows", rows.len());
        // Table `phases` keeps rows in the order they were written.
        rows.sort();
        rows
    }

    /// The (human, ball) phases of the humans `humans` of `house`, each human's balls
    /// by [`Situations::slice_balls`].
    fn phases_of(house: &House, humans: std::ops::Range<u32>) -> Vec<(u32, u32)> {
        humans.flat_map(|h| house.situations().slice_balls(h).map(move |b| (h, b))).collect()
    }

    #[test]
    fn slices_planned_in_copies_and_added_give_the_file_one_plan_gives() {
        let (house, dir, path) = small_file();
        let copy = |name: &str| {
            let to = dir.path().join(name);
            std::fs::copy(&path, &to).unwrap();
            to
        };
        let (one, first, second) = (copy("one.sqlite"), copy("first.sqlite"), copy("second.sqlite"));
        // One process plans every slice of humans 0-5; two copies plan them by halves
        // (overlapping in human 3), as two workers would.
        let humans = |r: std::ops::Range<u32>| phases_of(&house, r);
        plan_slices(&one, None, &humans(0..6), u64::MAX).unwrap();
        plan_slices(&first, None, &humans(0..4), u64::MAX).unwrap();
        plan_slices(&second, None, &humans(3..6), u64::MAX).unwrap();
        let done = add_slices(&path, None, &[first.clone(), second.clone()]).unwrap();
        // 6 humans of 11 balls and a held phase each, less the 2 phases the file held.
        assert_eq!((done.added, done.phases), (6 * 12 - 2, 6 * 12));
        assert_eq!(done.present, 2 + 12, "the file's own two in the first copy, human 3 again in the second");
        assert_eq!(contents(&path), contents(&one), "the one process's file, bit for bit");
        // Added again: nothing is missing, nothing is written.
        let before = std::fs::read(&path).unwrap();
        assert_eq!(add_slices(&path, None, &[second]).unwrap().added, 0);
        assert_eq!(std::fs::read(&path).unwrap(), before);
        // A copy of another policy (another law) is refused, naming it, and nothing is written.
        let other = copy("other.sqlite");
        rusqlite::Connection::open(&other)
            .unwrap()
            .execute_batch("UPDATE model_counts SET stay = 2 WHERE picture = 0;")
            .unwrap();
        let err = add_slices(&path, None, &[other]).unwrap_err().to_string();
        assert!(
            err.contains("other.sqlite` is not a copy of the policy") && err.contains("laws of their runs 0"),
            "{err}"
        );
        let whole = dir.path().join("whole.sqlite");
        std::fs::write(&whole, b"not a policy").unwrap();
        assert!(add_slices(&path, None, &[whole]).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), before, "nothing written");
    }

    #[test]
    fn planners_side_by_side_on_one_file_lose_nothing_and_plan_no_phase_twice() {
        let (house, dir, path) = small_file();
        let humans = |r: std::ops::Range<u32>| phases_of(&house, r);
        // Two planners at once, overlapping in humans 3 to 5, each on two threads: the
        // file ends with every phase asked, each committed by one of them.
        let pool = || rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let (first, second) = std::thread::scope(|s| {
            let a = s.spawn(|| pool().install(|| plan_slices(&path, None, &humans(0..6), u64::MAX).unwrap()));
            let b = s.spawn(|| pool().install(|| plan_slices(&path, None, &humans(3..9), u64::MAX).unwrap()));
            (a.join().unwrap(), b.join().unwrap())
        });
        assert_eq!(first.added + second.added, 9 * 12 - 2, "{first:?} {second:?}");
        assert_eq!(first.added + first.present, 6 * 12);
        // Planned once each, but human 3's held phase, which the file held as Q rows and
        // its fetch phases were planned against.
        assert_eq!(first.planned + second.planned, 9 * 12 - 1, "{first:?} {second:?}");
        let file = PolicyFile::open(&path).unwrap();
        let fresh = file.slice_planner(0, u64::MAX).unwrap();
        let listed = file.slices(0).unwrap();
        assert_eq!(listed.len(), 9 * 12);
        for &(h, b) in &listed {
            assert_eq!(file.slice_rows(0, h, b).unwrap().unwrap(), *fresh.rows(h, b), "({h}, {b})");
        }
        let rows: u64 = listed.iter().map(|&(h, b)| house.situations().phase_live_states(h, b)).sum();
        assert_eq!(file.runs()[0].visited_states, rows);
        let conn = rusqlite::Connection::open(&path).unwrap();
        let claims: i64 = conn.query_row("SELECT count(*) FROM planning", [], |r| r.get(0)).unwrap();
        let mode: String = conn.query_row("PRAGMA journal_mode", [], |r| r.get(0)).unwrap();
        assert_eq!((claims, mode.as_str()), (0, "delete"), "no claim left, the file back in rollback mode");
        drop((conn, file));
        assert_eq!(crate::tests::files_in(dir.path()), ["p.sqlite"], "no file beside it");
    }

    #[test]
    fn a_claim_of_a_live_planner_is_waited_for_and_a_dead_ones_taken_over() {
        let (house, _dir, path) = small_file();
        let file = PolicyFile::open(&path).unwrap();
        let mut writer = SliceWriter::open(file.path(), file.index_house(), 0).unwrap();
        let held = house.grid().held();
        assert_eq!(writer.claim(&[(3, 7), (0, 1), (0, held)]).unwrap(), [Claim::Present, Claim::Mine, Claim::Mine]);
        // Claimed by a process that runs (this test's parent), then by one that is gone.
        let conn = rusqlite::Connection::open(&path).unwrap();
        let owner = |pid: i64| conn.execute("UPDATE planning SET pid = ?1", [pid]).unwrap();
        owner(i64::from(std::os::unix::process::parent_id()));
        let policy = file.slice_planner(0, u64::MAX).unwrap();
        let late = std::thread::scope(|s| {
            let asked = s.spawn(|| plan_slices(&path, None, &[(0, 1)], u64::MAX).unwrap());
            // The planner waits while the claims stand; the live owner commits.
            std::thread::sleep(WAIT * 5);
            assert!(!asked.is_finished(), "a live claim is waited for");
            writer.commit(&[((0, 1), policy.rows(0, 1)), ((0, held), policy.rows(0, held))]).unwrap();
            asked.join().unwrap()
        });
        assert_eq!((late.added, late.present), (0, 2), "planned by the claim's owner, not again");
        let mut writer = SliceWriter::open(file.path(), file.index_house(), 0).unwrap();
        assert_eq!(writer.claim(&[(1, 0)]).unwrap(), [Claim::Mine]);
        owner(i64::from(u32::MAX));
        drop(writer);
        let done = plan_slices(&path, None, &[(1, 0)], u64::MAX).unwrap();
        assert_eq!(done.added, 2, "a dead planner's claim taken over");
        let claims: i64 = conn.query_row("SELECT count(*) FROM planning", [], |r| r.get(0)).unwrap();
        assert_eq!(claims, 0);
    }

    #[test]
    fn a_read_only_file_or_folder_is_refused_before_planning_and_left_as_it_was() {
        use std::os::unix::fs::PermissionsExt as _;
        let (_house, dir, path) = small_file();
        let before = std::fs::read(&path).unwrap();
        let mode = |p: &Path, m: u32| std::fs::set_permissions(p, std::fs::Permissions::from_mode(m)).unwrap();
        mode(&path, 0o444);
        let err = plan_slices(&path, None, &[(0, 5)], u64::MAX).unwrap_err().to_string();
        assert!(err.contains("p.sqlite` is read-only") && err.contains("chmod u+w"), "{err}");
        assert_eq!(std::fs::read(&path).unwrap(), before);
        assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o444, "its mode unchanged");
        // A slice it holds needs no writing: answered.
        assert_eq!(plan_slices(&path, None, &[(3, 7)], u64::MAX).unwrap().added, 0);
        mode(&path, 0o644);
        mode(dir.path(), 0o555);
        let err = plan_slices(&path, None, &[(0, 5)], u64::MAX).unwrap_err().to_string();
        mode(dir.path(), 0o755);
        assert!(err.contains("is read-only: SQLite writes its journal beside the file"), "{err}");
        assert_eq!(std::fs::read(&path).unwrap(), before);
        assert_eq!(crate::tests::files_in(dir.path()), ["p.sqlite"]);
    }
}
