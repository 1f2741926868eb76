"""The Ray extra: ``distributed.train`` makes the one-machine file's bits on local
workers, through a killed worker and on a two-node cluster, with its local Ray on the
loopback alone, refuses what it can before Ray starts and a bad address within its
bound; ``distributed.plan_slices`` plans a policy's slices in Ray tasks into the file
one process writes; ``sweep`` runs grid and ASHA sweeps whose table agrees with each trial's file,
and a sweep stopped by Ctrl-C says so and resumes to the uninterrupted sweep's table.
Every Ray is on this machine's loopback, bounded in time and shut down by its fixture;
the tests that need a local Ray share one (``rays``), started by househelper's own
``ray_session``, and the tests are in the order that starts it once."""

from __future__ import annotations

import csv
import faulthandler
import ipaddress
import json
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
import pytest

# Before Ray is imported: Ray reports no usage. (Nothing here keeps Ray on the loopback:
# househelper's own ray_session must, and the cluster's nodes are given 127.0.0.1.)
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


class _Rays:
    """The module's Ray: the local Ray of 2 CPUs the tests share, started when a test
    first needs it by ``distributed.ray_session`` (as ``distributed.train`` and
    ``sweep`` start theirs), or none, for a test that needs no Ray connected."""

    def __init__(self) -> None:
        self._local: ExitStack | None = None

    def local(self) -> None:
        if self._local is None:
            assert not ray.is_initialized(), "a Ray left over from an earlier test"
            stack = ExitStack()
            stack.enter_context(distributed.ray_session(num_cpus=2, object_store_memory=STORE_BYTES))
            self._local = stack

    def none(self) -> None:
        if self._local is not None:
            self._local.close()
            self._local = None
        assert not ray.is_initialized(), "a Ray left over from an earlier test"


@pytest.fixture(scope="module")
def rays() -> Iterator[_Rays]:
    shared = _Rays()
    try:
        yield shared
    finally:
        shared.none()


@pytest.fixture
def local_ray(rays: _Rays, away_from_the_sources: None) -> None:
    """The shared local Ray, started if need be."""
    rays.local()


@pytest.fixture
def no_ray(rays: _Rays, away_from_the_sources: None) -> None:
    """No Ray connected: the shared one shut down if it is up."""
    rays.none()


@pytest.fixture
def two_nodes(no_ray: None) -> Iterator[Cluster]:
    """A Ray cluster of two nodes of 1 CPU each, both given this machine's loopback
    address (which Ray, joining the cluster, would replace by the machine's network
    address, where nothing listens), shut down after."""
    store = STORE_BYTES // 2
    node: dict[str, Any] = {"num_cpus": 1, "object_store_memory": store, "node_ip_address": distributed.LOOPBACK}
    cluster = Cluster(initialize_head=True, head_node_args={**node, "include_dashboard": False})
    try:
        cluster.add_node(**node)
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


# -- Without Ray: what is refused before Ray starts, and the bad address's bound.


def test_parts_fit_the_memory_of_a_worker(no_ray: None, tmp_path: Path) -> None:
    house = hh.House.default()
    # Room for 5 humans a part: 4 parts (of 9 humans) are too big, 8 (of 5 or 4) fit.
    room = hh.training_bytes(house, "0-4")
    plan = distributed.plan_parts(house, workers=1, max_memory=room)
    assert len(plan) == 8 and all(p.bytes <= room for p in plan)
    assert [h for p in plan for h in range(p.first, p.last + 1)] == list(range(33))
    assert plan[0].bytes == room and plan[-1].bytes == hh.training_bytes(house, "29-32")
    with pytest.raises(ValueError, match=r"part 1/2 \(humans 0-16\) needs [0-9.]+ MiB \([0-9]+ bytes\), more than the memory limit of 10.00 MiB"):
        distributed.plan_parts(house, workers=1, parts=2, max_memory=10 << 20)


def _ray_must_not_start(*args: Any, **kwargs: Any) -> None:
    raise AssertionError("Ray was started")


def test_what_can_be_checked_is_refused_before_ray_starts(
    no_ray: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(ray, "init", _ray_must_not_start)
    out = tmp_path / "p.sqlite"
    small: dict[str, Any] = {"house": _small_house(), "out": out, "workers": 2, "quiet": True}
    # A setting, the episodes, the seeds: in the trainer's own words.
    with pytest.raises(ValueError, match=r"alpha `5` must be in"):
        distributed.train(100, alpha=5, **small)
    with pytest.raises(ValueError, match=r"episodes"):
        distributed.train(-5, **small)
    with pytest.raises(ValueError, match=r"learner"):
        distributed.train(100, learner="deep", **small)
    with pytest.raises(TypeError, match=r"needs episodes"):
        distributed.train(**small)
    # One human's part is the smallest there is.
    with pytest.raises(ValueError, match=r"humans [0-9]+\) needs [0-9.]+ MiB .* give more memory"):
        distributed.train(1000, max_memory=1 << 20, workers=2, out=out)
    # The arguments of distributed.train itself.
    with pytest.raises(TypeError, match="spreads every human over its parts: do not give humans="):
        distributed.train(1000, humans="0-3", out=out)
    with pytest.raises(ValueError, match=r"parts `1` must be between 2 and 33; for one part use househelper.train\(\)"):
        distributed.train(1000, parts=1, out=out)
    with pytest.raises(ValueError, match=r"parts `0` must be between 2 and 19"):
        distributed.train(1000, parts=0, **small)
    with pytest.raises(ValueError, match=r"workers `0` must be"):
        distributed.train(1000, **{**small, "workers": 0})
    with pytest.raises(ValueError, match=r"connect_timeout `0` must be"):
        distributed.train(1000, address="127.0.0.1:1", connect_timeout=0, **small)
    # `out`, as the merge would refuse it after every part: not a policy file, ...
    out.write_text("not a policy file")
    with pytest.raises(hh.PolicyFileError, match=r"is not a househelper policy file"):
        distributed.train(1000, force=True, **small)
    with pytest.raises(FileExistsError, match=r"already exists; pass force=True"):
        distributed.train(1000, **small)
    with pytest.raises(OSError, match=r"does not exist"):
        distributed.train(1000, **{**small, "out": tmp_path / "no" / "p.sqlite"})
    assert out.read_text() == "not a policy file"
    # The sweep's shared arguments too.
    with pytest.raises(ValueError, match=r"episodes"):
        hh.sweep({"alpha": 0.5}, -5, house=_small_house(), storage_path=tmp_path / "s", quiet=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.sqlite"], "nothing written"
    # A policy's slices: the file, the cells and the run are checked first.
    with pytest.raises(hh.PolicyFileError, match=r"is not a househelper policy file"):
        distributed.plan_slices(out)
    with pytest.raises(FileNotFoundError):
        distributed.plan_slices(tmp_path / "none.sqlite")
    on_demand = _on_demand_policy(tmp_path)
    with pytest.raises(hh.SituationError, match=r"^humans: cell \(2,0\) is on furniture `table`"):
        distributed.plan_slices(on_demand, humans=[(2, 0)])
    with pytest.raises(hh.UnknownRunError):
        distributed.plan_slices(on_demand, run=3)
    with pytest.raises(ValueError, match=r"tasks `0` must be"):
        distributed.plan_slices(on_demand, tasks=0)


class _Clock:
    """``time`` for ``househelper.distributed``: it moves only when the connection's
    retry loop sleeps, so that the loop's wait is counted, not timed, and a loop that
    retried past its bound fails at once instead of hanging."""

    def __init__(self) -> None:
        self.now = 0.0
        self.sleeps = 0

    def monotonic(self) -> float:
        return self.now

    def perf_counter(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.sleeps += 1
        assert self.sleeps <= 100, "retried past its bound"
        self.now += seconds


def test_a_bad_address_is_an_error_within_its_bound(
    no_ray: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    small: dict[str, Any] = {"house": _small_house(), "out": tmp_path / "p.sqlite", "quiet": True, "connect_timeout": 0.5}
    # Nothing listening, and a port that takes connections but is not Ray's: each is
    # tried again until the bound has passed on the loop's clock, then refused.
    with socket.socket() as mute:
        mute.bind(("127.0.0.1", 0))
        mute.listen()
        for address in ("127.0.0.1:1", "127.0.0.1:%d" % mute.getsockname()[1]):
            clock = _Clock()
            monkeypatch.setattr(distributed, "time", clock)
            with pytest.raises(hh.RayConnectionError, match=rf"no Ray cluster answered at `{address}`.* within 0.5 s"):
                distributed.train(1000, address=address, **small)
            assert clock.sleeps >= 1 and clock.now == pytest.approx(0.5), "retried for its bound, and no longer"
    clock = _Clock()
    monkeypatch.setattr(distributed, "time", clock)
    with pytest.raises(hh.RayConnectionError, match=r"`127.0.0.1:1`"):
        hh.sweep({"alpha": 0.5}, 1000, address="127.0.0.1:1", connect_timeout=0.5, storage_path=tmp_path, quiet=True)
    assert clock.sleeps >= 1 and clock.now == pytest.approx(0.5)
    assert not ray.is_initialized() and not (tmp_path / "p.sqlite").exists()


def test_the_sweep_command_line_loads_once(no_ray: None, tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-W", "error::RuntimeWarning", "-m", "househelper.sweep", "--help"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0 and "Warning" not in done.stderr, done.stderr
    assert "--resume" in done.stdout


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


# -- On the shared local Ray.


def _descendants(root: int) -> set[int]:
    """``root`` and every process below it."""
    children: dict[int, list[int]] = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path("/proc", entry, "stat").read_text()
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])
        children.setdefault(parent, []).append(int(entry))
    found: set[int] = set()
    todo = [root]
    while todo:
        pid = todo.pop()
        found.add(pid)
        todo.extend(children.get(pid, []))
    return found


def _address(hex_address: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address:
    """An address of ``/proc/net/tcp`` or ``tcp6`` (32-bit words, each little-endian)."""
    words = [bytes.fromhex(hex_address[i : i + 8])[::-1] for i in range(0, len(hex_address), 8)]
    return ipaddress.ip_address(b"".join(words))


def _listeners(pids: set[int]) -> list[tuple[int, str, int]]:
    """The TCP sockets that the processes ``pids`` listen on: (pid, address, port)."""
    listening: dict[str, tuple[str, int]] = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A":  # LISTEN
                host, port = fields[1].split(":")
                listening[fields[9]] = (str(_address(host)), int(port, 16))
    found = []
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if link.startswith("socket:[") and link[8:-1] in listening:
                found.append((pid, *listening[link[8:-1]]))
    return found


def _is_loopback(address: str) -> bool:
    ip = ipaddress.ip_address(address)
    mapped = getattr(ip, "ipv4_mapped", None)
    return (mapped or ip).is_loopback


def test_two_workers_make_the_one_machine_file_on_the_loopback(local_ray: None, tmp_path: Path) -> None:
    one = _one_machine(tmp_path)
    steps: list[distributed.Progress] = []
    listeners: list[tuple[int, str, int]] = []

    def progress(step: distributed.Progress) -> None:
        steps.append(step)
        if step.event == "part" and not listeners:
            # While the run is going: Ray's GCS, raylet, agents and workers (this
            # process's descendants) and this driver listen on the loopback alone.
            listeners.extend(_listeners(_descendants(os.getpid())))

    trained = distributed.train(
        EPISODES, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES, out=tmp_path / "two.sqlite",
        workers=2, progress=progress,
    )  # fmt: skip
    assert len({pid for pid, _, _ in listeners}) >= 4, listeners
    assert [l for l in listeners if not _is_loopback(l[1])] == [], "a listener off the loopback"
    assert {node["NodeManagerAddress"] for node in ray.nodes()} == {"127.0.0.1"}
    assert trained.path == tmp_path / "two.sqlite"
    _assert_same_bits(one, tmp_path / "two.sqlite", trained)
    assert [s.event for s in steps] == ["started"] + ["part"] * 8 + ["merged"], "4 parts a worker"
    parts = sorted((s.part for s in steps if s.part is not None), key=lambda p: p.first)
    assert [(p.first, p.last) for p in parts] == [(0, 2), (3, 5), (6, 8)] + [(h, h + 1) for h in range(9, 19, 2)]
    assert steps[-2].episodes == steps[-1].episodes == 2 * EPISODES, "each episode played in one part"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.sqlite", "two.sqlite"], "no part file left"


#: A house of two obstacles and a table: 11 humans, 121 (human, ball) slices.
SLICES_HOUSE = 'width = 4\nheight = 3\n[obstacles]\ncount = 2\n\n[[furniture]]\nname = "table"\ncells = [[2, 0]]\n'


#: The same map with one obstacle that keeps going the way it went (SPEC §10): its
#: policy plans with the law by heading its training found.
HEADING_SLICES_HOUSE = (
    'width = 4\nheight = 3\n[obstacles]\nwalk = "heading"\nkeep = 0.8\n\n[[furniture]]\nname = "table"\ncells = [[2, 0]]\n'
)


def _on_demand_policy(folder: Path, layout: str = SLICES_HOUSE) -> Path:
    """A model learner's policy planned on demand of ``layout``, holding the few slices
    its evaluation met."""
    out = folder / "on-demand.sqlite"
    house = hh.House.from_toml_text(layout)
    hh.train(200, house=house, learner="model", on_demand=True, eval_episodes=5, out=out)
    return out


@pytest.mark.parametrize("layout", [SLICES_HOUSE, HEADING_SLICES_HOUSE], ids=["random", "heading"])
def test_slices_planned_in_ray_tasks_make_the_one_process_file(local_ray: None, tmp_path: Path, layout: str) -> None:
    path = _on_demand_policy(tmp_path, layout)
    one = tmp_path / "one.sqlite"
    one.write_bytes(path.read_bytes())
    alone = hh.plan_slices(one)
    steps: list[distributed.SliceProgress] = []
    spread = distributed.plan_slices(path, workers=2, tasks=3, progress=steps.append)
    assert [s.event for s in steps] == ["started", "task", "task", "task", "added"]
    assert steps[-1].slices == 121 == spread["slices"] == alone["slices"]
    assert {k: spread[k] for k in ("phases_added", "phases_present", "phases", "rows")} == {
        k: alone[k] for k in ("phases_added", "phases_present", "phases", "rows")
    }
    assert spread["phases"] == 121 + 11, "every slice's fetch phase, and each human's held phase"

    def rows(p: Path) -> list[tuple[str, tuple[Any, ...]]]:
        with sqlite3.connect(p) as db:
            tables = [t for (t,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
            # Table `phases` keeps its rows in the order they were committed.
            return [(t, r) for t in tables for r in sorted(db.execute(f"SELECT * FROM {t}"), key=repr)
                    if "created_at" not in r]  # fmt: skip

    assert rows(path) == rows(one), "the file one process writes"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["on-demand.sqlite", "one.sqlite"], "no copy left"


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


#: Tries of the killed-worker test: the killer races the parts, and a try whose parts
#: all ended before it saw one kills nothing (each try must still make the file).
KILL_TRIES = 3


def test_a_killed_worker_changes_no_bit(local_ray: None, tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    one = _one_machine(tmp_path, KILLED_EPISODES)
    out = tmp_path / "two.sqlite"
    for _ in range(KILL_TRIES):
        killed: list[int] = []
        stop = threading.Event()
        killer = threading.Thread(target=_kill_first_part, args=(killed, stop), daemon=True)
        steps: list[distributed.Progress] = []
        killer.start()
        try:
            trained = distributed.train(
                KILLED_EPISODES, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES,
                out=out, force=True, workers=2, parts=2, progress=steps.append,
            )  # fmt: skip
        finally:
            stop.set()
            killer.join()
        _assert_same_bits(one, out, trained)
        if killed:
            break
    assert killed, f"no worker was seen training a part in {KILL_TRIES} tries"
    assert killed[0] not in {s.worker_pid for s in steps}, "the killed worker's part was tried again elsewhere"
    # Ray's message of the retry (its raylet's, printed here) names the part: waited
    # for, as Ray prints it when it will.
    printed, clock = "", time.perf_counter()
    while "will be retried" not in printed and time.perf_counter() - clock < 60:
        printed += "".join(capfd.readouterr())
        time.sleep(0.1)
    assert re.search(r"Task househelper part [12]/2 failed\. There are 3 retries remaining", printed), printed
    assert "_train_part" not in printed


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
        finished = row["status"] == "finished"
        assert (policy.episodes == episodes) == finished, row
        assert row["stopped_early"] == str(row["status"] == "stopped_early")
        cli = os.environ.get("HOUSEHELPER_BIN")
        if cli and finished:
            # The file's own exact success, from the command line.
            done = subprocess.run(
                [cli, "eval", row["policy"], "--json", "--episodes", "1"], capture_output=True, text=True, timeout=120
            )
            assert done.returncode == 0, done.stderr
            assert float(row["exact_success"]) == json.loads(done.stdout)["exact_success"], row


def _read_table(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _sweep_config(folder: Path) -> Path:
    folder.mkdir(exist_ok=True)
    (folder / "small.toml").write_text(SMALL_HOUSE)
    config = folder / "sweep.toml"
    config.write_text(
        'episodes = 20_000\nseeds = [3, 4]\nchunks = 4\neval_episodes = 500\nlayout = "small.toml"\n'
        'quiet = true\n\n[params]\nblock = 1000\nalpha = { grid = [0.3, 0.6] }\n'
    )
    return config


def _interrupt_after_a_trial(trials: Path, handler: Any, stop: threading.Event) -> None:
    """Sends this process SIGINT (Ctrl-C), once Tune has put its own handler in place
    and a third trial has reported: on 2 CPUs, one of the first two is then done."""
    while not stop.is_set():
        if signal.getsignal(signal.SIGINT) is not handler and len(list(trials.glob("*/result.json"))) >= 3:
            os.kill(os.getpid(), signal.SIGINT)
            return
        time.sleep(0.01)


def test_a_grid_sweep_from_a_file_stopped_and_resumed(local_ray: None, tmp_path: Path) -> None:
    config = _sweep_config(tmp_path / "one-go")
    assert sweep_main([str(config)]) == 0
    rows = _read_table(tmp_path / "one-go" / "sweep.csv")
    assert len(rows) == 4 and {(r["alpha"], r["seed"]) for r in rows} == {
        (a, s) for a in ("0.3", "0.6") for s in ("3", "4")
    }
    assert list(rows[0])[:4] == ["alpha", "block", "variant", "seed"]
    _assert_table_is_the_files(rows, 20_000)
    assert all(r["status"] == "finished" for r in rows)
    # A trial trained in resumed chunks is the training of its settings in one go.
    row = rows[0]
    one_go = hh.train(
        20_000, seed=int(row["seed"]), house=_small_house(), alpha=float(row["alpha"]), block=1000, eval_episodes=500
    )
    trial = hh.Policy.load(row["policy"])
    assert trial.config == one_go.default.policy.config
    assert np.array_equal(trial.q_table(), one_go.default.policy.q_table())
    best = max(rows, key=lambda r: (float(r["greedy_success"]), -float(r["greedy_collision"])))
    assert (tmp_path / "one-go" / "best.sqlite").read_bytes() == Path(best["policy"]).read_bytes()
    assert all(Path(r["policy"]).is_relative_to(tmp_path / "one-go" / "trials") for r in rows)
    with pytest.raises(SystemExit):
        sweep_main([str(config)])  # the table is there: --force to replace it

    # The same sweep, stopped by Ctrl-C once a trial is done: it says so, and resumes.
    config = _sweep_config(tmp_path / "stopped")
    stop = threading.Event()
    interrupter = threading.Thread(
        target=_interrupt_after_a_trial,
        args=(tmp_path / "stopped" / "trials" / "househelper-sweep", signal.getsignal(signal.SIGINT), stop),
        daemon=True,
    )
    interrupter.start()
    try:
        assert sweep_main([str(config)]) == 130
    finally:
        stop.set()
        interrupter.join()
    stopped = _read_table(tmp_path / "stopped" / "sweep.csv")
    statuses = [r["status"] for r in stopped]
    assert "finished" in statuses and "unfinished" in statuses and set(statuses) <= {"finished", "unfinished"}
    assert not (tmp_path / "stopped" / "best.sqlite").exists(), "no best of a stopped sweep"
    for r in stopped:
        if r["policy"]:
            assert int(r["episodes"]) == hh.Policy.load(r["policy"]).episodes, "the figures are of the policy shown"
    kept = {r["policy"]: Path(r["policy"]).read_bytes() for r in stopped if r["status"] == "finished"}
    with pytest.raises(SystemExit):
        sweep_main([str(config)])  # a sweep is there: --resume or --force
    assert sweep_main([str(config), "--resume"]) == 0
    resumed = _read_table(tmp_path / "stopped" / "sweep.csv")
    _assert_table_is_the_files(resumed, 20_000)
    for policy, data in kept.items():
        assert policy in {r["policy"] for r in resumed} and Path(policy).read_bytes() == data, "finished trials kept"
    ignore = ("seconds", "policy")
    assert [{k: v for k, v in r.items() if k not in ignore} for r in resumed] == [
        {k: v for k, v in r.items() if k not in ignore} for r in rows
    ]
    assert _contents(tmp_path / "stopped" / "best.sqlite") == _contents(tmp_path / "one-go" / "best.sqlite")
    trial_folders = [p for p in (tmp_path / "stopped" / "trials" / "househelper-sweep").iterdir() if p.is_dir()]
    assert len(trial_folders) == 4, "one folder a trial"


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
    rows = _read_table(tmp_path / "asha.csv")
    assert len(rows) == 6
    _assert_table_is_the_files(rows, 20_000)
    for variant in ("0", "1", "2"):
        gammas = {r["gamma"] for r in rows if r["variant"] == variant}
        assert len(gammas) == 1, "both seeds of a setting train the same gamma"
    assert {r["status"] for r in rows} <= {"finished", "stopped_early"} and any(r["status"] == "finished" for r in rows)
    # A trial the trainer refuses is a row with the trainer's own error.
    bad: dict[str, Any] = {"house": _small_house(), "storage_path": tmp_path / "bad", "quiet": True}
    failed = hh.sweep({"alpha": 5}, 1000, **bad)
    [row] = write_table(failed, tmp_path / "bad.csv")
    assert row["error"].startswith("ValueError: ") and "alpha `5` must be in" in row["error"]
    assert row["policy"] is None and row["status"] == "error"
    # The sweep's folder holds one sweep: another is refused, or replaces it with force.
    with pytest.raises(FileExistsError, match=r"already holds a sweep; pass resume=True .* or force=True"):
        hh.sweep({"alpha": 5}, 1000, **bad)
    again = hh.sweep({"alpha": 5}, 1000, force=True, **bad)
    assert len(again) == 1
    assert len([p for p in (tmp_path / "bad" / "househelper-sweep").iterdir() if p.is_dir()]) == 1, "one trial folder"


# -- On a cluster of two nodes (the shared local Ray shut down).


def test_a_two_node_cluster_on_the_loopback_makes_the_one_machine_file(two_nodes: Cluster, tmp_path: Path) -> None:
    one = _one_machine(tmp_path)
    steps: list[distributed.Progress] = []
    # Joining the cluster used to hang for more than 10 minutes: the module's bound
    # (``bounded``: TEST_SECONDS, then faulthandler's exit) fails a hang, with no
    # assertion on how fast a loaded machine joins.
    trained = distributed.train(
        EPISODES, 2, seed=11, house=_small_house(), eval_episodes=EVAL_EPISODES, out=tmp_path / "two.sqlite",
        address=two_nodes.address, workers=2, progress=steps.append,
    )  # fmt: skip
    _assert_same_bits(one, tmp_path / "two.sqlite", trained)
    assert len({s.node for s in steps if s.node is not None}) == 2, "parts trained on both nodes"
    assert not ray.is_initialized(), "train() leaves the cluster it joined"
