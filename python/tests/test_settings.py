"""Every front-end refuses a bad setting with the core's one message: the table of
``tests/bad-settings.toml`` (which ``tests/settings.rs`` runs through the core and the
command line) through ``househelper.train`` and ``househelper.distributed.train``,
whose checks come before Ray starts; and the parts of a distributed training, by the
core's rule, in ``plan_parts`` and ``distributed.train`` alike."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

import pytest

import househelper as hh
from househelper import distributed

TABLE = Path(__file__).parents[2] / "tests" / "bad-settings.toml"
ROWS: list[dict[str, Any]] = tomllib.loads(TABLE.read_text())["bad"]


def _ray_must_not_start(*args: Any, **kwargs: Any) -> None:
    raise AssertionError("Ray was started")


@pytest.fixture
def no_ray_start(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ray cannot start: a check that let a bad value through fails the test."""
    ray = pytest.importorskip("ray")
    monkeypatch.setattr(ray, "init", _ray_must_not_start)


@pytest.mark.parametrize("row", ROWS, ids=[" ".join(r["cli"]) for r in ROWS])
def test_python_and_ray_refuse_a_bad_setting_with_the_cores_message(
    row: dict[str, Any], tmp_path: Path, no_ray_start: None
) -> None:
    out = tmp_path / "p.sqlite"
    keywords: dict[str, Any] = {"episodes": 100, "eval_episodes": 5, "out": out, **row["python"]}
    message = re.escape(row["message"])
    with pytest.raises(ValueError, match=message) as python:
        hh.train(**keywords)
    with pytest.raises(ValueError, match=message) as ray:
        distributed.train(**keywords, workers=2, quiet=True)
    for error in (python, ray):
        assert str(error.value).count(row["message"]) == 1, str(error.value)
    assert not out.exists()


@pytest.mark.parametrize(
    ("parts", "message"),
    [
        (1, "parts `1` must be between 2 and 33"),
        (0, "parts `0` must be between 2 and 33"),
        (34, "parts `34` must be between 2 and 33"),
        (2.5, "parts `2.5` must be a whole number between 2 and 33"),
    ],
)
def test_the_parts_are_refused_by_the_cores_rule_wherever_given(
    parts: float, message: str, tmp_path: Path, no_ray_start: None
) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        distributed.plan_parts(workers=2, parts=parts)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=re.escape(message)):
        distributed.train(100, out=tmp_path / "p.sqlite", workers=2, parts=parts, quiet=True)  # type: ignore[arg-type]
    # The rule's bounds are a plan's.
    assert [len(distributed.plan_parts(workers=1, parts=n)) for n in (2, 33)] == [2, 33]
