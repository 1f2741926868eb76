"""A policy planned on demand from Python: trained with ``on_demand=True``, loaded
with ``Policy.load``; a lookup in a slice the file lacks plans it (once), and its
answer is the one the file gave before the slice was taken out; slices planned from
Python (``plan_slices``) are the command line's, and copies planned apart add up to
the file one plan writes (``add_slices``); on a heading-walk house (SPEC §10) too, each
lookup with the obstacle's heading answering as the file's ``policy`` view."""

from __future__ import annotations

import itertools
import os
import shutil
import sqlite3
import subprocess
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


def _without(policy: Path, copy: Path, where: str) -> Path:
    """A copy of the policy file ``policy`` without the phases (tables ``phases`` and
    ``slices``) that match the SQL condition ``where`` (``"1"``: every one), its count of
    rows kept true."""
    shutil.copy(policy, copy)
    with sqlite3.connect(copy) as db:
        for table in ("phases", "slices"):
            db.execute(f"DELETE FROM {table} WHERE {where}")
        db.execute("UPDATE runs SET visited_states = (SELECT coalesce(sum(rows), 0) FROM slices)")
    return copy


def test_a_lookup_in_a_missing_slice_plans_it_once_and_answers_as_the_file_did(
    trained: Path, tmp_path: Path
) -> None:
    full = hh.Policy.load(trained)
    assert full.on_demand and full.slices_planned == 0
    situation = {"robot": (0, 0), "obstacle": (3, 2), "human": (2, 1), "ball": (3, 0)}
    before = full.best_action(**situation)
    values = full.q_values(**situation)
    # The same file without the slice of human (2, 1) and ball (3, 0).
    cut = _without(trained, tmp_path / "cut.sqlite", "human_x = 2 AND human_y = 1 AND holding = 0 AND ball_key = 3")
    policy = hh.Policy.load(cut)
    assert policy.slices_planned == 0
    assert policy.best_action(**situation) == before
    # Its fetch phase, and its human's held phase again: the file holds that phase's Q
    # rows, and planning the fetch phase reads its values.
    assert policy.slices_planned == 2
    # The cache keeps each phase's greedy actions and values: the Q values plan the
    # phase's full rows (the same bits), kept for the next call.
    assert policy.q_values(**situation) == values
    assert policy.slices_planned == 3
    assert policy.q_values(**{**situation, "robot": (1, 0)}) == full.q_values(**{**situation, "robot": (1, 0)})
    assert policy.best_action(**{**situation, "robot": (1, 0)}) == full.best_action(**{**situation, "robot": (1, 0)})
    assert policy.slices_planned == 3, "lookups"
    assert policy.damage is None
    with pytest.raises(ValueError, match="planned on demand"):
        policy.q_table()


def test_a_cache_too_small_or_humans_are_refused(trained: Path) -> None:
    no_room = "leaves 0 bytes for a slice cache beside what the process keeps for itself"
    with pytest.raises(ValueError, match=no_room):
        hh.Policy.load(trained, max_memory=1000)
    with pytest.raises(ValueError, match="planned on demand, by \\(human, ball\\) slices"):
        hh.Policy.load(trained, humans=[(0, 0)])


def _rows(path: Path) -> list[tuple[str, tuple[object, ...]]]:
    """Every row of every table of a policy file, the time it was written aside."""
    with sqlite3.connect(path) as db:
        tables = [t for (t,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
        # Table `phases` keeps its rows in the order they were written.
        return [(t, row) for t in tables for row in sorted(db.execute(f"SELECT * FROM {t}"), key=repr)
                if "created_at" not in row]  # fmt: skip


def test_slices_planned_from_python_are_the_command_lines_and_copies_add_up(trained: Path, tmp_path: Path) -> None:
    cli = os.environ.get("HOUSEHELPER_BIN")
    house = hh.House.from_toml_text(LAYOUT)
    empty = _without(trained, tmp_path / "empty.sqlite", "1")
    # Human (0,0) is free cell 0; its slices are every ball cell but its own.
    assert hh.slices_of(empty, humans=[(0, 0)]) == [(0, b) for b in range(1, 12)]
    assert len(hh.slices_of(empty)) == 132 == len(house.free_cells) * (len(house.ball_cells) - 1)
    assert hh.slices_of(empty, humans=[(1, 2)], balls=[(0, 0), (3, 0)]) == [(9, 0), (9, 3)]
    done = hh.plan_slices(empty, humans=[(0, 0)])
    assert (done["slices"], done["phases_added"], done["phases_present"], done["phases"]) == (11, 12, 0, 12)
    again = hh.plan_slices(empty, slices=[(0, 3)])
    assert (again["phases_added"], again["phases_present"]) == (0, 2), "held already: nothing planned"
    # The rest planned in two copies, as two processes would, and added: the file one plan writes.
    first, second, one = (tmp_path / n for n in ("first.sqlite", "second.sqlite", "one.sqlite"))
    for copy in (first, second, one):
        shutil.copy(empty, copy)
    hh.plan_slices(first, humans=[(1, 0), (2, 0)])
    hh.plan_slices(second, humans=[(2, 0), (3, 0)], balls=[(0, 2)])
    added = hh.add_slices(empty, [first, second])
    assert added["phases"] == 12 + 2 * 12 + 2
    hh.plan_slices(one, humans=[(0, 0), (1, 0), (2, 0)])
    hh.plan_slices(one, humans=[(3, 0)], balls=[(0, 2)])
    assert _rows(empty) == _rows(one)
    if cli:
        # `househelper plan` of the same slices writes the same rows.
        shutil.copy(first, tmp_path / "cli.sqlite")
        for args in (["--humans", "0,0", "--balls", *[f"{x},{y}" for x, y in house.ball_cells if (x, y) != (0, 0)]],
                     ["--humans", "2,0", "--balls", *[f"{x},{y}" for x, y in house.ball_cells if (x, y) != (2, 0)]],
                     ["--humans", "3,0", "--balls", "0,2"]):  # fmt: skip
            ran = subprocess.run([cli, "plan", str(tmp_path / "cli.sqlite"), *args], capture_output=True, text=True)
            assert ran.returncode == 0, ran.stderr
        assert _rows(tmp_path / "cli.sqlite") == _rows(one)


def test_bad_slices_are_refused_naming_the_argument_and_nothing_is_written(trained: Path, tmp_path: Path) -> None:
    path = tmp_path / "p.sqlite"
    shutil.copy(trained, path)
    before = path.read_bytes()
    with pytest.raises(hh.SituationError, match=r"^humans: human cell `\(9,0\)` is outside the 4x3 house"):
        hh.plan_slices(path, humans=[(9, 0)])
    with pytest.raises(hh.SituationError, match=r"^balls: the ball at \(1,1\) is on the human's cell"):
        hh.plan_slices(path, humans=[(1, 1)], balls=[(0, 0), (1, 1)])
    with pytest.raises(TypeError, match=r"balls\[0\] must be an \(x, y\) pair"):
        hh.slices_of(path, balls=["a"])
    with pytest.raises(hh.SituationError, match=r"slices\[1\]: \(0, 0\) is not a \(human, ball\) slice"):
        hh.plan_slices(path, slices=[(0, 1), (0, 0)])
    with pytest.raises(ValueError, match="give slices= or humans= and balls=, not both"):
        hh.plan_slices(path, slices=[(0, 1)], humans=[(0, 0)])
    with pytest.raises(hh.UnknownRunError):
        hh.plan_slices(path, slices=[(0, 1)], run=4)
    other = tmp_path / "other.sqlite"
    shutil.copy(trained, other)
    with sqlite3.connect(other) as db:
        db.execute("UPDATE meta SET value = '0.5' WHERE key = 'plan_tolerance'")
    with pytest.raises(ValueError, match=r"other.sqlite` is not a copy of the policy .*: their `meta.plan_tolerance` differ"):
        hh.add_slices(path, [other])
    assert path.read_bytes() == before
    whole = tmp_path / "whole.sqlite"
    hh.train(house=hh.House.from_toml_text(LAYOUT), episodes=100, eval_episodes=10, out=whole)
    with pytest.raises(hh.PolicyFileError, match="whole-table policy, not one planned on demand"):
        hh.plan_slices(whole)


# Small houses whose obstacle keeps going the way it went, or walks to places (SPEC
# §10): 8 free cells. A goal house's policy sees cells and headings, never a
# destination: its slices are the heading index's.
HEADING = 'width = 4\nheight = 2\n[obstacles]\nwalk = "heading"\nkeep = 0.8\n'
GOAL = 'width = 4\nheight = 2\n[obstacles]\nwalk = "goal"\ndestinations = [[0, 0], [3, 1]]\nrationality = 2.0\n'


@pytest.mark.parametrize("layout", [HEADING, GOAL], ids=["heading", "goal"])
def test_a_house_with_headings_planned_on_demand_answers_as_its_sql_view_and_the_command_line(
    tmp_path: Path, layout: str
) -> None:
    cli = os.environ.get("HOUSEHELPER_BIN")
    out = tmp_path / "h.sqlite"
    hh.train(house=hh.House.from_toml_text(layout), episodes=500, eval_episodes=30, learner="model",
             on_demand=True, out=out)  # fmt: skip
    empty = _without(out, tmp_path / "empty.sqlite", "1")
    planned = tmp_path / "planned.sqlite"
    shutil.copy(empty, planned)
    done = hh.plan_slices(planned)
    assert done["phases"] == 8 * 7 + 8
    if cli:
        # `househelper plan --all` writes the same rows as Python.
        shutil.copy(empty, tmp_path / "cli.sqlite")
        ran = subprocess.run([cli, "plan", str(tmp_path / "cli.sqlite"), "--all"], capture_output=True, text=True)
        assert ran.returncode == 0, ran.stderr
        assert _rows(tmp_path / "cli.sqlite") == _rows(planned)
    # `meta.action_sql` answers each situation by the obstacle's heading too; a policy
    # loaded from the file without slices plans each slice once and answers every
    # situation as the query does.
    names = {-1: None, 0: "up", 1: "down", 2: "left", 3: "right"}
    cells = [(x, y) for y in range(2) for x in range(4)]
    policy = hh.Policy.load(empty)
    answered = 0
    with sqlite3.connect(planned) as db:
        (sql,) = db.execute("SELECT value FROM meta WHERE key = 'action_sql'").fetchone()
        for r, o, h, heading, ball in itertools.product(cells, cells, cells, names, [*cells, None]):
            values = {"robot_x": r[0], "robot_y": r[1], "obstacle_x": o[0], "obstacle_y": o[1],
                      "obstacle_heading": heading, "human_x": h[0], "human_y": h[1],
                      "ball_x": None if ball is None else ball[0], "ball_y": None if ball is None else ball[1]}  # fmt: skip
            row = db.execute(sql, values).fetchone()
            if row is None or row[0] is None:
                continue
            got = policy.best_action(r, o, h, ball, headings=[names[heading]])
            assert int(got) == row[0] and got.name.lower() == row[1], (r, o, h, heading, ball)
            answered += 1
    assert answered == done["rows"]
    assert policy.slices_planned == 8 * 7 + 8, "each phase planned once"


def test_a_policy_keeps_the_slices_it_plans_in_its_file_unless_read_only(trained: Path, tmp_path: Path) -> None:
    situation = {"robot": (0, 0), "obstacle": (3, 2), "human": (2, 1), "ball": (3, 0)}
    cut = _without(trained, tmp_path / "cut.sqlite", "human_x = 2 AND human_y = 1")
    before = cut.read_bytes()
    # read_only: planned in memory, the file untouched.
    policy = hh.Policy.load(cut, read_only=True)
    assert not policy.keeps_slices
    action = policy.best_action(**situation)
    assert policy.slices_planned == 2
    del policy
    assert cut.read_bytes() == before
    # By default the slices it plans go into the file: the next load reads them.
    policy = hh.Policy.load(cut)
    assert policy.keeps_slices
    assert policy.best_action(**situation) == action and policy.slices_planned == 2
    del policy
    again = hh.Policy.load(cut)
    assert again.best_action(**situation) == action
    assert again.slices_planned == 0, "read from the file, not planned again"
    del again
    with sqlite3.connect(cut) as db:
        (mode,) = db.execute("PRAGMA journal_mode").fetchone()
        (phases,) = db.execute("SELECT count(*) FROM slices WHERE human_x = 2 AND human_y = 1").fetchone()
    assert (mode, phases) == ("delete", 2)
    # A read-only file is read, and nothing is kept.
    cut2 = _without(trained, tmp_path / "cut2.sqlite", "human_x = 2 AND human_y = 1")
    cut2.chmod(0o444)
    locked = hh.Policy.load(cut2)
    assert not locked.keeps_slices and locked.best_action(**situation) == action
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.sqlite", "cut2.sqlite"]
