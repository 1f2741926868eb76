"""Stubs of ``househelper._native``, the Rust module (crates/py)."""

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, final

import numpy as np
import numpy.typing as npt

from ._action import Action
from ._types import Cell, CellLike, ExperienceLog, Situation

__all__ = [
    "DEFAULT_LEARNER",
    "DEFAULT_MAX_STEPS",
    "LEARNERS",
    "SPEC_REWARDS",
    "Curves",
    "House",
    "Policy",
    "Simulator",
    "TrainedRun",
    "Training",
    "Transitions",
    "merge",
    "read_experience",
    "render",
    "simulate",
    "train",
    "training_bytes",
]

@final
class House:
    """A checked house: the grid, its furniture and (optionally) its start situation."""

    @staticmethod
    def default() -> House:
        """The default house of SPEC §1 (the paper's Table 1), with the Table 1 start."""
    @staticmethod
    def from_toml(path: str | os.PathLike[str]) -> House:
        """Reads and checks a layout TOML file; ``LayoutError`` names a problem."""
    @staticmethod
    def from_toml_text(text: str) -> House:
        """Reads and checks layout TOML text; ``LayoutError`` names a problem."""
    def to_toml(self) -> str:
        """The layout as TOML text that ``from_toml_text`` reads back to an equal house."""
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
        """Number of dense states."""
    @property
    def obstacles(self) -> int:
        """The number of obstacles (SPEC §9)."""
    @property
    def stay(self) -> float:
        """The probability that an obstacle stays put in its turn (SPEC §9)."""
    def refine(self, r: int) -> House:
        """This house refined by ``r`` (SPEC §9)."""
    @property
    def valid_start_count(self) -> int:
        """Number of valid starts (SPEC §2)."""
    @property
    def start(self) -> Situation | None:
        """The layout's start situation, or ``None``."""
    def is_free(self, cell: CellLike) -> bool:
        """Whether ``cell`` is inside the house and not furniture."""
    def furniture_at(self, cell: CellLike) -> str | None:
        """The name of the furniture at ``cell``, or ``None``."""
    def encode(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
    ) -> int:
        """The dense state index of a situation, checked as ``Policy.best_action`` does."""
    def decode(self, state: int) -> Situation:
        """The situation of a dense state index."""
    def plan(self, state: int | None = None) -> str:
        """A text plan (each furniture piece its own letter) with a legend line, with the
        objects of ``state`` if given."""
    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickling and ``copy.deepcopy``: the house from its layout's TOML."""
    def __eq__(self, other: object, /) -> bool: ...
    def __ne__(self, other: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]

@final
class Curves:
    """Learning curves (SPEC §6): one entry per block of episodes."""

    @property
    def first_episode(self) -> npt.NDArray[np.uint64]:
        """The first episode of each block."""
    @property
    def episodes(self) -> npt.NDArray[np.uint32]:
        """Episodes in each block."""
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
class Policy:
    """A greedy policy: a Q table over the dense states of a house; ties go to the
    lowest action id."""

    @staticmethod
    def load(
        path: str | os.PathLike[str],
        run: int | None = None,
        humans: str | Sequence[int] | Sequence[CellLike] | None = None,
        max_memory: int | None = None,
    ) -> Policy:
        """Reads run ``run`` (the default run when ``None``) of a policy file; with
        ``humans``, only those humans' parts of the table (a lookup of another human
        raises ``SituationError``); a table larger than ``max_memory`` is answered from
        the file."""
    def best_action(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
    ) -> Action:
        """The greedy action in a situation (``ball=None`` or ``(-1, -1)`` when held)."""
    def q_values(
        self,
        robot: CellLike,
        obstacle: CellLike | None = None,
        human: CellLike | None = None,
        ball: CellLike | None = ...,
        holding: bool | None = None,
        *,
        obstacles: Sequence[CellLike] | npt.NDArray[np.integer[Any]] | None = None,
    ) -> tuple[float, float, float, float]:
        """The four Q values ``(up, down, left, right)`` of a situation."""
    def best_actions(self, situations: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """The greedy action ids of an ``(N, 6 + 2K)`` integer batch of situations (``K``
        obstacles; ``(N, 8)`` for one)."""
    def q_table(self) -> npt.NDArray[np.float32]:
        """The whole Q table, shape ``(state_count, 4)``."""
    @property
    def from_file(self) -> bool:
        """Whether lookups are answered from the file (a table too large to load)."""
    @property
    def house(self) -> House:
        """The house the policy was trained on."""
    @property
    def run_id(self) -> int:
        """The id of its run."""
    @property
    def run_ids(self) -> list[int]:
        """The ids of all runs of its policy file (or training)."""
    @property
    def path(self) -> Path | None:
        """The policy file it was read from, or ``None``."""
    @property
    def seed(self) -> int:
        """The run's generator seed."""
    @property
    def master_seed(self) -> int:
        """The training's master seed."""
    @property
    def episodes(self) -> int:
        """Episodes the run learned from."""
    @property
    def steps(self) -> int:
        """Steps the run learned from."""
    @property
    def visited_states(self) -> int:
        """States with at least one training step."""
    @property
    def config(self) -> dict[str, Any]:
        """The training settings."""
    @property
    def evaluation(self) -> dict[str, float]:
        """The greedy evaluation at the end of training."""
    @property
    def curves(self) -> Curves:
        """The run's learning curves."""

@final
class Transitions:
    """The exact outcomes of one action from one state."""

    @property
    def success(self) -> float:
        """Probability of success."""
    @property
    def collision(self) -> float:
        """Probability of a collision."""
    @property
    def empty_handed(self) -> float:
        """Probability of reaching the human without the ball."""
    @property
    def next(self) -> list[tuple[int, float]]:
        """The non-terminal next states with their probabilities."""

@final
class Simulator:
    """Episodes of the house task stepped by the Rust core (the engine of ``HouseEnv``)."""

    def __new__(
        cls,
        house: House,
        *,
        max_steps: int | None = 100,
        start: str = "uniform",
        success: float = 1.0,
        collision: float = -1.0,
        empty_handed: float = -1.0,
        step: float = 0.0,
        seed: int = 0,
    ) -> Simulator:
        """A simulator of ``house`` (see ``HouseEnv`` for the rules), truncating after
        ``max_steps`` steps (never when ``None``)."""
    def seed(self, seed: int) -> None:
        """Seeds the ``Pcg64Mcg`` generator."""
    def reset(self) -> int:
        """Starts an episode; returns its dense state."""
    def step(self, action: int) -> tuple[int, float, bool, bool, str | None]:
        """One step: ``(state, reward, terminated, truncated, outcome)``; a terminal
        step's state is the situation it ended in."""
    def info(self) -> dict[str, Any]:
        """``HouseEnv``'s ``info``: ``situation`` (an ``int64`` array ``robot x, y``, each
        obstacle's ``x, y``, ``human x, y, ball x, y``, ball ``-1, -1`` when held),
        ``steps`` and ``outcome`` (an index into ``househelper.env.OUTCOMES``)."""
    @property
    def state(self) -> int:
        """The dense state of the current situation."""
    @property
    def steps(self) -> int:
        """Steps taken in the current episode."""
    def situation(self) -> Situation:
        """The current situation."""
    def plan(self) -> str:
        """The current situation as a text plan."""
    def render_rgb(self, cell_px: int = 40) -> npt.NDArray[np.uint8]:
        """The current situation as an RGB array ``(height, width, 3)``."""
    def render_text(self, ansi: bool = True) -> str:
        """The current situation as a text grid, in ANSI colours when ``ansi``."""
    def transitions(self, state: int, action: int) -> Transitions:
        """The exact outcomes of ``action`` from ``state``; ``SituationError`` for a state
        no step starts from (a terminal step's)."""

@final
class TrainedRun:
    """One trained run."""

    @property
    def index(self) -> int:
        """Its index among the runs."""
    @property
    def seed(self) -> int:
        """Its generator seed."""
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
        """Whether learning stopped early."""
    @property
    def is_default(self) -> bool:
        """Whether it is the default (best) run."""
    @property
    def evaluation(self) -> dict[str, float]:
        """Its greedy evaluation."""
    @property
    def curves(self) -> Curves:
        """Its learning curves."""
    @property
    def policy(self) -> Policy:
        """What it learned."""
    @property
    def estimate(self) -> dict[str, Any] | None:
        """The model learner's counts of the obstacles' moves by local picture."""
    @property
    def plans(self) -> list[dict[str, Any]]:
        """The model learner's plans, in order."""

@final
class Training:
    """What ``train`` returns."""

    @property
    def runs(self) -> list[TrainedRun]:
        """The runs, by index."""
    @property
    def default(self) -> TrainedRun:
        """The default run (the best greedy evaluation)."""
    @property
    def house(self) -> House:
        """The house trained on."""
    @property
    def config(self) -> dict[str, Any]:
        """The training settings."""
    @property
    def seed(self) -> int:
        """The master seed."""
    @property
    def seconds(self) -> float:
        """Wall seconds of learning and evaluation."""
    @property
    def path(self) -> Path | None:
        """The policy file written, or ``None``."""
    @property
    def bad_lines(self) -> list[tuple[int, str]] | None:
        """The experience log's skipped bad lines, or ``None`` without a log."""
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
    house: House | None = None,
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
    """Trains ``seeds`` runs of ``episodes`` episodes as ``househelper train`` does
    (``humans``: only those humans' parts, into a part file; ``resume``: continue a
    policy file's runs)."""

def merge(
    parts: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    force: bool = False,
) -> Training:
    """Merges the parts of one training into the policy file ``out``, as
    ``househelper merge`` does, and returns it read back."""

def training_bytes(
    house: House | None = None,
    humans: str | Sequence[int] | Sequence[CellLike] | None = None,
    seeds: int = 1,
    learner: str = "q",
) -> int:
    """The bytes a training of those humans' parts needs (what ``max_memory`` is
    checked against)."""

def render(
    house: House | None = None,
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
    """The house as a picture (the layout's start without positions): an RGB array
    ``(height, width, 3)``, or ``None`` after writing ``out`` (``.png`` or ``.svg``)."""

def read_experience(
    path: str | os.PathLike[str],
    house: House | None = None,
    strict: bool = False,
) -> ExperienceLog:
    """Reads an experience log of ``house`` (the default house when ``None``) and checks
    every line: its good frames in ``segments``, its bad lines in ``bad`` as ``(line,
    reason)``; with ``strict``, the first bad line raises ``ValueError`` naming it."""

def simulate(
    path: str | os.PathLike[str],
    episodes: float,
    policy: str | os.PathLike[str] | Policy | None = "random",
    house: House | None = None,
    seed: int | None = 1,
    start: str = "uniform",
    max_steps: int | None = 100,
    force: bool = False,
) -> int:
    """Plays ``episodes`` episodes with ``policy`` (a baseline's name, a policy file or a
    ``Policy``) and writes their frames as an experience log at ``path``, as
    ``househelper simulate`` does; returns the frames written."""
