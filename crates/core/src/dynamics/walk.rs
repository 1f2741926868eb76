//! How one obstacle moves in step 5 (SPEC §3, §9, §10): a [`Walk`] is one obstacle's
//! turn by its local picture alone, sampled and exact in one implementation; the walks
//! that remember (SPEC §10: [`crate::HeadingWalk`], [`crate::GoalWalk`]) add a
//! [`Course`] to each obstacle. [`ObstacleLaw`] is what the planners read of a law (the
//! house's own walk, [`crate::HouseWalk`], or a learner's estimate,
//! [`crate::EstimatedLaw`]); the obstacles' turns together are [`crate::Turns`].

use rand::Rng;

use crate::House;

/// How one obstacle moves in its turn (SPEC §3 step 5, §9), given its *local picture*:
/// which of its four neighbours are open (free, not the human's cell, not another
/// obstacle's at that moment), as the bits `1 << d` of the directions `d` (the
/// [`crate::Action`] ids: up, down, left, right).
///
/// The exact law ([`Walk::split`]) and the sampled move ([`Walk::sample`]) live in the
/// same implementation, and `sampled_turns_follow_the_exact_law` holds every walk's two
/// to each other.
pub trait Walk: Sync {
    /// Splits `mass` over the outcomes of an obstacle whose open neighbours are `open`:
    /// `out[0]` the share of staying, `out[1 + d]` of moving in direction `d` (0 for a
    /// direction that is not open). The shares sum to `mass`.
    fn split(&self, open: u8, mass: f64, out: &mut [f64; 5]);

    /// One turn drawn from `rng`, for an obstacle whose open neighbours are `open`, `n`
    /// of them (`open.count_ones()`, which the caller has at hand): `None` when it
    /// stays by the walk's choice, else `Some(j)`, a move to its `j`-th open side in
    /// direction order. With no open side (`n == 0`) it is `Some(0)`, and the obstacle
    /// stays where it is: the move tables' first entry is then its own cell, so the
    /// step reads it without a branch.
    fn sample<R: Rng + ?Sized>(&self, open: u8, n: u32, rng: &mut R) -> Option<usize>
    where
        Self: Sized;
}

/// What an obstacle carries beside its cell with the walks of SPEC §10: its heading
/// (0 for none, `1 + d` after a move in direction `d`: the number of the outcome that
/// made it) and its destination (an index into the goal walk's list; 0 without one).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub(crate) struct Course {
    pub(crate) heading: u8,
    pub(crate) destination: u8,
}

/// What the obstacles' turns carry beside their cells: each obstacle's [`Course`]
/// (`[Course; 4]`), or nothing ([`NoCourses`], a zero-sized stand-in with which the
/// turns compile to the walk of cells alone).
pub(crate) trait Courses: Copy {
    /// Obstacle `i`'s course (the default without courses).
    fn get(&self, i: usize) -> Course;
    /// Sets obstacle `i`'s course (nothing without courses).
    fn set(&mut self, i: usize, course: Course);
    /// The first `k` courses (none without courses).
    fn first(&self, k: usize) -> &[Course];
}

impl Courses for [Course; 4] {
    #[inline]
    fn get(&self, i: usize) -> Course {
        self[i]
    }
    #[inline]
    fn set(&mut self, i: usize, course: Course) {
        self[i] = course;
    }
    #[inline]
    fn first(&self, k: usize) -> &[Course] {
        &self[..k]
    }
}

/// No course: the random walk's and the estimate's turns.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NoCourses;

impl Courses for NoCourses {
    #[inline]
    fn get(&self, _: usize) -> Course {
        Course::default()
    }
    #[inline]
    fn set(&mut self, _: usize, _: Course) {}
    #[inline]
    fn first(&self, _: usize) -> &[Course] {
        &[]
    }
}

/// The probability `x` (in `[0, 1)`) as a threshold on a 64-bit draw: `x * 2^64`, 0 for
/// `x = 0` (no draw is made then); a positive `x` below 2^-64 still draws.
pub(crate) fn below(x: f64) -> u64 {
    ((x * 18_446_744_073_709_551_616.0) as u64).max(u64::from(x > 0.0))
}

/// The direction of the `j`-th open side of `open` in direction order (the lowest when
/// `j` is past them).
#[inline]
pub(crate) fn nth_open(open: u8, j: usize) -> usize {
    let mut bits = open;
    for _ in 0..j {
        bits &= bits.wrapping_sub(1);
    }
    if bits == 0 { open.trailing_zeros() as usize } else { bits.trailing_zeros() as usize }
}

/// What the planners read of a law of the obstacles: the next configurations from a
/// configuration, each with its probability. Every [`Walk`] (a law by local picture, as
/// an estimate) is one, and so is the house's own [`crate::HouseWalk`].
pub trait ObstacleLaw: Sync {
    /// The law of the obstacles' next configuration from configuration `set` with the
    /// human at free cell `human`: `(rank, probability)` pairs, distinct, summing to 1,
    /// written into `out`.
    fn law(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>);

    /// [`ObstacleLaw::law`] and, into `passes`, where bodies pass over cells they do not
    /// cover at the end (SPEC §11, a pace above 1): by default none (a law of one move a
    /// step; the house's own walk knows its pace).
    fn law_passing(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>, passes: &mut Vec<Pass>) {
        self.law(house, human, set, out);
        passes.clear();
    }
}

/// A body passing over a cell during a step (SPEC §11): of the paths to configuration
/// `next`, those whose bodies cover free cell `cell` at some move before the last
/// round, though no body of `next` covers it, have probability `share`. A robot at
/// `cell` is hit on those paths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pass {
    /// The configuration the paths end in.
    pub next: u64,
    /// The free cell passed over.
    pub cell: u16,
    /// The probability of those paths.
    pub share: f64,
}

impl<W: Walk + ?Sized> ObstacleLaw for W {
    fn law(&self, house: &House, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        house.turns().obstacles_law(self, human, set, out);
    }
}

/// One obstacle's turn as it sees it: its open sides (the bits `1 << d`) and, for each
/// open direction `d`, the free cell `to[d]` it leads to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Turn {
    pub(crate) open: u8,
    pub(crate) to: [u32; 4],
}

impl Turn {
    /// The number of open sides.
    #[inline]
    pub(crate) fn sides(&self) -> u32 {
        self.open.count_ones()
    }

    /// The direction of the `j`-th open side in direction order, if there is one.
    #[inline]
    pub(crate) fn direction(&self, j: usize) -> Option<usize> {
        // Clear the `j` lowest open bits; the lowest left is the direction.
        let mut open = self.open;
        for _ in 0..j {
            open &= open.wrapping_sub(1);
        }
        (open != 0).then(|| open.trailing_zeros() as usize)
    }
}

/// What [`crate::Turns::obstacle_turns`] follows of one turn, naming an outcome `o` by 0 for
/// staying and `1 + d` for a move in open direction `d`. The obstacle's heading becomes
/// `o`; its destination stays unless the turn names a new one (the goal walk's step 1).
pub(crate) enum Follow<S> {
    /// This one outcome, with this state (a sampled turn).
    One(usize, S),
    /// For each outcome, `Some(state)` to follow it with that state.
    Each([Option<S>; 5]),
    /// This destination and this outcome, with this state (a sampled goal turn).
    OneTo(u8, usize, S),
    /// For each of the destinations (the first ones of the list that have an entry),
    /// each outcome as [`Follow::Each`].
    EachTo([u8; 8], [[Option<S>; 5]; 8]),
}

/// The outcomes of `shares` (by outcome, as [`Follow`] names them) that can happen, each
/// with its share.
pub(crate) fn possible(shares: [f64; 5]) -> [Option<f64>; 5] {
    shares.map(|share| (share > 0.0).then_some(share))
}

/// One obstacle's turn as its walk reads it: the human's free cell, the obstacle's free
/// cell `from`, its local picture and its course.
#[derive(Clone, Copy)]
pub(crate) struct TurnAt<'t> {
    pub(crate) human: u32,
    pub(crate) from: u32,
    pub(crate) turn: &'t Turn,
    pub(crate) course: Course,
}
