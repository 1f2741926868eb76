//! Value iteration one (human, ball) slice at a time (the model learner's criterion on
//! any walk): a human's held phase is iterated to convergence alone (no step leaves
//! it for a fetch phase), then each ball's fetch phase against the converged held
//! values. Each phase is swept in place (Gauss-Seidel: a set's row reads the rows
//! already backed up this sweep), which reaches the tolerance in fewer sweeps than the
//! whole-table planner's Jacobi sweeps. Memory for one slice; the same fixed point as
//! the whole-table planner ([`crate::PlanQuery`]), held to it by its tests.

use crate::dp::backup::{HumanLaws, Leads, Slice};
use crate::dp::value_iteration::backup_in_place;
use crate::{Criterion, House, ObstacleLaw, Until};

/// Value iteration of `criterion` on `house` with the obstacles moving by `walk`, one
/// slice at a time.
///
/// ```
/// use househelper_core::{Criterion, House, Rewards, SlicePlanner, Until};
///
/// let house = House::from_toml("width = 4\nheight = 3\n").unwrap();
/// let planner = SlicePlanner::new(&house, house.walk(), Criterion::discounted(&Rewards::SPEC, 0.95), Until::MODEL);
/// let held = planner.held(0);
/// let slice = planner.fetch(&held, 5);
/// assert_eq!(slice.q.len(), house.states().slice_states());
/// assert!(slice.values.iter().any(|&v| v > 0.5));
/// ```
pub struct SlicePlanner<'h, W: ObstacleLaw + ?Sized> {
    house: &'h House,
    walk: &'h W,
    criterion: Criterion,
    until: Until,
}

/// One phase of a slice planned: its values and Q rows (slice-local, `set * free +
/// robot`; 0 where no step starts), how many sweeps it took and the largest change of
/// its last sweep but one.
#[derive(Debug, Clone)]
pub struct PhasePlan {
    /// The human's free-cell index.
    pub human: u32,
    /// The ball's ball-cell index ([`crate::Grid::held`] for the held phase).
    pub ball: u32,
    /// The values of the phase's states.
    pub values: Vec<f64>,
    /// The Q values of the phase's states: `q[i][a]` the value of action `a` followed by
    /// the greedy policy (f32).
    pub q: Vec<[f32; 4]>,
    /// Sweeps made, the last (which writes the Q rows) included.
    pub sweeps: u32,
    /// The largest change of a value in the last sweep but one.
    pub change: f64,
}

/// A human's held phase planned, with the laws its fetch phases use too.
pub struct HeldPlan {
    laws: HumanLaws,
    /// The held phase's plan.
    pub plan: PhasePlan,
}

impl HeldPlan {
    /// Bytes its laws take.
    pub(crate) fn laws_bytes(&self) -> u64 {
        self.laws.bytes()
    }
}

impl<'h, W: ObstacleLaw + ?Sized> SlicePlanner<'h, W> {
    /// A planner of `criterion` until `until`.
    pub fn new(house: &'h House, walk: &'h W, criterion: Criterion, until: Until) -> Self {
        SlicePlanner { house, walk, criterion, until }
    }

    /// At most the bytes one slice's planning holds: a phase's values (counted twice,
    /// for the values it returns beside those it sweeps), its Q rows, its leads and
    /// (counted as at most `5^K` outcomes a set) its laws; a held phase kept beside it
    /// doubles the values and rows.
    pub fn bytes(house: &House) -> u64 {
        let slice = house.states().slice_states() as u64;
        slice * (2 * 8 + 16 + 8 + 8 + 16) + HumanLaws::bytes_bound(house)
    }

    /// The held phase of the human at free cell `human`, iterated alone until it
    /// converges.
    pub fn held(&self, human: u32) -> HeldPlan {
        let laws = HumanLaws::new(self.house, self.walk, human);
        let plan = self.iterate(&laws, human, self.house.grid().held(), None);
        HeldPlan { laws, plan }
    }

    /// The fetch phase of `held`'s human with the ball at ball cell `ball` (not held),
    /// iterated against the held phase's values until it converges.
    pub fn fetch(&self, held: &HeldPlan, ball: u32) -> PhasePlan {
        if ball == self.house.grid().held() {
            return held.plan.clone();
        }
        self.iterate(&held.laws, held.plan.human, ball, Some(&held.plan.values))
    }

    /// Gauss-Seidel sweeps of one phase in place from values 0 until `until`, reading
    /// `held` (this phase's own values when `None`), then one more that writes the Q
    /// rows.
    fn iterate(&self, laws: &HumanLaws, human: u32, ball: u32, held: Option<&[f64]>) -> PhasePlan {
        let house = self.house;
        let slice = house.states().slice_states();
        let leads = Leads::new(house, human, ball);
        let mut values = vec![0.0f64; slice];
        let mut q = vec![[0.0f32; 4]; slice];
        let phase = Slice { house, laws, leads: &leads };
        let sweep = |values: &mut [f64], rows: Option<&mut [[f32; 4]]>| {
            backup_in_place(&phase, &self.criterion, values, held, rows)
        };
        let (mut sweeps, mut change) = (0, f64::INFINITY);
        while sweeps < self.until.max_sweeps && change > self.until.tolerance {
            change = sweep(&mut values, None);
            sweeps += 1;
        }
        sweep(&mut values, Some(&mut q));
        PhasePlan { human, ball, values, q, sweeps: sweeps + 1, change }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EstimatedLaw, PlanQuery, Rewards};

    /// Plans `house` on `walk` whole and slice by slice, both iterated to 1e-12, and
    /// asserts every value within 1e-9 and every greedy action one of the whole
    /// table's best (within 1e-6 of its best Q value); returns how many states have a
    /// value above 0 slice by slice, and in the whole table.
    fn assert_slices_reach_the_whole_table(name: &str, house: &House, walk: &dyn ObstacleLaw) -> (usize, usize) {
        let until = Until { tolerance: 1e-12, max_sweeps: 100_000 };
        let criterion = Criterion::discounted(&Rewards::SPEC, 0.9);
        let whole = PlanQuery { until, ..PlanQuery::new(criterion) }.run(house, walk, None);
        let planner = SlicePlanner::new(house, walk, criterion, until);
        let mut valued = 0;
        for human in 0..house.grid().free_cells().len() as u32 {
            let held = planner.held(human);
            for ball in 0..=house.grid().held() {
                let plan = planner.fetch(&held, ball);
                let start = house.states().slice_start(human, ball) as usize;
                for (i, (&v, row)) in plan.values.iter().zip(&plan.q).enumerate() {
                    let (state, w) = ((start + i) as crate::State, whole.values[start + i]);
                    assert!((v - w).abs() < 1e-9, "{name} ({human}, {ball}) {i}: {v} vs {w}");
                    let full = whole.q.row(state);
                    let best = full.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                    let chosen = crate::best_lowest(row) as usize;
                    assert!(full[chosen] >= best - 1e-6, "{name} ({human}, {ball}) {i}: {row:?} vs {full:?}");
                    valued += usize::from(v > 0.0);
                }
            }
        }
        (valued, whole.values.iter().filter(|&&v| v > 0.0).count())
    }

    /// Slice by slice, value iteration reaches the whole-table planner's fixed point:
    /// both iterated to 1e-12, every value within 1e-9 and every greedy action one of
    /// the whole table's best (within 1e-6 of its best Q value).
    #[test]
    fn slices_reach_the_whole_tables_fixed_point() {
        // Two obstacles among furniture: the studio's bed and table (layouts/studio.toml)
        // in a 4x3 flat, 37,908 states where the studio's 825,384 took two thirds of
        // this test's time (the default house is the large one).
        let studio = "width = 4\nheight = 3\n[[furniture]]\nname = 'bed'\ncells = [[0, 0], [1, 0]]\n\
                      [[furniture]]\nname = 'table'\ncells = [[3, 2]]\n[obstacles]\ncount = 2\n";
        let houses = [
            ("small", House::from_toml("width = 5\nheight = 3\n[[furniture]]\nname='t'\ncells=[[4,2]]\n").unwrap()),
            ("lazy", House::from_toml("width = 4\nheight = 3\n[obstacles]\nstay = 0.25\n").unwrap()),
            ("two small", House::from_toml("width = 4\nheight = 3\n[obstacles]\ncount = 2\n").unwrap()),
            ("small studio", House::from_toml(studio).unwrap()),
            ("default", House::default()),
        ];
        for (name, house) in houses {
            let estimated = EstimatedLaw::of(house.walk().random().unwrap());
            let walks: [&dyn ObstacleLaw; 2] = [house.walk(), &estimated];
            // The default house on its own walk only: 1.6 M states iterated to 1e-12.
            let walks = if name == "default" { &walks[..1] } else { &walks[..] };
            for &walk in walks {
                assert_slices_reach_the_whole_table(name, &house, walk);
            }
        }
    }

    /// The estimate of exact counts of `house`'s obstacles walking with headings, the
    /// obstacle at free cell `c` keeping its heading with `keep(c)`: 100 turns of each
    /// (cell, picture, heading), split as SPEC §10's heading walk splits them.
    fn headed_estimate(house: &House, keep: impl Fn(u32) -> f64) -> crate::Estimate {
        use crate::{HEADINGS, PICTURES};
        let free = house.grid().free_cells().len();
        let mut celled = vec![[0.0f64; 5]; free * PICTURES * HEADINGS];
        let mut headed = [[[0.0f64; 5]; HEADINGS]; PICTURES];
        let mut counts = [[0.0f64; 5]; PICTURES];
        for (i, row) in celled.iter_mut().enumerate() {
            let (cell, picture, heading) = (i / (PICTURES * HEADINGS), (i / HEADINGS) % PICTURES, i % HEADINGS);
            crate::HeadingWalk::new(0.0, keep(cell as u32)).split(picture as u8, heading as u8, 100.0, row);
            for o in 0..5 {
                headed[picture][heading][o] += row[o];
                counts[picture][o] += row[o];
            }
        }
        let estimate = crate::Estimate::from_counts(counts).unwrap().with_headed_counts(headed).unwrap();
        estimate.with_cell_counts(free, celled).unwrap()
    }

    /// On houses whose obstacles walk with headings (SPEC §10), the same fixed point
    /// slice by slice for each law the model learner plans with: the house's own walk,
    /// a law by (picture, heading) and a law per cell.
    #[test]
    fn slices_reach_the_whole_tables_fixed_point_with_headings() {
        let heading = |count: u32, width: u32| {
            let text =
                format!("width = {width}\nheight = 2\n[obstacles]\ncount = {count}\nwalk = \"heading\"\nkeep = 0.6\n");
            House::from_toml(&text).unwrap()
        };
        for house in [heading(1, 4), heading(2, 3)] {
            let by_heading = headed_estimate(&house, |_| 0.6).plan_law();
            assert!(matches!(by_heading, crate::PlanLaw::Heading(_)), "the heading test finds headings");
            let per_cell = headed_estimate(&house, |c| 0.2 * f64::from(c % 4)).plan_law();
            assert!(matches!(per_cell, crate::PlanLaw::Cell(_)), "the cell test finds cells");
            let walks: [&dyn ObstacleLaw; 3] = [house.walk(), &by_heading, &per_cell];
            for (w, &walk) in walks.iter().enumerate() {
                let (checked, valued) = assert_slices_reach_the_whole_table(&format!("law {w}"), &house, walk);
                assert!(checked == valued && valued > 1000, "law {w}: {checked} states with a value of {valued}");
            }
        }
    }

    #[test]
    fn a_held_phase_converges_on_its_own_and_every_ball_reads_it() {
        let house = House::default();
        let criterion = Criterion::discounted(&Rewards::SPEC, 0.99);
        let planner = SlicePlanner::new(&house, house.walk(), criterion, Until::MODEL);
        let held = planner.held(4);
        assert!(held.plan.change <= Until::MODEL.tolerance && held.plan.sweeps > 2, "{:?}", held.plan.sweeps);
        let fetch = planner.fetch(&held, 10);
        assert!(fetch.change <= Until::MODEL.tolerance);
        assert_eq!(planner.fetch(&held, house.grid().held()).values, held.plan.values);
    }
}
