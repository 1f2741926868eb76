//! The finite-horizon optimum one (human, ball) slice at a time, for houses of any size:
//! a human's held phase is solved once, with its values at every number of steps to go,
//! and every ball's fetch phase reads it. A slice's layers take `sets * free` states
//! where the whole table takes every human's and ball's; the values are the whole-table
//! solver's, bit for bit (the same backup, `optimum.rs`).

use rand::RngExt;
use rayon::prelude::*;

use crate::dp::backup::{HumanLaws, Layers, Leads, Slice};
use crate::dp::optimum::{UniformSum, backup_slice, valid_start_sum};
use crate::{House, Parts, episode_rng};

/// The finite-horizon optimum of a house (SPEC §9: the best success probability within
/// `max_steps` steps), computed by slices: memory for one slice a thread, never the
/// whole table.
///
/// ```
/// use househelper_core::{House, SliceSolver, Solver};
///
/// let house = House::default();
/// let by_slices = SliceSolver::new(&house, 10).uniform();
/// assert_eq!(by_slices.success, Solver::new(&house).solve(10).success_uniform());
/// ```
#[derive(Debug, Clone, Copy)]
pub struct SliceSolver<'h> {
    house: &'h House,
    max_steps: u32,
}

/// One human's held phase solved: its values with `0..=max_steps` steps to go (layer
/// `k` holds `k` steps to go, slice-local: `set * free + robot`), and the obstacles'
/// laws of that human, which its fetch phases use too.
pub struct HeldPhase {
    human: u32,
    laws: HumanLaws,
    layers: Vec<f64>,
}

impl HeldPhase {
    /// The human's free-cell index.
    pub fn human(&self) -> u32 {
        self.human
    }
}

/// The optimum from the uniform start distribution, over every slice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformOptimum {
    /// The best success probability: the mean over every valid start.
    pub success: f64,
    /// Valid starts counted.
    pub starts: u64,
    /// (human, ball) slices solved.
    pub slices: u64,
}

/// The optimum from the uniform start distribution estimated from (human, ball) slices
/// drawn at random, each with the probability that a uniform start falls in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledOptimum {
    /// The mean of the drawn slices' mean values over their valid starts: an unbiased
    /// estimate of the best success from uniform starts.
    pub success: f64,
    /// Its standard error (the drawn slices' standard deviation over the square root of
    /// their number; 0 for one draw).
    pub standard_error: f64,
    /// Slices drawn (with replacement).
    pub draws: u64,
    /// Distinct slices among them, each solved once.
    pub slices: u64,
}

impl<'h> SliceSolver<'h> {
    /// The optimum within `max_steps` steps of `house`.
    pub fn new(house: &'h House, max_steps: u32) -> Self {
        SliceSolver { house, max_steps }
    }

    /// Bytes one thread holds while it solves a slice: its human's held phase at every
    /// step to go (8 bytes a state and step), two layers of the fetch phase, its laws
    /// (counted as 16 bytes an outcome, at most `5^K` outcomes a set) and one row.
    pub fn bytes(house: &House, max_steps: u32) -> u64 {
        let slice = house.states().slice_states() as u64;
        slice * 8 * (u64::from(max_steps) + 3)
            + HumanLaws::bytes_bound(house)
            + house.grid().free_cells().len() as u64 * 8
    }

    /// The held phase of the human at free cell `human`: `max_steps` backups of the
    /// states where the robot holds the ball.
    pub fn held(&self, human: u32) -> HeldPhase {
        let house = self.house;
        let slice = house.states().slice_states();
        let laws = HumanLaws::new(house, house.walk(), human);
        let leads = Leads::new(house, human, house.grid().held());
        let mut layers = vec![0.0f64; slice * (self.max_steps as usize + 1)];
        for k in 1..=self.max_steps as usize {
            let (before, rest) = layers.split_at_mut(k * slice);
            let old = &before[(k - 1) * slice..];
            let out = &mut rest[..slice];
            backup_slice(
                &Slice { house, laws: &laws, leads: &leads },
                Layers { same: old, held: old },
                out,
                None,
                None,
            );
        }
        HeldPhase { human, laws, layers }
    }

    /// The fetch phase of `held`'s human with the ball at ball cell `ball`: the best
    /// success probability with `max_steps` steps to go from every state of the slice
    /// (slice-local, `set * free + robot`; 0 where no step starts).
    pub fn fetch(&self, held: &HeldPhase, ball: u32) -> Vec<f64> {
        let house = self.house;
        let slice = house.states().slice_states();
        if ball == house.grid().held() {
            return held.layers[self.max_steps as usize * slice..].to_vec();
        }
        let leads = Leads::new(house, held.human, ball);
        let mut old = vec![0.0f64; slice];
        let mut next = vec![0.0f64; slice];
        for k in 1..=self.max_steps as usize {
            let old_held = &held.layers[(k - 1) * slice..][..slice];
            let layers = Layers { same: &old, held: old_held };
            backup_slice(&Slice { house, laws: &held.laws, leads: &leads }, layers, &mut next, None, None);
            std::mem::swap(&mut old, &mut next);
        }
        old
    }

    /// The best success probability within `max_steps` steps from `p` (one slice
    /// solved: its human's held phase and its own fetch phase).
    pub fn value(&self, p: Parts) -> f64 {
        let held = self.held(p.human);
        let values = self.fetch(&held, p.ball);
        values[(p.obstacle as usize) * self.house.grid().free_cells().len() + p.robot as usize]
    }

    /// The best success probability from the uniform start distribution: every slice
    /// solved, the humans in parallel on rayon's current pool (the same bits whatever
    /// the thread count, and the same as [`crate::Solver`]'s).
    pub fn uniform(&self) -> UniformOptimum {
        let house = self.house;
        // Each slice's sum, added in (human, ball) order as the whole-table solver adds
        // them.
        let per_human: Vec<Vec<UniformSum>> = (0..house.grid().free_cells().len() as u32)
            .into_par_iter()
            .with_max_len(1)
            .map(|human| {
                let held = self.held(human);
                house
                    .situations()
                    .slice_balls(human)
                    .map(|ball| valid_start_sum(house, human, ball, &self.fetch(&held, ball)))
                    .collect()
            })
            .collect();
        let mut total = UniformSum::default();
        for sum in per_human.into_iter().flatten() {
            total.add(sum);
        }
        UniformOptimum { success: total.mean(), starts: total.count, slices: house.states().slice_count() }
    }

    /// The best success from uniform starts estimated from `draws` (human, ball) slices
    /// drawn with replacement from the generator of `seed`, each with the probability
    /// that a uniform start falls in it ([`Starts::slice_start_count`](crate::Starts::slice_start_count)); every distinct
    /// slice solved once, the humans in parallel.
    pub fn sample(&self, draws: u64, seed: u64) -> SampledOptimum {
        let house = self.house;
        let balls = house.grid().held();
        let humans = house.grid().free_cells().len() as u32;
        // Cumulative valid starts over the (human, ball) slices in order.
        let mut cumulative = Vec::with_capacity((humans * balls) as usize);
        let mut total = 0u64;
        for human in 0..humans {
            for ball in 0..balls {
                total += house.starts().slice_start_count(human, ball);
                cumulative.push(total);
            }
        }
        let mut rng = episode_rng(seed, 0);
        let mut drawn: Vec<u32> = (0..draws)
            .map(|_| {
                let r = rng.random_range(0..total);
                cumulative.partition_point(|&c| c <= r) as u32
            })
            .collect();
        let order = drawn.clone();
        drawn.sort_unstable();
        drawn.dedup();
        let mut by_human: Vec<(u32, Vec<u32>)> = Vec::new();
        for &slice in &drawn {
            let (human, ball) = (slice / balls, slice % balls);
            match by_human.last_mut() {
                Some((h, list)) if *h == human => list.push(ball),
                _ => by_human.push((human, vec![ball])),
            }
        }
        let means: Vec<Vec<(u32, f64)>> = by_human
            .par_iter()
            .with_max_len(1)
            .map(|(human, balls_of)| {
                let held = self.held(*human);
                balls_of
                    .iter()
                    .map(|&ball| {
                        let sum = valid_start_sum(house, *human, ball, &self.fetch(&held, ball));
                        (human * balls + ball, sum.mean())
                    })
                    .collect()
            })
            .collect();
        let means: Vec<(u32, f64)> = means.into_iter().flatten().collect();
        let mean_of = |slice: u32| means[means.partition_point(|&(s, _)| s < slice)].1;
        let values: Vec<f64> = order.iter().map(|&s| mean_of(s)).collect();
        let n = values.len() as f64;
        let success = values.iter().sum::<f64>() / n;
        let variance =
            if values.len() > 1 { values.iter().map(|v| (v - success).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        SampledOptimum { success, standard_error: (variance / n).sqrt(), draws, slices: drawn.len() as u64 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Solver;

    fn houses() -> Vec<(&'static str, House)> {
        let read = |name: &str| {
            let path = format!("{}/layouts/{name}", env!("CARGO_MANIFEST_DIR"));
            House::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap()
        };
        vec![
            ("default", House::default()),
            ("lazy", read("lazy-obstacle.toml")),
            ("studio", read("studio.toml")),
            ("two small", House::from_toml("width = 5\nheight = 3\n[obstacles]\ncount = 2\nstay = 0.25\n").unwrap()),
            (
                "heading",
                House::from_toml("width = 4\nheight = 3\n[obstacles]\nwalk = 'heading'\nkeep = 0.6\n").unwrap(),
            ),
            (
                "goal",
                House::from_toml(
                    "width = 4\nheight = 3\n[obstacles]\nwalk = 'goal'\ndestinations = [[0, 0], [3, 2], [1, 2]]\nrationality = 1.0\n[start]\nrobot = [1, 0]\nobstacle = [2, 1]\nhuman = [0, 2]\nball = [3, 1]\n",
                )
                .unwrap(),
            ),
        ]
    }

    #[test]
    fn slices_give_the_whole_tables_values_bit_for_bit() {
        for (name, house) in houses() {
            let steps = 12;
            let whole = Solver::new(&house).solve(steps);
            let solver = SliceSolver::new(&house, steps);
            let slice = house.states().slice_states();
            for human in 0..house.grid().free_cells().len() as u32 {
                let held = solver.held(human);
                for ball in 0..=house.grid().held() {
                    let values = solver.fetch(&held, ball);
                    let start = house.states().slice_start(human, ball) as usize;
                    assert_eq!(values, whole.values()[start..start + slice], "{name}: slice ({human}, {ball})");
                }
            }
            let uniform = solver.uniform();
            assert_eq!(uniform.success, whole.success_uniform(), "{name}");
            assert_eq!(uniform.starts, house.starts().valid_start_count(), "{name}");
            assert_eq!(house.starts().layout_start_value(|p| solver.value(p)), whole.success_start(), "{name}");
        }
    }

    #[test]
    fn the_people_houses_reach_the_reference_figures() {
        // SPEC §10's and §11's independent reference figures within 20 steps (the houses'
        // comments): the heading walk's optimum, and the goal walk's full-information
        // optimum (the destinations seen), from uniform starts and from the layout's;
        // SPEC §11's person with a 3 x 3 body who makes two moves a step.
        for (name, uniform, start) in [
            ("people-heading.toml", 0.948_658, 0.998_558),
            ("people-goal.toml", 0.927_995, 0.999_984),
            ("body-studio.toml", 0.537_875, 0.343_969),
        ] {
            let path = format!("{}/layouts/{name}", env!("CARGO_MANIFEST_DIR"));
            let house = House::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let solver = SliceSolver::new(&house, 20);
            let got = solver.uniform();
            assert!((got.success - uniform).abs() < 5e-7, "{name}: {} vs {uniform}", got.success);
            assert_eq!(got.starts, house.starts().valid_start_count(), "{name}");
            let from_start = house.starts().layout_start_value(|p| solver.value(p)).unwrap();
            assert!((from_start - start).abs() < 5e-7, "{name}: {from_start} vs {start}");
        }
    }

    #[test]
    fn the_same_bits_whatever_the_thread_count() {
        for text in [
            "width = 5\nheight = 3\n[obstacles]\ncount = 2\n",
            "width = 5\nheight = 3\n[obstacles]\nwalk = 'goal'\ndestinations = [[0, 0], [4, 2]]\nrationality = 1.0\n",
        ] {
            let house = House::from_toml(text).unwrap();
            let on = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| (SliceSolver::new(&house, 9).uniform(), SliceSolver::new(&house, 9).sample(40, 3)))
            };
            assert_eq!(on(1), on(3), "{text}");
        }
    }

    #[test]
    fn sampled_slices_estimate_the_uniform_optimum() {
        let house = House::default();
        let solver = SliceSolver::new(&house, 15);
        let exact = solver.uniform().success;
        let sampled = solver.sample(400, 7);
        assert_eq!(sampled.draws, 400);
        assert!(sampled.slices <= 400 && sampled.slices > 100, "{sampled:?}");
        assert!(sampled.standard_error > 0.0, "{sampled:?}");
        assert!((sampled.success - exact).abs() < 4.0 * sampled.standard_error, "{sampled:?} vs {exact}");
        // Every slice drawn is one a uniform start can fall in: no slice of a ball on the
        // human's cell, none held.
        let one = solver.sample(1, 7);
        assert_eq!((one.draws, one.slices, one.standard_error), (1, 1, 0.0));
    }
}
