"""``train``: the command line's trainer from Python, its results, its policy file and
its refusals."""

from __future__ import annotations

import inspect
import json
import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import househelper as hh
from househelper import _native


def test_runs_carry_curves_evaluations_and_policies(training: hh.Training) -> None:
    assert len(training) == 2 and [r.index for r in training.runs] == [0, 1]
    assert sum(r.is_default for r in training.runs) == 1 and training.default.is_default
    best = max(training.runs, key=lambda r: (r.evaluation["success"], -r.evaluation["collision"], -r.index))
    assert training.default.index == best.index, "most successes, then fewest collisions, then the lowest id"
    for run in training.runs:
        assert run.episodes == 3000 and not run.interrupted and run.steps > 3000
        curves = run.curves
        assert isinstance(curves.success, np.ndarray) and len(curves) == 1
        assert (curves.success + curves.collision + curves.empty_handed + curves.timeout).tolist() == [3000]
        assert curves.success_rate.tolist() == pytest.approx((curves.success / 3000).tolist())
        assert run.evaluation["episodes"] == 300
        assert run.policy.house == training.house


def test_the_learners_come_from_the_cores_table() -> None:
    assert _native.LEARNERS == ("q", "model") and _native.DEFAULT_LEARNER == "q"
    assert inspect.signature(hh.training_bytes).parameters["learner"].default == _native.DEFAULT_LEARNER
    assert hh.train(100, eval_episodes=10).config["learner"] == _native.DEFAULT_LEARNER
    with pytest.raises(ValueError, match="learner `deep` must be one of q, model"):
        hh.train(100, learner="deep")
    # An evaluation's dict has the keys of `train --json`'s `eval`, in its order.
    evaluation = hh.train(100, eval_episodes=10).default.evaluation
    assert list(evaluation) == ["episodes", "success", "collision", "empty_handed", "timeout", "mean_steps"]


def test_blocks_make_the_curves() -> None:
    t = hh.train(2500, seed=3, block=1000, eval_episodes=10)
    curves = t.default.curves
    assert curves.episodes.tolist() == [1000, 1000, 500]
    assert curves.first_episode.tolist() == [0, 1000, 2000]
    assert (curves.mean_length > 0).all()


def test_same_seed_same_bits_whatever_the_threads() -> None:
    one = hh.train(2000, 2, seed=9, threads=1, eval_episodes=50)
    two = hh.train(2e3, 2, seed=9, threads=2, eval_episodes=50)
    for a, b in zip(one.runs, two.runs):
        assert a.seed == b.seed
        assert a.curves.success.tolist() == b.curves.success.tolist()
        np.testing.assert_array_equal(a.policy.q_table(), b.policy.q_table())
    other = hh.train(2000, 1, seed=10, eval_episodes=50)
    assert not np.array_equal(other.runs[0].policy.q_table(), one.runs[0].policy.q_table())


def test_settings_are_the_command_lines(training: hh.Training) -> None:
    config = training.config
    assert config["alpha"] == pytest.approx(0.6) and config["gamma"] == pytest.approx(0.99)
    assert config["exploration"] == {
        "kind": "epsilon",
        "start": 1.0,
        "end": 0.0,
        "decay": "linear",
        "episodes": 2400,
        "floor": -0.25,
    }
    assert config["rewards"] == {"success": 1.0, "collision": -1.0, "empty_handed": -1.0, "step": 0.0}
    assert (config["start"], config["max_steps"], config["block"]) == ("uniform", 100, 10_000)
    t = hh.train(
        500,
        exploration="paper",
        alpha=0.5,
        gamma=0.9,
        start="layout",
        max_steps=50,
        reward_step=-0.01,
        eval_episodes=5,
    )
    c = t.config
    assert c["exploration"] == {"kind": "paper"} and c["start"] == "layout" and c["max_steps"] == 50
    assert c["rewards"]["step"] == pytest.approx(-0.01)
    t = hh.train(500, epsilon_start=0.5, epsilon_decay="exponential", epsilon_end=0.01, epsilon_episodes=100, eval_episodes=5)
    assert t.config["exploration"]["episodes"] == 100 and t.config["exploration"]["decay"] == "exponential"
    t = hh.train(500, explore_floor=None, eval_episodes=5)
    assert "floor" not in t.config["exploration"]
    t = hh.train(500, explore_floor=-0.5, eval_episodes=5)
    assert t.config["exploration"]["floor"] == pytest.approx(-0.5)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"episodes": 0}, ValueError, "episodes `0` must be between 1 and 1000000000000"),
        ({"episodes": 2.5}, ValueError, "episodes `2.5` must be a whole number between 1 and"),
        ({"episodes": "many"}, TypeError, "episodes must be a whole number"),
        ({"seeds": 0}, ValueError, "seeds `0` must be between 1 and 1024"),
        ({"threads": 0}, ValueError, "threads `0` must be between 1 and 1024"),
        ({"alpha": 0}, ValueError, "alpha `0` must be in"),
        ({"gamma": 1.5}, ValueError, "gamma `1.5` must be in"),
        ({"alpha": "high"}, TypeError, "alpha must be a number"),
        ({"exploration": "greedy"}, ValueError, "exploration `greedy` must be one of paper, epsilon"),
        ({"explore_floor": "low"}, TypeError, "explore_floor must be a number"),
        ({"explore_floor": float("nan")}, ValueError, "explore floor `NaN` must be a finite number"),
        ({"epsilon_start": 2}, ValueError, "epsilon start `2`"),
        ({"reward_step": float("inf")}, ValueError, "step reward"),
        ({"max_steps": 0}, ValueError, "max steps `0` must be between 1 and 100000"),
        ({"colour": "red"}, TypeError, "unknown setting `colour`"),
        ({"seeds": 1024}, ValueError, "use fewer seeds"),
        ({"seeds": True}, TypeError, "seeds must be a whole number, not a bool"),
        ({"episodes": -5}, ValueError, "episodes `-5` must be between 1 and 1000000000000"),
    ],
)
def test_bad_settings_are_refused_before_training(
    kwargs: dict[str, object], error: type[Exception], message: str, tmp_path: Path
) -> None:
    args: dict[str, object] = {"episodes": 100, "eval_episodes": 5, "out": tmp_path / "p.sqlite", **kwargs}
    with pytest.raises(error, match=message):
        hh.train(**args)  # type: ignore[arg-type]
    assert not (tmp_path / "p.sqlite").exists()


def test_a_layout_start_needs_a_layout_with_one() -> None:
    with pytest.raises(ValueError, match=r"\[start\] table"):
        hh.train(100, house=hh.House.from_toml_text("width = 5\nheight = 4\n"), start="layout")


def test_the_policy_file_is_what_training_returned(training: hh.Training, policy_path: Path) -> None:
    for run in training.runs:
        loaded = hh.Policy.load(policy_path, run=run.index)
        np.testing.assert_array_equal(loaded.q_table(), run.policy.q_table())
        assert loaded.curves.success.tolist() == run.curves.success.tolist()
        assert loaded.visited_states == run.policy.visited_states
    assert hh.Policy.load(policy_path).run_id == training.default.index


def test_existing_files_are_never_lost(tmp_path: Path) -> None:
    out = tmp_path / "p.sqlite"
    hh.train(300, eval_episodes=5, out=out)
    before = out.read_bytes()
    with pytest.raises(FileExistsError, match="already exists; pass force=True"):
        hh.train(300, eval_episodes=5, out=out)
    assert out.read_bytes() == before
    replaced = hh.train(300, seed=5, eval_episodes=5, out=str(out), force=True)
    assert replaced.path == out and out.read_bytes() != before
    notes = tmp_path / "notes.sqlite"
    notes.write_text("not a policy")
    with pytest.raises(hh.PolicyFileError, match="is not a househelper policy file"):
        hh.train(300, eval_episodes=5, out=notes, force=True)
    assert notes.read_text() == "not a policy"
    with pytest.raises(OSError, match="does not exist"):
        hh.train(300, out=tmp_path / "no" / "p.sqlite")
    with pytest.raises(OSError, match="is a directory"):
        hh.train(300, out=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.sqlite", "p.sqlite"], "no temporary files left"


#: The child of the Ctrl-C test: a thread says `training` once the main thread has
#: been inside ``train`` for 20 of its ticks (1 ms sleeps; with the GIL released
#: there, as ``test_threads`` shows), so that the Ctrl-C comes during the training,
#: not before it; then says where the interrupt came out.
CTRL_C_CHILD = """
import threading, time, househelper as hh
inside = threading.Event()
def announce():
    inside.wait()
    for _ in range(20):
        time.sleep(0.001)
        if not inside.is_set():
            return
    print("training", flush=True)
threading.Thread(target=announce, daemon=True).start()
inside.set()
try:
    hh.train(1e9, out=OUT)
except KeyboardInterrupt:
    print("interrupted in train", flush=True)
    raise
finally:
    inside.clear()
print("train returned", flush=True)
"""


def test_ctrl_c_stops_training_and_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "p.sqlite"
    script = CTRL_C_CHILD.replace("OUT", repr(str(out)))
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        ready, _, _ = select.select([proc.stdout], [], [], 120)
        assert ready, "the child never said it was inside train"
        assert proc.stdout.readline() == "training\n"
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
        proc.wait()
    # Out of train itself, as KeyboardInterrupt, the child then ended by it: the
    # training stopped, and nothing was written, not even a temporary file.
    assert rest == "interrupted in train\n", (rest, err)
    assert proc.returncode != 0 and err.rstrip().endswith("KeyboardInterrupt"), err
    assert list(tmp_path.iterdir()) == []


#: Values at the limits, which both accept (one short episode, so that it trains fast).
AT_THE_LIMITS = [
    ("--max-steps", "max_steps", "100000"),
    ("--block", "block", "100000000"),
    ("--reward-step", "reward_step", "1e6"),
    ("--epsilon-episodes", "epsilon_episodes", "1000000000000"),
]


def _cli() -> Path:
    """The command line built by ``cargo test`` (``./scripts/test`` runs it first and
    sets ``HOUSEHELPER_BIN``)."""
    path = Path(os.environ.get("HOUSEHELPER_BIN", Path(__file__).parents[2] / "target" / "debug" / "househelper"))
    if not path.is_file():
        pytest.fail(f"the command line `{path}` is not built: run `cargo build` (./scripts/test does) or set HOUSEHELPER_BIN")
    return path


def _python_value(flag: str, text: str) -> object:
    return float(text) if flag in ("--alpha", "--gamma", "--epsilon-start", "--reward-step", "--explore-floor") else int(text)


def test_both_front_ends_make_the_same_configuration(tmp_path: Path) -> None:
    # The same settings through each front-end give the same stored configuration,
    # defaults included (epsilon's fall over 80% of the episodes among them).
    for flags, keywords in [
        ([], {}),
        (["--alpha", "0.3", "--exploration", "paper", "--max-steps", "50"], {"alpha": 0.3, "exploration": "paper", "max_steps": 50}),
        (["--explore-floor", "none", "--epsilon-decay", "exponential", "--epsilon-end", "0.01"], {"explore_floor": None, "epsilon_decay": "exponential", "epsilon_end": 0.01}),
    ]:
        cli = subprocess.run(
            [_cli(), "train", "--episodes", "700", "--eval-episodes", "5", "--out", tmp_path / "c.sqlite", "--force", "--json", *flags],
            capture_output=True,
            text=True,
        )
        assert cli.returncode == 0, cli.stderr
        python = hh.train(700, eval_episodes=5, **keywords)  # type: ignore[arg-type]
        assert json.loads(cli.stdout)["config"] == python.config, flags


@pytest.mark.parametrize(("flag", "keyword", "value"), AT_THE_LIMITS)
def test_both_front_ends_accept_the_same_limits(flag: str, keyword: str, value: str, tmp_path: Path) -> None:
    cli = subprocess.run(
        [_cli(), "train", "--episodes", "1", "--eval-episodes", "1", "--out", tmp_path / "c.sqlite", "--quiet", flag, value],
        capture_output=True,
        text=True,
    )
    assert cli.returncode == 0, cli.stderr
    hh.train(1, eval_episodes=1, out=tmp_path / "p.sqlite", **{keyword: _python_value(flag, value)})


def test_tables_past_the_memory_limit_are_refused_before_training(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"needs 40.89 MiB .* 1581228 states, more than the memory limit of 1.00 MiB"):
        hh.train(100, max_memory=1 << 20, out=tmp_path / "p.sqlite")
    assert not (tmp_path / "p.sqlite").exists()
    lazy = hh.House.from_toml_text(hh.House.default().to_toml().replace("[start]", "[obstacles]\nstay = 0.25\n\n[start]"))
    assert hh.train(200, house=lazy, eval_episodes=10).house.stay == 0.25


def test_check_training_refuses_what_train_refuses_and_trains_nothing(tmp_path: Path) -> None:
    # The same request as `train`'s, checked in the same place: what passes trains, what
    # `train` refuses is refused with its message, and nothing is written either way.
    assert _native.check_training(100, seed=3, out=tmp_path / "p.sqlite") is None
    assert list(tmp_path.iterdir()) == []
    for kwargs, error, words in [
        ({"alpha": 5}, ValueError, "alpha"),
        ({"experience": tmp_path / "log.jsonl"}, ValueError, "episodes"),
        ({"humans": [999]}, ValueError, "999"),
    ]:
        with pytest.raises(error, match=words):
            _native.check_training(100, **kwargs)
        with pytest.raises(error, match=words):
            hh.train(100, **kwargs)
    other = tmp_path / "notes.txt"
    other.write_text("mine")
    with pytest.raises(hh.PolicyFileError):
        _native.check_training(100, out=other, force=True)
    assert other.read_text() == "mine"


def test_q_learning_from_python_on_a_goal_house_learns_a_policy_of_headings(tmp_path: Path) -> None:
    # SPEC §10: on a goal-walk house the table is over what a policy sees (cells and
    # headings, House.state_count); its greedy policy, played on the goal chain, beats
    # the random baseline by far, and its file is read back as trained.
    house = hh.House.from_toml_text(
        'width = 4\nheight = 3\n[obstacles]\nwalk = "goal"\ndestinations = [[0, 0], [3, 2]]\nrationality = 2.0\n'
    )
    out = tmp_path / "q.sqlite"
    training = hh.train(100_000, house=house, seed=5, eval_episodes=2000, out=out)
    policy = training.default.policy
    assert policy.q_table().shape == (house.state_count, 4)
    assert training.house.walk == "goal"
    assert training.default.evaluation["success"] > 0.8
    assert policy.exact_evaluation(max_steps=30)["success"] > 0.8
    assert np.array_equal(hh.Policy.load(out).q_table(), policy.q_table())
