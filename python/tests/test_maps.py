"""Houses from occupancy maps: ``House.from_map`` and ``GridMap(house=...)`` taking the
map's metres with no origin set by hand."""

from __future__ import annotations

import math
import random
import shutil
from pathlib import Path

import pytest

import househelper as hh

MAPS = Path(__file__).resolve().parents[2] / "examples" / "maps"


def _flat(tmp_path: Path, yaw: float) -> Path:
    """The example map with its origin turned by ``yaw``."""
    shutil.copy(MAPS / "flat.pgm", tmp_path / "flat.pgm")
    text = (MAPS / "flat.yaml").read_text().replace("[-1.2, -0.8, 0.0]", f"[-1.2, -0.8, {yaw}]")
    (tmp_path / "flat.yaml").write_text(text)
    return tmp_path / "flat.yaml"


def test_the_example_flat_imports_with_its_metres() -> None:
    house = hh.House.from_map(MAPS / "flat.yaml", cell=0.1)
    assert (house.width, house.height, len(house.free_cells)) == (58, 38, 1522)
    place = house.map
    assert place is not None
    assert place["cell"] == 0.1 and place["yaw"] == 0.0
    assert place["origin"] == pytest.approx((-0.6, -0.2))
    assert list(house.furniture)[0] == "walls"
    # The TOML keeps the [map] table: a house read back is tied to the same metres.
    again = hh.House.from_toml_text(house.to_toml())
    assert again.map == place
    assert hh.House.default().map is None


@pytest.mark.parametrize("yaw", [0.0, 0.5])
def test_a_point_goes_to_its_cell_and_back_within_half_a_cell(tmp_path: Path, yaw: float) -> None:
    house = hh.House.from_map(_flat(tmp_path, yaw), cell=0.1)
    grid = hh.GridMap(house=house)
    assert (grid.y_up, grid.cell_size, grid.yaw) == (True, 0.1, yaw)
    (ox, oy), c, s = house.map["origin"], math.cos(yaw), math.sin(yaw)  # type: ignore[index]
    rng = random.Random(5)
    for _ in range(500):
        # A point of the house in its own metres (along its columns, up its rows),
        # then in the map frame.
        u, v = rng.uniform(0, 5.8), rng.uniform(0, 3.8)
        point = (ox + c * u - s * v, oy + s * u + c * v)
        cell = grid.to_cell(point)
        cx, cy = grid.cell_center(cell)
        # Back in the house's metres: within half a cell along each of its axes.
        du, dv = c * (cx - point[0]) + s * (cy - point[1]), -s * (cx - point[0]) + c * (cy - point[1])
        assert abs(du) <= 0.05 + 1e-9 and abs(dv) <= 0.05 + 1e-9, (point, cell)
    # The sofa's pixel at image column 30, row 20 (of 100 rows), in the map frame.
    px, py = 30.5 * 0.05, (100 - 20.5) * 0.05
    sofa = (-1.2 + c * px - s * py, -0.8 + s * px + c * py)
    assert house.furniture_at(grid.to_cell(sofa)) == "furniture 1"
    with pytest.raises(ValueError, match="outside the house"):
        grid.to_cell((ox - 0.3 * c, oy - 0.3 * s))


def test_a_map_house_needs_no_origin_and_refuses_one() -> None:
    house = hh.House.from_map(MAPS / "flat.yaml")
    with pytest.raises(ValueError, match=r"\[map\] table places it .* give no cell_size"):
        hh.GridMap(house=house, cell_size=0.1)
    with pytest.raises(ValueError, match="cell_size is needed"):
        hh.GridMap(house=hh.House.default())


def test_bad_maps_are_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="gone.yaml"):
        hh.House.from_map(tmp_path / "gone.yaml")
    yaml = _flat(tmp_path, 0.0)
    yaml.write_text(yaml.read_text().replace("resolution: 0.05\n", ""))
    with pytest.raises(hh.LayoutError, match="`resolution` is missing"):
        hh.House.from_map(yaml)
    with pytest.raises(hh.LayoutError, match="finer than the map's resolution"):
        hh.House.from_map(MAPS / "flat.yaml", cell=0.01)
    # At 20 cm, the robot's radius of 10 cm closes a doorway: two pieces, 191 and 7 cells.
    with pytest.raises(hh.LayoutError, match="falls apart into 2 pieces"):
        hh.House.from_map(MAPS / "flat.yaml", cell=0.2, inflate=0.1)
    assert len(hh.House.from_map(MAPS / "flat.yaml", cell=0.2, inflate=0.1, keep_largest=True).free_cells) == 191
