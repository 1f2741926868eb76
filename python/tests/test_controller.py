"""``examples/controller.py`` end to end: JSON lines of world coordinates in, moves out."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import househelper as hh

CONTROLLER = Path(__file__).resolve().parents[1] / "examples" / "controller.py"


def run(policy_path: Path, lines: list[str], *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(CONTROLLER), "--policy", str(policy_path), "--cell-size", "0.5", *extra],
        input="".join(line + "\n" for line in lines),
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_controller_prints_the_policys_move_for_each_line(policy: hh.Policy, policy_path: Path) -> None:
    grid = hh.GridMap(origin=(1.0, -2.0), cell_size=0.5)
    situations = []
    for state in range(0, policy.house.state_count, 7919):
        d = policy.house.decode(state)
        if len({d["robot"], d["obstacle"], d["human"]}) == 3 and d["ball"] not in (d["robot"], d["human"]):
            situations.append(d)
    assert len(situations) > 50
    lines = []
    for d in situations:
        message = {name: None if d[name] is None else list(grid.cell_center(d[name])) for name in ("robot", "obstacle", "human", "ball")}  # type: ignore[literal-required]
        lines.append(json.dumps(message))
    o = run(policy_path, lines, "--origin", "1.0", "-2.0")
    assert o.returncode == 0, o.stderr
    expect = [policy.best_action(d["robot"], d["obstacle"], d["human"], d["ball"]).label for d in situations]
    assert o.stdout.splitlines() == expect


def test_bad_lines_are_reported_and_the_rest_answered(policy: hh.Policy, policy_path: Path) -> None:
    good = json.dumps({"robot": [0.2, 0.2, 1.1], "obstacle": [2.7, 0.7], "human": [2.2, 2.2], "ball": [4.2, 2.2]})
    lines = [
        good,
        "{not json",
        json.dumps({"robot": [0.2, 0.2], "obstacle": [9.0, 0.7], "human": [2.2, 2.2], "ball": None}),
        json.dumps({"robot": [0.2, 0.2], "obstacle": [0.3, 0.3], "human": [2.2, 2.2], "ball": None}),
        json.dumps({"robot": [0.2, 0.2]}),
        good,
    ]
    o = run(policy_path, lines)
    assert o.returncode == 1
    expect = policy.best_action((0, 0), (5, 1), (4, 4), (8, 4)).label
    assert o.stdout.splitlines() == [expect, "error", "error", "error", "error", expect]
    err = o.stderr.splitlines()
    assert err[0].startswith("line 2: ")
    assert err[1].startswith("line 3: obstacle at (9, 0.7) m is outside the house")
    assert err[2] == "line 4: robot and obstacle are both at cell `(0,0)`"
    assert err[3] == "line 5: missing obstacle, human, ball"


def test_y_up_flips_the_rows(policy: hh.Policy, policy_path: Path) -> None:
    # With y up, the robot at (0.2, 2.3) m is in the top row: cell (0, 0).
    line = json.dumps({"robot": [0.2, 2.3], "obstacle": [2.7, 1.8], "human": [2.2, 0.2], "ball": [4.2, 0.2]})
    o = run(policy_path, [line], "--y-up")
    assert o.returncode == 0, o.stderr
    assert o.stdout.strip() == policy.best_action((0, 0), (5, 1), (4, 4), (8, 4)).label


def test_a_missing_policy_file_is_an_error(tmp_path: Path) -> None:
    o = run(tmp_path / "none.sqlite", [])
    assert o.returncode == 2 and "does not exist" in o.stderr


def test_a_camera_of_several_obstacles_gives_them_all(tmp_path: Path) -> None:
    text = hh.House.default().to_toml().split("[start]")[0] + "[obstacles]\ncount = 2\n"
    out = tmp_path / "two.sqlite"
    hh.train(3000, house=hh.House.from_toml_text(text), eval_episodes=10, out=out)
    policy = hh.Policy.load(out)
    line = json.dumps({"robot": [0.2, 0.2], "obstacles": [[2.7, 0.7], [1.7, 0.2]], "human": [2.2, 2.2], "ball": [4.2, 2.2]})
    o = run(out, [line, line.replace('"obstacles"', '"others"')])
    assert o.returncode == 1
    expect = policy.best_action((0, 0), human=(4, 4), ball=(8, 4), obstacles=[(5, 1), (3, 0)]).label
    assert o.stdout.splitlines() == [expect, "error"]
    assert o.stderr.strip() == "line 2: missing obstacle"


def test_a_house_from_a_map_needs_no_metres_flags(tmp_path: Path) -> None:
    # A 6 x 4 m room at 0.5 m a pixel, a table in it, placed at (2, 1) m in the map frame.
    rows = ["000000000000", "0ddddddddd00", "0dddd00dddd0", "0dddddddddd0", "0ddddddddd00", "000000000000"]
    rows = [r.replace("0", "\x00").replace("d", "\xfe") for r in rows]
    (tmp_path / "room.pgm").write_bytes(b"P5\n12 6\n255\n" + "".join(rows).encode("latin-1"))
    (tmp_path / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.5\norigin: [2.0, 1.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    house = hh.House.from_map(tmp_path / "room.yaml", cell=0.5)
    assert house.map is not None and (house.width, house.height) == (10, 4)
    path = tmp_path / "room.sqlite"
    hh.train(3000, 1, seed=3, house=house, eval_episodes=100, out=path)
    policy = hh.Policy.load(path)
    grid = hh.GridMap(house=policy.house)
    d = {"robot": (0, 0), "obstacle": (3, 1), "human": (8, 3), "ball": (2, 3)}
    message = {name: list(grid.cell_center(cell)) for name, cell in d.items()}
    o = subprocess.run(
        [sys.executable, str(CONTROLLER), "--policy", str(path)],
        input=json.dumps(message) + "\n",
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert o.returncode == 0, o.stderr
    assert o.stdout.splitlines() == [policy.best_action(**d).label]  # type: ignore[arg-type]
    assert "[map] table" in o.stderr
    # The house starts a pixel in from the image's corner at (2, 1) m: cell (0, 0), the
    # top-left one of 4 rows, has its centre at (2 + 0.5 + 0.25, 1 + 0.5 + 3.5 * 0.5) m.
    assert grid.cell_center((0, 0)) == pytest.approx((2.75, 3.25))
    o = subprocess.run(
        [sys.executable, str(CONTROLLER), "--policy", str(path), "--cell-size", "0.5"],
        input="",
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert o.returncode == 2 and "give no cell_size" in o.stderr
