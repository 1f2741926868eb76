//! The dense state index (SPEC §2), `((human * (balls + 1) + ball) * sets + obstacles) *
//! free + robot`, and the (human, ball) slices it is cut into. The house owns one
//! [`StateIndex`]; what a state means (its situation, whether it is live) is the
//! house's.

use crate::world::state::MAX_STATES;
use crate::{Error, Parts, Result, State};

/// The sizes the dense state index is made of.
#[derive(Debug, Clone, Copy)]
pub struct StateIndex {
    /// The free cells (the robot's and the human's places).
    free: usize,
    /// The obstacles' configurations ([`crate::Sets::set_count`]).
    sets: usize,
    /// The ball's places: every ball cell, and held.
    balls: usize,
}

impl StateIndex {
    /// The index of `free` free cells, `sets` configurations of the obstacles and
    /// `ball_cells` ball cells.
    pub(crate) fn new(free: usize, sets: usize, ball_cells: usize) -> StateIndex {
        StateIndex { free, sets, balls: ball_cells + 1 }
    }

    /// Number of states: `free^2 * sets * (ball cells + 1)`, `sets` the obstacles'
    /// configurations ([`crate::Sets::set_count`]; with one obstacle of the random walk
    /// `free^3 * (ball cells + 1)`). The dense state index covers them when there are at
    /// most [`MAX_STATES`] ([`StateIndex::check_dense`]).
    ///
    /// Past `usize::MAX` (a house with far more configurations than any table holds) it
    /// saturates there.
    pub fn count(&self) -> usize {
        let f = self.free;
        f.saturating_mul(f).saturating_mul(self.sets).saturating_mul(self.balls)
    }

    /// The number of states ([`StateIndex::count`]) exactly, however many.
    pub fn total(&self) -> u128 {
        let f = self.free as u128;
        f * f * self.sets as u128 * self.balls as u128
    }

    /// Whether the dense state index covers this house (at most [`MAX_STATES`] states).
    #[inline]
    pub fn is_dense(&self) -> bool {
        self.count() as u64 <= MAX_STATES
    }

    /// The dense state of `p` for an agent playing an episode: [`StateIndex::index`], or 0 in
    /// a house past the dense index, whose agents (baselines, simulations: nothing with
    /// a table) read the situation only.
    #[inline]
    pub fn play_state(&self, p: Parts) -> State {
        if self.is_dense() { self.index(p) } else { 0 }
    }

    /// Whether the dense state index covers this house, so that a whole table of its
    /// states (`what`) can be indexed; else [`Error::TooManyStates`], which points to
    /// the slices.
    pub fn check_dense(&self, what: &str) -> Result<()> {
        let states = self.total();
        if !self.is_dense() {
            return Err(Error::TooManyStates { what: what.to_owned(), states, max: MAX_STATES });
        }
        Ok(())
    }

    /// The dense state index of some indices.
    #[inline]
    pub fn index(&self, p: Parts) -> State {
        let (f, sets, balls) = (self.free as u32, self.sets as u32, self.balls as u32);
        ((p.human * balls + p.ball) * sets + p.obstacle as u32) * f + p.robot
    }

    /// The dense state index of some indices, counted from the first state of their
    /// human (`index(p) - index` of the same human's first state): the states of
    /// one human are contiguous.
    #[inline]
    pub fn index_within_human(&self, p: Parts) -> u32 {
        let (f, sets) = (self.free as u32, self.sets as u32);
        (p.ball * sets + p.obstacle as u32) * f + p.robot
    }

    /// The indices of a dense state. Panics if `state` is out of range.
    pub fn parts_of(&self, state: State) -> Parts {
        assert!((state as usize) < self.count(), "state {state} out of range");
        let (f, sets, balls) = (self.free as u32, self.sets as u32, self.balls as u32);
        let robot = state % f;
        let rest = state / f;
        let obstacle = u64::from(rest % sets);
        let rest = rest / sets;
        Parts { robot, obstacle, human: rest / balls, ball: rest % balls }
    }

    /// The states of one phase of a (human, ball) slice: every obstacle set and robot
    /// cell, `C(free, K) * free`. A slice is its fetch phase (the ball in place) and its
    /// human's held phase, which every ball of that human shares.
    pub fn slice_states(&self) -> usize {
        self.sets.saturating_mul(self.free)
    }

    /// The (human, ball) slices a start can fall in: every human with every ball cell
    /// but the human's own.
    pub fn slice_count(&self) -> u64 {
        self.free as u64 * (self.balls as u64 - 2)
    }

    /// The index of `p` within its (human, ball) slice's phase: `set * free + robot`,
    /// `0..slice_states()`, the order of [`crate::SlicePlanner`]'s rows.
    #[inline]
    pub fn slice_index(&self, p: Parts) -> usize {
        p.obstacle as usize * self.free + p.robot as usize
    }

    /// The dense state index of `p` counted in 64 bits: [`StateIndex::index`] where the
    /// dense index covers the house, and the same formula past it (the `state` column
    /// of a policy planned on demand, for any house).
    pub fn wide_index(&self, p: Parts) -> u64 {
        let (f, sets, balls) = (self.free as u64, self.sets as u64, self.balls as u64);
        ((u64::from(p.human) * balls + u64::from(p.ball)) * sets + p.obstacle) * f + u64::from(p.robot)
    }

    /// The first state of the slice where the human and the ball are fixed; the slice
    /// holds `sets * free` states, robot innermost.
    pub fn slice_start(&self, human: u32, ball: u32) -> State {
        self.index(Parts { robot: 0, obstacle: 0, human, ball })
    }
}
