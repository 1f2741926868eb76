//! Where episodes start: uniformly over all valid starts, or at the layout's start.

use rand::Rng;

use crate::{House, Parts};

/// The distribution episodes start from (SPEC §2, §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartDistribution {
    /// Uniform over all valid starts.
    #[default]
    Uniform,
    /// Always the layout's start (Table 1 for the default house).
    Layout,
}

impl StartDistribution {
    /// The name used on the command line and in files: `uniform` or `layout`.
    pub const fn name(self) -> &'static str {
        match self {
            StartDistribution::Uniform => "uniform",
            StartDistribution::Layout => "layout",
        }
    }

    /// One start, from one 64-bit draw of `rng` (see [`Self::from_word`]).
    #[inline]
    pub fn sample<R: Rng + ?Sized>(self, house: &House, rng: &mut R) -> Parts {
        self.from_word(house, rng.next_u64())
    }

    /// One start from one uniformly random 64-bit `word` ([`House::uniform_start_from`]
    /// for `Uniform`; the trainer hashes one word per episode). `Layout` on a house
    /// without a start falls back to `Uniform`; check [`House::start`] first where that
    /// matters.
    #[inline]
    pub fn from_word(self, house: &House, word: u64) -> Parts {
        if let (StartDistribution::Layout, Some(p)) = (self, house.start_parts()) {
            if house.start_fixed {
                return p;
            }
            // The goal walk's start without fixed destinations: one of its equally
            // likely starts, numbered by the word as a uniform start's digits are.
            let starts = house.layout_starts();
            return starts[((u128::from(word) * starts.len() as u128) >> 64) as usize];
        }
        house.uniform_start_from(word)
    }
}

impl House {
    /// The valid start numbered `floor(word * N / 2^64)` among the `N` valid starts
    /// ([`House::valid_start_count`]), each number hit by `floor(2^64 / N)` or one more
    /// words: for a uniform `word`, uniform over all valid starts to within `N / 2^64`
    /// (7e-14 in the default house), with no rejection loop.
    ///
    /// The number's mixed-radix digits (robot among the free cells; obstacle among the
    /// others; human among the rest; ball among the ball cells the three leave) come out
    /// one multiplication each: `word * n = digit * 2^64 + rest`, then `rest` goes on.
    ///
    /// With bodies (SPEC §11) the valid starts are fewer than the one-cell starts this
    /// numbers: a start is drawn so from each word of a SplitMix64 sequence seeded by
    /// `word` until one is valid with bodies (rejection, which SPEC §2 names as exact).
    #[inline]
    pub fn uniform_start_from(&self, word: u64) -> Parts {
        if self.body.reach() == 0 {
            return self.unit_start_from(word);
        }
        let mut state = word;
        loop {
            let p = self.unit_start_from(split_mix(&mut state));
            if self.is_valid_start(p) {
                return p;
            }
        }
    }

    /// The valid start of one-cell obstacles numbered by `word` (SPEC §2, §9, §10).
    #[inline]
    fn unit_start_from(&self, word: u64) -> Parts {
        let free = self.grid().free_cells().len() as u32;
        let mut rest = word;
        let mut digit = |n: u32| {
            let m = u128::from(rest) * u128::from(n);
            rest = m as u64;
            (m >> 64) as u32
        };
        let robot = digit(free);
        let p = if self.obstacle_count() > 1 {
            self.several_start(robot, &mut digit)
        } else {
            let obstacle = skip(digit(free - 1), &[robot]);
            let human = skip(digit(free - 2), &sorted([robot, obstacle]));
            let taken = sorted([robot, obstacle, human].map(|c| self.grid().free_to_ball(c)));
            let ball = skip(digit(self.grid().held() - 3), &taken);
            Parts { robot, obstacle: u64::from(obstacle), human, ball }
        };
        if self.sets.per_set() == 1 {
            return p;
        }
        // SPEC §10: every heading none; the destinations one more digit, uniform over
        // the choices not on the human's cell.
        let choice = digit(self.start_choices(p.human) as u32);
        let courses = self.start_destinations(p.human).nth(choice as usize).unwrap_or(0);
        Parts { obstacle: p.obstacle * self.sets.per_set() + u64::from(courses), ..p }
    }

    /// The rest of a uniform start with `K >= 2` obstacles: their set among the sets of
    /// the free cells other than `robot`, the human among the cells left, the ball among
    /// the ball cells left; each a digit of the same word.
    fn several_start(&self, robot: u32, digit: &mut impl FnMut(u32) -> u32) -> Parts {
        let free = self.grid().free_cells().len() as u32;
        let k = self.obstacle_count() as usize;
        let others = free - 1;
        let among = self.sets().subset_count(others as usize, k) as u32;
        let mut cells = [0u32; 4];
        self.sets().unrank_among(u64::from(digit(among)), others as usize, &mut cells[..k]);
        for c in &mut cells[..k] {
            *c += u32::from(*c >= robot);
        }
        let mut taken = [0u32; 6];
        taken[0] = robot;
        taken[1..=k].copy_from_slice(&cells[..k]);
        taken[..=k].sort_unstable();
        let human = skip(digit(free - 1 - k as u32), &taken[..=k]);
        let mut balls = [0u32; 6];
        for (b, &c) in balls.iter_mut().zip(taken[..=k].iter().chain([&human])) {
            *b = self.grid().free_to_ball(c);
        }
        balls[..k + 2].sort_unstable();
        let ball = skip(digit(self.grid().held() - 2 - k as u32), &balls[..k + 2]);
        Parts { robot, obstacle: self.sets().set_rank(&cells[..k]), human, ball }
    }
}

/// The next word of the SplitMix64 sequence at `state` (Steele, Lea and Flood, 2014).
#[inline]
fn split_mix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The `rank`-th number (from 0) that is not in `taken` (increasing).
#[inline]
fn skip(mut rank: u32, taken: &[u32]) -> u32 {
    for &t in taken {
        rank += u32::from(rank >= t);
    }
    rank
}

/// `v` in increasing order, by compare-exchanges that compile to conditional moves
/// (`sort_unstable`'s branches mispredicted about once a start).
#[inline]
fn sorted<const N: usize>(mut v: [u32; N]) -> [u32; N] {
    for i in 1..N {
        for j in (0..i).rev() {
            let (a, b) = (v[j], v[j + 1]);
            (v[j], v[j + 1]) = (a.min(b), a.max(b));
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn uniform_starts_are_valid_and_cover_every_cell() {
        let h = House::default();
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let mut robot = vec![0u32; h.grid().free_cells().len()];
        let mut ball = vec![0u32; h.grid().ball_cells().len()];
        let n = 200_000;
        for _ in 0..n {
            let p = StartDistribution::Uniform.sample(&h, &mut rng);
            assert!(h.is_valid_start(p));
            robot[p.robot as usize] += 1;
            ball[p.ball as usize] += 1;
        }
        // Each robot cell has probability 1/33; each free ball cell 30/(33*40) and each
        // furniture ball cell 1/40 (derivable from the count of valid starts).
        for &c in &robot {
            let expect = f64::from(n) / 33.0;
            assert!((f64::from(c) - expect).abs() < 5.0 * expect.sqrt(), "{c} vs {expect}");
        }
        for (i, &c) in ball.iter().enumerate() {
            let p = if h.grid().is_free(h.grid().ball_cells()[i]) { 30.0 / (33.0 * 40.0) } else { 1.0 / 40.0 };
            let expect = f64::from(n) * p;
            assert!((f64::from(c) - expect).abs() < 5.0 * expect.sqrt(), "ball {i}: {c} vs {expect}");
        }
    }

    #[test]
    fn words_number_every_valid_start_once() {
        // The word at the start of each number's share maps to that number: all N
        // valid starts come out, each once, so the map from words is onto and uniform.
        for house in [
            House::default(),
            House::from_toml("width = 3\nheight = 2\n[[furniture]]\nname = \"box\"\ncells = [[1, 1]]\n").unwrap(),
            House::from_toml(
                "width = 4\nheight = 3\n[[furniture]]\nname = \"box\"\ncells = [[1, 1]]\n[obstacles]\ncount = 2\n",
            )
            .unwrap(),
            House::from_toml("width = 4\nheight = 2\n[obstacles]\ncount = 3\n").unwrap(),
            House::from_toml(include_str!("../../layouts/studio.toml")).unwrap(),
            // SPEC §10: the starts of the heading walk, every heading none.
            House::from_toml(include_str!("../../layouts/people-heading.toml")).unwrap(),
        ] {
            let n = house.valid_start_count();
            let mut seen = std::collections::HashSet::new();
            for i in 0..n {
                let word = ((u128::from(i) << 64).div_ceil(u128::from(n))) as u64;
                let p = house.uniform_start_from(word);
                assert!(house.is_valid_start(p), "{i}: {p:?}");
                assert!(seen.insert(p), "{i}: {p:?} twice");
            }
            assert_eq!(seen.len() as u64, n);
            assert!(house.is_valid_start(house.uniform_start_from(u64::MAX)));
        }
    }

    #[test]
    fn goal_walk_starts_draw_destinations_off_the_humans_cell() {
        // SPEC §10: a start's destinations uniform among those not on the human's cell,
        // apart from its cells; the layout's start without fixed destinations draws them.
        let text = include_str!("../../layouts/people-goal.toml");
        // The human at (0,0), the first destination.
        let house = House::from_toml(&text.replace("human = [6, 0]", "human = [0, 0]")).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let mut drawn = [0u32; 3];
        for _ in 0..3000 {
            let p = StartDistribution::Layout.sample(&house, &mut rng);
            assert!(house.is_valid_start(p));
            drawn[house.destinations(p)[0] as usize] += 1;
            let u = StartDistribution::Uniform.sample(&house, &mut rng);
            assert!(house.is_valid_start(u), "{u:?}");
        }
        assert_eq!(drawn[0], 0, "never the human's cell");
        assert!(drawn[1].abs_diff(1500) < 150 && drawn[2].abs_diff(1500) < 150, "{drawn:?}");
    }

    #[test]
    fn layout_start_is_table_1() {
        // SPEC §2: the Table 1 start is robot (0,0), human (4,4), obstacle (5,1) and
        // ball (8,4), whatever the draw.
        let h = House::default();
        let table_1 = crate::Situation {
            robot: crate::Cell::new(0, 0),
            obstacles: crate::Obstacles::one(crate::Cell::new(5, 1)),
            human: crate::Cell::new(4, 4),
            ball: Some(crate::Cell::new(8, 4)),
        };
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        for _ in 0..100 {
            assert_eq!(h.situation(StartDistribution::Layout.sample(&h, &mut rng)), table_1);
        }
        for word in [0, u64::MAX] {
            assert_eq!(h.situation(StartDistribution::Layout.from_word(&h, word)), table_1);
        }
    }
}
