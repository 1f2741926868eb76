"""Shared fixtures: one small training, saved as a policy file, for the whole session."""

from __future__ import annotations

from pathlib import Path

import pytest

import househelper as hh

#: Small enough to train in well under a second, large enough to visit many states.
EPISODES = 3000


@pytest.fixture(scope="session")
def training(tmp_path_factory: pytest.TempPathFactory) -> hh.Training:
    out = tmp_path_factory.mktemp("policy") / "policy.sqlite"
    return hh.train(EPISODES, 2, seed=7, eval_episodes=300, out=out)


@pytest.fixture(scope="session")
def policy_path(training: hh.Training) -> Path:
    assert training.path is not None
    return Path(training.path)


@pytest.fixture(scope="session")
def policy(policy_path: Path) -> hh.Policy:
    return hh.Policy.load(policy_path)
