//! The policies that evaluation plays and solves: a learned Q table read greedily, and
//! the named baselines (`random`, `astar`, `astar-replan`, `optimal`); a learned policy
//! in another house's chain reads it through a [`PolicyView`].

use rand::{Rng, RngExt};

use crate::Action;
use crate::Agent;
use crate::QTable;
use crate::SlicePolicy;
use crate::world::moves::ObstacleMoves;
use crate::{Error, PolicyView, Result, Sees};
use crate::{House, Parts, State};
use crate::{Planner, PlannerSettings, Solution, Solver};

/// A baseline policy, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Baseline {
    /// Each action uniformly at random.
    Random,
    /// A shortest path to the ball and then to the human, planned once at the start
    /// and ignoring the obstacle (the paper's A* strawman).
    Astar,
    /// Replans a shortest path every step, treating the obstacle's cell and the cells
    /// it can reach next as blocked (with bodies, SPEC §11, every cell a body covers
    /// there); waits when no path exists.
    AstarReplan,
    /// The solver's optimal policy for the episode's horizon (time-dependent). With the
    /// goal walk (SPEC §10) it reads the chain's state, destinations included: the
    /// full-information optimum, a bound no policy may reach (the command line refuses
    /// to play it there).
    Optimal,
    /// The online planner with its default settings ([`PlannerSettings::DEFAULT`]): a
    /// search from the situation at each decision over the house's own law.
    Planner,
}

impl Baseline {
    /// Every baseline, in the order tables list them.
    pub const ALL: [Baseline; 5] =
        [Baseline::Random, Baseline::Astar, Baseline::AstarReplan, Baseline::Optimal, Baseline::Planner];

    /// The name used on the command line and in JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Baseline::Random => "random",
            Baseline::Astar => "astar",
            Baseline::AstarReplan => "astar-replan",
            Baseline::Optimal => "optimal",
            Baseline::Planner => "planner",
        }
    }
}

/// A policy that can be played (sampled) and evaluated exactly.
#[derive(Debug)]
pub enum Controller<'q> {
    /// A learned table, greedy with ties to the lowest action id (as the CLI's
    /// evaluation, the policy file's view and the Python lookup).
    Greedy(&'q QTable),
    /// A learned policy planned on demand, greedy with ties to the lowest action id:
    /// each (human, ball) slice planned the first time a decision needs it.
    OnDemand(&'q SlicePolicy),
    /// A baseline other than `optimal`.
    Baseline(Baseline),
    /// The optimal policy: the solver's action for the state and the steps left.
    Optimal(Box<Solution>),
    /// The online planner: a search at each decision ([`Planner::best_action`]).
    Planner(Planner),
    /// A learned policy ([`Controller::Greedy`] or [`Controller::OnDemand`]) in the
    /// chain of a house it was not made for (the same map, another walk: SPEC §10):
    /// each decision reads the policy at the view of the chain's state
    /// ([`Controller::seen_through`]).
    Seen(&'q Controller<'q>, PolicyView),
}

/// What a controller does in a state, as the exact evaluation needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Choice {
    /// This action.
    Act(Action),
    /// Each action with probability 1/4.
    Uniform,
}

/// A controller's memory within one episode (the plan of `astar`).
#[derive(Debug, Clone, Default)]
pub struct Memory {
    plan: Vec<Action>,
    next: usize,
}

impl Controller<'_> {
    /// The controller of a baseline for episodes of at most `max_steps` steps
    /// (`optimal` solves the house for that horizon: a few seconds for the default
    /// house, and 1 byte per state and step of memory; `planner` is refused where
    /// [`Planner::new`] refuses the house).
    pub fn baseline(house: &House, baseline: Baseline, max_steps: u32) -> Result<Controller<'static>> {
        Ok(match baseline {
            Baseline::Optimal => Controller::Optimal(Box::new(Solver::new(house).solve_with_policy(max_steps))),
            Baseline::Planner => Controller::Planner(Planner::new(house, PlannerSettings::DEFAULT)?),
            b => Controller::Baseline(b),
        })
    }

    /// This learned policy, which sees `sees` (see [`Sees::of`] its own house), read
    /// through the view of `chain`'s states. A baseline or a policy already seen
    /// through a view is refused ([`Error::NotLearned`]), and so is a table whose rows
    /// are not the view's states ([`Error::TableSize`]).
    pub fn seen_through(&self, chain: &House, sees: Sees) -> Result<Controller<'_>> {
        let view = PolicyView::new(sees, chain)?;
        match self {
            Controller::Greedy(q) if q.len() != view.state_count() => {
                Err(Error::TableSize { rows: q.len(), sees: sees.name(), states: view.state_count() })
            }
            Controller::Greedy(_) | Controller::OnDemand(_) => Ok(Controller::Seen(self, view)),
            other => Err(Error::NotLearned { policy: other.name() }),
        }
    }

    /// The name of the policy: `learned` or the baseline's name.
    pub fn name(&self) -> &'static str {
        match self {
            Controller::Greedy(_) | Controller::OnDemand(_) => "learned",
            Controller::Seen(policy, _) => policy.name(),
            Controller::Baseline(b) => b.name(),
            Controller::Optimal(_) => Baseline::Optimal.name(),
            Controller::Planner(_) => Baseline::Planner.name(),
        }
    }

    /// The learned table, if this is one (read in its own house's index).
    pub fn table(&self) -> Option<&QTable> {
        match self {
            Controller::Greedy(q) => Some(q),
            _ => None,
        }
    }

    /// Whether the decision in `state` (also given as `p`) reads a row of a learned
    /// table that the learner never visited.
    #[inline]
    pub fn reads_unvisited(&self, state: State, p: Parts) -> bool {
        match self {
            Controller::Greedy(q) => !q.is_visited(state),
            Controller::Seen(policy, view) => policy.reads_unvisited(view.state(p), view.parts(p)),
            _ => false,
        }
    }

    /// The policy planned on demand this is (seen through a view or not), whose
    /// sampled episodes are played grouped by human.
    pub fn on_demand(&self) -> Option<&SlicePolicy> {
        match self {
            Controller::OnDemand(policy) => Some(policy),
            Controller::Seen(policy, _) => policy.on_demand(),
            _ => None,
        }
    }

    /// Prepares an episode from `start` (plans `astar`'s path).
    pub fn begin(&self, house: &House, start: Parts) -> Memory {
        match self {
            Controller::Baseline(Baseline::Astar) => {
                Memory { plan: house.paths().shortest_path(start, &[]).unwrap_or_default(), next: 0 }
            }
            _ => Memory::default(),
        }
    }

    /// The action in `state` (also given as `p`) with `steps_left` steps to go
    /// (`max_steps` at the first step). `random` draws from `rng`; nothing else does.
    #[inline]
    pub fn choose<R: Rng + ?Sized>(
        &self,
        house: &House,
        memory: &mut Memory,
        state: State,
        p: Parts,
        steps_left: u32,
        rng: &mut R,
    ) -> Action {
        if let Controller::Baseline(Baseline::Astar) = self {
            // A plan ends at the human, so it never runs out while the episode lasts;
            // a start without a plan bumps or wanders with `up`.
            let a = memory.plan.get(memory.next).copied().unwrap_or(Action::Up);
            memory.next += 1;
            return a;
        }
        match self.markov(house, state, p, steps_left) {
            Choice::Act(a) => a,
            Choice::Uniform => Action::ALL[rng.random_range(0..4usize)],
        }
    }

    /// The choice of a controller that depends only on the state and the steps left
    /// (every one but `astar`, whose plan depends on the episode's start).
    #[inline]
    pub(crate) fn markov(&self, house: &House, state: State, p: Parts, steps_left: u32) -> Choice {
        match self {
            Controller::Greedy(q) => Choice::Act(q.best_action(state)),
            Controller::OnDemand(policy) => Choice::Act(policy.best_action(p)),
            Controller::Baseline(Baseline::Random) => Choice::Uniform,
            Controller::Baseline(Baseline::AstarReplan) => Choice::Act(replan(house, p)),
            Controller::Optimal(solution) => Choice::Act(solution.action_with(state, steps_left).unwrap_or(Action::Up)),
            Controller::Planner(planner) => Choice::Act(planner.best_action(house, p, steps_left)),
            Controller::Seen(policy, view) => policy.markov(house, view.state(p), view.parts(p), steps_left),
            Controller::Baseline(Baseline::Astar | Baseline::Optimal | Baseline::Planner) => {
                unreachable!("astar is open-loop, optimal is Controller::Optimal, planner Controller::Planner")
            }
        }
    }
}

/// A controller playing one episode as an [`Agent`]: it counts down the steps left and
/// (for a learned table) the decisions taken in never-visited states.
pub struct Player<'a, 'q> {
    house: &'a House,
    controller: &'a Controller<'q>,
    memory: Memory,
    steps_left: u32,
    unvisited: u64,
}

impl<'a, 'q> Player<'a, 'q> {
    /// A player of `controller` for an episode from `start` of at most `max_steps`.
    pub fn new(house: &'a House, controller: &'a Controller<'q>, start: Parts, max_steps: u32) -> Self {
        Player { house, controller, memory: controller.begin(house, start), steps_left: max_steps, unvisited: 0 }
    }

    /// Decisions taken so far in states the learner never visited (0 for baselines).
    pub fn unvisited(&self) -> u64 {
        self.unvisited
    }
}

impl<R: Rng + ?Sized> Agent<R> for Player<'_, '_> {
    #[inline]
    fn choose(&mut self, rng: &mut R, state: State, parts: Parts) -> Action {
        self.unvisited += u64::from(self.controller.reads_unvisited(state, parts));
        let a = self.controller.choose(self.house, &mut self.memory, state, parts, self.steps_left, rng);
        self.steps_left = self.steps_left.saturating_sub(1);
        a
    }
}

/// `astar-replan`'s move: the first action of a shortest path that avoids every
/// obstacle's cell and every cell each can move to next. Without such a path it waits:
/// it stays put (a bump) when its own cell is safe, else steps to a safe neighbour, else
/// stays, else moves up.
///
/// With bodies (SPEC §11) the cells blocked are those the bodies cover there.
pub(crate) fn replan(house: &House, p: Parts) -> Action {
    // Every obstacle's cell and every cell each could move to next: at most 4 x 5, or
    // with bodies the cells they cover there.
    let mut cells = Vec::with_capacity(20);
    for &o in &house.sets().set_cells(p.obstacle) {
        let mut scratch = ObstacleMoves::default();
        let moves = house.obstacle_moves.of(house.body(), p.human, u32::from(o), &mut scratch);
        for at in std::iter::once(o).chain(moves.to[..moves.len as usize].iter().copied()) {
            cells.extend(house.body().of(u32::from(at)).iter().map(|&c| u32::from(c)));
        }
    }
    let blocked = &cells[..];
    if let Some((a, _)) = house.paths().first_move(p, blocked) {
        return a;
    }
    let targets = *house.grid.robot_moves(p.robot);
    let stay = Action::ALL.into_iter().find(|&a| u32::from(targets[a as usize]) == p.robot);
    let safe_step = Action::ALL.into_iter().find(|&a| {
        let to = usize::from(targets[a as usize]);
        to != p.robot as usize && !blocked.contains(&(to as u32)) && to != p.human as usize
    });
    let first_choice = if blocked.contains(&p.robot) { safe_step.or(stay) } else { stay.or(safe_step) };
    first_choice.unwrap_or(Action::Up)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Situation;

    #[test]
    fn names_round_trip() {
        for b in Baseline::ALL {
            assert_eq!(<Baseline as crate::Named>::from_name(b.name()), Some(b));
        }
        assert_eq!(<Baseline as crate::Named>::from_name("dijkstra"), None);
        assert_eq!(<Baseline as crate::Named>::choices(), "random, astar, astar-replan, optimal, planner");
    }

    #[test]
    fn the_optimal_policy_takes_the_shortest_sure_way() {
        // The obstacle is boxed in by the human: every action sequence that reaches the
        // ball and then the human succeeds, so success alone does not pick one. Bumping
        // (up, down) ties with moving on; the kept policy must not dawdle.
        let house = House::from_toml(include_str!("../../tests/data/corridor.toml")).unwrap();
        let optimal = Controller::baseline(&house, Baseline::Optimal, 100).unwrap();
        let query =
            crate::EvalQuery { episodes: 10, seed: 1, start: crate::StartDistribution::Layout, ..Default::default() };
        let e = query.run(&house, &optimal);
        assert_eq!((e.ends.success, e.steps), (10, 30));
    }

    #[test]
    fn the_optimal_policy_does_not_fail_on_purpose() {
        // Hopeless: the human stands between the robot and the ball in a corridor, so
        // success is 0 whatever it does; walking into the human would end the episode
        // soonest, and the kept policy waits out the clock instead.
        let house = House::from_toml("width = 6\nheight = 1\n").unwrap();
        let s = Situation::at((2, 0), (0, 0), (3, 0), Some((5, 0)));
        let p = house.situations().parts(&s).unwrap();
        let optimal = Controller::baseline(&house, Baseline::Optimal, 10).unwrap();
        let Controller::Optimal(solution) = &optimal else { unreachable!() };
        assert_eq!(solution.value(house.states().index(p)), 0.0);
        for k in 1..=10 {
            let a = solution.action_with(house.states().index(p), k).unwrap();
            // Right meets the human empty-handed; left walks into the obstacle's only move.
            assert!(matches!(a, Action::Up | Action::Down), "{k} steps to go: {a:?}");
        }
    }

    #[test]
    fn replan_goes_around_the_obstacle_and_waits_when_cut_off() {
        let house = House::from_toml("width = 5\nheight = 2\n").unwrap();
        // Ball right of the robot, human far left; the obstacle sits on the straight way.
        let s = Situation::at((3, 0), (1, 0), (0, 0), None);
        let p = house.situations().parts(&s).unwrap();
        // Blocked: (1,0) and its moves (2,0), (1,1); (0,0) is the human. No path: the
        // robot's cell (3,0) is safe and `up` bumps, so it waits in place.
        assert_eq!(replan(&house, p), Action::Up);
        let s = Situation { obstacles: crate::Obstacles::one((2, 1).into()), ..s };
        let p = house.situations().parts(&s).unwrap();
        // Blocked: (2,1), (1,1), (3,1), (2,0): no way left through row 0 or row 1.
        assert_eq!(house.paths().first_move(p, &[]).map(|m| m.0), Some(Action::Left));
        assert_eq!(replan(&house, p), Action::Up);
        // Next to the obstacle but with a safe way round: it takes the way.
        let s = Situation::at((3, 0), (3, 1), (0, 0), None);
        let p = house.situations().parts(&s).unwrap();
        assert_eq!(replan(&house, p), Action::Left);
    }
}
