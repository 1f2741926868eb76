//! The one backup of the dynamic programs: a state's action is the robot's half of a
//! step ([`House::robot_half`]) and then the mean over the obstacles' next sets of what
//! follows, and that mean depends only on the obstacles' set and the cell the robot
//! moved to. So it is taken once per (set, cell) for every action that leads there
//! ([`obstacles_half`]), by the optimum (its values and its costs) and the exact
//! evaluation alike. Value iteration takes the same mean along contiguous rows
//! (`value_iteration.rs`), held to the optimum's values by its tests.

use crate::House;

/// What a backup carries: the optimum's success probability (`f64`), its cost
/// (`f32`), the exact evaluation's three end probabilities.
pub(crate) trait Value: Copy {
    /// Nothing yet.
    const ZERO: Self;
    /// `self += share * v`.
    fn add_share(&mut self, share: f64, v: Self);
}

impl Value for f64 {
    const ZERO: f64 = 0.0;
    #[inline]
    fn add_share(&mut self, share: f64, v: f64) {
        *self += share * v;
    }
}

impl Value for f32 {
    const ZERO: f32 = 0.0;
    #[inline]
    fn add_share(&mut self, share: f64, v: f32) {
        *self += share as f32 * v;
    }
}

impl Value for [f64; 3] {
    const ZERO: [f64; 3] = [0.0; 3];
    #[inline]
    fn add_share(&mut self, share: f64, v: [f64; 3]) {
        for j in 0..3 {
            self[j] += share * v[j];
        }
    }
}

/// The obstacles' half of a backup in the slice of `human` and `ball`, from the
/// obstacles' set `set` whose next sets are `law`: for every free cell `t` the robot
/// may have moved to (neither the human's nor an obstacle's of `set`), `after[t]` is
/// the mean over `law` of `next(holding, o * free + t)`, the value of the next state
/// (in the held slice when the robot holds the ball at `t`, else in this one), a next
/// set holding `t` counting `collision` (SPEC §3 step 6). The other cells get
/// [`Value::ZERO`]: no action leads there.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn obstacles_half<V: Value>(
    house: &House,
    human: u32,
    ball: u32,
    set: u32,
    law: &[(u32, f64)],
    collision: V,
    next: impl Fn(bool, usize) -> V,
    after: &mut [V],
) {
    let free = house.free_cells().len();
    let holds = &house.holding[ball as usize * free..][..free];
    for (t, out) in after.iter_mut().enumerate() {
        if t == human as usize || house.set_has(set, t as u32) {
            *out = V::ZERO;
            continue;
        }
        let mut sum = V::ZERO;
        for &(o, share) in law {
            let v = if house.set_has(o, t as u32) { collision } else { next(holds[t], o as usize * free + t) };
            sum.add_share(share, v);
        }
        *out = sum;
    }
}
