"""A policy planned on demand from Python: trained with ``on_demand=True``, loaded
with ``Policy.load``; a lookup in a slice the file lacks plans it (once), and its
answer is the one the file gave before the slice was taken out."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import pytest

import househelper as hh

# A small house of one obstacle: 12 free cells, 132 (human, ball) slices.
LAYOUT = "width = 4\nheight = 3\n"


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("on_demand") / "p.sqlite"
    house = hh.House.from_toml_text(LAYOUT)
    hh.train(house=house, episodes=300, eval_episodes=40, learner="model", on_demand=True, out=out)
    return out


def test_a_lookup_in_a_missing_slice_plans_it_once_and_answers_as_the_file_did(
    trained: Path, tmp_path: Path
) -> None:
    full = hh.Policy.load(trained)
    assert full.on_demand and full.slices_planned == 0
    situation = {"robot": (0, 0), "obstacle": (3, 2), "human": (2, 1), "ball": (3, 0)}
    before = full.best_action(**situation)
    values = full.q_values(**situation)
    # The same file without the slice of human (2, 1) and ball (3, 0).
    cut = tmp_path / "cut.sqlite"
    shutil.copy(trained, cut)
    with sqlite3.connect(cut) as db:
        for table in ("q_values", "slices"):
            db.execute(f"DELETE FROM {table} WHERE human_x = 2 AND human_y = 1 AND ball_x IS 3 AND ball_y IS 0")
        db.execute("UPDATE runs SET visited_states = (SELECT count(*) FROM q_values)")
    policy = hh.Policy.load(cut)
    assert policy.slices_planned == 0
    assert policy.best_action(**situation) == before
    # Its fetch phase, and its human's held phase again: the file holds that phase's Q
    # rows, and planning the fetch phase reads its values.
    assert policy.slices_planned == 2
    assert policy.q_values(**situation) == values
    assert policy.best_action(**{**situation, "robot": (1, 0)}) == full.best_action(**{**situation, "robot": (1, 0)})
    assert policy.slices_planned == 2, "a lookup"
    with pytest.raises(ValueError, match="planned on demand"):
        policy.q_table()


def test_a_cache_too_small_or_humans_are_refused(trained: Path) -> None:
    with pytest.raises(ValueError, match="the slice cache of a policy planned on demand"):
        hh.Policy.load(trained, max_memory=1000)
    with pytest.raises(ValueError, match="planned on demand, by \\(human, ball\\) slices"):
        hh.Policy.load(trained, humans=[(0, 0)])
