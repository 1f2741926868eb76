//! Shortest robot paths that ignore the obstacle's randomness: grasp the ball, then
//! reach the human (the classical planners' half of the task, and path efficiency).
//!
//! The search runs on the robot's own deterministic moves (SPEC §3 steps 1-4) over
//! nodes (robot cell, holding): a move that lands within distance 1 of the ball grasps
//! it, entering the human's cell ends the path (a success only when holding), and
//! cells marked blocked are never entered. On this unit-cost graph A* with any
//! consistent heuristic returns a shortest path, which breadth-first search finds
//! directly; among equally short paths it takes the lowest action id first, so every
//! path is deterministic.

use crate::Action;
use crate::{House, Parts};

use std::cell::RefCell;

/// Marks a node not reached yet; nodes are `robot * 2 + holding`.
const NONE: u32 = u32::MAX;

/// The search's buffers: per node the node it was reached from and the action; the
/// queue; per free cell whether it is blocked.
type Buffers = (Vec<(u32, u8)>, Vec<u32>, Vec<bool>);

thread_local! {
    /// The search's buffers, reused: planners run once per step of an evaluation.
    static SCRATCH: RefCell<Buffers> = const { RefCell::new((Vec::new(), Vec::new(), Vec::new())) };
}

/// The robot's shortest paths in a house, the obstacles aside (see the module's
/// opening). [`House::paths`] gives it.
#[derive(Clone, Copy)]
pub struct Paths<'a> {
    house: &'a House,
}

impl House {
    /// The robot's shortest paths in this house.
    #[inline]
    pub fn paths(&self) -> Paths<'_> {
        Paths { house: self }
    }
}

impl Paths<'_> {
    /// The length of a shortest path over free cells from every free cell to free cell
    /// `to` (furniture blocks; `u32::MAX` where none leads), by free-cell index. With
    /// bodies (SPEC §11) the path goes over the cells where a body fits (`u32::MAX` from
    /// the others).
    pub(crate) fn distances_from(&self, to: u32) -> Vec<u32> {
        let mut distance = vec![u32::MAX; self.house.grid.free_cells().len()];
        let mut queue = std::collections::VecDeque::from([to]);
        distance[to as usize] = 0;
        while let Some(c) = queue.pop_front() {
            for &n in self.house.grid.robot_moves(c) {
                let n = u32::from(n);
                if distance[n as usize] == u32::MAX && self.house.body().fits(n) {
                    distance[n as usize] = distance[c as usize] + 1;
                    queue.push_back(n);
                }
            }
        }
        distance
    }

    /// The actions of a shortest path from `p` that grasps the ball (unless held) and
    /// then enters the human's cell, never entering one of the `blocked` free cells
    /// nor the human's cell without the ball. `None` when no such path exists.
    pub fn shortest_path(&self, p: Parts, blocked: &[u32]) -> Option<Vec<Action>> {
        let mut path = Vec::new();
        self.search(p, blocked, Some(&mut path)).map(|_| path)
    }

    /// The first action of [`Paths::shortest_path`], and the path's length.
    pub fn first_move(&self, p: Parts, blocked: &[u32]) -> Option<(Action, u32)> {
        self.search(p, blocked, None).map(|(len, first)| (first, len))
    }

    /// The number of steps of the shortest obstacle-free success from `p` (the
    /// denominator of path efficiency), `None` when the ball or the human cannot be
    /// reached.
    pub fn shortest_success(&self, p: Parts) -> Option<u32> {
        self.search(p, &[], None).map(|(len, _)| len)
    }

    /// Breadth-first search; fills `path` (when given) with the path's actions and
    /// returns its length and first action.
    fn search(&self, p: Parts, blocked: &[u32], path: Option<&mut Vec<Action>>) -> Option<(u32, Action)> {
        SCRATCH.with_borrow_mut(|(parent, queue, is_blocked)| {
            is_blocked.resize(self.house.grid().free_cells().len(), false);
            for &b in blocked {
                is_blocked[b as usize] = true;
            }
            let found = self.search_in(p, is_blocked, path, parent, queue);
            for &b in blocked {
                is_blocked[b as usize] = false;
            }
            found
        })
    }

    fn search_in(
        &self,
        p: Parts,
        blocked: &[bool],
        path: Option<&mut Vec<Action>>,
        parent: &mut Vec<(u32, u8)>,
        queue: &mut Vec<u32>,
    ) -> Option<(u32, Action)> {
        let free = self.house.grid().free_cells().len();
        let held = self.house.grid().held();
        let holds_at = self.house.grid.holds_at(p.ball);
        let human = p.human as usize;
        // Per node: the node it was reached from and the action taken.
        parent.clear();
        parent.resize(free * 2, (NONE, 0));
        queue.clear();
        let start = p.robot as usize * 2 + usize::from(p.ball == held);
        parent[start] = (start as u32, 0);
        queue.push(start as u32);
        let mut head = 0;
        let mut goal = None;
        'search: while let Some(&node) = queue.get(head) {
            head += 1;
            let node = node as usize;
            let (cell, holding) = (node / 2, node % 2 == 1);
            for (a, &to) in self.house.grid.robot_moves(cell as u32).iter().enumerate() {
                let to = usize::from(to);
                if blocked[to] {
                    continue;
                }
                let holding = holding || holds_at[to];
                if to == human {
                    if holding {
                        goal = Some((node, a as u8));
                        break 'search;
                    }
                    continue;
                }
                let next = to * 2 + usize::from(holding);
                if parent[next].0 == NONE {
                    parent[next] = (node as u32, a as u8);
                    queue.push(next as u32);
                }
            }
        }
        let (mut node, mut action) = goal?;
        let mut len = 1;
        let mut actions = path;
        if let Some(path) = actions.as_deref_mut() {
            path.clear();
            path.push(Action::ALL[action as usize]);
        }
        while node != start {
            let (from, a) = parent[node];
            action = a;
            len += 1;
            if let Some(path) = actions.as_deref_mut() {
                path.push(Action::ALL[a as usize]);
            }
            node = from as usize;
        }
        if let Some(path) = actions {
            path.reverse();
        }
        Some((len, Action::ALL[action as usize]))
    }

    /// The longest fetch-and-deliver a start can ask, ignoring the obstacles: over the
    /// ball cells, twice the most moves from any free cell to a cell that grasps the
    /// ball there (the way to the ball, and back to a human as far). One breadth-first
    /// search a ball cell, from its grasping cells.
    pub fn longest_fetch(&self) -> u32 {
        let free = self.house.grid().free_cells().len();
        let mut dist = vec![u32::MAX; free];
        let mut queue = Vec::with_capacity(free);
        let mut longest = 0;
        for ball in 0..self.house.grid().ball_cells().len() {
            dist.fill(u32::MAX);
            queue.clear();
            for (cell, d) in dist.iter_mut().enumerate() {
                if self.house.grid.holds_at(ball as u32)[cell] {
                    *d = 0;
                    queue.push(cell as u32);
                }
            }
            let mut head = 0;
            while head < queue.len() {
                let at = queue[head];
                head += 1;
                for a in Action::ALL {
                    let to = self.house.grid().robot_target(at, a) as usize;
                    if dist[to] == u32::MAX {
                        dist[to] = dist[at as usize] + 1;
                        queue.push(to as u32);
                    }
                }
            }
            // The robot's moves are symmetric: the most moves to the ball are the most
            // from it.
            let far = dist.iter().filter(|&&d| d != u32::MAX).max().copied().unwrap_or(0);
            longest = longest.max(2 * far);
        }
        longest
    }

    /// A horizon that fits the house: twice [`Paths::longest_fetch`], and at least the
    /// project's default of 100 steps (the default house's, SPEC §4).
    pub fn fitting_max_steps(&self) -> u32 {
        (2 * self.longest_fetch()).max(crate::Settings::DEFAULT.max_steps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Outcome;
    use crate::Situation;

    /// The longest fetch is reached by a start and bounds every start's shortest
    /// success (the default house: 22 moves, so its fitting horizon stays 100; the
    /// flat's is 388 steps).
    #[test]
    fn the_longest_fetch_bounds_every_start_and_fits_the_horizon() {
        let house = House::default();
        let longest = house.paths().longest_fetch();
        assert_eq!(longest, 22);
        assert_eq!(house.paths().fitting_max_steps(), 100);
        let (mut most, mut checked) = (0, 0);
        for e in 0..4000 {
            let p = crate::start_with(&house, crate::StartDistribution::Uniform, 2, e);
            // A start whose every way to the ball passes the human has none.
            if let Some(d) = house.paths().shortest_success(p) {
                assert!(d <= longest, "{p:?}: {d}");
                most = most.max(d);
                checked += 1;
            }
        }
        assert!(checked > 3_500, "{checked} starts with a success");
        assert!(most >= longest - 4, "the longest start found takes {most}");
        let flat = House::from_toml(include_str!("../../layouts/flat-60x40.toml")).unwrap();
        assert_eq!(flat.paths().fitting_max_steps(), 388);
    }

    fn table1() -> (House, Parts) {
        let house = House::default();
        let start = house.start_parts().unwrap();
        (house, start)
    }

    #[test]
    fn the_table1_path_is_a_shortest_success_without_the_obstacle() {
        let (house, start) = table1();
        let path = house.paths().shortest_path(start, &[]).unwrap();
        // Robot (0,0) to beside the ball (8,4) past the furniture, then to the human (4,4).
        assert_eq!(path.len() as u32, house.paths().shortest_success(start).unwrap());
        // Played with the obstacle boxed away (far corner, moves irrelevant if it never
        // meets the path), the path's robot moves grasp and deliver.
        let mut p = start;
        let mut holding_at = None;
        for (i, &a) in path.iter().enumerate() {
            let r = house.robot_half(p, a);
            match r {
                Ok(next) => {
                    if next.ball == house.grid().held() && holding_at.is_none() {
                        holding_at = Some(i);
                    }
                    p = next;
                }
                Err(outcome) => {
                    assert_eq!(outcome, Outcome::Success);
                    assert_eq!(i, path.len() - 1);
                }
            }
        }
        assert!(holding_at.is_some());
    }

    #[test]
    fn no_shorter_success_exists() {
        // Exhaustive check on a small house: breadth-first over every action sequence
        // of the robot's deterministic moves up to the path's length.
        let house = House::from_toml("width = 4\nheight = 3\n[[furniture]]\nname='t'\ncells=[[1,1],[2,1]]\n").unwrap();
        let s = Situation::at((0, 0), (3, 0), (1, 2), Some((3, 2)));
        let p = house.situations().parts(&s).unwrap();
        let len = house.paths().shortest_success(p).unwrap();
        let mut frontier = vec![p];
        for depth in 1..=len {
            let mut next = Vec::new();
            for q in &frontier {
                for a in Action::ALL {
                    match house.robot_half(*q, a) {
                        Err(Outcome::Success) => assert_eq!(depth, len, "a success in {depth} < {len} steps"),
                        Err(_) => {}
                        Ok(n) => next.push(n),
                    }
                }
            }
            frontier = next;
        }
    }

    #[test]
    fn blocked_cells_are_avoided_or_there_is_no_path() {
        let house = House::from_toml("width = 5\nheight = 1\n").unwrap();
        let s = Situation::at((4, 0), (0, 0), (1, 0), Some((3, 0)));
        let p = house.situations().parts(&s).unwrap();
        assert_eq!(house.paths().shortest_path(p, &[]).unwrap(), vec![Action::Left, Action::Left, Action::Left]);
        let blocked = [house.grid().free_index((2, 0).into()).unwrap()];
        assert_eq!(house.paths().shortest_path(p, &blocked), None);
        // Stepping onto the ball's cell grasps it (distance 0), then the human is next.
        let s = Situation::at((4, 0), (0, 0), (2, 0), Some((3, 0)));
        let p = house.situations().parts(&s).unwrap();
        assert_eq!(house.paths().first_move(p, &[]), Some((Action::Left, 2)));
    }
}
