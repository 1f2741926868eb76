"""Type names shared by the stubs and the pure-Python modules."""

from __future__ import annotations

from typing import Any, NotRequired, TypedDict

import numpy as np
import numpy.typing as npt

#: A cell ``(x, y)``: ``x`` from 0 at the left, ``y`` from 0 at the top row (SPEC §1).
Cell = tuple[int, int]

#: What a cell argument accepts: an ``(x, y)`` tuple, a two-item list of integers, or a
#: numpy integer array of shape ``(2,)``.
CellLike = tuple[int, int] | list[int] | npt.NDArray[np.integer[Any]]


class Situation(TypedDict):
    """Where everything is: ``ball`` is ``None`` (and ``holding`` true) when held;
    ``obstacle`` is the first obstacle in reading order, and with several obstacles
    ``obstacles`` lists them all. Its keys are the keywords of ``Policy.best_action``,
    which takes the dict as it is: ``policy.best_action(**situation)``."""

    robot: Cell
    obstacle: Cell
    #: Every obstacle's cell in reading order, in houses of several obstacles.
    obstacles: NotRequired[list[Cell]]
    #: Each obstacle's heading in reading order (``None`` or ``"up"``, ``"down"``,
    #: ``"left"``, ``"right"``), in houses whose obstacles walk with headings (SPEC §10).
    headings: NotRequired[list[str | None]]
    human: Cell
    ball: Cell | None
    holding: bool


class MapPlace(TypedDict):
    """Where a house lies in an occupancy map's frame (a layout's ``[map]`` table):
    ``origin`` is the house's bottom-left corner in metres, ``cell`` a cell's side in
    metres, ``yaw`` the frame's rotation in radians, ``source`` the map's YAML file."""

    origin: tuple[float, float]
    cell: float
    yaw: float
    source: str | None


class Frame(TypedDict):
    """One frame of an experience log as its JSON line has it: the situation step
    ``step`` of episode ``episode`` ended in (step 0: the start), cells as ``[x, y]``
    lists, obstacles in reading order, ``ball`` ``None`` when the robot holds it."""

    episode: int
    step: int
    robot: list[int]
    obstacles: list[list[int]]
    human: list[int]
    ball: list[int] | None


class ExperienceLog(TypedDict):
    """An experience log as ``read_experience`` reads it."""

    #: Runs of consecutive good frames of one episode (steps t, t + 1, ...): a bad
    #: line, or a new episode, starts a new run.
    segments: list[list[Frame]]
    #: The bad lines: ``(line, reason)``, lines from 1.
    bad: list[tuple[int, str]]
    #: Lines read, empty ones included.
    lines: int
