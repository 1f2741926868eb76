//! How the obstacles move in step 5 (SPEC §3, §9): one after another in reading order,
//! each by a [`MoveLaw`] given its local picture; the house's own law is [`SpecLaw`].

use crate::House;

/// How one obstacle moves in its turn (SPEC §3 step 5, §9), given its *local picture*:
/// which of its four neighbours are open (free, not the human's cell, not another
/// obstacle's at that moment), as the bits `1 << d` of the directions `d` (the
/// [`Action`] ids: up, down, left, right). The house's own law is [`SpecLaw`]; a
/// learner's estimate is another ([`crate::EstimatedLaw`]).
pub trait MoveLaw: Sync {
    /// Splits `mass` over the outcomes of an obstacle whose open neighbours are `open`:
    /// `out[0]` the share of staying, `out[1 + d]` of moving in direction `d` (0 for a
    /// direction that is not open). The shares sum to `mass`.
    fn split(&self, open: u8, mass: f64, out: &mut [f64; 5]);
}

/// The law of SPEC §9: stay with probability `stay`, else move to an open neighbour
/// drawn uniformly; stay for sure with none open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpecLaw {
    /// `p`, the probability of staying put.
    pub stay: f64,
}

impl MoveLaw for SpecLaw {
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
}

impl House {
    /// The law of the obstacles' next set from set `set` with the human at free cell
    /// `human` (SPEC §3 step 5, §9): `(set rank, probability)` pairs, distinct, summing
    /// to 1, written into `out`. The obstacles move one after another in reading order,
    /// each staying with probability `p`, else moving to one of its free neighbours not
    /// the human's nor another obstacle's at that moment, drawn uniformly (staying when
    /// there is none). It does not depend on the robot: a next set holding the robot's
    /// cell is a collision.
    pub(crate) fn obstacle_law(&self, human: u32, set: u32, out: &mut Vec<(u32, f64)>) {
        self.obstacle_law_with(&self.spec_law(), human, set, out);
    }

    /// The house's own law of one obstacle's move ([`SpecLaw`] with its `p`).
    pub fn spec_law(&self) -> SpecLaw {
        SpecLaw { stay: self.stay }
    }

    /// As the house's obstacle law, with each obstacle moving by `law` in its turn
    /// instead: `(set rank, probability)` pairs, distinct, summing to 1. Outcomes of
    /// probability 0 are left out.
    pub fn obstacle_law_with<L: MoveLaw + ?Sized>(&self, law: &L, human: u32, set: u32, out: &mut Vec<(u32, f64)>) {
        out.clear();
        let mut cells = [0u32; 4];
        for (c, &f) in cells.iter_mut().zip(self.set_cells(set)) {
            *c = u32::from(f);
        }
        self.law_from(law, human, 0, &mut cells, 1.0, out);
    }

    /// The open neighbours of the obstacle at free cell `from` with the human at free
    /// cell `human` and the obstacles at `cells`: the picture's bits and the cell of
    /// each open direction.
    #[inline]
    pub(crate) fn open_around(&self, human: u32, from: u32, cells: &[u32]) -> (u8, [u32; 4]) {
        let moves = &self.obstacle_moves[human as usize * self.free_cells.len() + from as usize];
        let (mut open, mut to) = (0u8, [0u32; 4]);
        for (&t, &d) in moves.to[..usize::from(moves.len)].iter().zip(&moves.dir) {
            let t = u32::from(t);
            if !cells.contains(&t) {
                open |= 1 << d;
                to[usize::from(d)] = t;
            }
        }
        (open, to)
    }

    /// The obstacles from the `i`-th on move, with probability `mass` so far.
    fn law_from<L: MoveLaw + ?Sized>(
        &self,
        law: &L,
        human: u32,
        i: usize,
        cells: &mut [u32; 4],
        mass: f64,
        out: &mut Vec<(u32, f64)>,
    ) {
        let k = self.obstacles as usize;
        if i == k {
            let rank = self.set_rank(&cells[..k]);
            match out.iter_mut().find(|(r, _)| *r == rank) {
                Some(entry) => entry.1 += mass,
                None => out.push((rank, mass)),
            }
            return;
        }
        let from = cells[i];
        let (open, to) = self.open_around(human, from, &cells[..k]);
        let mut shares = [0.0f64; 5];
        law.split(open, mass, &mut shares);
        if shares[0] > 0.0 {
            self.law_from(law, human, i + 1, cells, shares[0], out);
        }
        for d in 0..4 {
            if open & (1 << d) != 0 && shares[1 + d] > 0.0 {
                cells[i] = to[d];
                self.law_from(law, human, i + 1, cells, shares[1 + d], out);
            }
        }
        cells[i] = from;
    }
}
