//! Planning on a model of the obstacles: value iteration of the task with any obstacle
//! law ([`Walk`]), giving a Q table whose greedy policy is a stationary one.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::Humans;
use crate::QTable;
use crate::Rewards;
use crate::dp::backup::{Discounted, HumanLaws, Layers, Leads, Slice, StepEnds, discounted_obstacles_half};
use crate::{House, ObstacleLaw, Outcome, State};

/// What a plan maximises: the expected discounted sum of SPEC §4's rewards.
/// [`Criterion::SUCCESS`] is the solver's: the probability of success.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    /// The value of a success.
    pub success: f64,
    /// The value of a collision.
    pub collision: f64,
    /// The value of meeting the human empty-handed.
    pub empty_handed: f64,
    /// The reward of a step that is not terminal.
    pub step: f64,
    /// The discount of a step.
    pub gamma: f64,
}

impl Criterion {
    /// The probability of success, undiscounted ([`crate::Solver`]'s criterion).
    pub const SUCCESS: Criterion = Criterion { success: 1.0, collision: 0.0, empty_handed: 0.0, step: 0.0, gamma: 1.0 };

    /// The value of an episode's end.
    #[inline]
    pub fn end(&self, outcome: Outcome) -> f64 {
        match outcome {
            Outcome::Success => self.success,
            Outcome::Collision => self.collision,
            Outcome::EmptyHanded => self.empty_handed,
        }
    }

    /// The discounted task of Q-learning with these terminal rewards and discount.
    pub fn discounted(rewards: &Rewards, gamma: f32) -> Criterion {
        Criterion {
            success: f64::from(rewards.success),
            collision: f64::from(rewards.collision),
            empty_handed: f64::from(rewards.empty_handed),
            step: f64::from(rewards.step),
            gamma: f64::from(gamma),
        }
    }

    /// What a step earns before its end is known, to the kernel's obstacles' half.
    fn step_reward(&self) -> Discounted {
        Discounted { step: self.step, gamma: self.gamma, collision: self.collision }
    }

    /// What each end of a step is worth, to the kernel's reading of the leads.
    fn step_ends(&self) -> StepEnds<f64> {
        StepEnds { success: self.success, collision: self.collision, empty_handed: self.empty_handed }
    }
}

/// When value iteration stops: after `max_sweeps` sweeps, or once no value changed by
/// more than `tolerance` in a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Until {
    /// The largest change of a value in a sweep that counts as converged.
    pub tolerance: f64,
    /// The most sweeps.
    pub max_sweeps: u32,
}

impl Until {
    /// What the model learner plans with: changes below 1e-4, at most 2,000 sweeps (on the default house the greedy policy is the same from 1e-3 to 1e-7).
    pub const MODEL: Until = Until { tolerance: 1e-4, max_sweeps: 2000 };
}

/// A plan's result.
#[derive(Debug, Clone)]
pub struct Planned {
    /// The Q values: `q[s][a]` the value of action `a` in state `s` followed by the
    /// greedy policy (f32); the live states are marked visited, the others hold 0.
    pub q: QTable,
    /// The values of every state (0 where no step can start).
    pub values: Vec<f64>,
    /// Sweeps made, the last (which writes the Q values) included: the most of any
    /// human's part.
    pub sweeps: u32,
    /// The largest change of a value in the last sweep but one, over the humans.
    pub change: f64,
    /// Seconds spent.
    pub seconds: f64,
}

/// A plan to make: value iteration of `criterion` until `until`, for the parts of
/// `humans` (all with `None`; the others keep values and Q rows of 0, in memory never
/// touched), stopping early once `stop` is set (looked at between sweeps; the Q values
/// are then those of the values reached, and [`Planned::change`] tells how far they
/// were from converged).
///
/// ```
/// use househelper_core::{Criterion, House, PlanQuery, Rewards};
///
/// let house = House::from_toml("width = 4\nheight = 3\n").unwrap();
/// let planned = PlanQuery::new(Criterion::discounted(&Rewards::SPEC, 0.95)).run(&house, house.walk(), None);
/// assert!(planned.values.iter().any(|&v| v > 0.5));
/// ```
#[derive(Clone, Copy)]
pub struct PlanQuery<'a> {
    /// What the plan maximises.
    pub criterion: Criterion,
    /// When it stops sweeping.
    pub until: Until,
    /// The humans whose parts are planned (all with `None`).
    pub humans: Option<&'a Humans>,
    /// Set from another thread to stop sweeping.
    pub stop: Option<&'a AtomicBool>,
    /// Told how far the plan has come while it sweeps: after the first sweep, then at
    /// most every [`SWEEP_REPORT_EVERY`] (from whichever thread made the latest sweep).
    pub on_sweep: Option<&'a (dyn Fn(Sweeping) + Sync)>,
}

impl std::fmt::Debug for PlanQuery<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlanQuery")
            .field("criterion", &self.criterion)
            .field("until", &self.until)
            .field("humans", &self.humans)
            .field("stop", &self.stop)
            .field("on_sweep", &self.on_sweep.is_some())
            .finish()
    }
}

/// How far a plan has come, told to [`PlanQuery::on_sweep`] while it sweeps. Each
/// human's part sweeps on its own until it converges, the parts in parallel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweeping {
    /// Sweeps made by the part furthest along.
    pub sweeps: u32,
    /// The largest change of a value in the latest sweep of each part still sweeping
    /// (0 once every part converged).
    pub change: f64,
    /// Parts done sweeping (converged, or at the most sweeps).
    pub done: u32,
    /// Parts planned.
    pub parts: u32,
}

/// The shortest time between two [`PlanQuery::on_sweep`] reports.
pub const SWEEP_REPORT_EVERY: Duration = Duration::from_millis(200);

impl<'a> PlanQuery<'a> {
    /// Every human's part, until [`Until::MODEL`], never stopped, not reporting.
    pub fn new(criterion: Criterion) -> PlanQuery<'a> {
        PlanQuery { criterion, until: Until::MODEL, humans: None, stop: None, on_sweep: None }
    }

    /// Value iteration on `house` with the obstacles moving by `walk`, from the values
    /// `warm` (all 0 when `None`), on rayon's current pool (the same result whatever the
    /// thread count). Each human's part is the same bits whichever other humans are
    /// planned with it.
    ///
    /// Each sweep is a Jacobi backup of every live state: the robot's half of SPEC §3
    /// ([`House::robot_half`]), then the mean over the obstacles' next sets by `walk`.
    /// The mean is taken once per (set, cell the robot moved to) and shared by every
    /// action that leads there, along contiguous rows of the slice. The human never
    /// moves, so each human's part of the table is iterated on its own until it
    /// converges, the humans in parallel. A last sweep after the stop writes the Q
    /// values.
    pub fn run<W: ObstacleLaw + ?Sized>(&self, house: &House, walk: &W, warm: Option<Vec<f64>>) -> Planned {
        value_iteration(house, walk, self, warm)
    }
}

/// Each part's latest sweep, gathered from the threads that sweep them, and the time of
/// the latest report.
struct SweepWatch<'a> {
    /// Per human: sweeps made, the latest change (as bits), done.
    sweeps: Vec<AtomicU32>,
    changes: Vec<AtomicU64>,
    done: Vec<AtomicBool>,
    parts: u32,
    /// When the latest report was made (`None` before the first).
    last: Mutex<Option<Instant>>,
    report: Option<&'a (dyn Fn(Sweeping) + Sync)>,
}

impl<'a> SweepWatch<'a> {
    fn new(humans: usize, parts: u32, report: Option<&'a (dyn Fn(Sweeping) + Sync)>) -> SweepWatch<'a> {
        SweepWatch {
            sweeps: (0..humans).map(|_| AtomicU32::new(0)).collect(),
            changes: (0..humans).map(|_| AtomicU64::new(f64::INFINITY.to_bits())).collect(),
            done: (0..humans).map(|_| AtomicBool::new(false)).collect(),
            parts,
            last: Mutex::new(None),
            report,
        }
    }

    /// Records a sweep of `human`'s part and reports if it is the first or the latest
    /// report is old enough (and no other thread is reporting).
    fn swept(&self, human: u32, sweeps: u32, change: f64, done: bool) {
        let Some(report) = self.report else { return };
        let h = human as usize;
        self.sweeps[h].store(sweeps, Ordering::Relaxed);
        self.changes[h].store(change.to_bits(), Ordering::Relaxed);
        self.done[h].store(done, Ordering::Relaxed);
        let Ok(mut last) = self.last.try_lock() else { return };
        if last.is_some_and(|t| t.elapsed() < SWEEP_REPORT_EVERY) {
            return;
        }
        *last = Some(Instant::now());
        let mut sweeping = Sweeping { sweeps: 0, change: 0.0, done: 0, parts: self.parts };
        for h in 0..self.sweeps.len() {
            let sweeps = self.sweeps[h].load(Ordering::Relaxed);
            sweeping.sweeps = sweeping.sweeps.max(sweeps);
            if self.done[h].load(Ordering::Relaxed) {
                sweeping.done += 1;
            } else if sweeps > 0 {
                sweeping.change = sweeping.change.max(f64::from_bits(self.changes[h].load(Ordering::Relaxed)));
            }
        }
        report(sweeping);
    }
}

fn value_iteration<L: ObstacleLaw + ?Sized>(
    house: &House,
    law: &L,
    query: &PlanQuery,
    warm: Option<Vec<f64>>,
) -> Planned {
    let PlanQuery { criterion, until, humans, .. } = *query;
    let never = AtomicBool::new(false);
    let stop = query.stop.unwrap_or(&never);
    let parts = humans.map_or(house.grid().free_cells().len(), |h| h.indices().count());
    let watch = SweepWatch::new(house.grid().free_cells().len(), parts as u32, query.on_sweep);
    let clock = Instant::now();
    let n = house.states().count();
    let mut values = warm.filter(|w| w.len() == n).unwrap_or_else(|| vec![0.0; n]);
    let mut rows = vec![[0.0f32; 4]; n];
    let slice = house.sets().set_count() * house.grid().free_cells().len();
    let part = (house.grid().held() as usize + 1) * slice;
    // The human never moves: each human's part is planned on its own, all its sweeps
    // one after the other in two buffers of its size (which stay in the core's cache
    // far better than sweeps over the whole table), the humans in parallel.
    let per_human: Vec<(u32, f64)> = values
        .par_chunks_mut(part)
        .zip(rows.par_chunks_mut(part))
        .enumerate()
        .with_max_len(1)
        .filter(|(human, _)| humans.is_none_or(|h| h.contains(*human as u32)))
        .map(|(human, (values, rows))| {
            let human = human as u32;
            let mut old = values.to_vec();
            let mut next = vec![0.0f64; part];
            let laws = HumanLaws::new(house, law, human);
            let leads: Vec<Leads> = (0..=house.grid().held()).map(|ball| Leads::new(house, human, ball)).collect();
            let sweep = |old: &[f64], next: &mut [f64], mut rows: Option<&mut [[f32; 4]]>| {
                let mut change = 0.0f64;
                let held = &old[house.grid().held() as usize * slice..][..slice];
                for (ball, out) in next.chunks_mut(slice).enumerate() {
                    let q = rows.as_deref_mut().map(|r| &mut r[ball * slice..][..slice]);
                    let old = Layers { same: &old[ball * slice..][..slice], held };
                    let phase = Slice { house, laws: &laws, leads: &leads[ball] };
                    change = change.max(backup(&phase, &criterion, old, out, q));
                }
                change
            };
            let (mut sweeps, mut change) = (0, f64::INFINITY);
            while sweeps < until.max_sweeps && change > until.tolerance && !stop.load(Ordering::Relaxed) {
                change = sweep(&old, &mut next, None);
                std::mem::swap(&mut old, &mut next);
                sweeps += 1;
                let done = sweeps >= until.max_sweeps || change <= until.tolerance;
                watch.swept(human, sweeps, change, done);
            }
            sweep(&old, &mut next, Some(rows));
            values.copy_from_slice(&next);
            (sweeps + 1, change)
        })
        .collect();
    let all = Humans::all(house.grid().free_cells().len());
    let live = humans
        .unwrap_or(&all)
        .indices()
        .flat_map(|h| (h as usize * part) as State..((h as usize + 1) * part) as State)
        .filter(|&s| house.situations().is_live(house.states().parts_of(s)));
    let q = QTable::from_rows(rows, live);
    let sweeps = per_human.iter().map(|h| h.0).max().unwrap_or(0);
    let change = per_human.iter().map(|h| h.1).fold(0.0, f64::max);
    Planned { q, values, sweeps, change, seconds: clock.elapsed().as_secs_f64() }
}

/// One Jacobi backup of the phase `slice` into `out` (and its Q rows into `q`), from
/// `old`, the values of that phase and of its human's held phase a sweep before;
/// returns the largest change.
pub(crate) fn backup(
    slice: &Slice<'_>,
    c: &Criterion,
    old: Layers<'_, f64>,
    out: &mut [f64],
    q: Option<&mut [[f32; 4]]>,
) -> f64 {
    let free = slice.house.grid().free_cells().len();
    backup_rows(slice, q, |set, after, q| {
        backup_set(slice, c, old, set, after, &mut out[set as usize * free..][..free], q)
    })
}

/// One Gauss-Seidel sweep of the phase `slice` in place: each set's row backed up from
/// `values` as they are (the rows of the sets before it already this sweep's) and
/// written back before the next set's; `held` is its human's held phase (`None`: this
/// phase is the held phase, its own values). Returns the largest change.
pub(crate) fn backup_in_place(
    slice: &Slice<'_>,
    c: &Criterion,
    values: &mut [f64],
    held: Option<&[f64]>,
    q: Option<&mut [[f32; 4]]>,
) -> f64 {
    let free = slice.house.grid().free_cells().len();
    let mut row = vec![0.0f64; free];
    backup_rows(slice, q, |set, after, q| {
        let old = Layers { same: &*values, held: held.unwrap_or(&*values) };
        let change = backup_set(slice, c, old, set, after, &mut row, q);
        values[set as usize * free..][..free].copy_from_slice(&row);
        change
    })
}

/// Backs up the rows of the phase `slice` in set order by `row(set, after, q)` (`after`
/// scratch of `free` values, `q` the row's Q rows when they are written); returns the
/// largest change.
#[inline]
fn backup_rows(
    slice: &Slice<'_>,
    mut q: Option<&mut [[f32; 4]]>,
    mut row: impl FnMut(u64, &mut [f64], Option<&mut [[f32; 4]]>) -> f64,
) -> f64 {
    let free = slice.house.grid().free_cells().len();
    let mut after = vec![0.0f64; free];
    let mut change = 0.0f64;
    for set in 0..slice.house.sets().set_count() {
        let q = q.as_deref_mut().map(|q| &mut q[set * free..][..free]);
        change = change.max(row(set as u64, &mut after, q));
    }
    change
}

/// The backup of one set's row of the phase `slice` into `out` (the row's `free`
/// states, and their Q rows into `q`), reading `old`: the obstacles' half
/// ([`discounted_obstacles_half`], into `after`, scratch of `free` values), then each
/// state's best action. Returns the row's largest change from `old`.
#[inline]
fn backup_set(
    slice: &Slice<'_>,
    c: &Criterion,
    old: Layers<'_, f64>,
    set: u64,
    after: &mut [f64],
    out: &mut [f64],
    mut q: Option<&mut [[f32; 4]]>,
) -> f64 {
    let Slice { house, laws, leads } = *slice;
    discounted_obstacles_half(house, laws, leads.ball, set, old, c.step_reward(), after);
    let ends = c.step_ends();
    let row_start = set as usize * after.len();
    let mut change = 0.0f64;
    for (j, out) in out.iter_mut().enumerate() {
        let i = row_start + j;
        let Some(row) = leads.values(i, &ends, after) else {
            *out = 0.0;
            continue;
        };
        let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        change = change.max((best - old.same[i]).abs());
        *out = best;
        if let Some(q) = q.as_deref_mut() {
            q[j] = row.map(|x| x as f32);
        }
    }
    change
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EstimatedLaw;
    use crate::Solver;

    fn small() -> House {
        House::from_toml(
            "width = 5\nheight = 3\n[[furniture]]\nname='t'\ncells=[[4,2],[2,1]]\n[[furniture]]\nname='b'\ncells=[[0,0]]\n",
        )
        .unwrap()
    }

    #[test]
    fn planning_success_on_the_true_law_gives_the_solvers_values() {
        for text in [None, Some("[obstacles]\ncount = 2\nstay = 0.25\n")] {
            let house = match text {
                None => small(),
                Some(extra) => House::from_toml(&format!("width = 5\nheight = 3\n{extra}")).unwrap(),
            };
            let fixed = Until { tolerance: -1.0, max_sweeps: 11 };
            let solver = Solver::new(&house).solve(12);
            let laws: [&dyn ObstacleLaw; 2] = [house.walk(), &EstimatedLaw::of(house.walk().random().unwrap())];
            for law in laws {
                let planned = PlanQuery { until: fixed, ..PlanQuery::new(Criterion::SUCCESS) }.run(&house, law, None);
                assert_eq!(planned.sweeps, 12);
                for (s, (a, b)) in planned.values.iter().zip(solver.values()).enumerate() {
                    assert!((a - b).abs() < 1e-12, "state {s}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn q_rows_are_the_backup_of_the_values_and_only_live_states_are_visited() {
        let house = small();
        let gamma = 0.9;
        let planned = PlanQuery::new(Criterion::discounted(&Rewards::SPEC, gamma)).run(&house, house.walk(), None);
        assert!(planned.change <= Until::MODEL.tolerance);
        for s in 0..house.states().count() as State {
            let live = house.situations().is_live(house.states().parts_of(s));
            assert_eq!(planned.q.is_visited(s), live);
            if !live {
                continue;
            }
            for a in crate::Action::ALL {
                let t = house.transitions(s, a);
                let mut x = t.success - t.collision - t.empty_handed;
                for &(n, p) in t.next() {
                    x += p * f64::from(gamma) * planned.values[n as usize];
                }
                // The rows back up the values one sweep before `values`: within the
                // tolerance of them.
                let got = f64::from(planned.q.row(s)[a as usize]);
                assert!((got - x).abs() < 2.0 * Until::MODEL.tolerance, "state {s} {a}: {got} vs {x}");
            }
        }
    }

    #[test]
    fn a_warm_start_at_the_fixed_point_stops_at_once() {
        let house = small();
        let c = Criterion::discounted(&Rewards::SPEC, 0.99);
        let cold = PlanQuery::new(c).run(&house, house.walk(), None);
        let warm = PlanQuery::new(c).run(&house, house.walk(), Some(cold.values.clone()));
        assert!(warm.sweeps <= 2, "{}", warm.sweeps);
        assert_eq!(warm.q.best_actions(), cold.q.best_actions());
    }

    #[test]
    fn a_plan_reports_its_sweeps_and_reporting_changes_no_value() {
        let house = small();
        let c = Criterion::discounted(&Rewards::SPEC, 0.99);
        let reports = Mutex::new(Vec::new());
        let record = |s: Sweeping| reports.lock().unwrap().push(s);
        let reported = PlanQuery { on_sweep: Some(&record), ..PlanQuery::new(c) }.run(&house, house.walk(), None);
        let silent = PlanQuery::new(c).run(&house, house.walk(), None);
        assert_eq!(reported.values, silent.values);
        let reports = reports.into_inner().unwrap();
        // The first sweep is always reported; every report counts the house's humans.
        let first = reports.first().expect("the first sweep is reported");
        assert!(first.sweeps >= 1 && first.change > 0.0);
        let humans = house.grid().free_cells().len() as u32;
        for pair in reports.windows(2) {
            assert!(pair[0].sweeps <= pair[1].sweeps && pair[0].done <= pair[1].done);
        }
        assert!(reports.iter().all(|r| r.parts == humans && r.done <= humans && r.sweeps < silent.sweeps));
    }
}
