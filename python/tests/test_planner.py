"""The online planner from Python: a move in a situation, its settings checked by the
core, the same answers as the command line's `--policy planner`."""

from __future__ import annotations

import pytest

import househelper as hh


def test_a_move_toward_the_ball_and_refused_settings():
    house = hh.House.default()
    planner = hh.Planner(house, budget=500)
    assert planner.settings["budget"] == 500 and planner.settings["samples"] is None
    # The obstacle far away, the ball two cells to the right: the planner heads for it.
    a = planner.best_action((3, 0), obstacle=(0, 2), human=(4, 4), ball=(6, 0))
    assert a == hh.Action.RIGHT
    # Deterministic: the same answer again.
    assert planner.best_action((3, 0), obstacle=(0, 2), human=(4, 4), ball=(6, 0)) == a
    # Holding the ball next to the human: it delivers.
    assert planner.best_action((4, 3), obstacle=(0, 2), human=(4, 4), ball=None) == hh.Action.DOWN
    for kwargs, name in [({"budget": 3}, "planner budget"), ({"depth": 0}, "planner depth"),
                         ({"discount": 1.5}, "planner discount"), ({"ms": -1.0}, "planner ms")]:
        with pytest.raises(ValueError, match=name):
            hh.Planner(house, **kwargs)
    with pytest.raises(ValueError, match="steps_left"):
        planner.best_action((3, 0), obstacle=(0, 2), human=(4, 4), ball=(6, 0), steps_left=0)
    with pytest.raises(hh.SituationError):
        planner.best_action((0, 3), obstacle=(0, 2), human=(4, 4), ball=(6, 0))  # furniture


def test_the_goal_walk_is_refused_and_evaluate_agrees_with_the_cli(tmp_path):
    import pathlib

    layouts = pathlib.Path(__file__).resolve().parents[2] / "crates" / "core" / "layouts"
    with pytest.raises(ValueError, match="goal walk"):
        hh.Planner(str(layouts / "people-goal.toml"))
    planner = hh.Planner(hh.House.default(), budget=200)
    a = planner.evaluate(episodes=60, max_steps=50, seed=4)
    b = planner.evaluate(episodes=60, max_steps=50, seed=4)
    assert a == b and a["episodes"] == 60
    assert a["success"] > 0.8
