"""Parts of a training from Python: ``train(humans=)``, ``merge``, ``train(resume=)``,
``Policy.load(humans=)`` and a policy answered from its file."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

import househelper as hh


def q_rows(path: Path) -> list[tuple[object, ...]]:
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        return db.execute("SELECT * FROM q_values").fetchall()


def test_parts_merged_equal_the_whole_training(tmp_path: Path) -> None:
    settings = dict(seed=3, eval_episodes=2000, block=500)
    whole = hh.train(8000, 2, out=tmp_path / "whole.sqlite", **settings)
    a = hh.train(8000, 2, humans="0-16", out=tmp_path / "a.sqlite", **settings)
    cells = hh.House.default().free_cells[17:]
    b = hh.train(8000, 2, humans=cells, out=tmp_path / "b.sqlite", **settings)
    counted = [t.default.evaluation["episodes"] for t in (a, b)]
    assert sum(counted) == 2000, "each evaluation episode counts in one part"
    with pytest.raises(hh.PolicyFileError, match=r"is a part of a training \(humans 0-16\)"):
        hh.Policy.load(tmp_path / "a.sqlite")
    merged = hh.merge([tmp_path / "b.sqlite", tmp_path / "a.sqlite"], tmp_path / "merged.sqlite")
    assert merged.path == tmp_path / "merged.sqlite"
    assert q_rows(tmp_path / "merged.sqlite") == q_rows(tmp_path / "whole.sqlite")
    for m, w in zip(merged.runs, whole.runs):
        assert m.evaluation == w.evaluation
        assert np.array_equal(m.curves.success, w.curves.success)
        assert np.array_equal(m.policy.q_table(), w.policy.q_table())
        assert m.is_default == w.is_default and m.steps == w.steps
    with pytest.raises(ValueError, match=r"cannot merge: humans 17-32 are in no part"):
        hh.merge([tmp_path / "a.sqlite"], tmp_path / "half.sqlite")
    with pytest.raises(ValueError, match=r"human `40` is out of range: the house has 33 free cells \(0-32\)"):
        hh.train(100, humans=[40])


def test_a_part_of_the_table_is_loaded_alone(policy_path: Path, policy: hh.Policy) -> None:
    house = policy.house
    human, other = house.free_cells[4], house.free_cells[20]
    part = hh.Policy.load(policy_path, humans=[human])
    assert not part.from_file
    situations = [
        (r, o, human, b)
        for r in house.free_cells[:12]
        for o in house.free_cells[12:18]
        for b in [house.ball_cells[0], None]
        if len({r, o, human}) == 3 and b not in (r, o, human)
    ]
    for r, o, h, b in situations:
        assert part.best_action(r, o, h, b) == policy.best_action(r, o, h, b)
        assert part.q_values(r, o, h, b) == policy.q_values(r, o, h, b)
    with pytest.raises(hh.SituationError, match=r"the human's cell `\(5,2\)` \(human 20\) was not loaded: this policy holds only humans 4$"):
        part.best_action(robot=house.free_cells[0], obstacle=house.free_cells[1], human=other, ball=None)
    rows = np.array([[*r, *o, *h, *(b or (-1, -1))] for r, o, h, b in situations], dtype=np.int64)
    assert np.array_equal(part.best_actions(rows), policy.best_actions(rows))
    rows[3, 4:6] = other
    with pytest.raises(hh.SituationError, match=r"situations row 3: .*was not loaded"):
        part.best_actions(rows)
    assert hh.Policy.load(policy_path, humans="4").best_action(*situations[0]) == policy.best_action(*situations[0])


def test_a_policy_too_large_for_its_memory_answers_from_its_file(policy_path: Path, policy: hh.Policy) -> None:
    small = hh.Policy.load(policy_path, max_memory=1 << 20)
    assert small.from_file and small.visited_states == policy.visited_states
    house = policy.house
    rng = np.random.default_rng(5)
    rows = []
    for _ in range(300):
        r, o, h = (house.free_cells[i] for i in rng.choice(len(house.free_cells), 3, replace=False))
        ball = None if rng.random() < 0.3 else house.ball_cells[rng.integers(len(house.ball_cells))]
        if ball in (r, o, h):
            continue
        assert small.q_values(r, o, h, ball) == policy.q_values(r, o, h, ball)
        assert small.best_action(r, o, h, ball) == policy.best_action(r, o, h, ball)
        rows.append([*r, *o, *h, *(ball or (-1, -1))])
    batch = np.array(rows, dtype=np.int64)
    assert np.array_equal(small.best_actions(batch), policy.best_actions(batch))
    with pytest.raises(ValueError, match=r"answers from its file: its Q table takes \d+ bytes, more than the memory limit of 1048576"):
        small.q_table()


def test_resuming_from_python_equals_one_go(tmp_path: Path) -> None:
    # The epsilon schedule is fixed, so that 2500 then 3500 episodes follow the one of 6000.
    settings = dict(seed=2, eval_episodes=500, epsilon_episodes=4800)
    hh.train(2500, out=tmp_path / "part.sqlite", **settings)
    with pytest.raises(ValueError, match=r"continues the file's runs with their own seed: do not give seed"):
        hh.train(3500, seed=2, resume=tmp_path / "part.sqlite")
    resumed = hh.train(3500, resume=tmp_path / "part.sqlite", eval_episodes=500)
    once = hh.train(6000, out=tmp_path / "once.sqlite", **settings)
    assert resumed.path == tmp_path / "part.sqlite"
    assert (resumed.default.episodes, resumed.seed) == (6000, 2)
    assert np.array_equal(resumed.default.policy.q_table(), once.default.policy.q_table())
    assert resumed.default.evaluation == once.default.evaluation


def test_training_bytes_count_the_parts() -> None:
    whole = hh.training_bytes()
    one = hh.training_bytes(humans=[0])
    assert whole == 16 * 1581228 + 1581228 + 500_000 * 32
    assert one - 500_000 * 32 == -(-(whole - 500_000 * 32) // 33)
    assert hh.training_bytes(humans="0-32") == whole
    assert hh.training_bytes(seeds=2, learner="model") > 2 * whole
    with pytest.raises(ValueError, match="learner `deep` must be one of q, model"):
        hh.training_bytes(learner="deep")
    with pytest.raises(ValueError, match="seeds `0` must be between 1 and 1024"):
        hh.training_bytes(seeds=0)
    with pytest.raises(ValueError, match=r"human `-1` is out of range: the house has 33 free cells \(0-32\)"):
        hh.training_bytes(humans=[-1])
