"""Stubs of ``househelper._native``, the Rust module (crates/py)."""

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, final, overload

import numpy as np
import numpy.typing as npt

from ._action import Action
from ._types import Cell, CellLike, ExperienceLog, MapPlace, Situation

__all__ = [
    "DEFAULT_LEARNER",
    "DEFAULT_MAX_STEPS",
    "LEARNERS",
    "SPEC_REWARDS",
    "Curves",
    "House",
    "Planner",
    "Policy",
    "Simulator",
    "TrainedRun",
    "Training",
    "Transitions",
    "add_slices",
    "check_parts",
    "check_training",
    "merge",
    "plan_slices",
    "read_experience",
    "render",
    "simulate",
    "slices_of",
    "train",
    "training_bytes",
]

@final
class House:
    """A checked house: the grid, its furniture and (optionally) its start situation.

    Cells are ``(x, y)`` tuples: ``x`` from 0 at the left, ``y`` from 0 at the top row
    (SPEC §1, as a ceiling camera sees the house)."""

    @staticmethod
    def default() -> House:
        """The default house of SPEC §1 (the paper's Table 1), with the Table 1 start."""
    @staticmethod
    def from_toml(path: str | os.PathLike[str]) -> House:
        """Reads and checks a layout TOML file (see the README's "Layout files").

        Raises ``FileNotFoundError`` (or another ``OSError``) when it cannot be read and
        ``LayoutError`` (a ``ValueError``) naming the problem when it is not a valid house."""
    @staticmethod
    def from_map(
        path: str | os.PathLike[str], cell: float = 0.1, inflate: float = 0.0, keep_largest: bool = False
    ) -> House:
        """A house made from an occupancy map: a ROS ``map_server`` YAML file and the PGM or
        PNG image it names, as ``househelper layout --from-map`` makes it. Cells of
        ``cell`` metres (at least the map's resolution) are free when every pixel they
        overlap is free; occupied space first grows by ``inflate`` metres, the robot's
        radius; with ``keep_largest`` every piece of free space but the largest is
        blocked instead of refused. The house's ``map`` ties its cells to the map's
        metres (``GridMap(house=...)``).

        Raises ``FileNotFoundError`` (or another ``OSError``) when the YAML cannot be read
        and ``LayoutError`` (a ``ValueError``) naming the problem otherwise: a key missing
        or out of range, an image that is not PGM or PNG, free space in pieces, a house
        too large (with a cell size that fits)."""
    @property
    def map(self) -> MapPlace | None:
        """Where the house lies in an occupancy map's frame (its layout's ``[map]`` table), or
        ``None``: ``{"origin": (x, y), "cell": metres, "yaw": radians, "source": str | None}``,
        the origin being the house's bottom-left corner in metres (the map frame's ``y``
        runs up, against the rows)."""
    @staticmethod
    def from_toml_text(text: str) -> House:
        """Reads and checks layout TOML text; ``LayoutError`` when it is not a valid house."""
    def to_toml(self) -> str:
        """The layout as TOML text that ``House.from_toml_text`` reads back to an equal house."""
    @property
    def width(self) -> int:
        """Columns."""
    @property
    def height(self) -> int:
        """Rows."""
    @property
    def furniture(self) -> dict[str, list[Cell]]:
        """The furniture: name to its cells, in layout order."""
    @property
    def free_cells(self) -> list[Cell]:
        """The free cells (not furniture), row by row from the top."""
    @property
    def ball_cells(self) -> list[Cell]:
        """The cells the ball may lie on (free, or furniture with a free neighbour)."""
    @property
    def state_count(self) -> int:
        """Number of states (the size of the Q table and of the observation space): the
        situations a policy sees, cells and headings; on a ``"goal"`` house, whose
        obstacles' destinations no policy sees (SPEC §10), fewer than its chain's. Past
        2**32 - 1 the house has no dense index: ``encode``, ``decode``, a Q table and
        ``HouseEnv`` are refused for it, and it is planned by slices."""
    @property
    def slice_states(self) -> int:
        """States of one phase of a (human, ball) slice, where an episode stays: every
        obstacle set and robot cell."""
    @property
    def obstacles(self) -> int:
        """The number of obstacles, ``K`` (SPEC §9; 1 in the default house)."""
    @property
    def stay(self) -> float:
        """The probability ``p`` that an obstacle stays put in its turn (SPEC §9; 0 in the
        default house)."""
    @property
    def body_size(self) -> int:
        """Cells a side of an obstacle's body (SPEC §11: an odd square around its cell; 1
        without the layout's ``size``)."""
    @property
    def pace(self) -> int:
        """Moves of its walk an obstacle makes in one step (SPEC §11; 1 without the layout's
        ``pace``)."""
    @property
    def walk(self) -> str:
        """How the obstacles walk (SPEC §10): ``"random"``, ``"heading"`` or ``"goal"``
        (situations then carry each obstacle's heading; the goal walk's destinations are
        in no situation and no state: no policy sees them)."""
    def refine(self, r: int) -> House:
        """This house refined by ``r`` (SPEC §9): every cell becomes ``r x r`` cells and a
        start's objects go to ``(r*x, r*y)``. ``LayoutError`` for ``r`` below 2, a house too
        large, or a start whose refined ball lands on furniture no free cell touches."""
    @property
    def valid_start_count(self) -> int:
        """Number of valid starts (SPEC §2): 1,309,440 in the default house."""
    @property
    def start(self) -> Situation | None:
        """The layout's start situation as a dict, or ``None`` when the layout has none."""
    def is_free(self, cell: CellLike) -> bool:
        """Whether ``cell`` is inside the house and not furniture."""
    def furniture_at(self, cell: CellLike) -> str | None:
        """The name of the furniture at ``cell``, or ``None`` (also outside the house)."""
    def encode(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
        headings: Sequence[str | int | None] | None = None,
    ) -> int:
        """The dense state index of a situation (``ball=None`` or ``(-1, -1)`` when held),
        checked as ``Policy.best_action`` checks it; ``SituationError`` names a bad object
        and cell."""
    def decode(self, state: int) -> Situation:
        """The situation of a dense state index, as a dict whose keys are the keywords of
        ``Policy.best_action`` (``policy.best_action(**house.decode(state))``)."""
    def plan(self, state: int | None = None) -> str:
        """A text plan, one character a cell: each furniture piece's own letter, ``.`` for
        free cells, and ``R O H b`` for the robot, obstacle, human and ball of ``state``
        if given (``+`` for the rest of an obstacle's body, SPEC §11); then a legend line
        naming every letter."""
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickling and ``copy.deepcopy`` (which ``gymnasium.make`` applies to its
        arguments): a house is rebuilt from its layout's TOML."""
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Curves:
    """Learning curves (SPEC §6): per block of episodes, how many ended in each way and the
    mean episode length, each as a numpy array with one entry per block."""

    @property
    def first_episode(self) -> npt.NDArray[np.uint64]:
        """The first episode of each block (0-based, counted over the run)."""
    @property
    def episodes(self) -> npt.NDArray[np.uint32]:
        """Episodes in each block (the block size; the last block may be shorter)."""
    @property
    def success(self) -> npt.NDArray[np.uint32]:
        """Episodes of each block that ended in success."""
    @property
    def collision(self) -> npt.NDArray[np.uint32]:
        """Episodes of each block that ended in a collision."""
    @property
    def empty_handed(self) -> npt.NDArray[np.uint32]:
        """Episodes of each block that met the human empty-handed."""
    @property
    def timeout(self) -> npt.NDArray[np.uint32]:
        """Episodes of each block truncated at ``max_steps``."""
    @property
    def success_rate(self) -> npt.NDArray[np.float64]:
        """The fraction of each block's episodes that succeeded."""
    @property
    def collision_rate(self) -> npt.NDArray[np.float64]:
        """The fraction of each block's episodes that collided."""
    @property
    def mean_length(self) -> npt.NDArray[np.float64]:
        """The mean episode length of each block."""
    def __len__(self) -> int: ...

@final
class Planner:
    """The online planner: the robot's move searched for the situation it is asked
    about, over the house's own law (exact outcomes where the obstacles branch little,
    else seeded draws), within a budget of expansions: depth-bounded expectimax,
    deepened step by step, its leaves valued by the obstacle-free shortest success.
    Needs no table, so it plans in houses too large for one. A decision is a function
    of the situation, ``steps_left`` and the settings (unless ``ms`` is given).

    ``Planner(house=None, *, budget=None, depth=None, ms=None, samples=None,
    discount=None, quiescence=None)``: ``house`` a ``House`` or a layout path (the default house when
    absent); ``budget`` the expansions a decision (4000), ``depth`` the deepest search
    (6), ``ms`` a wall-clock limit a decision stops at as well (none), ``samples`` the
    draws an expansion (the exact law where the obstacles have at most 625 joint moves
    a step, else 8), ``discount`` a leaf's worth per step (0.98), ``quiescence`` the
    steps searched past the depth from a leaf a body could reach (1): as ``eval --policy
    planner``'s ``--planner-*`` flags. Settings out of range are a ``ValueError`` naming
    the setting; so is a house of the goal walk, whose destinations a policy never sees."""

    def __new__(
        cls,
        house: House | str | os.PathLike[str] | None = None,
        *,
        budget: int | None = None,
        depth: int | None = None,
        ms: float | None = None,
        samples: int | None = None,
        discount: float | None = None,
        quiescence: int | None = None,
    ) -> Planner: ...
    @property
    def house(self) -> House:
        """The house it plans in."""
    @property
    def settings(self) -> dict[str, Any]:
        """Its settings: ``budget``, ``depth``, ``ms`` (or ``None``), ``samples`` (``None``:
        the exact law), ``discount`` and ``quiescence``."""
    def best_action(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
        headings: Sequence[str | int | None] | None = None,
        steps_left: int = 100,
    ) -> Action:
        """The planner's move (an ``Action``) in a situation given as ``Policy.best_action``
        takes it, with ``steps_left`` steps to go (at least 1: a ``ValueError`` else). A
        bad position is a ``SituationError`` naming it. Works without the GIL while it
        searches."""
    def evaluate(
        self, episodes: int = 1000, max_steps: int = 100, seed: int | None = None, start: str = "uniform"
    ) -> dict[str, Any]:
        """``episodes`` sampled episodes of at most ``max_steps`` steps played by the
        planner, from ``start`` (``"uniform"`` or ``"layout"``), as ``househelper eval
        --policy planner`` plays them (the same ``seed``, the same episodes): a dict of
        ``episodes``, ``success``, ``collision``, ``empty_handed``, ``timeout`` and
        ``mean_steps``. Works without the GIL."""

@final
class Policy:
    """A greedy policy: a Q table over the dense states of a house.

    The greedy action is the one with the highest Q value, ties to the lowest action id
    (``UP`` first): the rule of the command line's evaluation and of the policy file's
    ``best_actions`` view. A situation training never visited has all values 0, so its
    action is ``UP``."""

    @staticmethod
    def load(
        path: str | os.PathLike[str],
        run: int | None = None,
        humans: str | Sequence[int] | Sequence[CellLike] | None = None,
        max_memory: int | None = None,
        *,
        read_only: bool = False,
    ) -> Policy:
        """Reads run ``run`` (the file's default run when ``None``) of a policy file into a
        dense in-memory table. The GIL is released while the file is read.

        With ``humans`` (human cells ``[(x, y), ...]``, or indices of ``House.free_cells``
        as ints or a string of ranges like ``"0-15,20"``), only those humans' parts of
        the table are read (the human never moves during an episode), through the file's
        index: memory and time for those parts only. A lookup of another human then
        raises ``SituationError`` naming it.

        A table (or those parts) larger than ``max_memory`` bytes (default: half of this
        machine's memory, at most 2 GiB) is not loaded: the policy then answers each lookup from the
        file itself, by one search of its primary key (``from_file`` is ``True``;
        ``q_table()`` and ``q_rows()`` are refused). A policy of some humans refuses
        ``q_table()`` too (the others' rows would read as zeros); ``q_rows()`` gives its
        rows with their states.

        A policy planned on demand (``househelper train --learner model --on-demand``,
        or a house whose whole table does not fit) reads its law (``on_demand`` is
        ``True``; on a heading-walk house the law by heading or per cell its training
        planned with); the first lookup in a (human, ball) slice reads it from the file, or
        plans it if the file lacks it, without the GIL, and later ones read the cache of
        at most ``max_memory`` bytes; ``humans`` is refused, and so are ``q_table()``,
        ``q_rows()`` and ``policy_map()``. Each slice it plans is committed into the file
        (as ``househelper plan`` does), so that the next ``load`` reads it instead of
        planning it again, unless ``read_only=True`` or the file or its folder is
        read-only (``keeps_slices`` says which).

        Raises ``FileNotFoundError`` for a missing file, ``PolicyFileError`` (a
        ``ValueError``) for a file that is not a househelper policy file, has another
        schema version or is damaged, and ``UnknownRunError`` (a ``PolicyFileError`` and a
        ``KeyError``) for a run the file does not have."""
    def best_action(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
        headings: Sequence[str | int | None] | None = None,
    ) -> Action:
        """The greedy action (an ``Action``) in a situation. Positions are ``(x, y)`` cells:
        tuples, lists or numpy integer arrays of shape ``(2,)`` (read from the array's
        memory, as fast as a tuple). ``ball`` must be given: its cell, or ``None`` (or
        ``(-1, -1)``, the batch's spelling) when the robot holds it; ``holding``, if given,
        must say the same. In a house of several obstacles give them as
        ``obstacles=[(x, y), ...]`` in any order; an ``obstacle=`` given beside them must
        be one of them, so that a situation dict (``House.decode``, ``HouseEnv.situation``,
        which hold both) can be passed as keywords: ``best_action(**situation)``.

        The arguments are checked in the order of the signature, each named as given:
        ``TypeError`` for a missing one, a position that is not a pair of integers
        (booleans, floats and strings are refused) or a ``holding`` that is not a
        boolean; ``SituationError`` (a ``ValueError``) naming the argument and the cell
        for a position outside the house or on furniture (the ball may lie on furniture
        with a free neighbour), a wrong number of obstacles, then two objects on one cell
        or a ``holding`` that contradicts ``ball``.

        On a house whose obstacles walk with headings (``house.walk == "heading"``, SPEC
        §10), ``headings=[...]`` gives each obstacle's, in the order the obstacles are
        given: ``None`` (it stayed, or the episode just began), ``"up"``, ``"down"``,
        ``"left"``, ``"right"`` (or an ``Action``); without them it is a
        ``SituationError``. On a random-walk house headings are checked and ignored: no
        policy there depends on them."""
    def q_values(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
        headings: Sequence[str | int | None] | None = None,
    ) -> tuple[float, float, float, float]:
        """The four Q values ``(up, down, left, right)`` of a situation, checked as in
        ``best_action`` (``headings=`` too). A policy planned on demand keeps each
        phase's greedy actions and values only: its situation's phase is planned for its
        Q values (the same bits as ever; the last phase's are kept for the next call)."""
    def policy_map(
        self,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
        out: str | os.PathLike[str] | None = None,
        cell_px: int = 40,
    ) -> tuple[npt.NDArray[np.int8], npt.NDArray[np.float32]]:
        """The policy map of one situation of the others: the greedy action and its Q
        value in every cell of the house, the robot standing there, the obstacles
        (``obstacle=`` or ``obstacles=``), the human and the ball (``None`` when held)
        where given and checked as in ``best_action``. Returns ``(actions, values)``,
        arrays of shape ``(height, width)`` indexed ``[y, x]``: ``actions`` (``int8``)
        holds the greedy action's id (ties to the lowest, as ``best_action``), ``-1``
        for a state training never visited and ``-2`` for a cell the robot cannot stand
        on (furniture, an obstacle, the human, the ball); ``values`` (``float32``) the
        greedy action's Q value, ``nan`` where ``actions`` is negative. With ``out``,
        also writes the map as ``househelper render POLICY --policy-map`` draws it:
        ``.png``, ``.svg`` or ``.txt`` (one arrow a cell), ``cell_px`` pixels a cell.

        Raises ``TypeError`` for a missing argument, ``SituationError`` naming the
        argument and the cell for a bad position, ``ValueError`` for a policy that
        answers from its file, a bad ``out`` name or ``cell_px``, ``OSError`` when
        ``out`` cannot be written."""
    def best_actions(self, situations: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """The greedy action ids of a batch: an integer array of shape ``(N, 8)``, one row
        per situation ``robot x, y, obstacle x, y, human x, y, ball x, y`` with ball
        ``-1, -1`` when held (``(N, 6 + 2K)`` with each obstacle's ``x, y``, in any order,
        in a house of ``K`` obstacles). On a house whose obstacles walk with headings
        (SPEC §10), each obstacle's ``x, y`` is followed by its heading's code, ``-1`` for
        none, else the action id of its last move (``(N, 6 + 3K)``, as the policy file's
        key). Returns an ``int64`` array of ``N`` action ids (empty for an
        empty batch, ``[]`` included). The GIL is released for the lookups.

        Raises ``TypeError`` for a non-integer array, ``ValueError`` for another shape, and
        ``SituationError`` naming the first bad row, its object and its cell (the objects
        checked in the order of the columns)."""
    @overload
    def act(self, observation: int | np.integer[Any]) -> Action:
        """The greedy action of an observation of ``HouseEnv`` (a dense state index, as
        ``House.encode`` gives it), or the action ids of a batch of them, so that a
        Gymnasium loop runs the policy in one line: ``env.step(policy.act(obs))``, or
        ``envs.step(policy.act(obs))`` for a vector env.

        An int (Python's or a numpy integer) gives an ``Action``; an integer array (or a
        list or a tuple) of any shape gives an ``int64`` array of action ids of that shape. Ties go to
        the lowest id, as in ``best_action``, whose answer it is for every state a step
        starts from. A terminal step's observation (the robot on an obstacle's or the
        human's cell) has no move to make: it gives the greedy action of its Q row, never
        learned (``UP``), which a vector env's autoreset ignores.

        Raises ``TypeError`` for anything but integers, ``ValueError`` naming the first
        observation outside ``range(house.state_count)`` or past the 32-bit dense index
        (``2**32 - 1``: a larger house is asked by situation, ``best_action``), and ``SituationError`` for a
        state whose human ``Policy.load(humans=...)`` did not load."""
    @overload
    def act(self, observation: npt.ArrayLike) -> npt.NDArray[np.int64]: ...
    def q_table(self) -> npt.NDArray[np.float32]:
        """The whole Q table as a new ``float32`` array of shape ``(state_count, 4)``,
        indexed by dense state (see ``House.encode``).

        Refused (``ValueError``) for a policy that holds only some humans' parts
        (``Policy.load(humans=...)``): the others' rows would read as zeros, whose
        ``argmax`` is ``UP``, where a lookup raises; ``q_rows()`` gives the rows it holds
        with their states. Refused too for a policy that answers from its file."""
    def q_rows(self) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float32]]:
        """The rows of the Q table the policy holds, with their states: ``(states,
        values)``, an ``int64`` array of dense states in increasing order and a
        ``float32`` array of shape ``(len(states), 4)`` of their values. For a whole
        policy every state (``values`` is ``q_table()``); for one loaded with
        ``humans=``, the states of those humans (each human's states are one contiguous
        range). Refused (``ValueError``) for a policy that answers from its file."""
    @property
    def from_file(self) -> bool:
        """Whether the policy answers from its file (too large for the memory it was given)
        rather than from a table in memory."""
    @property
    def house(self) -> House:
        """The house the policy was trained on."""
    @property
    def run_id(self) -> int:
        """The id of its run in the policy file (its index among the runs of a training)."""
    @property
    def run_ids(self) -> list[int]:
        """The ids of all runs in its policy file (of its training)."""
    @property
    def path(self) -> Path | None:
        """The policy file it was read from, or ``None`` when it comes from ``train``."""
    @property
    def seed(self) -> int:
        """The run's generator seed."""
    @property
    def master_seed(self) -> int:
        """The master seed of the training the run belongs to."""
    @property
    def episodes(self) -> int:
        """Episodes the run learned from."""
    @property
    def steps(self) -> int:
        """Steps the run learned from."""
    @property
    def visited_states(self) -> int:
        """States with at least one training step (the rows of the policy file)."""
    @property
    def on_demand(self) -> bool:
        """Whether the policy is planned on demand: each (human, ball) slice planned by
        the first lookup that needs it (about a second for the largest houses), the
        later ones reading the cache, which holds at most ``max_memory`` bytes."""
    @property
    def keeps_slices(self) -> bool:
        """Whether this policy planned on demand commits the slices it plans into its file
        (``Policy.load`` without ``read_only=True``, the file and its folder writable)."""
    @property
    def damage(self) -> str | None:
        """For a policy planned on demand, what was wrong with the first phase its file
        held that could not be read (a value out of range, a lost row, ...): that phase
        was planned again, to the bits it should have held. ``None`` when none was."""
    @property
    def slices_planned(self) -> int:
        """Phases of (human, ball) slices this policy planned (a slice is its fetch phase
        and its human's held phase; those read from its file are not counted): 0 for a
        policy not planned on demand."""
    @property
    def config(self) -> dict[str, Any]:
        """The training settings (rewards, exploration, ...) as a dict."""
    @property
    def evaluation(self) -> dict[str, float]:
        """The greedy evaluation at the end of training: ``episodes`` and the fractions
        ``success``, ``collision``, ``empty_handed``, ``timeout``, plus ``mean_steps`` of
        the successful episodes."""
    @property
    def curves(self) -> Curves:
        """The run's learning curves, one entry per block of episodes."""
    def exact_evaluation(
        self,
        house: House | str | os.PathLike[str] | None = None,
        max_steps: int | None = None,
        max_memory: int | None = None,
    ) -> dict[str, Any]:
        """The exact outcome probabilities of this policy's greedy play (as ``househelper
        eval`` computes them) in episodes of at most ``max_steps`` steps (default: its
        training's), in ``house``: its own house by default, or another house of the same
        map (a ``House``, or a layout file's path, of the goal walk too) with another walk
        or ``stay`` (SPEC §10), as ``househelper eval --layout`` does. The chain is that house's (its
        headings and the goal walk's hidden destinations included); the policy sees what
        it was made to see (``sees``: ``"cells"``, or ``"headings"`` for a policy made on a
        heading-walk house, whose headings a random-walk house's chain then tracks).
        Returns a dict of ``success``, ``collision``, ``empty_handed`` and ``timeout``
        from uniform starts, ``layout_start`` (the same from the house's start, or
        ``None``), ``walk`` (the house's walk, as ``eval`` names it), ``sees`` and
        ``max_steps``. Works without the GIL. Another map is a ``ValueError`` naming the
        first difference; layers larger than ``max_memory`` bytes (default: half of this
        machine's memory, at most 2 GiB), a policy planned on demand or answered from its file, or one
        that holds some humans only: ``ValueError``."""

@final
class Transitions:
    """The exact outcomes of one action from one state: the probabilities of each terminal
    outcome and of each next state. They sum to 1."""

    @property
    def success(self) -> float:
        """Probability of success (reaching the human with the ball)."""
    @property
    def collision(self) -> float:
        """Probability of a collision (by the robot's move or the obstacle's)."""
    @property
    def empty_handed(self) -> float:
        """Probability of reaching the human without the ball."""
    @property
    def next(self) -> list[tuple[int, float]]:
        """The non-terminal next states with their probabilities, ``[(state, p), ...]``,
        all distinct."""

@final
class Simulator:
    """Episodes of the house task: a start drawn from the start distribution, then steps
    of SPEC §3 with the obstacle's moves drawn from a ``Pcg64Mcg`` generator, truncated
    after ``max_steps`` steps (never when ``None``). ``HouseEnv`` wraps it; use that
    unless you need speed."""

    def __new__(
        cls,
        house: House | str | os.PathLike[str],
        *,
        max_steps: int | None = 100,
        start: str = "uniform",
        success: float = 1.0,
        collision: float = -1.0,
        empty_handed: float = -1.0,
        step: float = 0.0,
        seed: int = 0,
        observation: str | None = None,
    ) -> Simulator:
        """Create and return a new object.  See help(type) for accurate signature."""
    def seed(self, seed: int) -> None:
        """Seeds the generator (``Pcg64Mcg`` from a 64-bit seed): the same seed gives the
        same episodes for the same actions."""
    def reset(self) -> int | npt.NDArray[np.int64]:
        """Starts an episode and returns its observation (see ``observation``). After a
        terminal step the start is the one drawn then (``info()["situation"]`` showed it),
        unless ``seed`` came between: the generator's draws are the same either way."""
    def step(self, action: int) -> tuple[int | npt.NDArray[np.int64], float, bool, bool, str | None]:
        """One step with action id ``action`` (0 up, 1 down, 2 left, 3 right). Returns
        ``(observation, reward, terminated, truncated, outcome)`` (the observation as
        ``reset``'s): ``outcome`` is ``"success"``,
        ``"collision"`` or ``"empty_handed"`` on a terminal step, else ``None``. A terminal
        step's state is the situation it ended in (``House::step_to``): the robot on the
        human's cell (success, holding the ball; empty-handed, the ball where it lies),
        the robot on the obstacle's cell (it walked into it) or the obstacle on the
        robot's (it moved onto the robot). No step starts from such a state. A terminal
        step also draws the next episode's start (see ``info``). ``truncated`` is true on
        step ``max_steps`` of an episode that did not end."""
    def info(self) -> dict[str, Any]:
        """``HouseEnv``'s ``info``, three keys of numbers so that a vector env batches them
        into plain arrays cheaply (its cost is per key): ``situation``, the situation the
        policy acts in next as an ``int64`` array of ``6 + 2K`` numbers ``robot x, y``,
        each obstacle's ``x, y`` in reading order, ``human x, y, ball x, y`` with ball
        ``-1, -1`` when held (a row of ``Policy.best_actions``; 8 numbers for one
        obstacle): the current situation, except after a terminal step, when it is the
        next episode's start (drawn then; ``reset()`` begins from it unless ``seed`` comes
        first); ``steps`` (int); ``outcome``, the code of how the last step ended: 0 not
        terminal (or a reset), 1 success, 2 collision, 3 empty-handed (the index in
        ``househelper.env.OUTCOMES``)."""
    @property
    def observation(self) -> str:
        """What ``reset`` and ``step`` return of a situation: ``"state"`` (its dense state
        index) or ``"situation"`` (its row of numbers, as ``info()["situation"]``)."""
    @property
    def house(self) -> House:
        """The house it simulates."""
    @property
    def state(self) -> int:
        """The dense state of the current situation (``House.encode`` of it: on a goal
        house, without the destinations); ``ValueError`` for a house without a dense
        index."""
    @property
    def steps(self) -> int:
        """Steps taken in the current episode."""
    def situation(self) -> Situation:
        """The current situation as a dict (``robot``, ``obstacle``, ``human``, ``ball``,
        ``holding``, and ``obstacles`` with several), the keywords of
        ``Policy.best_action``; after a terminal step, the situation it ended in."""
    def plan(self) -> str:
        """The current situation as a text plan (``House.plan``)."""
    def render_rgb(self, cell_px: int = 40) -> npt.NDArray[np.uint8]:
        """The current situation as an RGB ``uint8`` array of shape ``(height, width, 3)``,
        ``cell_px`` pixels a cell (the picture of ``househelper render``)."""
    def render_text(self, ansi: bool = True) -> str:
        """The current situation as a text grid with column and row numbers, in ANSI
        colours when ``ansi`` (the text of ``househelper replay``)."""
    def transitions(self, state: int, action: int) -> Transitions:
        """The exact outcomes of action id ``action`` from dense state ``state`` (SPEC §3).
        ``SituationError`` (a ``ValueError``) for a state no step starts from, such as a
        terminal step's; ``ValueError`` on a goal house, whose obstacles' moves depend
        on destinations no state holds (SPEC §10)."""

@final
class TrainedRun:
    """One trained run: its seed, counts, greedy evaluation, learning curves and policy."""

    @property
    def index(self) -> int:
        """Its index among the runs (its ``run_id`` in the policy file)."""
    @property
    def seed(self) -> int:
        """Its generator seed, derived from the master seed and the index."""
    @property
    def episodes(self) -> int:
        """Episodes played."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def seconds(self) -> float:
        """Seconds spent learning."""
    @property
    def interrupted(self) -> bool:
        """Whether learning stopped before all episodes were played."""
    @property
    def is_default(self) -> bool:
        """Whether it is the default run (the best evaluation)."""
    @property
    def evaluation(self) -> dict[str, float]:
        """Its greedy evaluation, as ``Policy.evaluation``."""
    @property
    def curves(self) -> Curves:
        """Its learning curves (one entry per block of episodes)."""
    @property
    def policy(self) -> Policy:
        """What it learned, as a ``Policy`` (shares the Q table; nothing is copied)."""
    @property
    def estimate(self) -> dict[str, Any] | None:
        """The model learner's estimate of how the obstacles move: a dict from each local
        picture (its open sides, e.g. ``"up left"``; ``""`` for none) to the counts of
        the moves seen there (``stay``, ``up``, ``down``, ``left``, ``right``), and
        ``stay_rate`` with its standard error; on a house whose obstacles walk with
        headings (SPEC §10) also ``heading_test`` and ``cell_test``, each a dict of
        ``statistic``, ``degrees_of_freedom``, ``p_value`` and ``matters`` (whether it
        is below 0.01); ``None`` for Q-learning."""
    @property
    def plans(self) -> list[dict[str, Any]]:
        """The model learner's plans, in order: dicts of ``episodes`` (of experience so
        far), ``observations``, ``sweeps``, ``seconds`` and ``evaluation`` (the planned
        policy's greedy rates on 10,000 episodes); empty for Q-learning."""

@final
class Training:
    """What ``train`` returns: the runs, the default one, the settings and the house."""

    @property
    def runs(self) -> list[TrainedRun]:
        """The runs, by index."""
    @property
    def default(self) -> TrainedRun:
        """The default run: the best greedy evaluation."""
    @property
    def house(self) -> House:
        """The house trained on."""
    @property
    def config(self) -> dict[str, Any]:
        """The training settings as a dict (as stored in the policy file)."""
    @property
    def seed(self) -> int:
        """The master seed."""
    @property
    def seconds(self) -> float:
        """Wall seconds of the whole training: learning, evaluation and writing the file."""
    @property
    def path(self) -> Path | None:
        """The policy file written, or ``None`` without ``out``."""
    @property
    def bad_lines(self) -> list[tuple[int, str]] | None:
        """The experience log's bad lines that were skipped, as ``(line, reason)`` pairs;
        ``None`` for a training that did not learn from a log."""
    def __len__(self) -> int: ...

#: The default step limit of an episode (SPEC §3.7), as the trainer has it.
DEFAULT_MAX_STEPS: int
#: SPEC §4's rewards: ``success``, ``collision``, ``empty_handed``, ``step``.
SPEC_REWARDS: dict[str, float]
#: The learners' names (``train(learner=...)``), from the core's one table of them.
LEARNERS: tuple[str, ...]
#: The learner of a training that names none.
DEFAULT_LEARNER: str

def train(
    episodes: float | None = None,
    seeds: int | None = None,
    *,
    seed: int | None = None,
    house: House | str | os.PathLike[str] | None = None,
    threads: int | None = None,
    eval_episodes: float | None = None,
    max_memory: int | None = None,
    out: str | os.PathLike[str] | None = None,
    force: bool = False,
    experience: str | os.PathLike[str] | None = None,
    strict: bool = False,
    humans: str | Sequence[int] | Sequence[CellLike] | None = None,
    resume: str | os.PathLike[str] | None = None,
    **config: Any,
) -> Training:
    """Trains ``seeds`` runs (default 1) of ``episodes`` Q-learning episodes each, in parallel, through
    the pipeline of ``househelper train``: the same settings, defaults and limits, then a
    greedy evaluation of each run on ``eval_episodes`` episodes (default 100,000; for a
    policy planned on demand as many as plan a bounded amount: ``househelper layout
    --plan`` gives the number) and the choice of the default run (most successes, then
    fewest collisions). ``house`` is a ``House`` or
    the path of a layout file (the default house when ``None``).

    ``**config`` takes the command line's settings in Python spelling (``learner``:
    ``"q"`` or ``"model"``, ``alpha``,
    ``gamma``, ``exploration``, ``epsilon_start``, ``epsilon_end``, ``epsilon_decay``,
    ``epsilon_episodes``, ``explore_floor`` (a number, or ``None`` for none), ``start``,
    ``max_steps``, ``block``, ``reward_success``, ``reward_collision``,
    ``reward_empty_handed``, ``reward_step``, ``on_demand``: the model learner plans each
    (human, ball) slice when an evaluation first meets it, as a house whose whole table
    does not fit always is, and the policy plans the others when a lookup needs them;
    a ``ValueError`` with the Q learner) with its defaults (``househelper train
    --help`` lists them). Run ``i`` is seeded from ``(seed, i)``: the same arguments give
    the same bits whatever ``threads`` is. With ``out``, writes the policy file there (an
    existing file only with ``force=True`` and only if it is a policy file; checked
    before training). A value out of range raises ``ValueError`` naming it, and so do
    tables larger than ``max_memory`` bytes (default: half of this machine's memory, at most 2 GiB).

    ``learner="model"`` estimates how the obstacles move from the episodes it plays
    (random actions) and plans on its estimate; with ``experience`` (the path of an
    experience log, as :func:`simulate` writes it) it learns from the log's episodes
    instead (``episodes`` and ``seeds`` may not be given then), skipping bad
    lines (counted in ``Training.bad_lines``), or with ``strict=True`` raising
    ``ValueError`` at the first; a missing log raises ``FileNotFoundError`` (as
    :func:`read_experience` does), and a file that is not a log (a binary file such as
    a policy file) or a log with no step of the house ``ValueError``.

    ``humans`` (indices of ``House.free_cells`` as ints, cells ``(x, y)``, or a string of
    ranges like ``"0-15,20"``) learns only those humans' parts of the table, as
    ``househelper train --humans`` does: episodes whose start has another human are
    skipped, so each part is the same bits as in a whole training, in memory for those
    parts only; ``out`` is then a part of the training, which :func:`merge` makes whole,
    and each run's evaluation and curves count its humans' episodes only.

    ``resume`` (a policy file) continues every run of the file for ``episodes`` more
    episodes, as ``househelper train --resume`` does (N then M episodes are the same bits
    as N + M in one go), written to ``out`` or back to the file; the settings, house and
    seeds are the file's, so they may not be given.

    The GIL is released while Rust works; Ctrl-C stops the training and raises
    ``KeyboardInterrupt`` without writing anything."""

def check_training(
    episodes: float | None = None,
    seeds: int | None = None,
    *,
    seed: int | None = None,
    house: House | str | os.PathLike[str] | None = None,
    threads: int | None = None,
    eval_episodes: float | None = None,
    max_memory: int | None = None,
    out: str | os.PathLike[str] | None = None,
    force: bool = False,
    experience: str | os.PathLike[str] | None = None,
    strict: bool = False,
    humans: str | Sequence[int] | Sequence[CellLike] | None = None,
    resume: str | os.PathLike[str] | None = None,
    **config: Any,
) -> None:
    """Checks a training as :func:`train` would, without training: the same arguments, the
    same refusals (the arguments that do not go together, every value, the memory of
    the tables, ``out`` as the writer will check it, the file to resume and the log to
    learn from), and ``None`` when all of them pass. The Ray layer checks a training with
    it before Ray starts."""

def check_parts(parts: float, house: House | str | os.PathLike[str] | None = None) -> int:
    """Checks ``parts``, the number of parts of a training of ``house`` (a ``House`` or a
    layout file's path; the default house when ``None``) spread over workers, by the
    core's rule: a whole number from 2 to the house's humans (a training of every human
    in one part is a whole policy file, which the merge does not take). Returns it as an
    ``int``; raises ``ValueError`` with the rule's message."""

def merge(
    parts: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    force: bool = False,
) -> Training:
    """Merges the parts of one training (files written by ``train(humans=..., out=...)``
    or ``househelper train --humans``) into the policy file ``out``, as ``househelper
    merge`` does: the parts must come from the same house, settings and seed and cover
    every human exactly once (``ValueError`` naming a missing, repeated or foreign
    part); the file has the same Q values, curves and greedy evaluation as the whole
    training, bit for bit. An existing ``out`` is replaced only with ``force=True``.
    Returns the ``Training`` read back from the file (its runs' ``seconds``: the parts'
    learning seconds summed)."""

def slices_of(
    path: str | os.PathLike[str],
    *,
    humans: Sequence[CellLike] | None = None,
    balls: Sequence[CellLike] | None = None,
) -> list[tuple[int, int]]:
    """The (human, ball) slices of the policy at ``path`` of the humans at ``humans`` (every
    human with ``None``) with the balls at ``balls`` (every ball of each human's slices
    with ``None``), as pairs of (free-cell index of the human, ball-cell index of the
    ball): what ``plan_slices`` plans for the same arguments. A cell outside the house,
    a human on furniture, a ball off the ball cells or on its human's cell is a
    ``SituationError`` naming it; a whole-table policy, a ``PolicyFileError``."""

def plan_slices(
    path: str | os.PathLike[str],
    *,
    humans: Sequence[CellLike] | None = None,
    balls: Sequence[CellLike] | None = None,
    slices: Sequence[tuple[int, int]] | None = None,
    run: int | None = None,
    max_memory: int | None = None,
) -> dict[str, Any]:
    """Plans the (human, ball) slices of the policy planned on demand at ``path`` that it
    does not hold yet and commits each into the file as soon as it is planned, as
    ``househelper plan`` does (planners side by side on one file lose nothing and plan
    no phase twice; a read-only file is refused before anything is planned): the slices of ``humans`` x ``balls`` (cells; ``None`` for every human
    or every ball of each human), or the index pairs ``slices`` (``slices_of``'s), of
    run ``run`` (the default run with ``None``), in a cache of at most ``max_memory``
    bytes (default: half of this machine's memory, at most 2 GiB). Works without the GIL. Returns the
    dict of ``househelper plan --json``: ``file``, ``run``, ``slices``,
    ``phases_added``, ``phases_present``, ``phases_planned``, ``phases``, ``rows``.
    ``distributed.plan_slices`` plans them in Ray tasks."""

def add_slices(
    path: str | os.PathLike[str],
    sources: Sequence[str | os.PathLike[str]],
    *,
    run: int | None = None,
) -> dict[str, Any]:
    """Adds to the policy planned on demand at ``path`` the slices of run ``run`` (the
    default run with ``None``) that the files ``sources`` hold and it does not: copies
    of it in which other processes planned slices, each human's phases committed in one
    transaction. The file then holds the rows ``plan_slices`` of the same slices gives.
    A source that is not a copy of the same policy is refused (``ValueError`` naming
    it), and nothing is written. Returns the dict of ``plan_slices`` (its ``slices`` and
    ``phases_planned`` 0, its ``phases_present`` the sources' phases the file held
    already)."""

def training_bytes(
    house: House | str | os.PathLike[str] | None = None,
    humans: str | Sequence[int] | Sequence[CellLike] | None = None,
    seeds: int = 1,
    learner: str = "q",
) -> int:
    """The bytes a training of ``seeds`` runs of ``learner`` (``"q"`` or ``"model"``) on
    ``house`` (a ``House`` or a layout file's path; the default house when ``None``)
    needs for the parts of ``humans`` (all
    when ``None``; as ``train`` takes them): what ``train(max_memory=...)`` is checked
    against before anything is allocated.

    (``learner``'s default is ``DEFAULT_LEARNER``, spelt out for the signature Python
    shows; `test_train.py` holds the two together.)"""

def render(
    house: House | str | os.PathLike[str] | None = None,
    *,
    robot: CellLike | None = None,
    obstacle: CellLike | None = None,
    human: CellLike | None = None,
    ball: CellLike | None = ...,
    holding: bool | None = None,
    cell_px: int = 40,
    out: str | os.PathLike[str] | None = None,
    obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
) -> npt.NDArray[np.uint8] | None:
    """The house as a picture (the paper's Figure 1): furniture coloured and labelled, the
    robot, the obstacle, the human and the ball. ``house`` is a ``House`` or a layout
    file's path (the default house when ``None``). Positions are ``(x, y)`` cells as in
    ``Policy.best_action`` (``ball=None`` or ``(-1, -1)`` when held, and ``ball`` must
    be given with the others); without any position, the layout's start. Returns an RGB
    ``uint8`` array of shape ``(height, width, 3)``; with ``out``, writes a ``.png`` or
    ``.svg`` file instead and returns ``None``.

    Raises ``SituationError`` naming the object and the cell for positions outside the
    house, on furniture or shared; ``ValueError`` for a ``cell_px`` outside 8 to 200 (as
    the command line), an ``out`` name not ending in ``.png`` or ``.svg``, or no
    positions on a layout without a start; ``TypeError`` when only some of the four
    positions are given; ``OSError`` when ``out`` cannot be written."""

def read_experience(
    path: str | os.PathLike[str],
    house: House | str | os.PathLike[str] | None = None,
    strict: bool = False,
) -> ExperienceLog:
    """Reads an experience log (one JSON object a line: ``episode``, ``step``, ``robot``,
    ``obstacles``, ``human``, ``ball``) of ``house`` (a ``House`` or a layout file's path;
    the default house when ``None``) and checks every line against the rules: a cell off the map or on furniture, a wrong
    number of obstacles, objects where no episode shows them, a step out of order, a
    frame after a terminal one, two frames that no step explains.

    Returns a dict: ``segments``, the runs of consecutive good frames of one episode (a
    bad line ends a run), each frame a dict as its JSON line has it; ``bad``, the bad
    lines as ``(line, reason)`` pairs (lines from 1); ``lines``, the lines read (empty
    ones, which are ignored, included). With ``strict=True`` the first bad line raises
    ``ValueError`` naming its line and reason. A missing file raises
    ``FileNotFoundError`` (another that cannot be read, an ``OSError``) naming it, as
    ``train(experience=...)`` does; a file whose first line is not text (a binary file,
    such as a policy file) is not an experience log: ``ValueError`` naming it, strict or
    not. The GIL is released while the file is read."""

def simulate(
    path: str | os.PathLike[str],
    episodes: float,
    policy: str | os.PathLike[str] | Policy | None = "random",
    house: House | str | os.PathLike[str] | None = None,
    seed: int | None = 1,
    start: str = "uniform",
    max_steps: int | None = 100,
    force: bool = False,
) -> int:
    """Plays ``episodes`` episodes (``5e3`` works) and writes what a ceiling camera sees, a
    frame a step, as an experience log at ``path``: the log ``househelper simulate``
    writes for the same arguments, byte for byte. ``policy`` is a baseline's name
    (``random``, ``astar``, ``astar-replan``, ``optimal``), a policy file's path (its
    default run plays greedily) or a ``Policy``; ``house`` (a ``House`` or a layout
    file's path) defaults to the policy's house (the default house for a baseline), and
    another house than a policy's is refused.
    Episode ``e`` starts and draws as episode ``e`` of a training run seeded ``seed``
    (``start``: ``uniform`` or ``layout``), at most ``max_steps`` steps.

    The log is written to a temporary file next to ``path`` and renamed, so a failure
    leaves nothing half-written; an existing ``path`` is replaced only with
    ``force=True``, and only if it is an experience log. Returns the number of frames
    (lines) written. The GIL is released while the episodes play."""
