"""``Policy.policy_map``: the greedy action and its value in every robot cell, the
others fixed, as the command line's ``render POLICY --policy-map`` draws it."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import househelper as hh

OTHERS: dict[str, Any] = {"obstacle": (5, 1), "human": (4, 4), "ball": (8, 4)}


def most_trained(policy: hh.Policy) -> dict[str, Any]:
    """The situation of the others whose slice has the most states with a learned value."""
    learned = np.flatnonzero(np.any(policy.q_table() != 0, axis=1))[:5000]
    counts: Counter[tuple[Any, ...]] = Counter()
    for state in learned:
        s = policy.house.decode(int(state))
        counts[(s["obstacle"], s["human"], s["ball"])] += 1
    (obstacle, human, ball), _ = counts.most_common(1)[0]
    return {"obstacle": obstacle, "human": human, "ball": ball}


def test_the_map_is_the_best_action_of_every_robot_cell(policy: hh.Policy) -> None:
    others = most_trained(policy)
    actions, values = policy.policy_map(**others)
    house = policy.house
    assert actions.shape == values.shape == (house.height, house.width)
    assert actions.dtype == np.int8 and values.dtype == np.float32
    blocked = {others["obstacle"], others["human"], others["ball"]}
    shown = 0
    for y in range(house.height):
        for x in range(house.width):
            a, v = int(actions[y, x]), float(values[y, x])
            if (x, y) in blocked or house.furniture_at((x, y)) is not None:
                assert a == -2 and np.isnan(v), (x, y)
                continue
            q = policy.q_values(robot=(x, y), **others)
            if a == -1:
                assert np.isnan(v) and q == (0.0, 0.0, 0.0, 0.0), (x, y)
                continue
            shown += 1
            assert a == int(policy.best_action(robot=(x, y), **others)), (x, y)
            assert v == pytest.approx(max(q), abs=0.0), (x, y)
    assert shown > 10, actions


def test_the_map_written_as_text_and_as_a_picture(policy: hh.Policy, tmp_path: Path) -> None:
    txt = tmp_path / "map.txt"
    actions, _ = policy.policy_map(obstacle=(5, 1), human=(4, 4), ball=None, out=txt)
    lines = txt.read_text().splitlines()
    assert lines[0].split() == [str(x) for x in range(policy.house.width)]
    row0 = lines[1].split()[1:]
    arrows = "^v<>"
    for x, glyph in enumerate(row0):
        a = int(actions[0, x])
        if a >= 0:
            assert glyph == arrows[a], (x, lines)
        else:
            assert (glyph == "?") == (a == -1), (x, lines)
    assert lines[-1] == "the robot holds the ball"
    png = tmp_path / "map.png"
    policy.policy_map(**OTHERS, out=png, cell_px=20)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_situations_are_refused_naming_the_argument(policy: hh.Policy) -> None:
    with pytest.raises(TypeError, match="human"):
        policy.policy_map(obstacle=(5, 1), ball=(8, 4))
    with pytest.raises(TypeError, match="ball"):
        policy.policy_map(obstacle=(5, 1), human=(4, 4))
    with pytest.raises(hh.SituationError, match=r"human.*\(2,2\).*sofa"):
        policy.policy_map(obstacle=(5, 1), human=(2, 2), ball=(8, 4))
    with pytest.raises(hh.SituationError, match="obstacle and human"):
        policy.policy_map(obstacle=(4, 4), human=(4, 4), ball=(8, 4))
    with pytest.raises(ValueError, match="map.gif"):
        policy.policy_map(**OTHERS, out="map.gif")
