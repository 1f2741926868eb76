"""``Policy``: loading a policy file, the greedy move for one situation or a batch,
its exact evaluation in its house and in another walk of its map, and every kind of
bad input."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
from pathlib import Path

import numpy as np
import pytest

import househelper as hh

START = {"robot": (0, 0), "obstacle": (5, 1), "human": (4, 4), "ball": (8, 4)}


def view_rows(path: Path, limit: int = 400) -> list[tuple[int, ...]]:
    """Rows of the file's `policy` view (the default run): situation, action, Q values."""
    with sqlite3.connect(path) as db:
        return db.execute(
            "SELECT q.robot_x, q.robot_y, q.obstacle_x, q.obstacle_y, q.human_x, q.human_y, "
            "coalesce(q.ball_x, -1), coalesce(q.ball_y, -1), "
            "(SELECT p.action FROM policy p WHERE p.robot_x = q.robot_x AND p.robot_y = q.robot_y "
            " AND p.obstacle_x = q.obstacle_x AND p.obstacle_y = q.obstacle_y AND p.human_x = q.human_x "
            " AND p.human_y = q.human_y AND p.holding = q.holding AND p.ball_x IS q.ball_x AND p.ball_y IS q.ball_y), "
            "q.q_up, q.q_down, q.q_left, q.q_right "
            "FROM (SELECT q_values.* FROM q_values JOIN runs USING (run_id) WHERE is_default = 1 "
            "      ORDER BY state LIMIT ?) AS q",
            (limit,),
        ).fetchall()


def test_best_action_agrees_with_the_policy_files_sql_view(policy: hh.Policy, policy_path: Path) -> None:
    rows = view_rows(policy_path)
    assert len(rows) == 400
    for r in rows:
        ball = None if r[6] == -1 else (r[6], r[7])
        kw = {"robot": (r[0], r[1]), "obstacle": (r[2], r[3]), "human": (r[4], r[5]), "ball": ball}
        action = policy.best_action(**kw)
        assert isinstance(action, hh.Action)
        assert action == r[8]
        assert policy.q_values(**kw) == pytest.approx(r[9:], rel=1e-6)
    batch = np.array([r[:8] for r in rows])
    assert policy.best_actions(batch).tolist() == [r[8] for r in rows]


def test_ties_go_to_the_lowest_action_id(policy: hh.Policy) -> None:
    q = policy.q_table()
    values = q.max(axis=1, keepdims=True)
    first_best = (q == values).argmax(axis=1)
    h = policy.house
    checked = 0
    for state in range(0, h.state_count, 4999):
        d = h.decode(state)
        try:
            action = policy.best_action(d["robot"], d["obstacle"], d["human"], d["ball"])
        except hh.SituationError:
            continue  # not a live situation
        assert action == first_best[state]
        checked += 1
    assert checked > 100
    # A situation training never visited: all values 0, the action is UP.
    unvisited = np.flatnonzero((q == 0).all(axis=1))
    d = h.decode(int(next(s for s in unvisited if _live(h.decode(int(s))))))
    assert policy.q_values(d["robot"], d["obstacle"], d["human"], d["ball"]) == (0.0, 0.0, 0.0, 0.0)
    assert policy.best_action(d["robot"], d["obstacle"], d["human"], d["ball"]) is hh.Action.UP


def _live(d: hh.Situation) -> bool:
    return len({d["robot"], d["obstacle"], d["human"]}) == 3 and d["ball"] not in (d["robot"], d["human"])


def test_a_held_ball_has_one_meaning_in_every_spelling(policy: hh.Policy) -> None:
    # A visited situation with the ball held, and the same one with the ball on a cell.
    h, q = policy.house, policy.q_table()
    held_states = [s for s in np.flatnonzero(q.any(axis=1)) if h.decode(int(s))["holding"]]
    d = h.decode(int(held_states[len(held_states) // 2]))
    r, o, hu = d["robot"], d["obstacle"], d["human"]
    held = policy.q_values(r, o, hu, None)
    assert held != (0.0, 0.0, 0.0, 0.0)
    assert policy.q_values(r, o, hu, (-1, -1)) == held, "the batch's spelling"
    assert policy.q_values(r, o, hu, [-1, -1]) == held
    assert policy.q_values(r, o, hu, np.array([-1, -1])) == held
    assert policy.q_values(r, o, hu, None, holding=True) == held
    on_a_cell = next(c for c in h.ball_cells if c not in (r, hu))
    assert h.encode(r, o, hu, on_a_cell, holding=False) != h.encode(r, o, hu, None)
    row = np.array([[*r, *o, *hu, -1, -1]])
    assert policy.best_action(r, o, hu, (-1, -1)) == policy.best_actions(row)[0]


def test_a_lost_ball_is_never_taken_as_held(policy: hh.Policy) -> None:
    # A camera that loses the ball must not get the held-ball move: no default for ball.
    with pytest.raises(TypeError, match="ball"):
        policy.best_action(robot=(0, 0), obstacle=(5, 1), human=(4, 4))  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="ball"):
        policy.q_values((0, 0), (5, 1), (4, 4))  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="ball"):
        policy.house.encode((0, 0), (5, 1), (4, 4))  # type: ignore[call-arg]
    with pytest.raises(hh.SituationError, match="holding=False but ball=None"):
        policy.best_action((0, 0), (5, 1), (4, 4), None, holding=False)
    with pytest.raises(hh.SituationError, match=r"holding=True but the ball is at cell `\(8,4\)`"):
        policy.best_action((0, 0), (5, 1), (4, 4), (8, 4), holding=True)
    with pytest.raises(TypeError, match="ball="):
        hh.render(robot=(0, 0), obstacle=(5, 1), human=(4, 4))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"robot": (0, 3)}, r"robot cell `\(0,3\)` is on furniture `bed`"),
        ({"obstacle": (9, 0)}, r"obstacle cell `\(9,0\)` is outside the 9x5 house"),
        ({"human": (-1, 2)}, r"human cell `\(-1,2\)` is outside the 9x5 house"),
        ({"ball": (0, 4)}, r"ball cell `\(0,4\)` on furniture `bed` has no free neighbour"),
        ({"ball": (3, 7)}, r"ball cell `\(3,7\)` is outside"),
        ({"obstacle": (0, 0)}, r"robot and obstacle are both at cell `\(0,0\)`"),
        ({"human": (5, 1)}, r"obstacle and human are both at cell `\(5,1\)`"),
        ({"ball": (0, 0)}, r"ball and robot are both at cell `\(0,0\)`"),
        ({"ball": (4, 4)}, r"ball and human are both at cell `\(4,4\)`"),
    ],
)
def test_impossible_situations_name_the_object_and_cell(
    policy: hh.Policy, change: dict[str, tuple[int, int]], message: str
) -> None:
    kw = {**START, **change}
    with pytest.raises(hh.SituationError, match=message):
        policy.best_action(**kw)
    with pytest.raises(ValueError, match=message):
        policy.q_values(**kw)


def test_positions_must_be_integer_pairs(policy: hh.Policy) -> None:
    bads = [(0,), (0, 0, 0), (0.5, 0), "00", 3, None, (True, False), [np.True_, 0], ("0", "0"), np.array([0.0, 0.0])]
    for bad in bads:
        with pytest.raises(TypeError, match="robot must be an"):
            policy.best_action(robot=bad, obstacle=(5, 1), human=(4, 4), ball=(8, 4))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="ball must be an"):
        policy.best_action((0, 0), (5, 1), (4, 4), (True, True))  # type: ignore[arg-type]
    expect = policy.best_action((0, 0), (5, 1), (4, 4), (8, 4))
    assert policy.best_action(robot=(np.int64(0), np.int32(0)), obstacle=(5, 1), human=(4, 4), ball=(8, 4)) == expect  # type: ignore[arg-type]
    # Rows of a camera's integer array, sliced: accepted as positions.
    rows = np.array([[0, 0, 5, 1, 4, 4, 8, 4]], dtype=np.int32)
    r = rows[0]
    assert policy.best_action(r[0:2], r[2:4], r[4:6], r[6:8]) == expect
    assert policy.q_values(rows[0, 0:2], rows[0, 2:4], rows[0, 4:6], rows[0, 6:8]) == policy.q_values(
        (0, 0), (5, 1), (4, 4), (8, 4)
    )
    assert policy.house.encode(r[0:2], r[2:4], r[4:6], r[6:8]) == policy.house.encode((0, 0), (5, 1), (4, 4), (8, 4))


def test_batches_accept_integer_arrays_of_any_layout(policy: hh.Policy, policy_path: Path) -> None:
    rows = np.array([r[:8] for r in view_rows(policy_path, 50)], dtype=np.int64)
    expect = policy.best_actions(rows)
    assert expect.dtype == np.int64 and expect.shape == (50,)
    assert policy.best_actions(rows.astype(np.int32)).tolist() == expect.tolist()
    assert policy.best_actions(rows.astype(np.uint16)).tolist() == expect.tolist()
    assert policy.best_actions(rows.tolist()).tolist() == expect.tolist()
    wide = np.zeros((50, 16), dtype=np.int64)
    wide[:, ::2] = rows
    assert policy.best_actions(wide[:, ::2]).tolist() == expect.tolist(), "a strided view"
    assert policy.best_actions(np.asfortranarray(rows)).tolist() == expect.tolist()
    assert policy.best_actions(np.zeros((0, 8), dtype=np.int64)).shape == (0,)
    for empty in ([], np.zeros((0, 8)), np.array([], dtype=np.int32)):
        answer = policy.best_actions(empty)
        assert answer.shape == (0,) and answer.dtype == np.int64, "an empty batch gets an empty answer"


def test_bad_batches_are_refused_naming_the_row(policy: hh.Policy) -> None:
    good = [0, 0, 5, 1, 4, 4, 8, 4]
    with pytest.raises(TypeError, match="integer array, not dtype float64"):
        policy.best_actions(np.array([good], dtype=float))
    with pytest.raises(TypeError, match="integer array"):
        policy.best_actions(np.array([[True] * 8]))
    with pytest.raises(ValueError, match=r"shape \(N, 8\).*got shape \[1, 7\]"):
        policy.best_actions(np.array([good[:7]]))
    with pytest.raises(ValueError, match=r"shape \(N, 8\).*got shape \[8\]"):
        policy.best_actions(np.array(good))
    bad = np.array([good, good, [0, 3, 5, 1, 4, 4, 8, 4], [9, 9, 5, 1, 4, 4, 8, 4]])
    with pytest.raises(hh.SituationError, match=r"situations row 2: robot cell `\(0,3\)` is on furniture `bed`"):
        policy.best_actions(bad)
    with pytest.raises(hh.SituationError, match=r"row 0: ball cell `\(-1,4\)` is outside"):
        policy.best_actions(np.array([[0, 0, 5, 1, 4, 4, -1, 4]]))
    with pytest.raises(hh.SituationError, match=r"row 0: robot and human are both at cell `\(4,4\)`"):
        policy.best_actions(np.array([[4, 4, 5, 1, 4, 4, -1, -1]]))


def test_loading_reads_the_default_run_or_the_one_asked(
    training: hh.Training, policy: hh.Policy, policy_path: Path
) -> None:
    assert policy.run_id == training.default.index
    assert policy.run_ids == [0, 1]
    assert policy.path == policy_path
    assert policy.house == hh.House.default()
    assert policy.episodes == 3000
    assert policy.seed == training.default.seed and policy.master_seed == 7
    assert policy.visited_states > 1000
    assert set(policy.evaluation) == {"episodes", "success", "collision", "empty_handed", "timeout", "mean_steps"}
    assert policy.evaluation == pytest.approx(training.default.evaluation)
    assert policy.config == training.config
    other = 1 - policy.run_id
    run = hh.Policy.load(str(policy_path), run=other)
    assert run.run_id == other
    assert not np.array_equal(run.q_table(), policy.q_table())
    np.testing.assert_array_equal(run.q_table(), training.runs[other].policy.q_table())
    curves = policy.curves
    assert len(curves) == 1 and curves.episodes.tolist() == [3000]
    total = curves.success + curves.collision + curves.empty_handed + curves.timeout
    assert total.tolist() == curves.episodes.tolist()


def test_load_errors(tmp_path: Path, policy_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        hh.Policy.load(tmp_path / "missing.sqlite")
    text = tmp_path / "notes.sqlite"
    text.write_text("not a database, just notes " * 100)
    with pytest.raises(hh.PolicyFileError, match="is not a househelper policy file"):
        hh.Policy.load(text)
    empty = tmp_path / "empty.sqlite"
    sqlite3.connect(empty).execute("CREATE TABLE t (x)").connection.close()
    with pytest.raises(hh.PolicyFileError, match="has no `meta` table"):
        hh.Policy.load(empty)
    with pytest.raises(hh.PolicyFileError, match="is a directory"):
        hh.Policy.load(tmp_path)
    newer = tmp_path / "newer.sqlite"
    newer.write_bytes(policy_path.read_bytes())
    with sqlite3.connect(newer) as db:
        db.execute("UPDATE meta SET value = '8' WHERE key = 'schema_version'")
    with pytest.raises(hh.PolicyFileError, match="schema version 8; this househelper reads versions 5 to 7.*upgrade"):
        hh.Policy.load(newer)
    with pytest.raises(hh.UnknownRunError, match="policy file has no run 5; its runs are 0, 1") as e:
        hh.Policy.load(policy_path, run=5)
    assert isinstance(e.value, KeyError) and isinstance(e.value, ValueError)
    assert str(e.value) == "policy file has no run 5; its runs are 0, 1"


def test_a_house_of_two_obstacles_takes_obstacles_in_any_order(tmp_path: Path) -> None:
    text = hh.House.default().to_toml().split("[start]")[0] + "[obstacles]\ncount = 2\n"
    house = hh.House.from_toml_text(text)
    assert (house.obstacles, house.state_count) == (2, 33 * 33 * 528 * 44)
    training = hh.train(20_000, house=house, eval_episodes=100, out=tmp_path / "two.sqlite")
    policy = hh.Policy.load(training.path)
    kw = {"robot": (0, 0), "human": (4, 4), "ball": (8, 4)}
    a = policy.q_values(obstacles=[(5, 1), (3, 0)], **kw)  # type: ignore[arg-type]
    assert policy.q_values(obstacles=[(3, 0), (5, 1)], **kw) == a, "a set: any order"  # type: ignore[arg-type]
    assert policy.q_values(obstacles=np.array([[3, 0], [5, 1]]), **kw) == a  # type: ignore[arg-type]
    row = np.array([[0, 0, 3, 0, 5, 1, 4, 4, 8, 4]])
    assert policy.best_actions(row)[0] == policy.best_action(obstacles=[(5, 1), (3, 0)], **kw)  # type: ignore[arg-type]
    with pytest.raises(hh.SituationError, match="has 2 obstacle"):
        policy.best_action(obstacle=(5, 1), **kw)  # type: ignore[arg-type]
    # A situation dict holds `obstacle` (the first in reading order) and `obstacles`:
    # passed as keywords, it is the situation it says.
    situation = house.decode(house.encode(obstacles=[(5, 1), (3, 0)], **kw))  # type: ignore[arg-type]
    assert situation["obstacle"] == (3, 0) and situation["obstacles"] == [(3, 0), (5, 1)]
    assert policy.q_values(**situation) == a
    assert policy.best_action(**situation) == policy.best_action(obstacles=[(5, 1), (3, 0)], **kw)  # type: ignore[arg-type]
    assert house.encode(**situation) == house.encode(obstacles=[(3, 0), (5, 1)], **kw)  # type: ignore[arg-type]
    assert policy.q_values(obstacle=(5, 1), obstacles=[(5, 1), (3, 0)], **kw) == a, "obstacle= one of them"  # type: ignore[arg-type]
    with pytest.raises(hh.SituationError, match=r"obstacle=`\(6,1\)` is not one of obstacles=`\[\(5,1\), \(3,0\)\]`"):
        policy.best_action(obstacle=(6, 1), obstacles=[(5, 1), (3, 0)], **kw)  # type: ignore[arg-type]
    with pytest.raises(hh.SituationError, match=r"has 2 obstacle\(s\) and 1 were given: give them all as obstacles="):
        policy.best_action(obstacle=(5, 1), **kw)  # type: ignore[arg-type]
    env = hh.HouseEnv(house)
    env.reset(seed=4)
    assert policy.best_action(**env.situation) == policy.best_actions(env._sim.info()["situation"][None])[0]
    # A bad obstacle of obstacles= is named as given.
    with pytest.raises(hh.SituationError, match=r"obstacles\[1\] cell `\(99,0\)` is outside the 9x5 house"):
        policy.best_action(obstacles=[(5, 1), (99, 0)], **kw)  # type: ignore[arg-type]
    with pytest.raises(hh.SituationError, match=r"obstacles\[0\] cell `\(2,2\)` is on furniture `sofa`"):
        policy.best_action(obstacles=[(2, 2), (3, 0)], **kw)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"obstacles\[1\] must be an \(x, y\) pair of integers"):
        policy.best_action(obstacles=[(5, 1), "3,0"], **kw)  # type: ignore[arg-type, list-item]
    with pytest.raises(hh.SituationError, match="both at cell"):
        policy.best_action(obstacles=[(5, 1), (5, 1)], **kw)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"shape \(N, 10\)"):
        policy.best_actions(np.zeros((1, 8), dtype=np.int64))


def test_each_argument_is_checked_in_the_order_of_the_signature(policy: hh.Policy) -> None:
    # Several bad arguments: the first in the signature is named.
    with pytest.raises(hh.SituationError, match=r"^robot cell `\(99,0\)` is outside"):
        policy.best_action(robot=(99, 0), obstacle=(99, 1), human=(99, 2), ball=(99, 3))
    with pytest.raises(hh.SituationError, match=r"^obstacle cell `\(0,3\)` is on furniture `bed`"):
        policy.best_action(robot=(0, 0), obstacle=(0, 3), human=(0, 4), ball=(99, 3))
    with pytest.raises(hh.SituationError, match=r"^human cell `\(0,4\)` is on furniture `bed`"):
        policy.best_action(robot=(0, 0), obstacle=(5, 1), human=(0, 4), ball=(99, 3))
    with pytest.raises(TypeError, match=r"^robot must be an \(x, y\) pair"):
        policy.best_action(robot="a", obstacle="b", human=(4, 4), ball=(8, 4))  # type: ignore[arg-type]
    # A bad cell before a shared one: each argument alone, then the situation.
    with pytest.raises(hh.SituationError, match=r"^ball cell `\(3,7\)` is outside"):
        policy.best_action(robot=(0, 0), obstacle=(0, 0), human=(4, 4), ball=(3, 7))
    # The batch's columns likewise.
    with pytest.raises(hh.SituationError, match=r"row 0: robot cell `\(9,9\)` is outside"):
        policy.best_actions(np.array([[9, 9, 5, 1, 4, 4, -1, 4]]))
    with pytest.raises(hh.SituationError, match=r"row 0: obstacle cell `\(2,2\)` is on furniture `sofa`"):
        policy.best_actions(np.array([[0, 0, 2, 2, 0, 4, 8, 4]]))


def test_holding_must_be_a_boolean(policy: hh.Policy) -> None:
    held = policy.q_values((0, 0), (5, 1), (4, 4), None)
    assert policy.q_values((0, 0), (5, 1), (4, 4), None, holding=True) == held
    assert policy.q_values((0, 0), (5, 1), (4, 4), None, holding=np.True_) == held  # type: ignore[arg-type]
    for bad in ("yes", 1, (8, 4)):
        with pytest.raises(TypeError, match=r"^holding must be True or False \(or None: what ball says\), not "):
            policy.best_action((0, 0), (5, 1), (4, 4), (8, 4), holding=bad)  # type: ignore[arg-type]


def test_numpy_positions_are_read_from_the_array(policy: hh.Policy) -> None:
    expect = policy.q_values((0, 0), (5, 1), (4, 4), (8, 4))
    for dtype in (np.int64, np.int32, np.int16, np.int8, np.uint8, np.uint16, np.uint32, np.uint64):
        row = np.array([0, 0, 5, 1, 4, 4, 8, 4], dtype=dtype)
        assert policy.q_values(row[0:2], row[2:4], row[4:6], row[6:8]) == expect, dtype
    column = np.array([[0, 5, 4, 8], [0, 1, 4, 4]])  # each cell a column: strided views
    assert policy.q_values(column[:, 0], column[:, 1], column[:, 2], column[:, 3]) == expect
    held = np.array([-1, -1], dtype=np.int32)
    assert policy.q_values((0, 0), (5, 1), (4, 4), held) == policy.q_values((0, 0), (5, 1), (4, 4), None)
    with pytest.raises(hh.SituationError, match=r"robot cell `\(-3,0\)` is outside"):
        policy.best_action(np.array([-3, 0]), (5, 1), (4, 4), (8, 4))
    for bad in (np.array([0, 0, 0]), np.array([[0, 0]]), np.array([True, False]), np.array([0.0, 0.0])):
        with pytest.raises(TypeError, match="robot must be an"):
            policy.best_action(bad, (5, 1), (4, 4), (8, 4))


def test_act_is_the_greedy_move_of_an_observation(policy: hh.Policy) -> None:
    house = policy.house
    env = hh.HouseEnv()
    obs, _ = env.reset(seed=2)
    observations, terminal = [], []
    rng = np.random.default_rng(1)
    while len(terminal) < 30:
        observations.append(obs)
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(4)))
        if terminated:
            terminal.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    for o in observations:
        assert policy.act(o) == policy.best_action(**house.decode(o))
    assert isinstance(policy.act(observations[0]), hh.Action)
    assert policy.act(np.int64(observations[0])) == policy.act(observations[0])
    batch = np.array(observations)
    acts = policy.act(batch)
    assert acts.dtype == np.int64 and acts.tolist() == [policy.act(o) for o in observations]
    assert policy.act(batch.reshape(-1, 1)).shape == (len(observations), 1), "the batch's shape"
    assert policy.act(observations[:5]).tolist() == acts[:5].tolist(), "a list"
    assert policy.act([]).shape == (0,)
    # A terminal observation has no move: its Q row, never learned, gives UP.
    assert all(policy.act(o) is hh.Action.UP for o in terminal)
    with pytest.raises(ValueError, match=rf"observation `{house.state_count}` is not a state of the house"):
        policy.act(house.state_count)
    with pytest.raises(ValueError, match=r"observations\[1\] `-1` is not a state of the house"):
        policy.act(np.array([0, -1]))
    for bad in (True, 1.0, "3", None):
        with pytest.raises(TypeError, match="observation must be an integer"):
            policy.act(bad)  # type: ignore[call-overload]
    with pytest.raises(TypeError, match="observations must be integers"):
        policy.act(np.array([1.0]))


def test_a_policy_of_some_humans_refuses_its_whole_table(policy_path: Path, policy: hh.Policy) -> None:
    house = policy.house
    part = hh.Policy.load(policy_path, humans=[(4, 4), (0, 0)])
    # The whole table would give zeros, "up", for the others, where a lookup raises.
    with pytest.raises(ValueError, match=r"holds only the parts of humans 0,30 .*q_rows\(\) gives the rows it holds"):
        part.q_table()
    states, values = part.q_rows()
    per_human = house.state_count // len(house.free_cells)
    first = [house.free_cells.index(c) * per_human for c in [(0, 0), (4, 4)]]
    assert states.dtype == np.int64 and values.dtype == np.float32
    assert states.tolist() == [*range(first[0], first[0] + per_human), *range(first[1], first[1] + per_human)]
    assert {house.decode(int(s))["human"] for s in states[:: per_human // 7]} == {(0, 0), (4, 4)}
    np.testing.assert_array_equal(values, policy.q_table()[states])
    whole_states, whole_values = policy.q_rows()
    assert whole_states.tolist() == list(range(house.state_count))
    np.testing.assert_array_equal(whole_values, policy.q_table())
    with pytest.raises(hh.SituationError, match=r"was not loaded"):
        part.act(house.encode((1, 0), (2, 0), (3, 0), (8, 4)))
    small = hh.Policy.load(policy_path, max_memory=1 << 20)
    with pytest.raises(ValueError, match=r"answers from its file.*so q_rows\(\) is not available"):
        small.q_rows()
    start = house.encode((0, 0), (5, 1), (4, 4), (8, 4))
    assert small.act(start) == policy.act(start)


def test_a_policy_that_sees_headings_is_asked_with_them(tmp_path: Path) -> None:
    # SPEC §10's heading walk on a small house: the model learner finds that headings
    # change the moves and plans with them; a lookup takes each obstacle's heading.
    house = hh.House.from_toml_text('width = 4\nheight = 3\n[obstacles]\nwalk = "heading"\nkeep = 0.8\n')
    out = tmp_path / "h.sqlite"
    hh.train(700, learner="model", house=house, seed=3, eval_episodes=200, out=out)
    training = hh.train(700, learner="model", house=house, seed=3, eval_episodes=200)
    estimate = training.runs[0].estimate
    assert estimate is not None and estimate["heading_test"]["matters"] and estimate["heading_test"]["p_value"] < 1e-6
    assert set(estimate["cell_test"]) == {"statistic", "degrees_of_freedom", "p_value", "matters"}
    policy = hh.Policy.load(out)
    assert policy.house.walk == "heading"
    where = {"robot": (0, 0), "obstacle": (2, 1), "human": (3, 2), "ball": (1, 2)}
    actions = {h: policy.best_action(**where, headings=[h]) for h in (None, "up", "down", "left", "right")}
    assert policy.best_action(**where, headings=[hh.Action.LEFT]) == actions["left"]
    with pytest.raises(hh.SituationError, match="give headings="):
        policy.best_action(**where)
    with pytest.raises(hh.SituationError, match="2 heading\\(s\\) given for 1 obstacle"):
        policy.best_action(**where, headings=["up", None])
    # The batch: each obstacle's x, y, then its heading's code (-1 none, else an action
    # id), as the policy file's key; the same answers as one at a time.
    codes = {None: -1, "up": 0, "down": 1, "left": 2, "right": 3}
    rows = np.array([[0, 0, 2, 1, codes[h], 3, 2, 1, 2] for h in actions])
    assert policy.best_actions(rows).tolist() == [int(a) for a in actions.values()]
    # house.decode gives each state's headings, which ask as the table does; and some
    # moves depend on the obstacle's heading alone.
    depends = 0
    for state in range(0, house.state_count, 53):
        s = house.decode(state)
        try:
            moves = {policy.best_action(**{**s, "headings": [h]}) for h in codes}
            assert policy.best_action(**s) == policy.act(state)
        except hh.SituationError:
            continue
        depends += len(moves) > 1
    assert depends > 0, "no move depends on the heading"
    # A policy map takes no headings: the obstacle's is none there.
    grid, _ = policy.policy_map(obstacle=(2, 1), human=(3, 2), ball=(1, 2))
    assert grid[0, 0] == int(actions[None])


def test_a_policy_is_evaluated_exactly_in_its_house_and_in_another_walk_of_its_map(tmp_path: Path) -> None:
    room = "width = 4\nheight = 3\n[[furniture]]\nname = \"table\"\ncells = [[1, 1]]\n"
    house = hh.House.from_toml_text(room)
    out = tmp_path / "q.sqlite"
    hh.train(3000, house=house, seed=2, eval_episodes=10, out=out)
    policy = hh.Policy.load(out)
    own = policy.exact_evaluation(max_steps=20)
    assert own["walk"] == "random (stay 0)" and own["sees"] == "cells" and own["max_steps"] == 20
    assert own["layout_start"] is None
    assert abs(sum(own[k] for k in ("success", "collision", "empty_handed", "timeout")) - 1) < 1e-12
    # SPEC §10: the heading walk with keep 0 and the goal walk with rationality 0 change
    # no probability of a cell, so a policy of the cells scores its own figure there.
    # (A goal-walk house is given as a layout file: no House shows its destinations.)
    for i, walk in enumerate(('walk = "heading"\nkeep = 0', 'walk = "goal"\ndestinations = [[0, 0], [3, 2]]\nrationality = 0')):
        layout = tmp_path / f"walk{i}.toml"
        layout.write_text(f"{room}[obstacles]\n{walk}\n")
        there = policy.exact_evaluation(layout, max_steps=20)
        assert abs(there["success"] - own["success"]) < 1e-12 and abs(there["collision"] - own["collision"]) < 1e-12
    assert there["walk"] == "goal (2 destinations, rationality 0, stay 0)"
    keeps = hh.House.from_toml_text(f'{room}[obstacles]\nwalk = "heading"\nkeep = 0.9\n')
    assert policy.exact_evaluation(keeps, max_steps=20)["walk"] == "heading (keep 0.9, stay 0)"
    # The command line's figure, when the binary is at hand.
    cli = os.environ.get("HOUSEHELPER_BIN")
    if cli:
        done = subprocess.run([cli, "eval", str(out), "--json", "--episodes", "1"], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        assert json.loads(done.stdout)["exact_success"] == policy.exact_evaluation()["success"]
    with pytest.raises(ValueError, match=r"the houses. maps differ: cell `\(1,1\)` is furniture `table`"):
        policy.exact_evaluation(hh.House.from_toml_text("width = 4\nheight = 3\n"))
    with pytest.raises(ValueError, match=r"no exact evaluation of this policy: it holds humans"):
        hh.Policy.load(out, humans=[(0, 0)]).exact_evaluation()
    with pytest.raises(ValueError, match=r"the exact evaluation's layers"):
        policy.exact_evaluation(max_memory=1000)


GOAL_ROOM = (
    'width = 4\nheight = 3\n[obstacles]\nwalk = "goal"\ndestinations = [[0, 0], [3, 0], [3, 2]]\n'
    "rationality = 2.0\nstay = 0.1\n"
)


def test_a_goal_house_policy_sees_headings_and_never_a_destination(tmp_path: Path) -> None:
    # SPEC §10's goal walk: a policy sees cells and headings, never a destination. The
    # file's key and `policy` view hold each obstacle's heading and no destination; a
    # lookup takes headings= (no destination argument) and answers as plain SQL does.
    house = hh.House.from_toml_text(GOAL_ROOM)
    assert house.walk == "goal"
    heading = hh.House.from_toml_text('width = 4\nheight = 3\n[obstacles]\nwalk = "heading"\nkeep = 0.0\nstay = 0.1\n')
    assert house.state_count == heading.state_count
    out = tmp_path / "goal.sqlite"
    hh.train(2000, learner="model", house=house, seed=3, eval_episodes=200, out=out)
    policy = hh.Policy.load(out)
    assert policy.house.walk == "goal" and policy.house.state_count == house.state_count
    with sqlite3.connect(out) as db:
        columns = [row[1] for row in db.execute("PRAGMA table_info(policy)")]
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
        rows = db.execute(
            "SELECT robot_x, robot_y, obstacle_x, obstacle_y, obstacle_heading, human_x, human_y, "
            "coalesce(ball_x, -1), coalesce(ball_y, -1), action FROM policy"
        ).fetchall()
    assert "obstacle_heading" in columns and not [c for c in columns if "destination" in c]
    assert (meta["walk"], json.loads(meta["destinations"]), float(meta["rationality"])) == (
        "goal",
        [[0, 0], [3, 0], [3, 2]],
        2.0,
    )
    assert int(meta["states"]) == house.state_count
    names = {-1: None, 0: "up", 1: "down", 2: "left", 3: "right"}
    for r in rows[::97]:
        ball = None if r[7] == -1 else (r[7], r[8])
        got = policy.best_action(robot=r[0:2], obstacle=r[2:4], human=r[5:7], ball=ball, headings=[names[r[4]]])
        assert int(got) == r[9], r
    assert policy.best_actions(np.array([r[:9] for r in rows[::97]])).tolist() == [r[9] for r in rows[::97]]
    # The exact evaluation plays the goal chain (destinations hidden from the policy).
    own = policy.exact_evaluation(max_steps=30)
    assert own["walk"].startswith("goal (3 destinations") and own["sees"] == "headings"
    assert own["success"] > 0.8
