//! What a policy sees of the exact chain's state (SPEC §10): the cells, or the cells
//! and the obstacles' headings, never a destination. A [`PolicyView`] projects a state
//! of one house's chain onto the index of a policy made for a house of the same map,
//! which is how a policy is evaluated in a house it was not made for
//! ([`exact_evaluate_elsewhere`]).

use crate::{Controller, Error, ExactEvaluation, House, ObstaclesSpec, Parts, Result, State, exact_evaluate};

/// What a policy sees of a situation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Sees {
    /// The cells alone: its index is the random walk's (the configuration is the set).
    Cells,
    /// The cells and every obstacle's heading: its index is the heading walk's (the
    /// configuration is the set and `5^K` headings), with no destination.
    Headings,
}

impl Sees {
    /// What a policy made for `house` sees: the headings where its walk has them (SPEC
    /// §10: a camera sees the last move), else the cells.
    pub fn of(house: &House) -> Sees {
        if house.walk().has_headings() { Sees::Headings } else { Sees::Cells }
    }

    /// Its name in output: `cells` or `headings`.
    pub fn name(self) -> &'static str {
        match self {
            Sees::Cells => "cells",
            Sees::Headings => "headings",
        }
    }
}

/// The projection of a chain's state onto what a policy sees, as the policy's own
/// [`Parts`] and dense state: the robot, the human and the ball as they are (the map is
/// the same), the obstacles' configuration with the destinations dropped and, for a
/// policy that sees cells alone, the headings too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PolicyView {
    sees: Sees,
    /// The chain's configurations per set of cells (`5^K` headings times `D^K`
    /// destinations, or 1).
    chain_per_set: u64,
    /// `D^K`: the chain's destination digits, the lowest of a configuration's rank.
    chain_destinations: u64,
    /// The policy's configurations per set: 1 or `5^K`.
    per_set: u64,
    /// The policy's configurations: the sets times `per_set`.
    sets: u64,
    free: u32,
    /// The ball's values: the ball cells and *held*.
    balls: u32,
    /// Whether the projection is the identity (the policy's index is the chain's).
    identity: bool,
}

impl PolicyView {
    /// The view of a policy that sees `sees` on the chain of `chain`. A policy that
    /// sees headings needs a chain that holds them: [`Error::HeadingsNotHeld`] refuses
    /// the random walk's, whose headings the heading walk with `keep = 0` tracks
    /// ([`House::chain_for`]).
    pub fn new(sees: Sees, chain: &House) -> Result<PolicyView> {
        let k = chain.obstacle_count();
        let chain_per_set = u64::from(chain.sets().courses_per_set());
        let chain_destinations = u64::from(chain.walk().destination_count().pow(k));
        if sees == Sees::Headings && !chain.walk().has_headings() {
            return Err(Error::HeadingsNotHeld { walk: chain.walk().name() });
        }
        let per_set = match sees {
            Sees::Cells => 1,
            Sees::Headings => 5u64.pow(k),
        };
        let sets = chain.sets().set_count() as u64 / chain_per_set * per_set;
        Ok(PolicyView {
            sees,
            chain_per_set,
            chain_destinations,
            per_set,
            sets,
            free: chain.grid().free_cells().len() as u32,
            balls: chain.grid().held() + 1,
            identity: per_set == chain_per_set,
        })
    }

    /// What the policy sees.
    pub fn sees(&self) -> Sees {
        self.sees
    }

    /// Whether the projection is the identity (the policy's index is the chain's: a
    /// policy in its own house of the random or heading walk).
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// The number of states of the policy's index (a Q table's rows).
    pub fn state_count(&self) -> usize {
        self.free as usize * self.free as usize * self.sets as usize * self.balls as usize
    }

    /// The policy's dense state of the chain's state `p`, counted from the first state
    /// of its human ([`StateIndex::index_within_human`](crate::StateIndex::index_within_human) in the policy's house).
    #[inline]
    pub fn state_within_human(&self, p: Parts) -> u32 {
        let p = self.parts(p);
        ((u64::from(p.ball) * self.sets + p.obstacle) * u64::from(self.free) + u64::from(p.robot)) as u32
    }

    /// The policy's indices of the chain's state `p`.
    #[inline]
    pub fn parts(&self, p: Parts) -> Parts {
        if self.identity {
            return p;
        }
        let (set, courses) = (p.obstacle / self.chain_per_set, p.obstacle % self.chain_per_set);
        let obstacle = match self.sees {
            Sees::Cells => set,
            // The chain's rank is `(set * 5^K + headings) * D^K + destinations`.
            Sees::Headings => set * self.per_set + courses / self.chain_destinations,
        };
        Parts { obstacle, ..p }
    }

    /// The policy's dense state of the chain's state `p` (its house's
    /// [`StateIndex::index`](crate::StateIndex::index) layout: human and ball outermost, then the configuration, then
    /// the robot).
    #[inline]
    pub fn state(&self, p: Parts) -> State {
        let p = self.parts(p);
        let slice = u64::from(p.human * self.balls + p.ball);
        ((slice * self.sets + p.obstacle) * u64::from(self.free) + u64::from(p.robot)) as State
    }
}

/// The first difference between the maps of `policy` and `other` (size, then each
/// cell, furniture or free, in reading order, then the obstacles' number), if any. The
/// free and ball cells, the robot's moves, grasping and the human's possible cells
/// follow from these; the walk, `stay`, the start and the furniture's names do not
/// count.
pub fn map_difference(policy: &House, other: &House) -> Option<String> {
    let size = |h: &House| format!("{}x{}", h.grid().width(), h.grid().height());
    if (policy.grid().width(), policy.grid().height()) != (other.grid().width(), other.grid().height()) {
        return Some(format!("the policy's house is {} and the other {}", size(policy), size(other)));
    }
    for y in 0..policy.grid().height() {
        for x in 0..policy.grid().width() {
            let cell = crate::Cell::new(x, y);
            let what =
                |h: &House| h.grid().furniture_at(cell).map_or("free".to_owned(), |f| format!("furniture `{f}`"));
            if policy.grid().is_free(cell) != other.grid().is_free(cell) {
                return Some(format!(
                    "cell {cell} is {} in the policy's house and {} in the other",
                    what(policy),
                    what(other)
                ));
            }
        }
    }
    if policy.obstacle_count() != other.obstacle_count() {
        return Some(format!(
            "the policy's house has {} obstacle(s) and the other {}",
            policy.obstacle_count(),
            other.obstacle_count()
        ));
    }
    None
}

impl House {
    /// This house's map with another walk: the walk's keys of `walk` (`walk`, `keep`,
    /// `destinations`, `rationality`, `stay`; its `count` is ignored), the obstacles'
    /// number, their bodies and pace (SPEC §11, unless `walk` gives its own) and the
    /// start's cells kept (a start's destinations dropped: with the goal walk they are
    /// drawn). Checked as any layout.
    pub fn with_walk(&self, walk: &ObstaclesSpec) -> Result<House> {
        let mut layout = self.layout().clone();
        let own = layout.obstacles.clone().unwrap_or_default();
        layout.obstacles = Some(ObstaclesSpec {
            count: own.count,
            size: walk.size.or(own.size),
            pace: walk.pace.or(own.pace),
            ..walk.clone()
        });
        if let Some(start) = &mut layout.start {
            start.destinations = None;
        }
        House::from_layout(layout)
    }

    /// The house whose index a learned policy of this house uses (its Q table's rows,
    /// its policy file's `q_values` key): the house itself with the random and heading
    /// walks; with the goal walk, whose chain holds destinations no policy may see
    /// (SPEC §10), the same map with the heading walk, `keep = 0` and the same `stay`:
    /// the index of [`Sees::Headings`], `D^K` times smaller than the goal chain's. A
    /// policy of this house plays this house's chain through [`House::policy_view`].
    #[must_use]
    pub fn policy_house(&self) -> House {
        if self.walk().has_destinations() {
            self.with_keepless_headings(self.walk().stay())
                .expect("a checked house's map with the heading walk and its own stay is a house")
        } else {
            self.clone()
        }
    }

    /// The view of this house's chain onto the index of [`House::policy_house`] (what a
    /// policy of this house sees, [`Sees::of`] it): the identity but with the goal walk,
    /// whose destinations it drops.
    pub fn policy_view(&self) -> PolicyView {
        PolicyView::new(Sees::of(self), self).expect("a policy of a house sees what its chain holds")
    }

    /// The chain on which a policy that sees `sees` is evaluated in this house: the
    /// house itself, but for a policy that sees headings in a random-walk house, the
    /// heading walk with `keep = 0` and the same `stay`, which tracks the headings and
    /// moves the cells with the same probabilities (SPEC §10).
    pub fn chain_for(&self, sees: Sees) -> Result<House> {
        match (sees, self.walk().random()) {
            (Sees::Headings, Some(w)) => self.with_keepless_headings(w.stay),
            _ => Ok(self.clone()),
        }
    }

    /// This house's map with the heading walk, `keep = 0` and `stay`: its states hold
    /// the headings, and its cells move as SPEC §9's walk with that `stay` (SPEC §10).
    fn with_keepless_headings(&self, stay: f64) -> Result<House> {
        self.with_walk(&ObstaclesSpec {
            walk: Some("heading".to_owned()),
            keep: Some(0.0),
            stay: Some(stay),
            ..ObstaclesSpec::default()
        })
    }
}

/// The exact evaluation (as [`exact_evaluate`]) of `policy`, a learned policy made for
/// `policy_house` that sees `sees` (a [`Controller::Greedy`] table over that view's
/// index, or a [`Controller::OnDemand`] policy), in `other`, a house of the same map
/// with any walk and `stay`: on `other`'s chain ([`House::chain_for`]), each decision
/// reading the policy through a [`PolicyView`]. A baseline is evaluated on `other`
/// itself. A map that differs is refused naming the first difference
/// ([`Error::MapDiffers`]), and so is a table whose rows are not the view's states.
pub fn exact_evaluate_elsewhere(
    policy_house: &House,
    policy: &Controller<'_>,
    sees: Sees,
    other: &House,
    max_steps: u32,
) -> Result<ExactEvaluation> {
    if let Some(difference) = map_difference(policy_house, other) {
        return Err(Error::MapDiffers { difference });
    }
    if !matches!(policy, Controller::Greedy(_) | Controller::OnDemand(_)) {
        return Ok(exact_evaluate(other, policy, max_steps));
    }
    let chain = other.chain_for(sees)?;
    let seen = policy.seen_through(&chain, sees)?;
    Ok(exact_evaluate(&chain, &seen, max_steps))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Action, Baseline, Cell, QTable, Situation};

    /// A 4 x 2 room with one table, its start in a corner.
    const ROOM: &str = "width = 4\nheight = 2\n[[furniture]]\nname = 't'\ncells = [[3, 1]]\n[start]\nrobot = [0, 0]\nobstacle = [2, 1]\nhuman = [0, 1]\nball = [3, 1]\n";

    fn room(obstacles: &str) -> House {
        House::from_toml(&format!("{ROOM}[obstacles]\n{obstacles}")).unwrap()
    }

    /// Any fixed table over the plain index: its greedy policy, whatever it is, is a
    /// policy of the cells.
    fn some_table(house: &House) -> QTable {
        let mut q = QTable::new(house.states().count());
        for s in 0..house.states().count() as State {
            let r = s.wrapping_mul(2_654_435_761);
            *q.row_mut(s) = [(r % 7) as f32, (r % 5) as f32, (r % 3) as f32, (r % 11) as f32];
        }
        q
    }

    fn close(a: ExactEvaluation, b: ExactEvaluation) -> bool {
        let near = |x: crate::Rates, y: crate::Rates| {
            [(x.success, y.success), (x.collision, y.collision), (x.empty_handed, y.empty_handed)]
                .iter()
                .all(|(a, b)| (a - b).abs() < 1e-12)
        };
        near(a.uniform, b.uniform) && a.layout.zip(b.layout).is_some_and(|(x, y)| near(x, y))
    }

    #[test]
    fn a_random_walk_policy_scores_its_own_figure_on_the_walks_that_change_no_cell() {
        // SPEC §10: the heading walk with keep 0 and the goal walk with rationality 0
        // move the cells as §9's walk does; a policy of the cells scores the same.
        let random = room("stay = 0.2\n");
        let q = some_table(&random);
        let own = exact_evaluate(&random, &Controller::Greedy(&q), 12);
        let heading = room("walk = 'heading'\nkeep = 0.0\nstay = 0.2\n");
        let goal = room("walk = 'goal'\ndestinations = [[0, 0], [3, 0], [1, 1]]\nrationality = 0.0\nstay = 0.2\n");
        for other in [&heading, &goal] {
            let there = exact_evaluate_elsewhere(&random, &Controller::Greedy(&q), Sees::Cells, other, 12).unwrap();
            assert!(close(own, there), "{}: {own:?} against {there:?}", other.walk());
        }
        // With keep > 0 the same policy meets another walk, and scores otherwise.
        let keeps = room("walk = 'heading'\nkeep = 0.8\nstay = 0.2\n");
        let there = exact_evaluate_elsewhere(&random, &Controller::Greedy(&q), Sees::Cells, &keeps, 12).unwrap();
        assert!((there.uniform.success - own.uniform.success).abs() > 1e-6, "{own:?} against {there:?}");
    }

    #[test]
    fn another_map_is_refused_naming_the_first_difference() {
        let random = room("");
        let q = some_table(&random);
        let refuse = |other: &House| {
            exact_evaluate_elsewhere(&random, &Controller::Greedy(&q), Sees::Cells, other, 5).unwrap_err().to_string()
        };
        let wide = House::from_toml("width = 5\nheight = 2\n").unwrap();
        assert_eq!(refuse(&wide), "the houses' maps differ: the policy's house is 4x2 and the other 5x2");
        let moved = House::from_toml("width = 4\nheight = 2\n[[furniture]]\nname = 'bed'\ncells = [[2, 0]]\n").unwrap();
        assert_eq!(
            refuse(&moved),
            "the houses' maps differ: cell `(2,0)` is free in the policy's house and furniture `bed` in the other"
        );
        let two = House::from_toml(
            "width = 4\nheight = 2\n[[furniture]]\nname = 't'\ncells = [[3, 1]]\n[obstacles]\ncount = 2\n",
        )
        .unwrap();
        assert_eq!(refuse(&two), "the houses' maps differ: the policy's house has 1 obstacle(s) and the other 2");
        // The walk, `stay`, the start and the pieces' names are not the map.
        let renamed = House::from_toml("width = 4\nheight = 2\n[[furniture]]\nname = 'desk'\ncells = [[3, 1]]\n[obstacles]\nwalk = 'heading'\nkeep = 0.5\nstay = 0.3\n").unwrap();
        assert!(map_difference(&random, &renamed).is_none());
    }

    #[test]
    fn a_policy_that_sees_headings_reads_them_through_its_view() {
        // A hand-made table over the heading index of the room: every action scores 0
        // but `right` where the obstacle's heading is `left` and `down` elsewhere. On the
        // heading chain, the view hands the table the chain's heading.
        let heading = room("walk = 'heading'\nkeep = 0.5\n");
        let view = PolicyView::new(Sees::Headings, &heading).unwrap();
        assert_eq!(view.state_count(), heading.states().count(), "the heading index is the heading house's");
        let mut q = QTable::new(view.state_count());
        for s in 0..heading.states().count() as State {
            let p = heading.states().parts_of(s);
            let left = heading.situations().situation(p).obstacles.headings()[0] == Some(Action::Left);
            q.row_mut(s)[if left { Action::Right } else { Action::Down } as usize] = 1.0;
        }
        let greedy = Controller::Greedy(&q);
        let situation = |h: Option<Action>| Situation {
            robot: Cell::new(1, 0),
            obstacles: crate::Obstacles::with_headings(&[Cell::new(2, 1)], &[h]).unwrap(),
            human: Cell::new(0, 1),
            ball: None,
        };
        // The goal house's chain also holds destinations, which the view drops.
        let goal = room("walk = 'goal'\ndestinations = [[0, 0], [3, 0]]\nrationality = 1.0\n");
        for chain in [&heading, &goal] {
            let seen = greedy.seen_through(chain, Sees::Headings).unwrap();
            for (h, want) in
                [(Some(Action::Left), Action::Right), (None, Action::Down), (Some(Action::Up), Action::Down)]
            {
                let destinations = vec![1; chain.situations().destinations(chain.start_parts().unwrap()).len()];
                let p = chain.situations().chain_parts(&situation(h), &destinations).unwrap();
                let mut memory = seen.begin(chain, p);
                let mut rng = crate::RunRng::seed_from_u64(0);
                let got = seen.choose(chain, &mut memory, chain.states().index(p), p, 5, &mut rng);
                assert_eq!(got, want, "{}: heading {h:?}", chain.walk());
            }
        }
        // On a random-walk house, its chain is the heading walk with keep 0, whose
        // figures are the random walk's for a policy of the cells.
        let random = room("");
        assert!(matches!(PolicyView::new(Sees::Headings, &random), Err(Error::HeadingsNotHeld { walk: "random" })));
        let chain = random.chain_for(Sees::Headings).unwrap();
        assert_eq!(chain.walk().to_string(), "heading (keep 0, stay 0)");
        // A heading table that ignores the headings (each row the plain table's row of
        // its cells) scores there exactly the plain table's figure in the random house.
        let plain = some_table(&random);
        let cells = PolicyView::new(Sees::Cells, &chain).unwrap();
        let mut blind = QTable::new(chain.states().count());
        for s in 0..chain.states().count() as State {
            *blind.row_mut(s) = *plain.row(cells.state(chain.states().parts_of(s)));
        }
        let there =
            exact_evaluate_elsewhere(&heading, &Controller::Greedy(&blind), Sees::Headings, &random, 10).unwrap();
        let own = exact_evaluate(&random, &Controller::Greedy(&plain), 10);
        assert!(close(own, there), "{own:?} against {there:?}");
        // A table that reads the headings is evaluated there on the heading walk with
        // keep 0, whose index is its own.
        let read = exact_evaluate_elsewhere(&heading, &greedy, Sees::Headings, &random, 10).unwrap();
        let on_chain = exact_evaluate(&chain, &greedy, 10);
        assert_eq!(read.uniform, on_chain.uniform);
        assert!(read.uniform.success > 0.0, "{read:?}");
        // A table of the wrong size is refused.
        let err = Controller::Greedy(&plain).seen_through(&heading, Sees::Headings).unwrap_err();
        assert!(matches!(err, Error::TableSize { .. }), "{err}");
        // A baseline is evaluated on the other house as it is.
        let astar = Controller::Baseline(Baseline::Astar);
        assert_eq!(
            exact_evaluate_elsewhere(&random, &astar, Sees::Cells, &heading, 10).unwrap(),
            exact_evaluate(&heading, &astar, 10)
        );
    }

    #[test]
    fn the_policy_house_of_a_goal_house_is_the_heading_index_of_its_map() {
        // SPEC §10: a policy sees cells and headings, never a destination. A goal house's
        // policy is indexed by its map's heading walk (keep 0, the same stay), D^K times
        // smaller than its chain; the random and heading walks' policies by the house.
        let goal = room("walk = 'goal'\ndestinations = [[0, 0], [3, 0], [1, 1]]\nrationality = 1.0\nstay = 0.2\n");
        let index = goal.policy_house();
        assert_eq!(index.walk().to_string(), "heading (keep 0, stay 0.2)");
        assert!(map_difference(&goal, &index).is_none());
        assert_eq!(index.states().count() * 3, goal.states().count());
        let heading = room("walk = 'heading'\nkeep = 0.0\nstay = 0.2\n");
        assert_eq!(index.states().count(), heading.states().count());
        assert_eq!(Sees::of(&index), Sees::of(&goal));
        let view = goal.policy_view();
        assert!(!view.is_identity() && view.state_count() == index.states().count());
        // Within a human, the view is the policy house's own index.
        let start = goal.start_parts().unwrap();
        let seen = index.situations().parts(&goal.situations().situation(start)).unwrap();
        assert_eq!(view.state(start), index.states().index(seen));
        assert_eq!(view.state_within_human(start), index.states().index_within_human(seen));
        for walk in ["", "walk = 'heading'\nkeep = 0.4\n"] {
            let house = room(walk);
            assert_eq!(house.policy_house().layout(), house.layout());
            assert!(house.policy_view().is_identity());
        }
    }

    #[test]
    fn the_view_of_a_chain_is_the_index_of_what_the_policy_sees() {
        // Two obstacles of the goal walk: the view of every chain state is the index of
        // its situation (cells and headings) in the heading house of the map, and of
        // its cells in the random-walk house.
        let two = "width = 4\nheight = 2\n[[furniture]]\nname = 't'\ncells = [[3, 1]]\n[obstacles]\ncount = 2\n";
        let goal =
            House::from_toml(&format!("{two}walk = 'goal'\ndestinations = [[0, 0], [3, 0]]\nrationality = 1.0\n"))
                .unwrap();
        let heading = House::from_toml(&format!("{two}walk = 'heading'\nkeep = 0.3\n")).unwrap();
        let random = House::from_toml(two).unwrap();
        let headings = PolicyView::new(Sees::Headings, &goal).unwrap();
        let cells = PolicyView::new(Sees::Cells, &goal).unwrap();
        assert_eq!((headings.state_count(), cells.state_count()), (heading.states().count(), random.states().count()));
        let mut seen = 0;
        for s in (0..goal.states().count() as State).step_by(13) {
            let p = goal.states().parts_of(s);
            if !goal.situations().is_live(p) {
                continue;
            }
            let situation = goal.situations().situation(p);
            assert_eq!(
                headings.state(p),
                heading.states().index(heading.situations().parts(&situation).unwrap()),
                "{situation:?}"
            );
            let plain =
                Situation { obstacles: crate::Obstacles::new(situation.obstacles.cells()).unwrap(), ..situation };
            assert_eq!(
                cells.state(p),
                random.states().index(random.situations().parts(&plain).unwrap()),
                "{situation:?}"
            );
            seen += 1;
        }
        assert!(seen > 1000, "{seen} live states looked at");
    }

    use rand::SeedableRng;
}
