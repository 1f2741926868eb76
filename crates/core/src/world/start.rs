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

    /// One start from one uniformly random 64-bit `word` ([`Starts::uniform_start_from`]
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
            let starts = house.starts().layout_starts();
            return starts[((u128::from(word) * starts.len() as u128) >> 64) as usize];
        }
        house.starts().uniform_start_from(word)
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

/// Where episodes can start in a house (SPEC §2, §9-§11): the valid starts, their
/// counts (in all and by slice), uniform draws among them and the layout's own starts.
/// [`House::starts`] gives it.
#[derive(Clone, Copy)]
pub struct Starts<'a> {
    house: &'a House,
}

impl House {
    /// Where episodes can start in this house.
    #[inline]
    pub fn starts(&self) -> Starts<'_> {
        Starts { house: self }
    }
}

impl Starts<'_> {
    /// Number of valid starts (SPEC §2, §9): a robot, a set of `K` obstacles among the
    /// other free cells, a human apart from them, and a ball cell apart from them all.
    /// Their headings are none; the goal walk's destinations are drawn apart from the
    /// cells and not counted here (SPEC §10).
    ///
    /// With bodies (SPEC §11) the obstacles' sets are counted one by one: a set whose
    /// bodies fit and are apart covers `K s^2` free cells, and the human, the ball and
    /// the robot are placed off them.
    pub fn valid_start_count(&self) -> u64 {
        let (f, k) = (self.house.grid.free_cells().len() as u64, u64::from(self.house.sets.count()));
        if self.house.body.reach() != 0 {
            return self.house.body.standing_sets(self.house.sets.count(), false) * self.starts_per_standing_set();
        }
        let sets =
            self.house.sets.subset_count(self.house.grid.free_cells().len() - 1, self.house.sets.count() as usize);
        f * sets * (f - 1 - k) * (self.house.grid.ball_cells().len() as u64 - 2 - k)
    }

    /// With bodies (SPEC §11), the valid starts of each set whose bodies stand apart: a
    /// human off the `K s^2` cells they cover, a ball off them and the human's cell, a
    /// robot off them all.
    pub(crate) fn starts_per_standing_set(&self) -> u64 {
        let (f, k) = (self.house.grid.free_cells().len() as u64, u64::from(self.house.sets.count()));
        let on_furniture = (self.house.grid.ball_cells().len() - self.house.grid.free_cells().len()) as u64;
        let open = f.saturating_sub(k * u64::from(self.house.body.size()).pow(2));
        open * (open.saturating_sub(1) * open.saturating_sub(2) + on_furniture * open.saturating_sub(1))
    }

    /// Number of valid starts in the slice of the human at free cell `human` and the
    /// ball at ball cell `ball`: none when the ball is held or on the human's cell; else
    /// a robot on another free cell than the human's and the ball's, and `K` obstacles
    /// on the free cells left. They sum to [`Starts::valid_start_count`].
    pub fn slice_start_count(&self, human: u32, ball: u32) -> u64 {
        if ball == self.house.grid().held() || self.house.grid().free_to_ball(human) == ball {
            return 0;
        }
        let (f, k) = (self.house.grid.free_cells().len(), self.house.sets.count() as usize);
        let on_free = self.house.grid().free_index(self.house.grid.ball_cells()[ball as usize]).is_some();
        let robots = f - 1 - usize::from(on_free);
        if self.house.body.reach() != 0 {
            // SPEC §11: the sets whose bodies stand apart from the human and the ball,
            // the robot off the human, the ball and every body.
            let covered = k * (self.house.body.size() as usize).pow(2);
            let per = robots.saturating_sub(covered) as u64;
            let sets = (0..self.house.sets().set_count() as u64).step_by(self.house.sets.per_set() as usize);
            return sets.filter(|&s| self.house.bodies().set_stands(s, human) && self.ball_uncovered(s, ball)).count()
                as u64
                * per;
        }
        robots as u64 * self.house.sets.subset_count(robots - 1, k)
    }

    /// Whether `p` is a valid start (SPEC §2, §9, §10: every heading none, no
    /// destination on the human's cell).
    pub fn is_valid_start(&self, p: Parts) -> bool {
        self.house.situations().is_live(p)
            && p.ball != self.house.grid().held()
            && self.ball_uncovered(p.obstacle, p.ball)
            && self.is_start_course(p.obstacle, p.human)
    }

    /// Whether ball cell `ball` is in no obstacle's body of set `set` (SPEC §2, §11: a
    /// start's ball; a ball on furniture is in none).
    #[inline]
    fn ball_uncovered(&self, set: u64, ball: u32) -> bool {
        match self.house.grid().free_index(self.house.grid.ball_cells()[ball as usize]) {
            Some(b) => !self.house.bodies().set_has(set, b),
            None => true,
        }
    }

    /// Whether the courses of configuration `set` can start an episode with the human
    /// at free cell `human` (SPEC §10): every heading none, no destination on the
    /// human's cell. Always with the random walk.
    #[inline]
    fn is_start_course(&self, set: u64, human: u32) -> bool {
        if self.house.sets.per_set() == 1 {
            return true;
        }
        let courses = self.house.sets().courses_of(set);
        let on_human =
            |c: &crate::dynamics::walk::Course| self.house.walk.destination_on_human(usize::from(c.destination), human);
        courses[..self.house.sets.count() as usize].iter().all(|c| c.heading == 0 && !on_human(c))
    }

    /// The mean of `value` over the layout's equally likely starts
    /// ([`Starts::layout_starts`]), if it has a start. With one start, its value.
    pub fn layout_start_value(&self, value: impl Fn(Parts) -> f64) -> Option<f64> {
        let starts = self.layout_starts();
        match starts.len() {
            0 => None,
            1 => Some(value(starts[0])),
            n => Some(starts.iter().map(|&p| value(p)).sum::<f64>() / n as f64),
        }
    }

    /// How many equally likely choices of destinations a start with the human at free
    /// cell `human` has (SPEC §10): the destinations not on the human's cell, to the
    /// power `K`; 1 without the goal walk. A valid start's states in a slice are its
    /// cells' starts times this.
    pub(crate) fn start_choices(&self, human: u32) -> u64 {
        (self.house.walk.open_destinations(human).len() as u64).pow(self.house.sets.count())
    }

    /// The valid start numbered `floor(word * N / 2^64)` among the `N` valid starts
    /// ([`Starts::valid_start_count`]), each number hit by `floor(2^64 / N)` or one more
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
        if self.house.body.reach() == 0 {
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
        let free = self.house.grid().free_cells().len() as u32;
        let mut rest = word;
        let mut digit = |n: u32| {
            let m = u128::from(rest) * u128::from(n);
            rest = m as u64;
            (m >> 64) as u32
        };
        let robot = digit(free);
        let p = if self.house.obstacle_count() > 1 {
            self.several_start(robot, &mut digit)
        } else {
            let obstacle = skip(digit(free - 1), &[robot]);
            let human = skip(digit(free - 2), &sorted([robot, obstacle]));
            let taken = sorted([robot, obstacle, human].map(|c| self.house.grid().free_to_ball(c)));
            let ball = skip(digit(self.house.grid().held() - 3), &taken);
            Parts { robot, obstacle: u64::from(obstacle), human, ball }
        };
        if self.house.sets.per_set() == 1 {
            return p;
        }
        // SPEC §10: every heading none; the destinations one more digit, uniform over
        // the choices not on the human's cell.
        let choice = digit(self.start_choices(p.human) as u32);
        let courses = self.start_destinations(p.human).nth(choice as usize).unwrap_or(0);
        Parts { obstacle: p.obstacle * self.house.sets.per_set() + u64::from(courses), ..p }
    }

    /// The rest of a uniform start with `K >= 2` obstacles: their set among the sets of
    /// the free cells other than `robot`, the human among the cells left, the ball among
    /// the ball cells left; each a digit of the same word.
    fn several_start(&self, robot: u32, digit: &mut impl FnMut(u32) -> u32) -> Parts {
        let free = self.house.grid().free_cells().len() as u32;
        let k = self.house.obstacle_count() as usize;
        let others = free - 1;
        let among = self.house.sets().subset_count(others as usize, k) as u32;
        let mut cells = [0u32; 4];
        self.house.sets().unrank_among(u64::from(digit(among)), others as usize, &mut cells[..k]);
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
            *b = self.house.grid().free_to_ball(c);
        }
        balls[..k + 2].sort_unstable();
        let ball = skip(digit(self.house.grid().held() - 2 - k as u32), &balls[..k + 2]);
        Parts { robot, obstacle: self.house.sets().set_rank(&cells[..k]), human, ball }
    }

    /// The layout's start as the equally likely states it may be (SPEC §10): one, but
    /// with the goal walk and a start that does not fix the destinations, one for every
    /// choice of destinations not on the human's cell. Empty without a start.
    pub fn layout_starts(&self) -> Vec<Parts> {
        let Some(start) = self.house.start else { return Vec::new() };
        if self.house.start_fixed {
            return vec![start];
        }
        self.start_destinations(start.human)
            .map(|courses| Parts {
                obstacle: start.obstacle - start.obstacle % self.house.sets.per_set() + u64::from(courses),
                ..start
            })
            .collect()
    }

    /// The courses' part of the configuration rank (every heading none) of every choice
    /// of destinations not on the human's cell, in increasing order: the ways a start
    /// with the human at free cell `human` may begin (SPEC §10). One (0) without the goal
    /// walk.
    pub(crate) fn start_destinations(&self, human: u32) -> impl Iterator<Item = u32> + use<> {
        let allowed = self.house.walk.open_destinations(human);
        let (k, d) = (self.house.sets.count(), self.house.walk.destination_count());
        let choices = (allowed.len() as u32).pow(k);
        (0..choices).map(move |mut c| {
            let (mut rank, mut scale) = (0, 1);
            for _ in 0..k {
                rank += allowed[(c % allowed.len() as u32) as usize] * scale;
                c /= allowed.len() as u32;
                scale *= d;
            }
            rank
        })
    }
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
            assert!(h.starts().is_valid_start(p));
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
            let n = house.starts().valid_start_count();
            let mut seen = std::collections::HashSet::new();
            for i in 0..n {
                let word = ((u128::from(i) << 64).div_ceil(u128::from(n))) as u64;
                let p = house.starts().uniform_start_from(word);
                assert!(house.starts().is_valid_start(p), "{i}: {p:?}");
                assert!(seen.insert(p), "{i}: {p:?} twice");
            }
            assert_eq!(seen.len() as u64, n);
            assert!(house.starts().is_valid_start(house.starts().uniform_start_from(u64::MAX)));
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
            assert!(house.starts().is_valid_start(p));
            drawn[house.situations().destinations(p)[0] as usize] += 1;
            let u = StartDistribution::Uniform.sample(&house, &mut rng);
            assert!(house.starts().is_valid_start(u), "{u:?}");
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
            assert_eq!(h.situations().situation(StartDistribution::Layout.sample(&h, &mut rng)), table_1);
        }
        for word in [0, u64::MAX] {
            assert_eq!(h.situations().situation(StartDistribution::Layout.from_word(&h, word)), table_1);
        }
    }
}
