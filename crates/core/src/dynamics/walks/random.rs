//! SPEC §9's random walk: stay with probability `stay`, else a uniform open side.

use rand::Rng;

use crate::ObstaclesSpec;
use crate::dynamics::walk::{Follow, Turn, TurnAt, Walk, possible};
use crate::dynamics::walks::WalkKind;

/// The walk of SPEC §9: stay with probability `stay`, else move to an open neighbour
/// drawn uniformly; stay for sure with none open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomWalk {
    /// `p`, the probability of staying put.
    pub stay: f64,
    /// A stay draw below this means the obstacle stays: `p * 2^64`, 0 for `p = 0` (no
    /// draw is made then, so a house that never stays draws as SPEC §3 alone). A `p`
    /// below 2^-64 still draws, and stays once in 2^64 draws.
    stay_below: u64,
}

impl RandomWalk {
    /// The walk that stays with probability `stay` (`0 <= stay < 1`, checked by the
    /// layout).
    pub fn new(stay: f64) -> RandomWalk {
        let stay_below = ((stay * 18_446_744_073_709_551_616.0) as u64).max(u64::from(stay > 0.0));
        RandomWalk { stay, stay_below }
    }
}

impl RandomWalk {
    /// One turn drawn from `rng` as [`Turns::obstacle_turns`] follows it.
    #[inline]
    pub(crate) fn sample_turn<R: Rng + ?Sized>(&self, turn: &Turn, rng: &mut R) -> Follow<()> {
        // No open side (`Some(0)` with `n == 0`): the obstacle stays too.
        match self.sample(turn.open, turn.sides(), rng).and_then(|j| turn.direction(j)) {
            Some(d) => Follow::One(1 + d, ()),
            None => Follow::One(0, ()),
        }
    }
}

impl Walk for RandomWalk {
    #[inline]
    fn split(&self, open: u8, mass: f64, out: &mut [f64; 5]) {
        *out = [0.0; 5];
        let n = open.count_ones();
        if n == 0 {
            out[0] = mass;
            return;
        }
        out[0] = mass * self.stay;
        let share = mass * (1.0 - self.stay) / f64::from(n);
        for d in 0..4 {
            if open & (1 << d) != 0 {
                out[1 + d] = share;
            }
        }
    }

    /// A lazy obstacle stays when a first draw falls below `p * 2^64`; then one 64-bit
    /// draw, made whatever the number of moves: the move is `floor(draw * n / 2^64)`,
    /// uniform to within n / 2^64 (as `random_range`), without a hard-to-predict
    /// branch on `n`.
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, _open: u8, n: u32, rng: &mut R) -> Option<usize> {
        if self.stay_below != 0 && rng.next_u64() < self.stay_below {
            return None;
        }
        Some(((u128::from(rng.next_u64()) * u128::from(n.max(1))) >> 64) as usize)
    }
}

impl WalkKind for RandomWalk {
    const NAME: &'static str = "random";
    const KEYS: &'static [&'static str] = &[];
    const CARRIES: &'static str = "";
    const HEADINGS: bool = false;

    fn from_keys(_spec: &ObstaclesSpec, stay: f64) -> crate::Result<RandomWalk> {
        Ok(RandomWalk::new(stay))
    }

    fn stay(&self) -> f64 {
        self.stay
    }

    #[inline]
    fn follow_exact(&self, at: TurnAt<'_>, mass: f64) -> Follow<f64> {
        let mut shares = [0.0f64; 5];
        self.split(at.turn.open, mass, &mut shares);
        Follow::Each(possible(shares))
    }

    #[inline]
    fn follow_sampled<R: Rng + ?Sized>(&self, at: TurnAt<'_>, rng: &mut R) -> Follow<()> {
        self.sample_turn(at.turn, rng)
    }

    fn numbers(&self) -> String {
        format!("stay {}", self.stay)
    }
}
