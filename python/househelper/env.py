"""``HouseEnv``: the house task (SPEC §3) as a Gymnasium environment, stepped by the
Rust simulator, registered as ``househelper/House-v0``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, SupportsInt, cast

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from ._house import HouseLike, house_arg
from ._native import DEFAULT_MAX_STEPS, SPEC_REWARDS, House, Simulator, Transitions
from ._types import Situation

#: Environment id for ``gymnasium.make``.
ENV_ID = "househelper/House-v0"

_REWARD_KEYS = tuple(SPEC_REWARDS)

#: ``info["outcome"]`` is an index into this: how the step ended (``None``: it did not).
OUTCOMES: tuple[str | None, ...] = (None, "success", "collision", "empty_handed")

#: An observation: a dense state index, or a situation's row of numbers (a house
#: without a dense index, or ``observation="situation"``).
Observation = int | npt.NDArray[np.int64]

#: SPEC §3.7's default horizon: ``househelper/House-v0`` is truncated after this many
#: steps by Gymnasium's ``TimeLimit``.
MAX_EPISODE_STEPS = DEFAULT_MAX_STEPS


def _render_ansi(env: HouseEnv) -> str:
    """The situation as a text grid in ANSI colours, with column and row numbers:
    ``.`` free, each furniture piece its own letter, ``R`` robot, ``O`` obstacle, ``H``
    human, ``b`` ball, and a legend line naming every letter (the text of
    ``househelper replay``)."""
    return env._sim.render_text(ansi=True)


def _render_rgb(env: HouseEnv) -> Any:
    """The situation as an RGB ``uint8`` array ``(height, width, 3)``, 40 pixels a
    cell (the picture of ``househelper render``)."""
    return env._sim.render_rgb(40)


# One function per render mode, all drawn by the Rust renderer of the command line.
_RENDERERS: dict[str, Callable[[HouseEnv], Any]] = {"ansi": _render_ansi, "rgb_array": _render_rgb}


class HouseEnv(gym.Env[Observation, int]):
    """The house task of SPEC §3 as a Gymnasium environment, stepped by the Rust core.

    ## Description
    A household robot fetches a ball and brings it to a human in a house seen from
    the ceiling as a grid (the default house: 9x5 cells with a bed, a sofa, a stove, a
    table and a chair, the paper's Table 1), while an obstacle moves every step to a
    random free neighbouring cell (SPEC §9: a house may have several obstacles, moving
    one after another, and lazy ones, staying put with a probability). The human and
    the ball stay where they are.

    ## Action Space
    ``Discrete(4)``, the ids of ``Action``: 0 up ``(0,-1)``, 1 down ``(0,+1)``, 2 left
    ``(-1,0)``, 3 right ``(+1,0)``. A move off the grid or onto furniture leaves the robot
    where it is. One step (SPEC §3): the robot moves; a collision if it is on the
    obstacle's cell; it grasps the ball if that is within Manhattan distance 1; it meets
    the human if on the human's cell; then the obstacle moves to one of its free
    4-neighbours other than the human's cell, drawn uniformly (it stays if there is
    none); a collision if it lands on the robot.

    ## Observation Space
    ``Discrete(house.state_count)`` (1,581,228 in the default house): the dense state
    index ``((human * (balls + 1) + ball) * sets + obstacles) * free + robot`` of the
    situation (free-cell indices in ``house.free_cells``, the ball's in
    ``house.ball_cells``, ``ball == balls`` when held), as in the policy file's
    ``state`` column; ``house.decode(state)`` gives the situation. In a house whose
    obstacles walk with headings (SPEC §10), ``obstacles`` ranks the obstacles' cells
    with their headings (``sets`` counts each set of cells ``5^K`` times), so the
    observation carries every heading and ``house.decode`` gives them (``headings``).
    With the goal walk the observation is the same heading index: the obstacles'
    destinations are in no observation and no ``info`` (no policy sees them), so
    ``house.state_count`` is that index's.

    A house past 2**32 - 1 states has no dense index (``flat-60x40.toml``, 10 cm cells
    and three walkers of SPEC §11): its observation is the situation's row of numbers
    instead, ``Box(-1, max(width, height) - 1, (n,), int64)`` with the ``n`` numbers of
    ``info["situation"]`` (see Information) for the situation the observation is of.
    ``observation="situation"`` asks for that row in any house, ``observation="state"``
    for the dense index (refused where there is none).

    The observation of a terminal step is the situation the step ended in:

    - success: the robot on the human's cell, holding the ball (grasped on this step
      if it lay within distance 1 of that cell);
    - empty-handed: the robot on the human's cell, the ball where it lies;
    - collision by the robot's move (SPEC §3.2): the robot on the obstacle's cell, the
      obstacle where it was, the ball as before the step (a collision comes before any
      grasp);
    - collision by the obstacle's move (§3.6): the obstacle on the robot's new cell,
      the ball held if the robot had it or grasped it on this step.

    No step starts from these states: ``transitions`` refuses them, and a learner
    takes ``max Q`` of a terminal state as 0 (SPEC §5).

    ## Starting State
    ``start="uniform"`` (the default): uniform over all valid starts (SPEC §2: robot,
    obstacle and human on distinct free cells, the ball on none of their cells, not
    held; 1,309,440 in the default house). ``start="layout"``: the layout's ``[start]``
    (in the default house the Table 1 start: robot (0,0), obstacle (5,1), human (4,4),
    ball (8,4) on the table).

    ## Rewards
    SPEC §4: ``+1`` success, ``-1`` collision, ``-1`` empty-handed, ``0`` any other step;
    ``rewards`` overrides some of ``success``, ``collision``, ``empty_handed``, ``step``.

    ## Episode End
    - Termination: success (the robot reaches the human holding the ball), a collision
      (robot and obstacle on one cell), empty-handed (the robot reaches the human
      without the ball).
    - Truncation: ``gymnasium.make("househelper/House-v0")`` is registered with
      ``max_episode_steps=100`` (SPEC §3.7's horizon), so Gymnasium's ``TimeLimit``
      truncates on step 100 (``max_episode_steps=N`` changes it). ``HouseEnv`` itself
      truncates only with ``max_steps=N``, on step ``N``. A learner still bootstraps
      from a truncated step's state.

    ## Information
    ``reset()`` and ``step()`` return an ``info`` of three keys of numbers, so that
    vector environments batch it into plain arrays (their cost is per key):

    - ``situation``: an ``int64`` array of 8 numbers, ``robot x, y, obstacle x, y,
      human x, y, ball x, y`` (ball ``-1, -1`` when held; ``6 + 2K`` numbers with each
      obstacle's ``x, y`` in a house of ``K`` obstacles; ``6 + 3K`` in a house whose
      obstacles walk with headings, SPEC §10, each obstacle's ``x, y`` followed by its
      heading's code, ``-1`` none, else the action id of its last move): the situation the policy acts
      in next, a row of ``Policy.best_actions``'s batch. After ``reset()`` and a step
      that is not terminal it is the situation the observation encodes. After a
      terminal step it is the start of the next episode, drawn then from the
      generator as ``reset()`` would draw it: the start that ``reset()`` without a
      ``seed`` (and a vector env's autoreset) begins from, so that
      ``envs.step(policy.best_actions(info["situation"]))`` runs on over the ends of
      episodes; the situation the episode ended in is ``house.decode(observation)``
      (and ``env.situation``). A ``reset(seed=s)`` draws its own start instead. A
      truncated step's row is the situation it was truncated in (``TimeLimit`` ends the
      episode outside the env): a live situation too, whose action the autoreset
      ignores.
    - ``steps``: steps taken in the episode;
    - ``outcome``: how the step ended, an index into ``househelper.env.OUTCOMES``:
      0 not terminal (and on reset), 1 success, 2 collision, 3 empty-handed.

    ``env.situation`` gives the current situation (after a terminal step, the one it
    ended in) as a dict of ``(x, y)`` tuples (``ball`` ``None`` when held), whose keys
    are ``Policy.best_action``'s: ``policy.best_action(**env.situation)``.
    ``policy.act(observation)`` is the policy's action for an observation, or for a
    vector env's batch of them.

    ## Arguments
    ```python
    gymnasium.make("househelper/House-v0", house=None, max_steps=None,
                   start="uniform", rewards=None, render_mode=None, observation=None)
    ```

    - ``house``: a ``House``, or the path of a layout file (a ``str`` or an
      ``os.PathLike``, read by ``House.from_toml``); the default house when ``None``.
    - ``max_steps``: ``None`` (no limit of its own; the registered env has
      ``TimeLimit``) or a step limit of at least 1 for a bare ``HouseEnv``.
    - ``start``: ``"uniform"`` or ``"layout"`` (see Starting State).
    - ``rewards``: a mapping overriding some of the SPEC §4 rewards.
    - ``render_mode``: ``"ansi"`` (``render()`` returns the situation as a text grid in
      ANSI colours, a letter per object and per furniture piece, with a legend line) or
      ``"rgb_array"`` (an RGB ``uint8`` array ``(height, width, 3)``, 40 pixels a cell),
      both drawn by the command line's renderer.
    - ``observation``: ``None`` (the dense state index where the house has one, else
      the situation's row), ``"state"`` or ``"situation"`` (see Observation Space).

    ``reset(seed=s)`` seeds the Rust ``Pcg64Mcg`` generator with ``s`` (modulo 2**64):
    the same seed and actions give the same episode. Without a seed the first reset
    seeds it from Gymnasium's ``np_random``.
    """

    metadata: dict[str, Any] = {"render_modes": list(_RENDERERS), "render_fps": 4}

    def __init__(
        self,
        house: HouseLike | None = None,
        *,
        max_steps: int | None = None,
        start: str = "uniform",
        rewards: Mapping[str, float] | None = None,
        render_mode: str | None = None,
        observation: str | None = None,
    ) -> None:
        """An environment for ``house`` (a ``House`` or a layout file's path; the default
        house when ``None``); see the class's Arguments."""
        #: The house simulated (read from its layout file when given as a path).
        self.house: House = house_arg(house)
        if render_mode is not None and render_mode not in _RENDERERS:
            raise ValueError(f"render_mode {render_mode!r} is not one of {list(_RENDERERS)}")
        unknown = set(rewards or {}) - set(_REWARD_KEYS)
        if unknown:
            raise ValueError(f"unknown reward {sorted(unknown)}; the rewards are {', '.join(_REWARD_KEYS)}")
        self.max_steps = max_steps
        self.rewards: dict[str, float] = dict(SPEC_REWARDS)
        self.rewards.update(rewards or {})
        r = self.rewards
        self._sim = Simulator(
            self.house,
            max_steps=max_steps,
            start=start,
            success=r["success"],
            collision=r["collision"],
            empty_handed=r["empty_handed"],
            step=r["step"],
            observation=observation,
        )
        if self._sim.observation == "state":
            # Plain ints (as in Gymnasium's toy-text envs).
            space: spaces.Space[Any] = spaces.Discrete(self.house.state_count)
        else:
            n = len(self._sim.info()["situation"])
            space = spaces.Box(-1, max(self.house.width, self.house.height) - 1, (n,), np.int64)
        self.observation_space = cast("spaces.Space[Observation]", space)
        self.action_space = cast("spaces.Space[int]", spaces.Discrete(4))
        self.render_mode = render_mode
        self._seeded = False
        self._running = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Starts an episode; returns its state and ``info``."""
        super().reset(seed=seed)
        if seed is not None:
            self._sim.seed(seed % 2**64)
        elif not self._seeded:
            self._sim.seed(int(self.np_random.integers(2**63)))
        self._seeded = True
        state = self._sim.reset()
        self._running = True
        return state, self._sim.info()

    def step(self, action: SupportsInt) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """One step of SPEC §3; returns ``(state, reward, terminated, truncated, info)``.
        A terminal step's ``state`` is the situation it ended in, and its
        ``info["situation"]`` the next episode's start (see Information)."""
        if not self._running:
            raise ResetNeeded("the episode is over (or not started): call reset() first")
        state, reward, terminated, truncated, _ = self._sim.step(int(action))
        self._running = not (terminated or truncated)
        return state, reward, terminated, truncated, self._sim.info()

    def render(self) -> Any:
        """The current situation in ``render_mode`` (``None`` without a mode)."""
        if self.render_mode is None:
            gym.logger.warn("HouseEnv.render() was called without a render_mode")
            return None
        return _RENDERERS[self.render_mode](self)

    def transitions(self, state: int, action: int) -> Transitions:
        """The exact outcomes of ``action`` from ``state`` (SPEC §3): probabilities of
        success, collision, empty-handed and of each next state. The rewards are in
        ``self.rewards``. ``SituationError`` (a ``ValueError``) for a state no step
        starts from: a terminal step's observation (the robot on the obstacle's or the
        human's cell), or a situation no episode reaches; ``ValueError`` on a goal-walk
        house, whose obstacles' moves depend on destinations no state holds (SPEC §10)."""
        return self._sim.transitions(state, action)

    @property
    def situation(self) -> Situation:
        """The current situation (after a terminal step, the one it ended in) as a dict
        of ``(x, y)`` tuples, ``ball`` ``None`` when held; its keys are the keywords of
        ``Policy.best_action``."""
        return self._sim.situation()


def register() -> None:
    """Registers ``househelper/House-v0`` with Gymnasium (done on import), truncated
    by Gymnasium's ``TimeLimit`` after ``MAX_EPISODE_STEPS`` steps."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="househelper.env:HouseEnv", max_episode_steps=MAX_EPISODE_STEPS)


register()
