//! Adding (human, ball) slices to a policy planned on demand (`househelper plan`): the
//! missing ones planned by its own law and settings, the file rewritten whole into a
//! temporary file and renamed into place, so that an error or a kill leaves it as it was.

use std::path::Path;

use househelper_core::{Block, Estimate, PlanPoint};
use rayon::prelude::*;

use crate::read::PolicyFile;
use crate::write::{KeyOrder, OnDemandRow, PAGE_SIZE, Phase, RunRow, live_rows, write_file};
use crate::{Error, Result};

/// What [`plan_slices`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlicesPlanned {
    /// The run whose slices were planned.
    pub run: u32,
    /// Phases planned and added (a slice's fetch phase, and its human's held phase when
    /// the file did not hold it).
    pub added: u64,
    /// Phases asked for that the file held already.
    pub present: u64,
    /// Phases the run holds now.
    pub phases: u64,
    /// Its `q_values` rows now.
    pub rows: u64,
}

/// Plans the (human, ball) slices `slices` (free-cell index of the human, ball-cell
/// index of the ball) of run `run` (the default run with `None`) of the policy planned
/// on demand at `path` that it does not hold yet, each with its human's held phase, in
/// a cache of about `budget` bytes, the humans in parallel on the current rayon pool,
/// and writes the file again with them: the same
/// runs, curves and law, every phase it held, and the new ones. Nothing is written
/// when nothing is missing; an error before the rename leaves the file as it was.
pub fn plan_slices(path: &Path, run: Option<i64>, slices: &[(u32, u32)], budget: u64) -> Result<SlicesPlanned> {
    let file = PolicyFile::open(path)?;
    let held = file.house().held();
    file.on_demand().ok_or_else(|| Error::NotOnDemand(path.to_owned()))?;
    let chosen = file.run(run)?.run_id;
    let policy = file.slice_planner(chosen, budget)?;
    let mut wanted: Vec<(u32, u32)> = slices.iter().flat_map(|&(h, b)| [(h, b), (h, held)]).collect();
    wanted.sort_unstable();
    wanted.dedup();
    let held = file.slices(chosen)?;
    let holds: std::collections::HashSet<(u32, u32)> = held.iter().copied().collect();
    let (present, missing): (Vec<_>, Vec<_>) = wanted.into_iter().partition(|key| holds.contains(key));
    // In parallel by human (each human's phases on one thread, so that its held phase is
    // planned once): a phase is a function of the law, the settings and the slice
    // alone, the same bits on any thread, and the rows stay in key order.
    let humans: Vec<&[(u32, u32)]> = missing.chunk_by(|a, b| a.0 == b.0).collect();
    let added: Vec<Phase> = humans
        .par_iter()
        .flat_map_iter(|mine| mine.iter().map(|&(human, ball)| ((human, ball), policy.rows(human, ball))))
        .collect();
    rewrite_with(path, &file, chosen, added, present.len() as u64)
}

/// Adds to the policy planned on demand at `path` the phases of run `run` (the default
/// run with `None`) that the files `sources` hold and it does not: copies of it in
/// which other processes planned slices (`househelper.distributed.plan_slices` plans
/// them as Ray tasks). Each source must be a copy of the same policy (the same meta,
/// house, law and settings, and the same runs); a phase is the planner's function of
/// those alone, so the file written is the one [`plan_slices`] writes for the same
/// slices, bit for bit. Nothing is written when nothing is missing; an error before
/// the rename leaves the file as it was.
pub fn add_slices(path: &Path, run: Option<i64>, sources: &[std::path::PathBuf]) -> Result<SlicesPlanned> {
    let file = PolicyFile::open(path)?;
    file.on_demand().ok_or_else(|| Error::NotOnDemand(path.to_owned()))?;
    let chosen = file.run(run)?.run_id;
    let mut known: std::collections::HashSet<(u32, u32)> = file.slices(chosen)?.into_iter().collect();
    let mut added: Vec<Phase> = Vec::new();
    let mut present = 0u64;
    for source in sources {
        let other = PolicyFile::open(source)?;
        same_policy(&file, &other)?;
        let listed = other.slices(chosen)?;
        let mut humans: Vec<u32> = listed.iter().map(|p| p.0).collect();
        humans.dedup();
        for human in humans {
            for (ball, rows) in other.human_phases(chosen, human, &listed)? {
                if known.insert((human, ball)) {
                    added.push(((human, ball), std::sync::Arc::new(rows)));
                } else {
                    present += 1;
                }
            }
        }
    }
    rewrite_with(path, &file, chosen, added, present)
}

/// Refuses `other` unless it is a copy of the policy of `file` (slices aside).
fn same_policy(file: &PolicyFile, other: &PolicyFile) -> Result<()> {
    let differ = |what: &str| {
        Error::Merge(format!(
            "`{}` is not a copy of the policy `{}`: {what} differ",
            other.path().display(),
            file.path().display()
        ))
    };
    if other.on_demand().is_none() {
        return Err(Error::NotOnDemand(other.path().to_owned()));
    }
    // Every key but the time each was written.
    let keys = file.meta().keys().chain(other.meta().keys()).filter(|k| *k != "created_at");
    if let Some(key) = keys.into_iter().find(|k| file.meta().get(*k) != other.meta().get(*k)) {
        return Err(differ(&format!("their `meta.{key}`")));
    }
    if file.runs().len() != other.runs().len() {
        return Err(differ("their numbers of runs"));
    }
    for (a, b) in file.runs().iter().zip(other.runs()) {
        let same = a.run_id == b.run_id
            && a.seed == b.seed
            && a.master_seed == b.master_seed
            && a.episodes == b.episodes
            && a.config == b.config
            && a.eval_seed == b.eval_seed
            && a.eval_episodes == b.eval_episodes;
        if !same {
            return Err(differ(&format!("their runs {}", a.run_id)));
        }
        if file.estimate(a.run_id)? != other.estimate(b.run_id)? {
            return Err(differ(&format!("the laws of their runs {}", a.run_id)));
        }
    }
    Ok(())
}

/// Writes the policy `file` (at `path`) again with the phases `added` of run `chosen`
/// besides every phase it holds (nothing is written when `added` is empty): the same
/// runs, curves and law, the phases in key order.
fn rewrite_with(path: &Path, file: &PolicyFile, chosen: u32, added: Vec<Phase>, present: u64) -> Result<SlicesPlanned> {
    // The phases are of the policy's index (a goal house's without destinations).
    let house = file.index_house();
    let until = file.on_demand().ok_or_else(|| Error::NotOnDemand(path.to_owned()))?;
    if added.is_empty() {
        let run = file.run(Some(i64::from(chosen)))?;
        return Ok(SlicesPlanned {
            run: chosen,
            added: 0,
            present,
            phases: file.slices(chosen)?.len() as u64,
            rows: run.visited_states,
        });
    }
    let new = added.len() as u64;
    // Every run's phases, read whole (the chosen run's new ones added below).
    let mut phases: Vec<Vec<Phase>> = Vec::with_capacity(file.runs().len());
    for info in file.runs() {
        let listed = file.slices(info.run_id)?;
        let mut humans: Vec<u32> = listed.iter().map(|p| p.0).collect();
        humans.dedup();
        let mut mine = Vec::new();
        for human in humans {
            for (ball, rows) in file.human_phases(info.run_id, human, &listed)? {
                mine.push(((human, ball), std::sync::Arc::new(rows)));
            }
        }
        phases.push(mine);
    }
    let index = file.runs().iter().position(|r| r.run_id == chosen).expect("a run of the file");
    phases[index].extend(added);
    phases[index].sort_by_key(|p| p.0);
    let counted = |p: &[Phase]| (p.len() as u64, live_rows(house, p));
    let (count, rows) = counted(&phases[index]);
    let done = SlicesPlanned { run: chosen, added: new, present, phases: count, rows };
    let estimates = file.runs().iter().map(|r| file.estimate(r.run_id)).collect::<Result<Vec<Option<Estimate>>>>()?;
    let curves = file
        .runs()
        .iter()
        .map(|r| Ok((file.blocks(r.run_id)?, file.plans(r.run_id)?)))
        .collect::<Result<Vec<(Vec<Block>, Vec<PlanPoint>)>>>()?;
    let visited: Vec<u64> = phases.iter().map(|p| live_rows(house, p)).collect();
    let run_rows: Vec<RunRow<'_>> = file
        .runs()
        .iter()
        .enumerate()
        .map(|(i, info)| RunRow {
            index: info.run_id,
            seed: info.seed,
            master_seed: info.master_seed,
            config: &info.config,
            episodes: info.episodes,
            steps: info.steps,
            seconds: info.wall_seconds,
            interrupted: info.interrupted,
            visited: visited[i],
            evaluation: info.evaluation,
            eval_episodes: info.eval_episodes,
            eval_seed: info.eval_seed,
            is_default: info.is_default,
            estimate: estimates[i].as_ref(),
            plans: &curves[i].1,
            blocks: &curves[i].0,
            on_demand: Some(OnDemandRow { until, phases: &phases[i] }),
        })
        .collect();
    let order = KeyOrder::new(house);
    let io = |source| Error::Io { what: "cannot write the Q values of", path: path.to_owned(), source };
    write_file(path, file.house(), &run_rows, None, true, PAGE_SIZE, |emit| {
        for (info, mine) in file.runs().iter().zip(&phases) {
            order.slice_rows(house, mine, |row| emit(info.run_id, row)).map_err(io)?;
        }
        Ok(())
    })?;
    Ok(done)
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

    /// The `policy` view, by key: every column but `state` as text.
    fn view(path: &Path) -> Vec<String> {
        let conn = rusqlite::Connection::open(path).unwrap();
        let sql = "SELECT robot_x, robot_y, obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, human_x, human_y, \
                   holding, ball_x, ball_y, action FROM policy ORDER BY human_x, human_y, robot_x, robot_y, \
                   obstacle_x, obstacle_y, obstacle2_x, obstacle2_y, holding, ball_x, ball_y";
        let mut st = conn.prepare(sql).unwrap();
        st.query_map([], |r| Ok((0..12).map(|i| format!("{:?}", r.get_ref(i).unwrap())).collect::<Vec<_>>().join("|")))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap()
    }

    #[test]
    fn a_policy_planned_on_demand_holds_what_it_planned_and_plan_adds_the_rest() {
        let house = small();
        let dir = tempfile::tempdir().unwrap();
        let path = with_slices(&house, dir.path(), &[(3, 7), (3, 9), (10, 0)]);
        let file = PolicyFile::open(&path).unwrap();
        let listed = file.slices(0).unwrap();
        // Key order: human (3) is (3,0), human (10) is (2,2).
        assert_eq!(listed, [(10, 0), (10, house.held()), (3, 7), (3, 9), (3, house.held())]);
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
        let (h, b) = *listed.iter().find(|p| p.1 != house.held()).unwrap();
        let done = plan_slices(&path, None, &[(h, b)], u64::MAX).unwrap();
        assert_eq!((done.added, done.present), (0, 2));
        assert_eq!(std::fs::read(&path).unwrap(), before);
        // Every slice planned: the file answers for every situation a whole-table file
        // does, each with the action the planner gives it.
        let every: Vec<(u32, u32)> =
            (0..house.free_cells().len() as u32).flat_map(|h| house.slice_balls(h).map(move |b| (h, b))).collect();
        let done = plan_slices(&path, None, &every, u64::MAX).unwrap();
        assert_eq!((done.added, done.phases), (132 + 12 - 5, 132 + 12));
        let planned = view(&path);
        let file = PolicyFile::open(&path).unwrap();
        assert_eq!(file.runs()[0].visited_states, planned.len() as u64);
        let mut checked = 0;
        for s in 0..house.state_count() as State {
            let p: Parts = house.parts_of(s);
            if house.is_live(p) {
                assert_eq!(file.q_row(0, p).unwrap(), Some(fresh.q_row(p)), "state {s}");
                checked += 1;
            }
        }
        // One row of the `policy` view a situation that can occur: as a whole table's.
        assert_eq!(checked, planned.len());
    }

    #[test]
    fn a_file_whose_law_or_settings_are_missing_is_refused_and_a_bad_plan_changes_nothing() {
        let house = small();
        let dir = tempfile::tempdir().unwrap();
        let path = with_slices(&house, dir.path(), &[(3, 7)]);
        let before = std::fs::read(&path).unwrap();
        let file = PolicyFile::open(&path).unwrap();
        let too_small = SlicePolicy::slice_bytes(&house) - 1;
        let err = file.slice_policy(0, too_small).unwrap_err().to_string();
        assert!(err.contains("the slice cache of a policy planned on demand"), "{err}");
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
        let no_rule = broken("no-rule.sqlite", "DELETE FROM meta WHERE key = 'plan_tolerance';");
        let err = PolicyFile::open(&no_rule).unwrap_err().to_string();
        assert!(err.contains("`meta.plan_tolerance` is missing"), "{err}");
        let lost_row =
            broken("lost-row.sqlite", "DELETE FROM q_values WHERE robot_x = 0 AND robot_y = 0 AND holding = 1;");
        // A damaged phase is found when a decision first needs it: planned again, to the
        // bits the file should have held, and the damage named.
        let policy = PolicyFile::open(&lost_row).unwrap().slice_policy(0, u64::MAX).unwrap();
        let fresh = PolicyFile::open(&path).unwrap().slice_planner(0, u64::MAX).unwrap();
        assert_eq!(policy.rows(3, 7), fresh.rows(3, 7));
        let err = policy.source_error().unwrap();
        assert!(err.contains("rows of its") && err.contains("live states"), "{err}");
        let err = plan_slices(&lost_row, None, &[(0, 5)], u64::MAX).unwrap_err().to_string();
        assert!(err.contains("rows of its") && err.contains("live states"), "{err}");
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
        let every: Vec<(u32, u32)> =
            (0..house.free_cells().len() as u32).flat_map(|h| house.slice_balls(h).map(move |b| (h, b))).collect();
        let done = plan_slices(&path, None, &every, u64::MAX).unwrap();
        assert_eq!(done.phases, 121 + 11);
        let file = PolicyFile::open(&path).unwrap();
        for s in 0..house.state_count() as State {
            let p: Parts = house.parts_of(s);
            if house.is_live(p) {
                assert_eq!(file.q_row(0, p).unwrap(), Some(trained.q_row(p)), "state {s}");
            }
        }
        // Plain SQL: the `policy` view keys each situation by the obstacle's heading too,
        // and some moves differ by the heading alone.
        let conn = rusqlite::Connection::open(&path).unwrap();
        let (headings, rows): (i64, i64) = conn
            .query_row("SELECT count(DISTINCT obstacle_heading), count(*) FROM policy", [], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .unwrap();
        assert_eq!((headings, rows as u64), (5, done.rows));
        let differ: i64 = conn
            .query_row(
                "SELECT count(*) FROM (SELECT 1 FROM policy GROUP BY robot_x, robot_y, obstacle_x, obstacle_y, \
                 human_x, human_y, holding, ball_x, ball_y HAVING count(DISTINCT action) > 1)",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert!(differ > 0, "no move depends on the heading");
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
        assert!(rows.len() > 1000, "{} rows", rows.len());
        rows
    }

    #[test]
    fn slices_planned_in_copies_and_added_give_the_file_one_plan_gives() {
        let house = small();
        let dir = tempfile::tempdir().unwrap();
        let path = with_slices(&house, dir.path(), &[(3, 7)]);
        let copy = |name: &str| {
            let to = dir.path().join(name);
            std::fs::copy(&path, &to).unwrap();
            to
        };
        let (one, first, second) = (copy("one.sqlite"), copy("first.sqlite"), copy("second.sqlite"));
        // One process plans every slice of humans 0-5; two copies plan them by halves
        // (overlapping in human 3), as two workers would.
        let humans = |r: std::ops::Range<u32>| -> Vec<(u32, u32)> {
            r.flat_map(|h| house.slice_balls(h).map(move |b| (h, b))).collect()
        };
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
}
