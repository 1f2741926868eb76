"""``simulate`` and ``read_experience``: the experience log (one JSON line a frame)
written from Python as the command line writes it, read back, and its bad lines."""

from __future__ import annotations

import json
import os
import re
import sqlite3
import subprocess
from pathlib import Path

import pytest

import househelper as hh

LAYOUTS = Path(__file__).resolve().parents[2] / "crates" / "core" / "layouts"


def _cli() -> Path:
    """The command line built by ``cargo test`` (``./scripts/test`` sets ``HOUSEHELPER_BIN``)."""
    path = Path(os.environ.get("HOUSEHELPER_BIN", Path(__file__).parents[2] / "target" / "debug" / "househelper"))
    if not path.is_file():
        pytest.fail(f"the command line `{path}` is not built: run `cargo build` (./scripts/test does) or set HOUSEHELPER_BIN")
    return path


def test_a_simulated_log_reads_back_one_segment_an_episode(tmp_path: Path) -> None:
    out = tmp_path / "log.jsonl"
    frames = hh.simulate(out, 5e2, seed=4)
    lines = out.read_text().splitlines()
    assert frames == len(lines)
    log = hh.read_experience(out)
    assert log["bad"] == [] and log["lines"] == len(lines)
    assert len(log["segments"]) == 500
    assert [s[0]["episode"] for s in log["segments"]] == list(range(500))
    flat = [f for s in log["segments"] for f in s]
    # A frame is its line as JSON has it.
    assert flat == [json.loads(line) for line in lines]
    assert all(s[0]["step"] == 0 and [f["step"] for f in s] == list(range(len(s))) for s in log["segments"])
    assert hh.read_experience(out, strict=True) == log


def test_several_obstacles_are_listed_in_reading_order(tmp_path: Path) -> None:
    house = hh.House.from_toml(LAYOUTS / "two-obstacles.toml")
    out = tmp_path / "two.jsonl"
    hh.simulate(out, 50, "astar-replan", house, start="layout", max_steps=30)
    log = hh.read_experience(out, house)
    assert log["bad"] == [] and len(log["segments"]) == 50
    start = house.start
    assert start is not None and "obstacles" in start
    first = log["segments"][0][0]
    assert first["obstacles"] == [list(c) for c in start["obstacles"]]
    for frame in (f for s in log["segments"] for f in s):
        cells = frame["obstacles"]
        assert len(cells) == 2 and cells == sorted(cells, key=lambda c: (c[1], c[0]))
    # Read in the default house, the same log is all bad lines.
    wrong = hh.read_experience(out)
    assert wrong["segments"] == [] and len(wrong["bad"]) == wrong["lines"]
    assert "has 2 obstacle(s) and the house 1" in wrong["bad"][0][1]


@pytest.mark.parametrize(
    ("flags", "keywords"),
    [
        ([], {}),
        (["--policy", "astar", "--seed", "3", "--start", "layout", "--max-steps", "20"], {"policy": "astar", "seed": 3, "start": "layout", "max_steps": 20}),
        (["--policy", "optimal", "--max-steps", "15"], {"policy": "optimal", "max_steps": 15}),
        (["--layout", str(LAYOUTS / "studio.toml"), "--seed", "11"], {"house": hh.House.from_toml(LAYOUTS / "studio.toml"), "seed": 11}),
    ],
)
def test_the_command_lines_log_is_pythons(flags: list[str], keywords: dict[str, object], tmp_path: Path) -> None:
    cli, python = tmp_path / "cli.jsonl", tmp_path / "python.jsonl"
    o = subprocess.run([_cli(), "simulate", "--episodes", "300", "--out", cli, *flags], capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    frames = hh.simulate(python, 300, **keywords)  # type: ignore[arg-type]
    assert python.read_bytes() == cli.read_bytes()
    assert f"300 episodes, {frames} frames" in o.stdout


def test_a_policy_file_or_a_policy_plays_as_the_command_line(policy_path: Path, policy: hh.Policy, tmp_path: Path) -> None:
    cli = tmp_path / "cli.jsonl"
    o = subprocess.run([_cli(), "simulate", "--episodes", "200", "--policy", policy_path, "--out", cli], capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    players: list[str | os.PathLike[str] | hh.Policy] = [policy_path, str(policy_path), policy]
    for i, who in enumerate(players):
        out = tmp_path / f"python{i}.jsonl"
        hh.simulate(out, 200, who)
        assert out.read_bytes() == cli.read_bytes(), who
    with pytest.raises(ValueError, match="trained on another house"):
        hh.simulate(tmp_path / "x.jsonl", 1, policy, hh.House.from_toml(LAYOUTS / "studio.toml"))
    assert not (tmp_path / "x.jsonl").exists()


def _line(episode: int, step: int, robot: hh.Cell, obstacle: hh.Cell, ball: hh.Cell | None = (8, 4)) -> str:
    """A line of the default house, the human at (4, 4)."""
    cells = {"robot": list(robot), "obstacles": [list(obstacle)], "human": [4, 4], "ball": None if ball is None else list(ball)}
    return json.dumps({"episode": episode, "step": step, **cells})


def test_bad_lines_are_reported_with_their_line_and_reason(tmp_path: Path) -> None:
    lines = [
        _line(0, 0, (0, 0), (5, 1)),  # 1: the start of SPEC's Table 1
        _line(0, 1, (1, 0), (5, 0)),  # 2
        "",  # 3: ignored
        _line(0, 2, (2, 0), (5, 2)),  # 4: the obstacle jumped two cells
        _line(0, 3, (3, 0), (5, 3)),  # 5: a new segment
        '{"episode": 0, "step": 4,',  # 6: not JSON
        _line(0, 5, (9, 0), (5, 3)),  # 7: off the map
        _line(1, 1, (0, 0), (5, 1)),  # 8: a new segment (after a bad line, no step 0 needed)
        _line(1, 3, (0, 1), (5, 1)),  # 9: step 2 is missing
        _line(0, 0, (0, 0), (5, 1)),  # 10: episode 0 again
        _line(2, 0, (0, 0), (5, 1), None),  # 11: a start with the ball held
    ]
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join(lines) + "\n")
    log = hh.read_experience(path)
    assert log["lines"] == 11
    assert [[f["step"] for f in s] for s in log["segments"]] == [[0, 1], [3], [1]]
    bad = dict(log["bad"])
    assert list(bad) == [4, 6, 7, 9, 10, 11]
    assert "no move of the obstacles leads from `(5,0)` to `(5,2)`" in bad[4]
    assert bad[6].startswith("not a frame")
    assert "robot cell `(9,0)` is outside the 9x5 house" in bad[7]
    assert "step 2 is missing" in bad[9]
    assert "episode numbers must not go back" in bad[10]
    assert "not a valid start: a start situation must not have the ball held" in bad[11]
    with pytest.raises(ValueError, match=r"bad.jsonl` line 4: no step leads from step 1 to step 2 of episode 0"):
        hh.read_experience(path, strict=True)
    with pytest.raises(FileNotFoundError, match="cannot read the experience log"):
        hh.read_experience(tmp_path / "missing.jsonl")


def test_a_missing_log_and_a_file_that_is_no_log_are_refused_alike_by_both(tmp_path: Path, policy_path: Path) -> None:
    missing = tmp_path / "missing.jsonl"
    said = rf"^cannot read the experience log `{re.escape(str(missing))}`: No such file or directory"
    with pytest.raises(FileNotFoundError, match=said):
        hh.read_experience(missing)
    with pytest.raises(FileNotFoundError, match=said):
        hh.train(experience=missing)
    # A policy file (SQLite) is not read as a log of bad lines, one a line.
    no_log = rf"`{re.escape(str(policy_path))}`: not an experience log: it is a SQLite database"
    with pytest.raises(ValueError, match=rf"^`{re.escape(str(policy_path))}` is not an experience log: it is a SQLite"):
        hh.read_experience(policy_path)
    with pytest.raises(ValueError, match=rf"^cannot learn from the experience log {no_log}"):
        hh.train(experience=policy_path)
    # Other binary files: a NUL byte, or bytes that are not UTF-8, on the first line.
    for name, data in (("zeros.bin", b"\0" * 100), ("gzip.gz", b"\x1f\x8b\x08\x00 \n{}\n")):
        path = tmp_path / name
        path.write_bytes(data)
        with pytest.raises(ValueError, match=r"is not an experience log: its first line .* a binary file"):
            hh.read_experience(path, strict=False)
    # The command line's refusal of episodes beside a log comes before the log is read.
    with pytest.raises(ValueError, match="learns from the log's episodes: do not give episodes"):
        hh.train(5, experience=missing)


def test_simulate_refuses_what_it_cannot_do(tmp_path: Path) -> None:
    out = tmp_path / "log.jsonl"
    hh.simulate(out, 2)
    first = out.read_bytes()
    with pytest.raises(FileExistsError, match="pass force=True"):
        hh.simulate(out, 3, seed=2)
    assert out.read_bytes() == first
    hh.simulate(out, 3, seed=2, force=True)
    assert out.read_bytes() != first
    notes = tmp_path / "notes.txt"
    notes.write_text("not a log\n")
    with pytest.raises(OSError, match="is not an experience log"):
        hh.simulate(notes, 1, force=True)
    assert notes.read_text() == "not a log\n"
    for kwargs, message in [
        ({"policy": "dijkstra"}, "neither a baseline"),
        ({"start": "corner"}, "start `corner` must be one of uniform, layout"),
        ({"max_steps": 0}, "max steps `0` must be between 1 and 100000"),
        ({"house": hh.House.from_toml_text("width = 5\nheight = 2\n"), "start": "layout"}, "needs a house with a start"),
    ]:
        with pytest.raises(ValueError, match=message):
            hh.simulate(tmp_path / "x.jsonl", 1, **kwargs)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="episodes `0` must be between 1"):
        hh.simulate(tmp_path / "x.jsonl", 0)
    with pytest.raises(TypeError, match="policy must be"):
        hh.simulate(tmp_path / "x.jsonl", 1, 3)  # type: ignore[arg-type]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.jsonl", "notes.txt"], "nothing else is written"


SMALL = "width = 4\nheight = 3\n[obstacles]\nstay = 0.25\n"


def test_the_model_learner_learns_from_a_log_as_from_the_same_episodes(tmp_path: Path) -> None:
    house = hh.House.from_toml_text(SMALL)
    log = tmp_path / "log.jsonl"
    played = hh.train(600, learner="model", house=house, seed=3, eval_episodes=2000, out=tmp_path / "played.sqlite")
    # The run's episodes are simulate's `random` episodes with the run's own seed.
    hh.simulate(log, 600, house=house, seed=played.runs[0].seed)
    read = hh.train(experience=log, house=house, eval_episodes=2000, out=tmp_path / "read.sqlite")
    assert read.config["learner"] == "model" and played.config["learner"] == "model"
    assert read.runs[0].episodes == 600 and read.runs[0].steps == played.runs[0].steps
    # The same estimate plans the same policy (the played run's last plan is warm-started,
    # so values agree to the planning tolerance and the greedy moves, bar ties, match).
    a, b = played.runs[0].policy, read.runs[0].policy
    rows = [(r, o, h, None) for r in [(0, 0), (3, 2)] for o in [(1, 1), (2, 0)] for h in [(3, 0), (0, 2)]]
    rows = [x for x in rows if len({x[0], x[1], x[2]}) == 3]
    for robot, obstacle, human, ball in rows:
        qa = a.q_values(robot=robot, obstacle=obstacle, human=human, ball=ball)
        qb = b.q_values(robot=robot, obstacle=obstacle, human=human, ball=ball)
        assert max(abs(x - y) for x, y in zip(qa, qb)) < 0.02
    sql = sqlite3.connect(tmp_path / "read.sqlite")
    assert sql.execute("SELECT learner FROM runs").fetchall() == [("model",)]
    assert sql.execute("SELECT count(*) FROM model_counts").fetchone() == (16,)
    sql.close()


def test_a_log_with_bad_lines_is_learned_from_without_them_or_refused_with_strict(tmp_path: Path) -> None:
    house = hh.House.from_toml_text(SMALL)
    log = tmp_path / "log.jsonl"
    hh.simulate(log, 50, house=house, seed=2)
    lines = log.read_text().splitlines()
    lines.insert(3, "{not json")
    log.write_text("\n".join(lines) + "\n")
    trained = hh.train(experience=log, house=house, eval_episodes=100)
    assert trained.runs[0].episodes == 50
    with pytest.raises(ValueError, match="line 4"):
        hh.train(experience=log, house=house, strict=True)
    with pytest.raises(ValueError, match="seeds"):
        hh.train(experience=log, house=house, seeds=2)
    # The command line's refusals (`--experience` with `--episodes`, `--strict` without
    # it), from the same place.
    with pytest.raises(ValueError, match="learns from the log's episodes: do not give episodes"):
        hh.train(100, experience=log, house=house)
    with pytest.raises(ValueError, match="with experience only"):
        hh.train(100, house=house, strict=True)
    with pytest.raises(TypeError, match="episodes"):
        hh.train()


def test_a_model_run_shows_its_estimate_and_plans_and_a_q_run_has_none() -> None:
    lazy = hh.House.from_toml(LAYOUTS / "lazy-obstacle.toml")
    trained = hh.train(1500, learner="model", house=lazy, eval_episodes=1000)
    run = trained.runs[0]
    p, se = run.estimate["stay_rate"]
    assert abs(p - 0.25) < 4 * se, (p, se)
    assert run.estimate["pictures"][""]["up"] == 0.0
    assert [x["episodes"] for x in run.plans] == [100, 200, 500, 1000, 1500]
    assert all(0.9 < x["evaluation"]["success"] <= 1.0 for x in run.plans)
    q = hh.train(100, house=lazy, eval_episodes=10).runs[0]
    assert q.estimate is None and q.plans == []


def test_the_skipped_lines_are_on_the_training_and_an_empty_log_is_refused(tmp_path: Path) -> None:
    house = hh.House.from_toml_text(SMALL)
    log = tmp_path / "log.jsonl"
    hh.simulate(log, 20, house=house, seed=2)
    lines = log.read_text().splitlines()
    lines[2] = "not json"
    log.write_text("\n".join(lines) + "\n")
    trained = hh.train(experience=log, house=house, eval_episodes=100)
    assert [line for line, _ in trained.bad_lines] == [3]
    assert hh.train(30, house=house, eval_episodes=10).bad_lines is None
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    with pytest.raises(ValueError, match="holds no step of this house"):
        hh.train(experience=empty, house=house)
