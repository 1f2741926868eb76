//! SPEC §10's goal walk: each obstacle is bound for one of the destinations, with rationality `b`.

use rand::Rng;

use crate::dynamics::walk::{Follow, Turn, TurnAt, below, possible};
use crate::dynamics::walks::WalkKind;
use crate::{Cell, Error, House, ObstaclesSpec, Result};

/// The goal walk of SPEC §10: each obstacle walks to its destination, moving to an open
/// side `a` with probability proportional to `exp(-rationality * d(a))` (`d` the length
/// of a shortest path over free cells from that side to the destination), staying with
/// probability `stay`, and picking a new destination uniformly among the others not on
/// the human's cell once it stands on its own or the human does.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalWalk {
    /// `p`, the probability of staying put.
    pub stay: f64,
    /// `b`, the rationality.
    pub rationality: f64,
    /// The destinations' free cells, in the layout's order.
    destinations: Vec<u32>,
    /// `distances[j * free + c]`: the length of a shortest path over free cells from
    /// free cell `c` to destination `j` (furniture blocks; nothing else does).
    distances: Vec<u32>,
    /// `covering[j * free + h]`: whether a body at destination `j` covers free cell `h`
    /// (SPEC §11; with one-cell bodies, whether `h` is the destination).
    covering: Vec<bool>,
    stay_below: u64,
}

impl GoalWalk {
    /// The walk to the free cells `destinations` of `house` (each reachable from every
    /// free cell, checked by the layout); the distances are computed here, once.
    pub(crate) fn new(house: &House, stay: f64, rationality: f64, destinations: Vec<u32>) -> GoalWalk {
        let distances = destinations.iter().flat_map(|&d| house.paths().distances_from(d)).collect();
        let free = house.grid().free_cells().len() as u32;
        let covering = destinations.iter().flat_map(|&d| (0..free).map(move |h| house.body().covers(d, h))).collect();
        GoalWalk { stay, rationality, destinations, distances, covering, stay_below: below(stay) }
    }

    /// Whether destination `j` is "on the human's cell" (SPEC §10), the human at free
    /// cell `human`: with bodies (SPEC §11), whether a body at the destination would
    /// cover the human's cell.
    #[inline]
    pub(crate) fn on_human(&self, j: usize, human: u32) -> bool {
        let free = self.covering.len() / self.destinations.len();
        self.covering.get(j * free + human as usize).copied().unwrap_or(false)
    }

    /// A walk of `count` destinations not yet placed (the layout's check counts them
    /// before the cells are indexed).
    pub(crate) fn placeholder(stay: f64, rationality: f64, count: usize) -> GoalWalk {
        GoalWalk {
            stay,
            rationality,
            destinations: vec![0; count],
            distances: Vec::new(),
            covering: Vec::new(),
            stay_below: below(stay),
        }
    }

    /// The destinations' free cells, in the layout's order.
    pub fn destinations(&self) -> &[u32] {
        &self.destinations
    }

    /// The destinations an obstacle at free cell `from` bound for destination `own` may
    /// be bound for once step 1 of its turn is done, with the human at free cell
    /// `human`: `own` alone when it need not pick, else the others not on the human's
    /// cell (`own` alone when there is none). The first `len` entries.
    #[inline]
    fn choices(&self, human: u32, from: u32, own: u8) -> ([u8; 8], usize) {
        let (mut out, mut len) = ([own; 8], 1);
        let at = self.destinations[usize::from(own)];
        if at != from && !self.on_human(usize::from(own), human) {
            return (out, len);
        }
        len = 0;
        for j in 0..self.destinations.len() {
            if j != usize::from(own) && !self.on_human(j, human) {
                out[len] = j as u8;
                len += 1;
            }
        }
        (out, len.max(1))
    }

    /// The weights `exp(-b * (d(a) - m))` of the open sides of `turn` bound for
    /// destination `to` (`m` the smallest `d` among them: no underflow), by direction,
    /// and their sum.
    #[inline]
    fn weights(&self, turn: &Turn, to: u8) -> ([f64; 4], f64) {
        let free = self.distances.len() / self.destinations.len();
        let row = &self.distances[usize::from(to) * free..][..free];
        let mut nearest = u32::MAX;
        for d in 0..4 {
            if turn.open & (1 << d) != 0 {
                nearest = nearest.min(row[turn.to[d] as usize]);
            }
        }
        let (mut w, mut total) = ([0.0; 4], 0.0);
        for d in 0..4 {
            if turn.open & (1 << d) != 0 {
                w[d] = (-self.rationality * f64::from(row[turn.to[d] as usize] - nearest)).exp();
                total += w[d];
            }
        }
        (w, total)
    }

    /// Splits `mass` over the outcomes of steps 2-3 of a turn bound for destination `to`.
    pub(crate) fn split(&self, turn: &Turn, to: u8, mass: f64, out: &mut [f64; 5]) {
        *out = [0.0; 5];
        if turn.open == 0 {
            out[0] = mass;
            return;
        }
        out[0] = mass * self.stay;
        let moving = mass * (1.0 - self.stay);
        let (w, total) = self.weights(turn, to);
        for d in 0..4 {
            if turn.open & (1 << d) != 0 {
                out[1 + d] = moving * w[d] / total;
            }
        }
    }

    /// Steps 2-3 drawn from `rng`: the outcome (0 stay, `1 + d` a move in direction `d`).
    fn sample<R: Rng + ?Sized>(&self, turn: &Turn, to: u8, rng: &mut R) -> usize {
        if turn.open == 0 || (self.stay_below != 0 && rng.next_u64() < self.stay_below) {
            return 0;
        }
        let (w, total) = self.weights(turn, to);
        let mut u = (rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0) * total;
        let mut last = 0;
        for (d, &weight) in w.iter().enumerate() {
            if turn.open & (1 << d) != 0 {
                if u < weight {
                    return 1 + d;
                }
                u -= weight;
                last = d;
            }
        }
        1 + last
    }
}

impl WalkKind for GoalWalk {
    const NAME: &'static str = "goal";
    const KEYS: &'static [&'static str] = &["destinations", "rationality"];
    const CARRIES: &'static str = " with their headings and destinations";
    const HEADINGS: bool = true;

    fn from_keys(spec: &ObstaclesSpec, stay: f64) -> Result<GoalWalk> {
        let b = spec.rationality.unwrap_or(0.0);
        if !(b.is_finite() && b >= 0.0) {
            return Err(Error::WalkKey {
                key: format!("[obstacles] rationality = `{b}`"),
                reason: "must be a finite number at least 0".to_owned(),
            });
        }
        let count = spec.destinations.as_ref().map_or(0, Vec::len);
        if !(2..=8).contains(&count) {
            return Err(Error::WalkKey {
                key: "[obstacles] destinations".to_owned(),
                reason: format!("the goal walk needs 2 to 8 destinations, not {count}"),
            });
        }
        // Placeholders of the right number, replaced once the cells are indexed.
        Ok(GoalWalk::placeholder(stay, b, count))
    }

    fn stay(&self) -> f64 {
        self.stay
    }

    fn destination_count(&self) -> u32 {
        self.destinations.len() as u32
    }

    #[inline]
    fn follow_exact(&self, at: TurnAt<'_>, mass: f64) -> Follow<f64> {
        let mut shares = [0.0f64; 5];
        let (choices, n) = self.choices(at.human, at.from, at.course.destination);
        let mut each = [[None; 5]; 8];
        for (slot, &to) in each.iter_mut().zip(&choices[..n]) {
            self.split(at.turn, to, mass / n as f64, &mut shares);
            *slot = possible(shares);
        }
        Follow::EachTo(choices, each)
    }

    #[inline]
    fn follow_sampled<R: Rng + ?Sized>(&self, at: TurnAt<'_>, rng: &mut R) -> Follow<()> {
        let (choices, n) = self.choices(at.human, at.from, at.course.destination);
        let to = if n == 1 { choices[0] } else { choices[((u128::from(rng.next_u64()) * n as u128) >> 64) as usize] };
        Follow::OneTo(to, self.sample(at.turn, to, rng), ())
    }

    fn numbers(&self) -> String {
        format!("{} destinations, rationality {}, stay {}", self.destinations.len(), self.rationality, self.stay)
    }

    fn file_keys(&self, free: &[Cell]) -> Vec<(&'static str, String)> {
        let cells: Vec<[u32; 2]> = self.destinations.iter().map(|&d| free[d as usize]).map(|c| [c.x, c.y]).collect();
        let cells = serde_json::to_string(&cells).expect("cells serialise");
        vec![("destinations", cells), ("rationality", self.rationality.to_string())]
    }
}
