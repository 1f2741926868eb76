//! The one backup kernel of the dynamic programs: a state's action is the robot's half
//! of a step ([`House::robot_half`], worked out once a phase: [`Leads`]) and then the
//! mean over the obstacles' next sets of what follows, and that mean depends only on
//! the obstacles' set and the cell the robot moved to. So it is taken once per (set,
//! cell) for every action that leads there, along contiguous rows of the slice, in one
//! place ([`mean_of_rows`]): on values [`prepare`]d once a backup by the optimum (its
//! values and its costs) and the exact evaluation ([`obstacles_half`]), on the old
//! values themselves by value iteration ([`discounted_obstacles_half`]). What a lead is
//! worth is read in one place too ([`StepEnds::of`]).

use crate::dynamics::walk::Pass;
use crate::{Action, House, ObstacleLaw, Outcome, Parts};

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

/// What the obstacles' half of a backup reads, prepared once a backup of the slice of
/// `ball`: for every obstacles' set `o` and free cell `t`, `out[o * free + t]` is
/// `collision` when a body of `o` covers `t` (SPEC §3 step 6, §11), else `next(holding,
/// o * free + t)`, the value of the next state (in the held phase when the robot holds
/// the ball at `t`, else in this one).
pub(crate) fn prepare<V: Value>(
    house: &House,
    ball: u32,
    collision: V,
    next: impl Fn(bool, usize) -> V,
    out: &mut [V],
) {
    let free = house.grid().free_cells().len();
    let holds = house.grid.holds_at(ball);
    for (o, row) in out.chunks_exact_mut(free).enumerate() {
        let base = o * free;
        for (t, (v, &holding)) in row.iter_mut().zip(holds).enumerate() {
            *v = next(holding, base + t);
        }
        house.bodies().each_covered(o as u64, |c| row[c] = collision);
    }
}

/// The mean over the law `next_sets` of the rows of the next sets in `rows`, for every
/// free cell at once: `after[t]` is the sum over `(o, share)` of `share * rows[o * free +
/// t]` (`free` being `after.len()`), the terms added in the order of the law from
/// [`Value::ZERO`]. A loop without branches, which the compiler vectorises; every
/// backup's obstacles' mean is this one.
#[inline]
pub(crate) fn mean_of_rows<V: Value>(next_sets: &[(u64, f64)], rows: &[V], after: &mut [V]) {
    let free = after.len();
    after.fill(V::ZERO);
    for &(o, share) in next_sets {
        let row = &rows[o as usize * free..][..free];
        for (out, &v) in after.iter_mut().zip(row) {
            out.add_share(share, v);
        }
    }
}

/// The obstacles' half of a backup in the slice of `human`, from the obstacles' set
/// `set` whose next sets are `laws.of(set)`: for every free cell `t` the robot may have
/// moved to (neither the human's nor in a body of `set`), `after[t]` is the mean over
/// the law of `prepared[o * free + t]` ([`prepare`], [`mean_of_rows`]), the paths on
/// which a body passes over `t` (SPEC §11, [`HumanLaws::passes_of`]) counted as
/// `collision` instead. The other cells get [`Value::ZERO`]: no action leads there.
#[inline]
pub(crate) fn obstacles_half<V: Value>(
    house: &House,
    human: u32,
    set: u64,
    laws: &HumanLaws,
    prepared: &[V],
    collision: V,
    after: &mut [V],
) {
    let free = house.grid().free_cells().len();
    mean_of_rows(laws.of(set), prepared, &mut after[..free]);
    if house.body().pace() > 1 {
        for pass in laws.passes_of(set) {
            let t = usize::from(pass.cell);
            after[t].add_share(pass.share, collision);
            after[t].add_share(-pass.share, prepared[pass.next as usize * free + t]);
        }
    }
    after[human as usize] = V::ZERO;
    house.bodies().each_covered(set, |c| after[c] = V::ZERO);
}

/// What a step of the discounted task earns before its end is known (value iteration's
/// [`discounted_obstacles_half`]): `step + gamma * v` when it goes on to a state of
/// value `v`, `collision` when a body meets the robot.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Discounted {
    pub(crate) step: f64,
    pub(crate) gamma: f64,
    pub(crate) collision: f64,
}

/// The obstacles' half of value iteration's backup of the slice of `ball`, from the
/// obstacles' set `set`: for every free cell `t` the robot may have moved to, `after[t]`
/// is the mean over the law of `step + gamma * v`, `v` the old value of the next state
/// (in the held phase when the robot grasps the ball at `t`), or `collision` where a
/// body of the next set covers `t` or passes over it (SPEC §11). Cells no action leads
/// to hold what they may.
///
/// The mean is [`mean_of_rows`] on the old values themselves, not on values
/// [`prepare`]d: the step's reward and the discount are applied to the mean, then each
/// next set's bodies corrected to a collision, and the cells where the robot grasps
/// summed again from the held phase. The same numbers as [`obstacles_half`] on
/// prepared values up to rounding (value iteration's tests hold it to the optimum's
/// values), in the order of terms value iteration has always added, so that its plans
/// keep their bits.
#[inline]
pub(crate) fn discounted_obstacles_half(
    house: &House,
    laws: &HumanLaws,
    ball: u32,
    set: u64,
    old: Layers<'_, f64>,
    d: Discounted,
    after: &mut [f64],
) {
    let free = house.grid().free_cells().len();
    let (old_same, old_held) = (old.same, old.held);
    let next_sets = laws.of(set);
    mean_of_rows(next_sets, old_same, &mut after[..free]);
    let mass = next_sets.iter().fold(0.0, |mass, &(_, share)| mass + share);
    for a in after.iter_mut() {
        *a = d.step * mass + d.gamma * *a;
    }
    for &(o, share) in next_sets {
        house.bodies().each_covered(o, |t| {
            after[t] += share * (d.collision - d.step - d.gamma * old_same[o as usize * free + t]);
        });
    }
    let passes = laws.passes_of(set);
    for pass in passes {
        let (o, t) = (pass.next as usize, usize::from(pass.cell));
        after[t] += pass.share * (d.collision - d.step - d.gamma * old_same[o * free + t]);
    }
    if ball == house.grid().held() {
        return;
    }
    let grasp_at = house.grid.holds_at(ball);
    for t in (0..free).filter(|&t| grasp_at[t]) {
        let mut sum = 0.0;
        for &(o, share) in next_sets {
            sum += share
                * if house.bodies().set_has(o, t as u32) {
                    d.collision
                } else {
                    d.step + d.gamma * old_held[o as usize * free + t]
                };
        }
        for pass in passes.iter().filter(|pass| usize::from(pass.cell) == t) {
            let o = pass.next as usize;
            sum += pass.share * (d.collision - d.step - d.gamma * old_held[o * free + t]);
        }
        after[t] = sum;
    }
}

/// What each end of a step is worth to a backup: a success, a collision, meeting the
/// human empty-handed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepEnds<V> {
    pub(crate) success: V,
    pub(crate) collision: V,
    pub(crate) empty_handed: V,
}

impl<V: Copy> StepEnds<V> {
    /// What the lead `to` ([`Leads`]) is worth: its end's value, or `after[to]` (the
    /// obstacles' half) when the robot moved to free cell `to`.
    #[inline]
    pub(crate) fn of(&self, to: u16, after: &[V]) -> V {
        match to {
            Leads::SUCCESS => self.success,
            Leads::COLLISION => self.collision,
            Leads::EMPTY_HANDED => self.empty_handed,
            t => after[usize::from(t)],
        }
    }
}

/// One phase of a slice as its backups read it: the house, the obstacles' laws of its
/// human and where its actions lead (which know the human and the ball).
#[derive(Clone, Copy)]
pub(crate) struct Slice<'a> {
    pub(crate) house: &'a House,
    pub(crate) laws: &'a HumanLaws,
    pub(crate) leads: &'a Leads,
}

/// The obstacles' law from every set of one human's slices, computed once for all the
/// backups of that human (every step or sweep, the held phase and every ball's):
/// `entries[offsets[set]..offsets[set + 1]]`, as [`Turns::obstacles_law`] gives them.
///
/// With a pace above 1 (SPEC §11), also where bodies pass over cells on the way
/// (`passes[pass_offsets[set]..pass_offsets[set + 1]]`, [`ObstacleLaw::law_passing`]).
pub(crate) struct HumanLaws {
    offsets: Vec<usize>,
    entries: Vec<(u64, f64)>,
    pass_offsets: Vec<usize>,
    passes: Vec<Pass>,
}

impl HumanLaws {
    /// The laws by `walk` with the human at free cell `human`.
    pub(crate) fn new<W: ObstacleLaw + ?Sized>(house: &House, walk: &W, human: u32) -> HumanLaws {
        let sets = house.sets().set_count();
        let (mut offsets, mut entries, mut one) = (Vec::with_capacity(sets + 1), Vec::new(), Vec::new());
        let (mut pass_offsets, mut passes, mut passing) = (Vec::with_capacity(sets + 1), Vec::new(), Vec::new());
        offsets.push(0);
        pass_offsets.push(0);
        for set in 0..sets as u64 {
            walk.law_passing(house, human, set, &mut one, &mut passing);
            entries.extend_from_slice(&one);
            offsets.push(entries.len());
            passes.extend_from_slice(&passing);
            pass_offsets.push(passes.len());
        }
        HumanLaws { offsets, entries, pass_offsets, passes }
    }

    /// Where bodies pass over cells on the way from set `set` (none with a pace of 1).
    #[inline]
    pub(crate) fn passes_of(&self, set: u64) -> &[Pass] {
        &self.passes[self.pass_offsets[set as usize]..self.pass_offsets[set as usize + 1]]
    }

    /// At most the bytes a human's laws take: 16 bytes an outcome, at most `5^K`
    /// outcomes a configuration (`(5 (D - 1))^K` with the goal walk's `D > 2`
    /// destinations, which an obstacle may pick among), and never more than a slice's
    /// states.
    pub(crate) fn bytes_bound(house: &House) -> u64 {
        let per_turn = 5 * u64::from(house.walk().destination_count().saturating_sub(1).max(1));
        let outcomes = per_turn.pow(house.obstacle_count()).min(house.states().slice_states() as u64);
        outcomes * house.sets().set_count() as u64 * 16
    }

    /// Bytes these laws take.
    pub(crate) fn bytes(&self) -> u64 {
        let passes = self.passes.len() * std::mem::size_of::<Pass>() + self.pass_offsets.len() * 8;
        (self.entries.len() * 16 + self.offsets.len() * 8 + passes) as u64
    }

    /// The law of the next set from set `set`.
    #[inline]
    pub(crate) fn of(&self, set: u64) -> &[(u64, f64)] {
        &self.entries[self.offsets[set as usize]..self.offsets[set as usize + 1]]
    }
}

/// The values a backup of one slice reads: those of the slice itself (`same`) and of
/// its human's held phase (`held`; the same values when the slice is the held phase),
/// one step fewer to go (or one sweep before).
#[derive(Clone, Copy)]
pub(crate) struct Layers<'a, V> {
    pub(crate) same: &'a [V],
    pub(crate) held: &'a [V],
}

impl<V: Copy> Layers<'_, V> {
    /// The value of the slice-local state `at`, in the held phase when `holding`.
    #[inline]
    pub(crate) fn at(&self, holding: bool, at: usize) -> V {
        if holding { self.held[at] } else { self.same[at] }
    }
}

/// Where each action of each state of one phase of a slice leads (SPEC §3 steps 1-4,
/// [`House::robot_half`]), worked out once for all the backups of that phase: per
/// slice-local state, for each action, the free cell the robot is on once it moved
/// (and grasped), or the end the step comes to there ([`Leads::SUCCESS`],
/// [`Leads::COLLISION`], [`Leads::EMPTY_HANDED`]); a state where no step starts has
/// [`Leads::DEAD`] first.
pub(crate) struct Leads {
    pub(crate) to: Vec<[u16; 4]>,
    /// The slice's human (a free cell).
    pub(crate) human: u32,
    /// The slice's ball: a ball cell, or held.
    pub(crate) ball: u32,
}

impl Leads {
    /// The step ends in success.
    pub(crate) const SUCCESS: u16 = u16::MAX;
    /// The step ends in a collision.
    pub(crate) const COLLISION: u16 = u16::MAX - 1;
    /// The step ends meeting the human empty-handed.
    pub(crate) const EMPTY_HANDED: u16 = u16::MAX - 2;
    /// No step starts from this state (it is not live).
    pub(crate) const DEAD: u16 = u16::MAX - 3;

    /// The leads of the slice of `human` and `ball` (a ball cell, or held).
    pub(crate) fn new(house: &House, human: u32, ball: u32) -> Leads {
        let free = house.grid().free_cells().len() as u32;
        let mut to = Vec::with_capacity(house.states().slice_states());
        for set in 0..house.sets().set_count() as u64 {
            for robot in 0..free {
                let p = Parts { robot, obstacle: set, human, ball };
                if !house.situations().is_live(p) {
                    to.push([Leads::DEAD; 4]);
                    continue;
                }
                to.push(Action::ALL.map(|action| match house.robot_half(p, action) {
                    Ok(moved) => moved.robot as u16,
                    Err(Outcome::Success) => Leads::SUCCESS,
                    Err(Outcome::Collision) => Leads::COLLISION,
                    Err(Outcome::EmptyHanded) => Leads::EMPTY_HANDED,
                }));
            }
        }
        Leads { to, human, ball }
    }

    /// What the four actions of the slice-local state `i` are worth ([`StepEnds::of`]),
    /// or `None` where no step starts.
    #[inline]
    pub(crate) fn values<V: Copy>(&self, i: usize, ends: &StepEnds<V>, after: &[V]) -> Option<[V; 4]> {
        let lead = self.to[i];
        (lead[0] != Leads::DEAD).then(|| lead.map(|to| ends.of(to, after)))
    }
}
