"""``GridMap``: metres to cells and back, both ways ``y`` can run."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import househelper as hh


def test_points_in_one_cell_map_to_that_cell_y_down() -> None:
    m = hh.GridMap(origin=(1.0, 2.0), cell_size=0.5)
    assert (m.width, m.height, m.y_up) == (9, 5, False)
    assert m.to_cell((1.0, 2.0)) == (0, 0), "the origin is the top-left corner of (0, 0)"
    for point in [(1.01, 2.01), (1.49, 2.49), (1.25, 2.25)]:
        assert m.to_cell(point) == (0, 0)
    assert m.to_cell((1.5, 2.0)) == (1, 0), "an edge belongs to the cell right of it"
    assert m.to_cell((5.49, 4.49)) == (8, 4), "the bottom-right cell"
    assert m.to_cell((3.3, 3.1, 1.7)) == (4, 2), "a height above the floor is ignored"


def test_y_up_counts_rows_from_the_top() -> None:
    m = hh.GridMap(origin=(0.0, 0.0), cell_size=1.0, y_up=True)
    assert m.to_cell((0.5, 0.5)) == (0, 4), "the origin is the bottom-left corner"
    assert m.to_cell((8.5, 4.5)) == (8, 0)
    assert m.cell_center((0, 0)) == (0.5, 4.5)


@pytest.mark.parametrize("y_up", [False, True])
def test_cell_center_is_the_inverse(y_up: bool) -> None:
    m = hh.GridMap(origin=(-3.2, 7.5), cell_size=0.4, width=6, height=4, y_up=y_up)
    for cell in itertools.product(range(6), range(4)):
        assert m.to_cell(m.cell_center(cell)) == cell
    with pytest.raises(ValueError, match=r"cell \(6, 0\) is outside the 6x4 house"):
        m.cell_center((6, 0))


def test_points_outside_the_house_are_refused_by_name() -> None:
    m = hh.GridMap(origin=(0.0, 0.0), cell_size=0.5)
    for point in [(4.5, 0.0), (-0.01, 1.0), (1.0, 2.5), (1.0, -3.0)]:
        with pytest.raises(ValueError, match=r"robot at .* m is outside the house: x must be in \[0, 4.5\)"):
            m.to_cell(point, "robot")
    with pytest.raises(ValueError, match="ball x must be a finite number"):
        m.to_cell((float("nan"), 1.0), "ball")
    for bad in [(1.0,), ("a", 1.0), ("2.2", "0.7"), (True, False), (np.True_, 1.0), None, 2.2, "2.2,0.7"]:
        with pytest.raises(TypeError, match="ball"):
            m.to_cell(bad, "ball")  # type: ignore[arg-type]


def test_numpy_points_and_cells_are_accepted() -> None:
    m = hh.GridMap(origin=(0.0, 0.0), cell_size=0.5)
    frame = np.array([[2.2, 0.7, 1.1], [0.2, 0.3, 0.0]])
    assert m.to_cell(frame[0]) == (4, 1), "a row of a camera's array, with its height"
    assert m.to_cell(frame[1, 0:2]) == (0, 0)
    assert m.to_cell(np.array([2, 1], dtype=np.int32)) == (4, 2)
    assert m.to_cell((np.float32(2.2), np.int64(0))) == (4, 0)
    assert m.cell_center(np.array([4, 1])) == m.cell_center((4, 1))
    for bad in [(True, 1), (1.0, 1), ("4", "1"), None]:
        with pytest.raises(TypeError, match="cell must be an"):
            m.cell_center(bad)  # type: ignore[arg-type]


def test_the_house_argument_is_a_house_or_a_layout_files_path(tmp_path: Path) -> None:
    layout = tmp_path / "small.toml"
    layout.write_text("width = 4\nheight = 3\n")
    for house in (layout, str(layout), hh.House.from_toml(layout)):
        m = hh.GridMap(cell_size=0.5, house=house)
        assert (m.width, m.height) == (4, 3)
    with pytest.raises(TypeError, match=r"house must be a House or the path of a layout file \(a str or an os.PathLike\), not 3"):
        hh.GridMap(cell_size=0.5, house=3)  # type: ignore[arg-type]
    with pytest.raises(FileNotFoundError, match=r"cannot read layout file `.*missing.toml`"):
        hh.GridMap(cell_size=0.5, house=tmp_path / "missing.toml")


def test_a_point_on_an_edge_is_in_the_cell_after_it_despite_rounding() -> None:
    # 0.3 / 0.1 is 2.9999999999999996 in floating point: 0.3 m is still the edge of
    # cells 2 and 3 when cells are 0.1 m.
    m = hh.GridMap(cell_size=0.1)
    assert 0.3 / 0.1 < 3
    assert m.to_cell((0.3, 0)) == (3, 0)
    assert [m.to_cell((round(0.1 * i, 10), 0.1 * j))[0] for i in range(9) for j in range(5)] == [
        i for i in range(9) for _ in range(5)
    ]
    assert [m.to_cell((0.05, 0.1 * j))[1] for j in range(5)] == list(range(5)), "the y edges too"
    assert m.to_cell((0.1 * 3, 0)) == (3, 0), "0.30000000000000004: on the edge as well"
    assert m.to_cell((0.29999999, 0)) == (2, 0), "a point truly left of the edge"
    assert m.to_cell((0.0 - 1e-18, 0.0)) == (0, 0), "rounding noise below the origin"
    with pytest.raises(ValueError, match="outside"):
        m.to_cell((0.9, 0.0))  # 0.9 / 0.1 = 9.000000000000002: the right edge, outside
    with pytest.raises(ValueError, match="outside"):
        m.to_cell((-1e-9, 0.0))
    up = hh.GridMap(cell_size=0.1, y_up=True)
    assert up.to_cell((0.05, 0.3)) == (0, 5 - 1 - 3), "y_up: the edge belongs to the band above"
    shifted = hh.GridMap(origin=(1000.0, 0.0), cell_size=0.1)
    assert shifted.to_cell((1000.3, 0.0)) == (3, 0), "rounding of the subtraction too"
    for i in range(9):
        assert m.to_cell(m.cell_center((i, 0))) == (i, 0)


def test_the_grid_size_comes_from_a_house() -> None:
    house = hh.House.from_toml_text("width = 4\nheight = 3\n")
    m = hh.GridMap(origin=(0, 0), cell_size=2.0, house=house)
    assert (m.width, m.height) == (4, 3)
    assert m.to_cell((7.9, 5.9)) == (3, 2)
    with pytest.raises(ValueError, match="outside"):
        m.to_cell((8.0, 1.0))
    with pytest.raises(ValueError, match="either house or width"):
        hh.GridMap(cell_size=1.0, house=house, width=4)
    with pytest.raises(ValueError, match="cell_size must be above 0"):
        hh.GridMap(cell_size=0.0)
    with pytest.raises(ValueError, match="width must be"):
        hh.GridMap(cell_size=1.0, width=0, height=3)
