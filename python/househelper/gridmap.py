"""Camera or world coordinates in metres to the cells of the house grid and back, the
way the paper turned the 3D positions a camera saw into its 2D grid."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ._house import HouseLike, house_arg
from ._types import Cell


class GridMap:
    """Maps points in metres to house cells: a rectangle of ``width x height`` square
    cells of ``cell_size`` metres, its corner at ``origin``.

    The house covers ``x`` in ``[origin_x, origin_x + width * cell_size)`` and ``y`` in
    ``[origin_y, origin_y + height * cell_size)``; a point on a shared edge belongs to
    the cell right of it (or below it). Cell ``x`` grows with the point's ``x``. A
    point within rounding error of an edge (a few units in the last place of the numbers
    given) counts as on it: in floating point ``0.3 / 0.1`` is ``2.9999999999999996``,
    yet ``x = 0.3`` with ``cell_size=0.1`` is on the edge of cells 2 and 3, so in cell 3.

    Which way ``y`` runs: by default (``y_up=False``) as in SPEC §1 and in a ceiling
    camera's image, downwards: ``origin`` is the top-left corner and row 0 is the top
    row. With ``y_up=True`` (a floor plan or a world frame with ``y`` pointing away from
    the camera's top edge, e.g. ROS), ``y`` runs upwards: ``origin`` is the bottom-left
    corner, and the grid row is counted from the top, ``row = height - 1 - floor(...)``.
    With ``yaw`` (radians, counter-clockwise) the house's columns run at that angle to
    the frame's ``x`` axis: a point is turned by ``-yaw`` about ``origin`` first.

    A house imported from an occupancy map (``House.from_map``, or a layout with a
    ``[map]`` table) carries all of this: ``GridMap(house=house)`` takes the map's
    metres, ``y`` up, with no origin or cell size set by hand.

    Points may have a third coordinate (height above the floor): it is ignored, as the
    paper projected 3D positions onto the floor grid.
    """

    __slots__ = ("_origin", "_cell_size", "_width", "_height", "_y_up", "_yaw", "_turn")

    def __init__(
        self,
        *,
        origin: Sequence[float] | None = None,
        cell_size: float | None = None,
        width: int | None = None,
        height: int | None = None,
        house: HouseLike | None = None,
        y_up: bool | None = None,
        yaw: float | None = None,
    ) -> None:
        """A map with ``origin`` ``(x, y)`` in metres (default ``(0, 0)``) and square cells
        of ``cell_size`` metres. The grid size is ``house``'s (a ``House`` or a layout
        file's path), or ``width`` by ``height``, or the default house's 9 x 5. A house
        with a ``[map]`` table gives the origin, the cell size, ``y_up=True`` and the yaw
        itself; passing any of them too is a ``ValueError``."""
        if house is not None and (width is not None or height is not None):
            raise ValueError("give either house or width and height, not both")
        if house is None and (width is None) != (height is None):
            raise ValueError("give both width and height")
        place = None
        if house is not None:
            grid = house_arg(house)
            width, height = grid.width, grid.height
            place = grid.map
        elif width is None or height is None:
            width, height = 9, 5
        for name, side in (("width", width), ("height", height)):
            if isinstance(side, bool) or not isinstance(side, int) or side < 1:
                raise ValueError(f"{name} must be a whole number of cells, at least 1, not {side!r}")
        if place is not None:
            given = [k for k, v in (("origin", origin), ("cell_size", cell_size), ("y_up", y_up), ("yaw", yaw)) if v is not None]
            if given:
                raise ValueError(
                    f"the house's [map] table places it in the map's metres: give no {', '.join(given)} "
                    "(or a house without a [map] table)"
                )
            origin, cell_size, y_up, yaw = place["origin"], place["cell"], True, place["yaw"]
        if cell_size is None:
            raise ValueError("cell_size is needed (metres a cell), unless the house has a [map] table")
        size = _number(cell_size, "cell_size")
        if size <= 0:
            raise ValueError(f"cell_size must be above 0 metres, not {cell_size!r}")
        ox, oy = _point((0.0, 0.0) if origin is None else origin, "origin", (2,))
        turn = _number(0.0 if yaw is None else yaw, "yaw")
        self._origin = (ox, oy)
        self._cell_size = size
        self._width = width
        self._height = height
        self._y_up = bool(y_up)
        self._yaw = turn
        self._turn = (math.cos(turn), math.sin(turn))

    @property
    def origin(self) -> tuple[float, float]:
        """The corner of the house in metres: top-left, or bottom-left with ``y_up``."""
        return self._origin

    @property
    def cell_size(self) -> float:
        """The side of a cell in metres."""
        return self._cell_size

    @property
    def width(self) -> int:
        """Columns of the grid."""
        return self._width

    @property
    def height(self) -> int:
        """Rows of the grid."""
        return self._height

    @property
    def y_up(self) -> bool:
        """Whether the world's ``y`` runs upwards (against the grid's rows)."""
        return self._y_up

    @property
    def yaw(self) -> float:
        """The angle from the frame's ``x`` axis to the house's columns, radians."""
        return self._yaw

    def to_cell(self, point: Sequence[float] | npt.NDArray[Any], what: str = "point") -> Cell:
        """The cell ``(x, y)`` of a point ``(x, y)`` or ``(x, y, z)`` in metres: a tuple, a
        list or a numpy array of 2 or 3 numbers.

        Raises ``ValueError`` naming ``what`` and the point when it lies outside the
        house or a coordinate is not finite, ``TypeError`` when it is not 2 or 3 numbers
        (booleans and strings are not numbers here).
        """
        x, y = _point(point, what, (2, 3))
        (ox, oy), s = self._origin, self._cell_size
        if self._yaw == 0.0:
            column, band = _band(x, ox, s), _band(y, oy, s)
        else:
            # The point in the house's own frame: turned by -yaw about the origin.
            c, t = self._turn
            dx, dy = x - ox, y - oy
            column, band = _band(c * dx + t * dy, 0.0, s), _band(-t * dx + c * dy, 0.0, s)
        if not (0 <= column < self._width and 0 <= band < self._height):
            turned = f" in the house's frame (turned by {self._yaw:g} rad)" if self._yaw else ""
            raise ValueError(
                f"{what} at ({x:g}, {y:g}) m is outside the house: x must be in "
                f"[{ox:g}, {ox + self._width * s:g}) and y in [{oy:g}, {oy + self._height * s:g}) m{turned}"
            )
        row = self._height - 1 - band if self._y_up else band
        return (column, row)

    def cell_center(self, cell: Sequence[int]) -> tuple[float, float]:
        """The centre ``(x, y)`` in metres of a cell ``(x, y)`` (the inverse of
        ``to_cell``); ``ValueError`` for a cell outside the grid."""
        cx, cy = _cell(cell)
        if not (0 <= cx < self._width and 0 <= cy < self._height):
            raise ValueError(f"cell ({cx}, {cy}) is outside the {self._width}x{self._height} house")
        band = self._height - 1 - cy if self._y_up else cy
        (ox, oy), s = self._origin, self._cell_size
        u, v = (cx + 0.5) * s, (band + 0.5) * s
        if self._yaw == 0.0:
            return (ox + u, oy + v)
        c, t = self._turn
        return (ox + c * u - t * v, oy + t * u + c * v)

    def __repr__(self) -> str:
        turned = f", yaw={self._yaw}" if self._yaw else ""
        return (
            f"GridMap(origin={self._origin}, cell_size={self._cell_size}, width={self._width}, "
            f"height={self._height}, y_up={self._y_up}{turned})"
        )


#: How many units in the last place (of the point, the origin and the quotient) a
#: point may be from an edge and count as on it: more than the rounding of the
#: numbers given and of one subtraction and one division.
_EDGE_ULPS = 4


def _band(value: float, origin: float, size: float) -> int:
    """The index of the band of ``size`` that ``value`` lies in, counted from ``origin``:
    ``floor((value - origin) / size)``, but a quotient within rounding error of a whole
    number (``_EDGE_ULPS`` units in the last place of ``value`` and ``origin``, scaled by
    ``size``, and of the quotient) is taken as that number: the edge, in the band after
    it."""
    q = (value - origin) / size
    nearest = round(q)
    slack = _EDGE_ULPS * (math.ulp(max(abs(nearest), 1.0)) + (math.ulp(value) + math.ulp(origin)) / size)
    if abs(q - nearest) <= slack:
        return int(nearest)
    return math.floor(q)


def _items(value: object, name: str, sizes: tuple[int, ...], what: str) -> list[object]:
    """The items of a tuple, a list or a one-dimensional numpy array of one of ``sizes``
    items; ``TypeError`` naming ``name`` otherwise."""
    if isinstance(value, np.ndarray) and value.ndim == 1:
        items: list[object] = list(value)
    elif isinstance(value, (tuple, list)):
        items = list(value)
    else:
        items = []
    if len(items) not in sizes:
        raise TypeError(f"{name} must be {what}, not {value!r}")
    return items


def _point(value: object, name: str, sizes: tuple[int, ...]) -> tuple[float, float]:
    """The ``(x, y)`` of a point of ``sizes`` numbers in metres (a third is ignored)."""
    what = "an (x, y) or (x, y, z) point in metres" if 3 in sizes else "an (x, y) point in metres"
    items = _items(value, name, sizes, what)
    return (_number(items[0], f"{name} x"), _number(items[1], f"{name} y"))


def _cell(value: object) -> tuple[int, int]:
    """An ``(x, y)`` pair of integers (Python or numpy, not booleans)."""
    items = _items(value, "cell", (2,), "an (x, y) pair of integers")
    if not all(isinstance(c, (int, np.integer)) and not isinstance(c, (bool, np.bool_)) for c in items):
        raise TypeError(f"cell must be an (x, y) pair of integers, not {value!r}")
    return (int(items[0]), int(items[1]))  # type: ignore[call-overload]


def _number(value: object, name: str) -> float:
    """A finite float from an int, a float or a numpy number (not a bool, not a
    string): ``TypeError`` naming ``name`` otherwise, ``ValueError`` when not finite."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number of metres, not {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number of metres, not {value!r}")
    return number
