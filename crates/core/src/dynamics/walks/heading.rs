//! SPEC §10's heading walk: an obstacle keeps the way it went with probability `keep`.

use rand::Rng;

use crate::dynamics::walk::{Follow, TurnAt, below, nth_open, possible};
use crate::dynamics::walks::WalkKind;
use crate::{Cell, Error, ObstaclesSpec, Result};

/// The heading walk of SPEC §10: stay with probability `stay` (heading none); else, with
/// `n` open sides, go on the way it went with probability `keep + (1 - keep) / n` when
/// that side is open, and to each other open side with `(1 - keep) / n`; uniformly when
/// its heading is none or blocked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingWalk {
    /// `p`, the probability of staying put.
    pub stay: f64,
    /// `q`, the extra probability of repeating the last move.
    pub keep: f64,
    stay_below: u64,
    keep_below: u64,
}

impl HeadingWalk {
    /// The walk with these probabilities (`0 <= stay, keep < 1`, checked by the layout).
    pub fn new(stay: f64, keep: f64) -> HeadingWalk {
        HeadingWalk { stay, keep, stay_below: below(stay), keep_below: below(keep) }
    }

    /// Whether heading `heading` (0 none, `1 + d`) is one of the open sides `open`.
    #[inline]
    fn kept(open: u8, heading: u8) -> bool {
        heading != 0 && open & (1 << (heading - 1)) != 0
    }

    /// Splits `mass` over the outcomes of an obstacle with open sides `open` and heading
    /// `heading`: `out[0]` staying, `out[1 + d]` a move in direction `d`.
    pub fn split(&self, open: u8, heading: u8, mass: f64, out: &mut [f64; 5]) {
        *out = [0.0; 5];
        let n = open.count_ones();
        if n == 0 {
            out[0] = mass;
            return;
        }
        out[0] = mass * self.stay;
        let moving = mass * (1.0 - self.stay);
        let kept = HeadingWalk::kept(open, heading);
        let share = if kept { moving * (1.0 - self.keep) / f64::from(n) } else { moving / f64::from(n) };
        for d in 0..4 {
            if open & (1 << d) != 0 {
                out[1 + d] = share;
            }
        }
        if kept {
            out[usize::from(heading)] += moving * self.keep;
        }
    }

    /// One turn drawn from `rng`: the outcome (0 stay, `1 + d` a move in direction `d`).
    /// A stay draw, then a keep draw when the heading is open, then a uniform side.
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, open: u8, heading: u8, rng: &mut R) -> usize {
        let n = open.count_ones();
        if n == 0 || (self.stay_below != 0 && rng.next_u64() < self.stay_below) {
            return 0;
        }
        if HeadingWalk::kept(open, heading) && self.keep_below != 0 && rng.next_u64() < self.keep_below {
            return usize::from(heading);
        }
        1 + nth_open(open, ((u128::from(rng.next_u64()) * u128::from(n)) >> 64) as usize)
    }
}

impl WalkKind for HeadingWalk {
    const NAME: &'static str = "heading";
    const KEYS: &'static [&'static str] = &["keep"];
    const CARRIES: &'static str = " with their headings";
    const HEADINGS: bool = true;

    fn from_keys(spec: &ObstaclesSpec, stay: f64) -> Result<HeadingWalk> {
        let keep = spec.keep.unwrap_or(0.0);
        if !(0.0..1.0).contains(&keep) {
            return Err(Error::WalkKey {
                key: format!("[obstacles] keep = `{keep}`"),
                reason: "must be a number in [0, 1)".to_owned(),
            });
        }
        Ok(HeadingWalk::new(stay, keep))
    }

    fn stay(&self) -> f64 {
        self.stay
    }

    #[inline]
    fn follow_exact(&self, at: TurnAt<'_>, mass: f64) -> Follow<f64> {
        let mut shares = [0.0f64; 5];
        self.split(at.turn.open, at.course.heading, mass, &mut shares);
        Follow::Each(possible(shares))
    }

    #[inline]
    fn follow_sampled<R: Rng + ?Sized>(&self, at: TurnAt<'_>, rng: &mut R) -> Follow<()> {
        Follow::One(self.sample(at.turn.open, at.course.heading, rng), ())
    }

    fn numbers(&self) -> String {
        format!("keep {}, stay {}", self.keep, self.stay)
    }

    fn file_keys(&self, _free: &[Cell]) -> Vec<(&'static str, String)> {
        vec![("keep", self.keep.to_string())]
    }
}
