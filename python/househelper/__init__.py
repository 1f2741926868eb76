"""househelper: a household robot's learned policy from Python.

Look up the robot's move in a trained policy file (``Policy``), map ceiling-camera
coordinates to the grid (``GridMap``), simulate the house task as a Gymnasium
environment (``HouseEnv``, ``househelper/House-v0``), draw the house (``render``),
train (``train``), plan the slices of a policy planned on demand (``plan_slices``),
and write and read experience logs, what a ceiling camera sees a step at a time
(``simulate``, ``read_experience``), all backed by the Rust core; with the ``ray``
extra, train and plan slices over Ray workers (``distributed.train``,
``distributed.plan_slices``) and sweep settings with Ray Tune (``sweep``). Cells are ``(x, y)`` with ``y = 0`` the top row (SPEC §1).
"""

from __future__ import annotations

from ._action import Action
from ._errors import LayoutError, PolicyFileError, RayConnectionError, RayExtraError, SituationError, UnknownRunError
from ._native import (
    Curves,
    House,
    Planner,
    Policy,
    Simulator,
    Training,
    TrainedRun,
    Transitions,
    add_slices,
    merge,
    plan_slices,
    read_experience,
    render,
    simulate,
    slices_of,
    train,
    training_bytes,
)
from ._types import Cell, CellLike, ExperienceLog, Frame, Situation
from .env import ENV_ID, OUTCOMES, HouseEnv
from .gridmap import GridMap
# Ray is imported only when these are called (the `ray` extra). The function `sweep`
# hides its package's name here; `from househelper.sweep import ...` reaches the
# package, and `python -m househelper.sweep` runs its `__main__`.
from . import distributed
from .sweep import sweep

__all__ = [
    "ENV_ID",
    "Action",
    "Cell",
    "CellLike",
    "Curves",
    "ExperienceLog",
    "Frame",
    "GridMap",
    "House",
    "HouseEnv",
    "OUTCOMES",
    "LayoutError",
    "Planner",
    "Policy",
    "PolicyFileError",
    "RayConnectionError",
    "RayExtraError",
    "Simulator",
    "Situation",
    "SituationError",
    "TrainedRun",
    "Training",
    "Transitions",
    "UnknownRunError",
    "add_slices",
    "merge",
    "plan_slices",
    "read_experience",
    "render",
    "simulate",
    "slices_of",
    "sweep",
    "train",
    "training_bytes",
]
