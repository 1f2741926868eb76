//! How episodes end (SPEC §6), one figure for each of the four ends: [`Ends`] of
//! counts (a block's, an evaluation's) or of probabilities (an exact evaluation's,
//! [`crate::Rates`]). The one type of outcome figures.

use std::ops::{Add, AddAssign};

use serde::{Deserialize, Serialize};

use crate::{End, Outcome};

/// One figure for each way an episode ends: counts, or probabilities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Ends<T> {
    /// The robot reached the human holding the ball.
    pub success: T,
    /// The robot and an obstacle shared a cell.
    pub collision: T,
    /// The robot reached the human without the ball.
    pub empty_handed: T,
    /// Truncated at `max_steps`.
    pub timeout: T,
}

impl<T: Copy> Ends<T> {
    /// The figure of `end`.
    pub fn of(&self, end: End) -> T {
        match end {
            End::Outcome(Outcome::Success) => self.success,
            End::Outcome(Outcome::Collision) => self.collision,
            End::Outcome(Outcome::EmptyHanded) => self.empty_handed,
            End::Timeout => self.timeout,
        }
    }

    fn of_mut(&mut self, end: End) -> &mut T {
        match end {
            End::Outcome(Outcome::Success) => &mut self.success,
            End::Outcome(Outcome::Collision) => &mut self.collision,
            End::Outcome(Outcome::EmptyHanded) => &mut self.empty_handed,
            End::Timeout => &mut self.timeout,
        }
    }
}

impl<T: Copy + Add<Output = T>> Ends<T> {
    /// Both figures of each end added.
    #[must_use]
    pub fn plus(&self, o: &Ends<T>) -> Ends<T> {
        Ends {
            success: self.success + o.success,
            collision: self.collision + o.collision,
            empty_handed: self.empty_handed + o.empty_handed,
            timeout: self.timeout + o.timeout,
        }
    }

    /// The four figures added: every episode counted, or a probability of 1.
    pub fn total(&self) -> T {
        self.success + self.collision + self.empty_handed + self.timeout
    }
}

impl<T: Copy + AddAssign + From<u8>> Ends<T> {
    /// Counts one episode that ended by `end`.
    #[inline]
    pub fn count(&mut self, end: End) {
        *self.of_mut(end) += T::from(1);
    }
}

impl Ends<f64> {
    /// The probabilities of an episode's ends from those of its three terminal ends:
    /// the timeout is the rest.
    pub(crate) fn from_terminal([success, collision, empty_handed]: [f64; 3]) -> Ends<f64> {
        Ends { success, collision, empty_handed, timeout: (1.0 - success - collision - empty_handed).max(0.0) }
    }
}
