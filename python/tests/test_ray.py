"""The Ray extra: ``distributed.train`` makes the one-machine file's bits on local
workers, through a killed worker and on a two-node cluster, and ``sweep`` runs grid and
ASHA sweeps whose table agrees with each trial's file. Every Ray is on this machine,
bounded in time and shut down by its fixture."""

from __future__ import annotations

import csv
import faulthandler
import os
import signal
import sqlite3
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
import pytest

# Before Ray is imported: every Ray address stays on the loopback (Ray otherwise puts a
# cluster's nodes on the machine's outward address), and Ray reports no usage.
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
ray = pytest.importorskip("ray")

from ray import tune  # noqa: E402
from ray.cluster_utils import Cluster  # noqa: E402
from ray.tune.schedulers import ASHAScheduler  # noqa: E402

import househelper as hh  # noqa: E402
from househelper import distributed  # noqa: E402
from househelper.sweep import _scheduler, draw_settings, write_table  # noqa: E402
from househelper.sweep import main as sweep_main  # noqa: E402

#: Episodes of the distributed trainings, on ``SMALL_HOUSE``.
EPISODES = 100_000
#: Enough that each of two parts trains for a good fraction of a second, for the
#: killer to find it.
KILLED_EPISODES = 1_000_000
EVAL_EPISODES = 2_000
#: The object store of each test's Ray: the part files pass through it.
STORE_BYTES = 150 << 20
#: Seconds any one test may take before it is failed.
TEST_SECONDS = 150
#: A small house (19 free cells, 144,039 states): a training of it trains and reads
#: back in a fraction of a second, so that the tests measure Ray's and Tune's work.
SMALL_HOUSE = 'width = 5\nheight = 4\n\n[[furniture]]\nname = "table"\ncells = [[4, 3]]\n'


def _alarm(signum: int, frame: FrameType | None) -> None:
    raise TimeoutError(f"the test took more than {TEST_SECONDS} s")


@pytest.fixture(autouse=True)
def bounded() -> Iterator[None]:
    """Fails a test that runs longer than ``TEST_SECONDS``, and ends the whole run a
    minute later if the test is stuck where Python's signal handler cannot run (in
    Ray's native code), printing every thread's stack."""
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, TEST_SECONDS)
    faulthandler.dump_traceback_later(TEST_SECONDS + 60, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture
def away_from_the_sources(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs the test in its temporary folder: Ray puts the driver's folder first on its
    workers' ``sys.path``, and ``python/househelper`` (the sources, no compiled part)
    would hide the installed package from them."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def local_ray(away_from_the_sources: None) -> Iterator[None]:
    """A local Ray of 2 CPUs on the loopback address, no dashboard, shut down after."""
    assert not ray.is_initialized(), "a Ray left over from an earlier test"
    ray.init(
        address="local",
        num_cpus=2,
        include_dashboard=False,
        object_store_memory=STORE_BYTES,
        _node_ip_address="127.0.0.1",
    )
    try:
        yield
    finally:
        ray.shutdown()


@pytest.fixture
def two_nodes(away_from_the_sources: None) -> Iterator[Cluster]:
    """A Ray cluster of two nodes of 1 CPU each, both on this machine's loopback
    address, shut down after."""
    assert not ray.is_initialized(), "a Ray left over from an earlier test"
    store = STORE_BYTES // 2
    cluster = Cluster(
        initialize_head=True, head_node_args={"num_cpus": 1, "object_store_memory": store, "include_dashboard": False}
    )
    try:
        cluster.add_node(num_cpus=1, object_store_memory=store)
        cluster.wait_for_nodes()
        yield cluster
    finally:
        ray.shutdown()
        cluster.shutdown()  # type: ignore[no-untyped-call]


def _contents(path: Path) -> dict[str, list[tuple[Any, ...]]]:
    """What a policy file holds, less its clock readings: every Q row, every run's row
    (without ``wall_seconds``) and every block."""
    with sqlite3.connect(path) as db:
        runs = db.execute("SELECT * FROM runs ORDER BY run_id")
        names = [d[0] for d in runs.description]
        keep = [i for i, n in enumerate(names) if n != "wall_seconds"]
        return {
            "q_values": db.execute("SELECT * FROM q_values ORDER BY run_id, state").fetchall(),
            "runs": [tuple(row[i] for i in keep) for row in runs.fetchall()],
            "blocks": db.execute("SELECT * FROM blocks ORDER BY run_id, block").fetchall(),
        }


def _small_house() -> hh.House:
    return hh.House.from_toml_text(SMALL_HOUSE)


def _one_machine(tmp_path: Path, episodes: int = EPISODES) -> Path:
    out = tmp_path / "one.sqlite"
    hh.train(episodes, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES, out=out)
    return out


def _assert_same_bits(one: Path, spread: Path, trained: hh.Training) -> None:
    a, b = _contents(one), _contents(spread)
    assert len(a["q_values"]) > 100_000
    for table in a:
        assert a[table] == b[table], table
    for run in trained.runs:
        expected = hh.Policy.load(one, run=run.index)
        assert run.evaluation == expected.evaluation
        assert run.curves.success.tolist() == expected.curves.success.tolist()


def test_two_workers_make_the_one_machine_file(local_ray: None, tmp_path: Path) -> None:
    one = _one_machine(tmp_path)
    steps: list[distributed.Progress] = []
    trained = distributed.train(
        EPISODES, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES, out=tmp_path / "two.sqlite",
        workers=2, progress=steps.append,
    )  # fmt: skip
    assert trained.path == tmp_path / "two.sqlite"
    _assert_same_bits(one, tmp_path / "two.sqlite", trained)
    assert [s.event for s in steps] == ["started"] + ["part"] * 8 + ["merged"], "4 parts a worker"
    parts = sorted((s.part for s in steps if s.part is not None), key=lambda p: p.first)
    assert [(p.first, p.last) for p in parts] == [(0, 2), (3, 5), (6, 8)] + [(h, h + 1) for h in range(9, 19, 2)]
    assert steps[-2].episodes == steps[-1].episodes == 2 * EPISODES, "each episode played in one part"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.sqlite", "two.sqlite"], "no part file left"
    # A setting the trainer refuses is refused as it refuses it, in its own words.
    with pytest.raises(ValueError, match=r"alpha `5` must be in"):
        distributed.train(100, house=_small_house(), out=tmp_path / "bad.sqlite", workers=2, alpha=5, quiet=True)
    assert not (tmp_path / "bad.sqlite").exists()


def _kill_first_part(killed: list[int], stop: threading.Event) -> None:
    """Kills, with SIGKILL, the first Ray worker process seen training a part (its
    process title names the part's task)."""
    while not stop.is_set():
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                title = Path("/proc", pid, "cmdline").read_bytes()
            except OSError:
                continue
            if title.startswith(b"ray::househelper part"):
                os.kill(int(pid), signal.SIGKILL)
                killed.append(int(pid))
                return
        time.sleep(0.005)


def test_a_killed_worker_changes_no_bit(local_ray: None, tmp_path: Path) -> None:
    one = _one_machine(tmp_path, KILLED_EPISODES)
    killed: list[int] = []
    stop = threading.Event()
    killer = threading.Thread(target=_kill_first_part, args=(killed, stop), daemon=True)
    steps: list[distributed.Progress] = []
    killer.start()
    try:
        trained = distributed.train(
            KILLED_EPISODES, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES,
            out=tmp_path / "two.sqlite", workers=2, parts=2, progress=steps.append,
        )  # fmt: skip
    finally:
        stop.set()
        killer.join()
    assert killed, "no worker was seen training a part"
    assert killed[0] not in {s.worker_pid for s in steps}, "the killed worker's part was tried again elsewhere"
    _assert_same_bits(one, tmp_path / "two.sqlite", trained)


def test_a_two_node_cluster_makes_the_one_machine_file(two_nodes: Cluster, tmp_path: Path) -> None:
    one = _one_machine(tmp_path)
    steps: list[distributed.Progress] = []
    trained = distributed.train(
        EPISODES, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES, out=tmp_path / "two.sqlite",
        address=two_nodes.address, workers=2, progress=steps.append,
    )  # fmt: skip
    _assert_same_bits(one, tmp_path / "two.sqlite", trained)
    assert len({s.node for s in steps if s.node is not None}) == 2, "parts trained on both nodes"
    assert not ray.is_initialized(), "train() leaves the cluster it joined"


def test_parts_fit_the_memory_of_a_worker(tmp_path: Path) -> None:
    house = hh.House.default()
    # Room for 5 humans a part: 4 parts (of 9 humans) are too big, 8 (of 5 or 4) fit.
    room = hh.training_bytes(house, "0-4")
    plan = distributed.plan_parts(house, workers=1, max_memory=room)
    assert len(plan) == 8 and all(p.bytes <= room for p in plan)
    assert [h for p in plan for h in range(p.first, p.last + 1)] == list(range(33))
    assert plan[0].bytes == room and plan[-1].bytes == hh.training_bytes(house, "29-32")
    with pytest.raises(ValueError, match=r"part 1/2 \(humans 0-16\) needs [0-9.]+ MiB \([0-9]+ bytes\), more than the memory limit of 10.00 MiB"):
        distributed.plan_parts(house, workers=1, parts=2, max_memory=10 << 20)
    # One human's part is the smallest there is: refused before Ray starts.
    with pytest.raises(ValueError, match=r"humans [0-9]+\) needs [0-9.]+ MiB .* give more memory"):
        distributed.train(1000, max_memory=1 << 20, workers=2, out=tmp_path / "p.sqlite")
    # Arguments it cannot take are refused before Ray starts too.
    with pytest.raises(TypeError, match="spreads every human over its parts: do not give humans="):
        distributed.train(1000, humans="0-3", out=tmp_path / "p.sqlite")
    with pytest.raises(ValueError, match="parts=1 trains the whole table in one task"):
        distributed.train(1000, parts=1, out=tmp_path / "p.sqlite")
    assert not ray.is_initialized() and not (tmp_path / "p.sqlite").exists()


def _assert_table_is_the_files(rows: list[dict[str, str]], episodes: int) -> None:
    """Each row of a sweep's table says what its trial's own policy file holds."""
    for row in rows:
        assert row["error"] == "", row["error"]
        policy = hh.Policy.load(row["policy"])
        assert float(row["greedy_success"]) == policy.evaluation["success"]
        assert float(row["greedy_collision"]) == policy.evaluation["collision"]
        assert int(row["episodes"]) == policy.episodes and int(row["steps"]) == policy.steps
        assert int(row["seed"]) == policy.master_seed
        assert float(row["alpha"]) == pytest.approx(policy.config["alpha"])
        finished = row["stopped_early"] == "False"
        assert (policy.episodes == episodes) == finished, row
        if os.environ.get("HOUSEHELPER_BIN") and finished:
            assert 0.0 <= float(row["exact_success"]) <= 1.0


def test_a_grid_sweep_from_a_file(local_ray: None, tmp_path: Path) -> None:
    (tmp_path / "small.toml").write_text(SMALL_HOUSE)
    config = tmp_path / "sweep.toml"
    config.write_text(
        'episodes = 20_000\nseeds = [3, 4]\nchunks = 4\neval_episodes = 500\nlayout = "small.toml"\n'
        'storage = "trials"\nquiet = true\n\n[params]\nblock = 1000\nalpha = { grid = [0.3, 0.6] }\n'
    )
    assert sweep_main([str(config)]) == 0
    with open(tmp_path / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and {(r["alpha"], r["seed"]) for r in rows} == {
        (a, s) for a in ("0.3", "0.6") for s in ("3", "4")
    }
    assert list(rows[0])[:4] == ["alpha", "block", "variant", "seed"]
    _assert_table_is_the_files(rows, 20_000)
    assert all(r["stopped_early"] == "False" for r in rows)
    # A trial trained in resumed chunks is the training of its settings in one go.
    row = rows[0]
    one_go = hh.train(
        20_000, seed=int(row["seed"]), house=_small_house(), alpha=float(row["alpha"]), block=1000, eval_episodes=500
    )
    trial = hh.Policy.load(row["policy"])
    assert trial.config == one_go.default.policy.config
    assert np.array_equal(trial.q_table(), one_go.default.policy.q_table())
    best = max(rows, key=lambda r: (float(r["greedy_success"]), -float(r["greedy_collision"])))
    assert (tmp_path / "best.sqlite").read_bytes() == Path(best["policy"]).read_bytes()
    assert all(Path(r["policy"]).is_relative_to(tmp_path / "trials") for r in rows)
    with pytest.raises(SystemExit):
        sweep_main([str(config)])  # the table is there: --force to replace it


def test_a_scheduler_table_with_an_unknown_key_is_refused() -> None:
    with pytest.raises(ValueError, match=r"\[scheduler\] has unknown key\(s\) `grace`: asha takes grace_period"):
        _scheduler({"kind": "asha", "grace": 2}, 4)
    assert isinstance(_scheduler({"kind": "asha", "grace_period": 2}, 4), ASHAScheduler)


def test_settings_are_drawn_once_for_every_seed() -> None:
    space = {"alpha": tune.grid_search([0.1, 0.5]), "gamma": tune.uniform(0.9, 0.99), "block": 1000}
    drawn = draw_settings(space, num_samples=3, sample_seed=5)
    assert [d["alpha"] for d in drawn] == [0.1, 0.5] * 3 and {d["block"] for d in drawn} == {1000}
    assert len({d["gamma"] for d in drawn}) == 6 and all(0.9 <= d["gamma"] <= 0.99 for d in drawn)
    assert draw_settings(space, num_samples=3, sample_seed=5) == drawn


def test_an_asha_sweep_stops_trials_early(local_ray: None, tmp_path: Path) -> None:
    results = hh.sweep(
        {"alpha": tune.grid_search([0.1, 0.5, 0.9]), "gamma": tune.uniform(0.9, 0.99), "block": 1000},
        20_000,
        seeds=2,
        scheduler=ASHAScheduler(max_t=4, grace_period=1, reduction_factor=2),
        house=hh.House.from_toml_text(SMALL_HOUSE),
        chunks=4,
        eval_episodes=500,
        storage_path=tmp_path / "trials",
        quiet=True,
    )
    assert len(results) == 6 and not results.errors
    write_table(results, tmp_path / "asha.csv")
    with open(tmp_path / "asha.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6
    _assert_table_is_the_files(rows, 20_000)
    for variant in ("0", "1", "2"):
        gammas = {r["gamma"] for r in rows if r["variant"] == variant}
        assert len(gammas) == 1, "both seeds of a setting train the same gamma"
    # A trial the trainer refuses is a row with the trainer's own error.
    failed = hh.sweep({"alpha": 5}, 1000, house=_small_house(), storage_path=tmp_path / "bad", quiet=True)
    [row] = write_table(failed, tmp_path / "bad.csv")
    assert row["error"].startswith("ValueError: ") and "alpha `5` must be in" in row["error"]
    assert row["policy"] is None
    assert any(r["stopped_early"] == "False" for r in rows)
