//! The obstacles' turns together (SPEC §3 step 5, §9, §11): [`Turns::obstacle_turns`]
//! is the one statement of their order (one after another, in reading order, each
//! seeing the others where they are at that moment, in SPEC §11's rounds), used by the
//! sampled step, the exact law of the next configuration and the estimate's readings
//! alike; the house's own walk ([`HouseWalk`]) gives each obstacle's turn.

use rand::Rng;

use crate::House;
use crate::dynamics::walk::{Course, Courses, Follow, NoCourses, ObstacleLaw, Pass, Turn, TurnAt, Walk};
use crate::dynamics::walks::HouseWalk;
use crate::world::moves::ObstacleMoves;

/// Where [`Turns::turns_from`] is in a step: round `number` of rounds `0..=last` (SPEC
/// §11's pace), obstacle `first` next, and the cells obstacles moved to in the rounds
/// before the last (`passed[..len]`: at most 3 rounds of 4 moves).
#[derive(Debug, Clone, Copy)]
struct Round {
    number: u32,
    last: u32,
    first: usize,
    passed: [u32; 12],
    len: usize,
}

impl Round {
    /// The first obstacle of the first of `pace` rounds.
    #[inline]
    fn first(pace: u32) -> Round {
        Round { number: 0, last: pace - 1, first: 0, passed: [0; 12], len: 0 }
    }

    /// The place after obstacle `i`'s move to `cell`, logged when `log`.
    #[inline]
    fn after(mut self, i: usize, log: bool, cell: u32) -> Round {
        self.first = i + 1;
        if log {
            self.passed[self.len] = cell;
            self.len += 1;
        }
        self
    }
}

impl House {
    /// The house's own walk (SPEC §9, §10).
    pub fn walk(&self) -> &HouseWalk {
        &self.walk
    }
}

/// Merges equal configurations of a law: a stable sort keeps each one's shares in the
/// order reached, then the first place each was reached orders them.
fn merge_reached(out: &mut Vec<(u64, f64)>) {
    let mut order: Vec<(u64, usize)> = out.iter().enumerate().map(|(i, &(rank, _))| (rank, i)).collect();
    order.sort_unstable();
    let mut merged: Vec<(usize, u64, f64)> = Vec::with_capacity(order.len());
    for (rank, i) in order {
        match merged.last_mut() {
            Some(last) if last.1 == rank => last.2 += out[i].1,
            _ => merged.push((i, rank, out[i].1)),
        }
    }
    merged.sort_unstable_by_key(|m| m.0);
    out.clear();
    out.extend(merged.into_iter().map(|(_, rank, p)| (rank, p)));
}

/// The obstacles' turns in a house (SPEC §3 step 5, §9, §11): their order, the exact
/// law of the next configuration and the sampled move, read from the house's parts (its
/// obstacles' move table, sets, bodies and walk). [`House::turns`] gives it.
#[derive(Clone, Copy)]
pub struct Turns<'a> {
    house: &'a House,
}

impl House {
    /// The obstacles' turns in this house.
    #[inline]
    pub fn turns(&self) -> Turns<'_> {
        Turns { house: self }
    }
}

impl Turns<'_> {
    /// The turn of the obstacle at free cell `from` with the human at free cell `human`
    /// and the obstacles at `cells` (where they are at that moment).
    #[inline]
    pub(crate) fn turn(&self, human: u32, from: u32, cells: &[u32]) -> Turn {
        let mut scratch = ObstacleMoves::default();
        let moves = self.house.obstacle_moves.of(&self.house.body, human, from, &mut scratch);
        let (mut open, mut to) = (0u8, [0u32; 4]);
        // SPEC §11: no other body overlaps its body at `t` (one-cell bodies: no other
        // obstacle is on the cell).
        let apart = |t: u32| {
            if self.house.body.reach() == 0 {
                !cells.contains(&t)
            } else {
                cells.iter().all(|&c| c == from || !self.house.body().overlap(c, t))
            }
        };
        for (&t, &d) in moves.to[..usize::from(moves.len)].iter().zip(&moves.dir) {
            let t = u32::from(t);
            if apart(t) {
                open |= 1 << d;
                to[usize::from(d)] = t;
            }
        }
        Turn { open, to }
    }

    /// The start of step 5: the first obstacle of the first of the house's rounds.
    #[inline]
    fn first_round(&self) -> Round {
        Round::first(self.house.body.pace())
    }

    /// The obstacles' turns of step 5 from `cells` (their free cells in reading order,
    /// the first `K` entries): each obstacle `i` in its turn sees the others where they
    /// are at that moment (one that moved at its new cell), and `turn(i, from, turn,
    /// state)` says which of its outcomes to follow ([`Follow`]); `end(cells, state)`
    /// sees where every followed sequence of outcomes leaves the obstacles. `cells` is
    /// as given again afterwards. For the walks with courses, [`Turns::course_turns`].
    ///
    /// The one statement of SPEC §9's order (and §11's rounds: `pace` of them, each in
    /// the reading order of the cells at its start): the sampled step follows one
    /// outcome a turn, the exact law every outcome with its probability, the estimate
    /// every outcome that two observed situations allow.
    #[inline]
    pub(crate) fn obstacle_turns<S: Copy>(
        &self,
        human: u32,
        cells: &mut [u32; 4],
        state: S,
        turn: &mut impl FnMut(usize, u32, &Turn, S) -> Follow<S>,
        end: &mut impl FnMut(&[u32], S),
    ) {
        self.turns_from(
            self.first_round(),
            human,
            cells,
            &mut NoCourses,
            state,
            &mut |i, from, seen, _, state| turn(i, from, seen, state),
            &mut |cells, _, _, state| end(cells, state),
        );
    }

    /// [`Turns::obstacle_turns`] with each obstacle's course (SPEC §10: its heading and
    /// destination, `courses[i]` beside `cells[i]`), which `turn` reads and `end` sees
    /// as each followed sequence of outcomes leaves it.
    #[inline]
    pub(crate) fn course_turns<S: Copy>(
        &self,
        human: u32,
        cells: &mut [u32; 4],
        courses: &mut [Course; 4],
        state: S,
        turn: &mut impl FnMut(usize, u32, &Turn, Course, S) -> Follow<S>,
        end: &mut impl FnMut(&[u32], &[Course], S),
    ) {
        self.turns_from(self.first_round(), human, cells, courses, state, turn, &mut |cells, courses, _, state| {
            end(cells, courses, state);
        });
    }

    /// [`Turns::course_turns`] through every round of a step (SPEC §11: `pace` rounds,
    /// each in the reading order of the cells at its start), `end` also seeing the cells
    /// the obstacles moved to before the last round (where a body passed, which the end
    /// cells do not show).
    #[inline]
    pub(crate) fn paced_turns<S: Copy, C: Courses>(
        &self,
        human: u32,
        cells: &mut [u32; 4],
        courses: &mut C,
        state: S,
        turn: &mut impl FnMut(usize, u32, &Turn, Course, S) -> Follow<S>,
        end: &mut impl FnMut(&[u32], &[Course], &[u32], S),
    ) {
        self.turns_from(self.first_round(), human, cells, courses, state, turn, end);
    }

    /// The turns from obstacle `round.first` of round `round.number` on. A turn that
    /// follows one outcome goes on in the loop (the sampled step never recurses); one
    /// that follows each of several recurses into them. After the last obstacle, the
    /// next round (in the reading order of the cells then) or the end.
    #[allow(clippy::too_many_arguments)]
    fn turns_from<S: Copy, C: Courses>(
        &self,
        mut round: Round,
        human: u32,
        cells: &mut [u32; 4],
        courses: &mut C,
        mut state: S,
        turn: &mut impl FnMut(usize, u32, &Turn, Course, S) -> Follow<S>,
        end: &mut impl FnMut(&[u32], &[Course], &[u32], S),
    ) {
        let k = self.house.sets.count() as usize;
        let (start, start_courses) = (*cells, *courses);
        // Cells moved to before the last round are where a body passed (SPEC §11).
        let logs = round.number < round.last;
        for i in round.first..k {
            let from = cells[i];
            let seen = self.turn(human, from, &cells[..k]);
            let cell_of = |o: usize| if o == 0 { from } else { seen.to[o - 1] };
            let course = courses.get(i);
            let destination = course.destination;
            let (to, outcome, next) = match turn(i, from, &seen, course, state) {
                Follow::One(o, next) => (destination, o, next),
                Follow::OneTo(to, o, next) => (to, o, next),
                Follow::Each(each) => {
                    for (o, next) in each.into_iter().enumerate() {
                        if let Some(next) = next {
                            cells[i] = cell_of(o);
                            courses.set(i, Course { heading: o as u8, destination });
                            let on = round.after(i, logs && o != 0, cells[i]);
                            self.turns_from(on, human, cells, courses, next, turn, end);
                        }
                    }
                    (*cells, *courses) = (start, start_courses);
                    return;
                }
                Follow::EachTo(to, each) => {
                    for (&to, each) in to.iter().zip(each) {
                        for (o, next) in each.into_iter().enumerate() {
                            if let Some(next) = next {
                                cells[i] = cell_of(o);
                                courses.set(i, Course { heading: o as u8, destination: to });
                                let on = round.after(i, logs && o != 0, cells[i]);
                                self.turns_from(on, human, cells, courses, next, turn, end);
                            }
                        }
                    }
                    (*cells, *courses) = (start, start_courses);
                    return;
                }
            };
            cells[i] = cell_of(outcome);
            courses.set(i, Course { heading: outcome as u8, destination: to });
            round = round.after(i, logs && outcome != 0, cells[i]);
            state = next;
        }
        if round.number < round.last {
            // The next round, in the reading order of the cells now.
            for i in 1..k {
                for j in (0..i).rev() {
                    if cells[j] < cells[j + 1] {
                        break;
                    }
                    cells.swap(j, j + 1);
                    let (a, b) = (courses.get(j), courses.get(j + 1));
                    courses.set(j, b);
                    courses.set(j + 1, a);
                }
            }
            round.number += 1;
            round.first = 0;
            self.turns_from(round, human, cells, courses, state, turn, end);
        } else {
            end(&cells[..k], courses.first(k), &round.passed[..round.len], state);
        }
        (*cells, *courses) = (start, start_courses);
    }

    /// The first `K` entries: the free cells of the obstacles' set of rank `set`.
    #[allow(clippy::inline_always)] // measured: the training loop is 1.35x slower out of line
    #[inline(always)]
    pub(crate) fn cells_of_set(&self, set: u64) -> [u32; 4] {
        let mut cells = [0u32; 4];
        for (c, &f) in cells.iter_mut().zip(self.house.sets().set_cells(set).iter()) {
            *c = u32::from(f);
        }
        cells
    }

    /// The law of the obstacles' next set from set `set` with the human at free cell
    /// `human` (SPEC §3 step 5, §9) by the house's own walk: `(set rank, probability)`
    /// pairs, distinct, summing to 1, written into `out`. It does not depend on the
    /// robot: a next set holding the robot's cell is a collision.
    #[cfg(test)]
    pub(crate) fn obstacle_law(&self, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        self.house.walk.law(self.house, human, set, out);
    }

    /// [`Turns::obstacle_law`] and where bodies pass over cells on the way (SPEC §11,
    /// [`Pass`]; none with a pace of 1). A robot on a cell passed over collides.
    pub(crate) fn obstacle_law_passing(&self, human: u32, set: u64, out: &mut Vec<(u64, f64)>, passes: &mut Vec<Pass>) {
        self.house.walk.law_passing(self.house, human, set, out, passes);
    }

    /// The law of the next configuration from configuration `set` by `walk`, a walk
    /// with courses (SPEC §10): every sequence of turns followed with its probability,
    /// the configurations merged (in the order first reached; each one's shares added in
    /// the order reached).
    pub(crate) fn course_law(&self, walk: &HouseWalk, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        self.course_law_by(human, set, out, &mut |from, turn, course, mass| {
            walk.follow_exact(TurnAt { human, from, turn, course }, mass)
        });
    }

    /// The law of the next configuration from configuration `set` with each turn's
    /// outcomes given by `follow(from, turn, course, mass)` (as [`Turns::course_law`]
    /// does for the house's walk; an estimate's law by picture and heading too).
    pub(crate) fn course_law_by(
        &self,
        human: u32,
        set: u64,
        out: &mut Vec<(u64, f64)>,
        follow: &mut impl FnMut(u32, &Turn, Course, f64) -> Follow<f64>,
    ) {
        self.law_through_rounds(human, set, out, None, follow);
    }

    /// The law of the next configuration from configuration `set` by the house's walk
    /// `walk` through the step's rounds (SPEC §11), as [`Turns::course_law`], and where
    /// bodies passed over cells no body covers at the end ([`Pass`], merged by next
    /// configuration and cell).
    pub(crate) fn passing_law(
        &self,
        walk: &HouseWalk,
        human: u32,
        set: u64,
        out: &mut Vec<(u64, f64)>,
        passes: &mut Vec<Pass>,
    ) {
        self.law_through_rounds(human, set, out, Some(passes), &mut |from, turn, course, mass| {
            walk.follow_exact(TurnAt { human, from, turn, course }, mass)
        });
    }

    /// Every sequence of turns from configuration `set` followed with its probability
    /// (`follow`), through the step's rounds: the configurations merged (in the order
    /// first reached; each one's shares added in the order reached) into `out`, and,
    /// when asked, the cells bodies passed over into `passes`.
    fn law_through_rounds(
        &self,
        human: u32,
        set: u64,
        out: &mut Vec<(u64, f64)>,
        mut passes: Option<&mut Vec<Pass>>,
        follow: &mut impl FnMut(u32, &Turn, Course, f64) -> Follow<f64>,
    ) {
        out.clear();
        if let Some(passes) = passes.as_deref_mut() {
            passes.clear();
        }
        let mut cells = self.cells_of_set(set);
        let mut courses = self.house.sets().courses_of(set);
        self.paced_turns(
            human,
            &mut cells,
            &mut courses,
            1.0,
            &mut |_, from, turn, course, mass| follow(from, turn, course, mass),
            &mut |cells, courses, passed, mass| {
                let next = self.house.sets().config_rank(cells, courses);
                out.push((next, mass));
                if let Some(passes) = passes.as_deref_mut() {
                    self.record_passes(cells, passed, next, mass, passes);
                }
            },
        );
        merge_reached(out);
        if let Some(passes) = passes {
            passes.sort_by_key(|q| (q.next, q.cell));
            passes.dedup_by(|q, kept| {
                let same = q.next == kept.next && q.cell == kept.cell;
                if same {
                    kept.share += q.share;
                }
                same
            });
        }
    }

    /// One path's passes: each free cell in a body at a cell of `passed` and in no body
    /// at the end `cells`, once, with the path's probability `mass`.
    fn record_passes(&self, cells: &[u32], passed: &[u32], next: u64, mass: f64, passes: &mut Vec<Pass>) {
        let first = passes.len();
        for &p in passed {
            for &cell in self.house.body().of(p) {
                let c = u32::from(cell);
                let listed = passes[first..].iter().any(|q| q.cell == cell);
                if !listed && !cells.iter().any(|&f| self.house.body().covers(f, c)) {
                    passes.push(Pass { next, cell, share: mass });
                }
            }
        }
    }

    /// As the house's obstacle law, with each obstacle moving by `walk` in its turn
    /// instead: `(set rank, probability)` pairs, distinct, summing to 1. Outcomes of
    /// probability 0 are left out.
    pub fn obstacles_law<W: Walk + ?Sized>(&self, walk: &W, human: u32, set: u64, out: &mut Vec<(u64, f64)>) {
        let mut shares = [0.0f64; 5];
        let mut split = |turn: &Turn, mass| {
            walk.split(turn.open, mass, &mut shares);
            Follow::Each(shares.map(|share| (share > 0.0).then_some(share)))
        };
        if self.house.sets.per_set() == 1 {
            out.clear();
            let mut cells = self.cells_of_set(set);
            let mut add = |rank: u64, mass| match out.iter_mut().find(|(r, _)| *r == rank) {
                Some(entry) => entry.1 += mass,
                None => out.push((rank, mass)),
            };
            self.obstacle_turns(
                human,
                &mut cells,
                1.0,
                &mut |_, _, turn, mass| split(turn, mass),
                &mut |cells, mass| {
                    add(self.house.sets().set_rank(cells), mass);
                },
            );
        } else {
            // A law by picture in a house whose states hold courses: the headings its
            // moves give, the destinations kept.
            self.course_law_by(human, set, out, &mut |_, turn, _, mass| split(turn, mass));
        }
    }

    /// The obstacles' next configuration from configuration `set` with the human at
    /// free cell `human`, each turn drawn from `rng` by the house's walk, and whether a
    /// body passed over free cell `robot` before the last round (SPEC §11; never with a
    /// pace of 1: the end cells tell). One obstacle of the random walk that moves once a
    /// step takes the move tables' fast path, several [`Turns::obstacle_turns`]; the
    /// walks with courses go through [`Turns::course_turns`].
    #[inline]
    pub(crate) fn sample_obstacles<R: Rng + ?Sized>(
        &self,
        human: u32,
        set: u64,
        robot: u32,
        rng: &mut R,
    ) -> (u64, bool) {
        let mut next = (set, false);
        let hit = |passed: &[u32]| passed.iter().any(|&p| self.house.body().covers(p, robot));
        if let HouseWalk::Random(walk) = &self.house.walk
            && self.house.sets.count() == 1
            && self.house.body.pace() == 1
        {
            let mut scratch = ObstacleMoves::default();
            let moves = self.house.obstacle_moves.of(&self.house.body, human, set as u32, &mut scratch);
            return match walk.sample(moves.open, u32::from(moves.len), rng) {
                None => (set, false),
                Some(j) => (u64::from(moves.to[j & 3]), false),
            };
        }
        let mut cells = self.cells_of_set(set);
        if let HouseWalk::Random(walk) = &self.house.walk {
            self.paced_turns(
                human,
                &mut cells,
                &mut NoCourses,
                (),
                &mut |_, _, turn, _, ()| walk.sample_turn(turn, rng),
                &mut |cells, _, passed, ()| next = (self.house.sets().set_rank(cells), hit(passed)),
            );
            return next;
        }
        let mut courses = self.house.sets().courses_of(set);
        self.paced_turns(
            human,
            &mut cells,
            &mut courses,
            (),
            &mut |_, from, turn, course, ()| self.house.walk.follow_sampled(TurnAt { human, from, turn, course }, rng),
            &mut |cells, courses, passed, ()| next = (self.house.sets().config_rank(cells, courses), hit(passed)),
        );
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Action;
    use crate::dynamics::seeding::episode_rng;
    use crate::{HeadingWalk, RandomWalk};

    /// An outcome of probability `p` drawn `seen` times in `draws`: within 5 standard
    /// errors of `p`, and never when `p` is 0.
    fn assert_drawn_as(p: f64, seen: u32, draws: u32, what: &str) {
        if p == 0.0 {
            assert_eq!(seen, 0, "{what}: never possible, drawn");
        } else {
            let freq = f64::from(seen) / f64::from(draws);
            let se = (p * (1.0 - p) / f64::from(draws)).sqrt().max(1e-9);
            assert!((freq - p).abs() <= 5.0 * se, "{what}: {freq} vs {p}");
        }
    }

    /// Every walk's sampled turns, in every picture, against its exact law: each
    /// outcome's frequency within 5 standard errors of its probability, and no outcome
    /// of probability 0 ever drawn.
    fn sampled_turns_follow_the_exact_law(walk: &impl Walk) {
        let draws = 40_000u32;
        let mut rng = episode_rng(11, 0);
        for open in 0..16u8 {
            let n = open.count_ones();
            let mut exact = [0.0; 5];
            walk.split(open, 1.0, &mut exact);
            let mut seen = [0u32; 5];
            for _ in 0..draws {
                let turn = Turn { open, to: [0; 4] };
                let outcome = match walk.sample(open, n, &mut rng) {
                    None => 0,
                    Some(j) => {
                        assert!(j < n.max(1) as usize, "picture {open:04b}: side {j} of {n}");
                        turn.direction(j).map_or(0, |d| 1 + d)
                    }
                };
                seen[outcome] += 1;
            }
            for o in 0..5 {
                assert_drawn_as(exact[o], seen[o], draws, &format!("picture {open:04b} outcome {o}"));
            }
        }
    }

    #[test]
    fn the_random_walk_samples_its_law() {
        for stay in [0.0, 0.25, 0.9] {
            sampled_turns_follow_the_exact_law(&RandomWalk::new(stay));
        }
    }

    #[test]
    fn an_estimated_walk_samples_its_law() {
        // Uneven counts: in every picture, staying once and each open side `d` seen
        // `1 + 3 d` times.
        let mut counts = [[0.0; 5]; 16];
        for (open, row) in counts.iter_mut().enumerate() {
            row[0] = 1.0;
            for d in 0..4 {
                if open & (1 << d) != 0 {
                    row[1 + d] = 1.0 + 3.0 * d as f64;
                }
            }
        }
        sampled_turns_follow_the_exact_law(&crate::Estimate::from_counts(counts).unwrap().law());
    }

    /// A walk with courses, sampled in many turns of obstacles of `house`, against its
    /// exact law: each (destination, outcome)'s frequency within 5 standard errors of its
    /// probability, none of probability 0 ever drawn. Every picture with every heading,
    /// from cells chosen for their pictures, bound for every destination.
    fn sampled_courses_follow_the_exact_law(house: &House) {
        let walk = house.walk();
        let draws = 10_000u32;
        let mut rng = episode_rng(12, 0);
        let free = house.grid().free_cells().len() as u32;
        let human = free / 2;
        for from in (0..free).filter(|&c| c != human).step_by(3) {
            let seen = house.turns().turn(human, from, &[from]);
            for open in (0..16u8).filter(|&o| o & !seen.open == 0) {
                let turn = Turn { open, to: seen.to };
                for heading in 0..5u8 {
                    for destination in 0..walk.destination_count() as u8 {
                        let course = Course { heading, destination };
                        let mut exact = [[0.0; 5]; 8];
                        match walk.follow_exact(TurnAt { human, from, turn: &turn, course }, 1.0) {
                            Follow::Each(each) => exact[usize::from(destination)] = each.map(|p| p.unwrap_or(0.0)),
                            Follow::EachTo(to, each) => {
                                for (&j, each) in to.iter().zip(each) {
                                    for (o, p) in each.into_iter().enumerate() {
                                        exact[usize::from(j)][o] += p.unwrap_or(0.0);
                                    }
                                }
                            }
                            _ => unreachable!("an exact turn follows each outcome"),
                        }
                        let mut seen_count = [[0u32; 5]; 8];
                        for _ in 0..draws {
                            match walk.follow_sampled(TurnAt { human, from, turn: &turn, course }, &mut rng) {
                                Follow::One(o, ()) => seen_count[usize::from(destination)][o] += 1,
                                Follow::OneTo(j, o, ()) => seen_count[usize::from(j)][o] += 1,
                                _ => unreachable!("a sampled turn follows one outcome"),
                            }
                        }
                        for (j, (exact, seen)) in exact.iter().zip(&seen_count).enumerate() {
                            for o in 0..5 {
                                let what = format!(
                                    "{} from {from} picture {open:04b} heading {heading} bound for {destination}: ({j}, {o})",
                                    walk.name()
                                );
                                assert_drawn_as(exact[o], seen[o], draws, &what);
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_walks_that_remember_sample_their_law() {
        let people = |name: &str, extra: &str| {
            let text = match name {
                "heading" => include_str!("../../layouts/people-heading.toml"),
                _ => include_str!("../../layouts/people-goal.toml"),
            };
            House::from_toml(&text.replace("[obstacles]\n", &format!("[obstacles]\n{extra}"))).unwrap()
        };
        sampled_courses_follow_the_exact_law(
            &House::from_toml(include_str!("../../layouts/lazy-obstacle.toml")).unwrap(),
        );
        sampled_courses_follow_the_exact_law(&people("heading", "stay = 0.2\n"));
        sampled_courses_follow_the_exact_law(&people("goal", ""));
    }

    #[test]
    fn the_walks_that_remember_follow_spec_10() {
        // Heading walk, p = 0.1, q = 0.6: a heading open among 4 sides gets
        // 0.9 * (0.6 + 0.4 / 4), the others 0.9 * 0.4 / 4; a blocked heading, 0.9 / n.
        let w = HeadingWalk::new(0.1, 0.6);
        let mut out = [0.0; 5];
        w.split(0b1111, 1 + Action::Up as u8, 1.0, &mut out);
        let close = |a: [f64; 5], b: [f64; 5]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        assert!(close(out, [0.1, 0.63, 0.09, 0.09, 0.09]), "{out:?}");
        w.split(0b1110, 1 + Action::Up as u8, 1.0, &mut out);
        assert!(close(out, [0.1, 0.0, 0.3, 0.3, 0.3]), "{out:?}");
        w.split(0, 1 + Action::Up as u8, 1.0, &mut out);
        assert_eq!(out, [1.0, 0.0, 0.0, 0.0, 0.0], "no open side: it stays");
        // q = 0 and b = 0 give SPEC §9's law.
        let random = RandomWalk::new(0.25);
        for open in 0..16u8 {
            let mut want = [0.0; 5];
            random.split(open, 1.0, &mut want);
            for heading in 0..5 {
                HeadingWalk::new(0.25, 0.0).split(open, heading, 1.0, &mut out);
                assert!(close(out, want), "{open:04b} {heading}");
            }
        }
        let goal = House::from_toml(
            &include_str!("../../layouts/people-goal.toml").replace("rationality = 2.0", "rationality = 0.0"),
        )
        .unwrap();
        let HouseWalk::Goal(walk) = goal.walk() else { unreachable!() };
        let mut want = [0.0; 5];
        for from in 0..goal.grid().free_cells().len() as u32 {
            let turn = goal.turns().turn(0, from, &[from]);
            walk.split(&turn, 1, 1.0, &mut out);
            RandomWalk::new(0.1).split(turn.open, 1.0, &mut want);
            assert!(close(out, want), "from {from}");
        }
    }

    #[test]
    fn the_turns_see_the_others_where_they_are_at_that_moment() {
        // Two obstacles in a corridor of 5 cells, the human at cell 3.
        let house = House::from_toml("width = 5\nheight = 1\n[obstacles]\ncount = 2\n").unwrap();
        let human = 3;
        let mut law = Vec::new();
        // From {0, 1}: the first (at 0) has no open side (1 is the other's) and stays;
        // the second (at 1) sees 0 taken and goes to 2. Then {0, 2} for sure.
        house.turns().obstacle_law(human, house.sets().set_rank(&[0, 1]), &mut law);
        assert_eq!(law, vec![(house.sets().set_rank(&[0, 2]), 1.0)]);
        // From {1, 2}: the first (at 1) sees 2 taken and goes to 0; the second (at 2)
        // then sees 1 free (3 is the human's) and goes there. Then {0, 1} for sure.
        house.turns().obstacle_law(human, house.sets().set_rank(&[1, 2]), &mut law);
        assert_eq!(law, vec![(house.sets().set_rank(&[0, 1]), 1.0)]);
    }
}
