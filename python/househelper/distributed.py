"""Work spread over Ray (``pip install ./python[ray]``): a training, the humans split into
parts, each part trained by the native trainer in a Ray task and the parts merged into
one policy file (``train``), and the slices of a policy planned on demand, planned in
Ray tasks and added to its file (``plan_slices``); both the same bits as one process."""

from __future__ import annotations

import importlib
import ipaddress
import logging
import math
import os
import socket
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import _native
from ._errors import RayConnectionError, RayExtraError
from ._house import HouseLike, house_arg

if TYPE_CHECKING:
    import ray

__all__ = [
    "CONNECT_TIMEOUT",
    "LOOPBACK",
    "Part",
    "Progress",
    "RaySession",
    "SliceProgress",
    "plan_parts",
    "plan_slices",
    "ray_session",
    "train",
]

#: Parts per worker when ``parts`` is not given: a few, so that a slow or retried part
#: holds up little, each small in memory.
PARTS_PER_WORKER = 4
#: Seconds ``ray_session`` waits, by default, for a cluster's address to answer before
#: it raises ``RayConnectionError``.
CONNECT_TIMEOUT = 30.0
#: The loopback address every process of a local Ray listens on.
LOOPBACK = "127.0.0.1"
#: Ray's setting that keeps its nodes on the loopback address: on Linux Ray otherwise
#: replaces 127.0.0.1 by the machine's network address, and its servers then listen
#: on every interface.
_SINGLE_MACHINE = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
#: An HTTP/2 client's opening (the connection preface and an empty SETTINGS frame):
#: a Ray server (gRPC) answers it with its own SETTINGS frame.
_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"


@dataclass(frozen=True)
class Part:
    """Humans ``first`` to ``last`` (indices of ``House.free_cells``, both included), the
    part ``index`` of a distributed training, and the bytes its training needs."""

    index: int
    first: int
    last: int
    bytes: int

    @property
    def humans(self) -> str:
        """The humans as ``househelper.train(humans=...)`` takes them: ``"4-7"``, ``"4"``."""
        return f"{self.first}-{self.last}" if self.last > self.first else str(self.first)

    def __len__(self) -> int:
        return self.last - self.first + 1


@dataclass(frozen=True)
class Progress:
    """One step of a distributed training, as ``train`` hands it to ``progress``:
    ``event`` is ``"started"`` (Ray is up, no part done), ``"part"`` (``part`` done) or
    ``"merged"`` (the policy file written)."""

    event: str
    parts_done: int
    parts: int
    #: Episodes the parts done played (each part plays only its humans' episodes).
    episodes: int
    #: Wall seconds since the first part was sent, Ray's start-up not included.
    seconds: float
    #: Wall seconds Ray took to start or join (0 when it was already up).
    ray_seconds: float
    part: Part | None = None
    #: The process id and the Ray node id of the worker that trained ``part``.
    worker_pid: int | None = None
    node: str | None = None
    #: The merged policy file, on ``"merged"``.
    path: Path | None = None

    def line(self) -> str:
        """The line ``train`` prints for this step when no ``progress`` is given."""
        if self.event == "started":
            ray = f"Ray up in {self.ray_seconds:.1f} s" if self.ray_seconds else "Ray already up"
            return f"househelper: {ray}; training {self.parts} parts"
        if self.event == "part" and self.part is not None:
            return (
                f"househelper: part {self.part.index + 1}/{self.parts} (humans {self.part.humans}) done: "
                f"{self.parts_done}/{self.parts} parts, {self.episodes:,} episodes, {self.seconds:.1f} s"
            )
        return (
            f"househelper: {self.parts} parts merged into {self.path} after {self.seconds:.1f} s "
            f"(Ray start-up {self.ray_seconds:.1f} s apart)"
        )


@dataclass(frozen=True)
class RaySession:
    """The Ray that ``ray_session`` connected to: whether it started it, and how long
    starting or joining took."""

    started: bool
    seconds: float


@contextmanager
def ray_session(
    address: str | None = None,
    num_cpus: int | None = None,
    object_store_memory: int | None = None,
    quiet: bool = False,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> Iterator[RaySession]:
    """Ray for the length of the ``with``: the one this process is already connected to
    (left running), else a new local Ray of ``num_cpus`` CPUs when ``address`` is
    ``None`` (or ``"local"``), else the cluster at ``address`` (``"auto"``, ``"HOST:PORT"`` or
    ``"ray://HOST:PORT"``, disconnected at the end).

    A local Ray has no dashboard, is shut down at the end, and has every process
    (its GCS, raylet, agents and workers, and this driver) on the loopback address
    127.0.0.1 alone, so that nothing off this machine can reach it; should Ray put it
    anywhere else, it is shut down and ``RayConnectionError`` raised. A cluster's
    address must answer (a gRPC server there) within ``connect_timeout`` seconds, else
    ``RayConnectionError`` names it; a cluster whose nodes are on the loopback address
    is joined there. Ray's usage statistics are off unless ``RAY_USAGE_STATS_ENABLED``
    says otherwise. ``quiet`` keeps Ray's own messages to warnings and errors and, in
    a Ray it starts, leaves its workers' output in Ray's logs instead of printing it
    here. Without Ray installed, raises ``RayExtraError`` (a ``ModuleNotFoundError``)."""
    _need("ray", "distributed.ray_session()")
    import ray

    if ray.is_initialized():
        yield RaySession(started=False, seconds=0.0)
        return
    _check_connect_timeout(connect_timeout)
    if address == "local":
        address = None
    # Set before Ray starts: a local Ray and its workers then send nothing off this machine.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    level = logging.WARNING if quiet else logging.INFO
    clock = time.perf_counter()
    if address is None:
        with _on_the_loopback():
            ray.init(
                address="local",
                num_cpus=num_cpus,
                object_store_memory=object_store_memory,
                include_dashboard=False,
                logging_level=level,
                log_to_driver=not quiet,
                _node_ip_address=LOOPBACK,
            )
            try:
                _check_on_the_loopback()
                yield RaySession(started=True, seconds=time.perf_counter() - clock)
            finally:
                ray.shutdown()
        return
    loopback = _reach(address, connect_timeout)
    with _on_the_loopback() if loopback else nullcontext():
        ray.init(address=address, logging_level=level)
        try:
            yield RaySession(started=False, seconds=time.perf_counter() - clock)
        finally:
            ray.shutdown()


def _need(module: str, user: str) -> None:
    """Imports ``module`` (``ray`` or ``ray.tune``), or raises ``RayExtraError`` naming
    the ``ray`` extra that ``user`` needs."""
    try:
        importlib.import_module(module)
    except ModuleNotFoundError as e:
        raise RayExtraError(
            f"{user} needs Ray Tune, which is not installed (no module named `{e.name}`): install househelper "
            'with its `ray` extra, pip install "househelper[ray]" (in a checkout: pip install "./python[ray]")'
            if module == "ray.tune"
            else f"{user} needs Ray, which is not installed (no module named `{e.name}`): install househelper with "
            'its `ray` extra, pip install "househelper[ray]" (in a checkout: pip install "./python[ray]")',
            name=e.name,
        ) from e


def _check_connect_timeout(connect_timeout: float) -> None:
    if isinstance(connect_timeout, bool) or not isinstance(connect_timeout, (int, float)) or not (
        0 < connect_timeout < math.inf
    ):
        raise ValueError(f"connect_timeout `{connect_timeout!r}` must be a number of seconds above 0")


@contextmanager
def _on_the_loopback() -> Iterator[None]:
    """Ray as it is on one machine alone (Ray's ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``):
    127.0.0.1 kept as the node's address, not replaced by the machine's network
    address, so that Ray's servers listen on the loopback alone. The processes Ray
    starts read the setting from their environment; this process's Ray read it when it
    was imported, so its constant is set too, and both are put back at the end."""
    from ray._private import ray_constants

    saved_env = os.environ.get(_SINGLE_MACHINE)
    saved = ray_constants.ENABLE_RAY_CLUSTER
    os.environ[_SINGLE_MACHINE] = "0"
    ray_constants.ENABLE_RAY_CLUSTER = False
    try:
        yield
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = saved
        if saved_env is None:
            os.environ.pop(_SINGLE_MACHINE, None)
        else:
            os.environ[_SINGLE_MACHINE] = saved_env


def _check_on_the_loopback() -> None:
    """Refuses a local Ray that has this driver or a node anywhere but the loopback."""
    import ray

    nodes: list[dict[str, Any]] = ray.nodes()  # type: ignore[no-untyped-call]
    driver: str = ray.util.get_node_ip_address()  # type: ignore[no-untyped-call]
    addresses = {str(node["NodeManagerAddress"]) for node in nodes} | {driver}
    away = sorted(a for a in addresses if not _is_loopback(a))
    if away:
        raise RayConnectionError(
            f"the local Ray came up on {', '.join(away)}, not on the loopback address {LOOPBACK} alone; "
            "it is shut down rather than left open to the network"
        )


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return host == "localhost"


def _reach(address: str, timeout: float) -> bool:
    """Waits up to ``timeout`` seconds for the cluster at ``address`` to answer where
    Ray will connect to it; returns whether it answers only on the loopback (a cluster
    whose nodes were given 127.0.0.1, which Ray would otherwise look for at the
    machine's network address, in vain). Raises ``RayConnectionError`` naming the
    address when nothing answers in time."""
    if not isinstance(address, str):
        raise TypeError(f"address `{address!r}` must be a string: \"auto\", \"HOST:PORT\" or \"ray://HOST:PORT\"")
    from ray._private import services

    if address.startswith("ray://"):
        targets = [address.removeprefix("ray://")]
    else:
        try:
            where = services.canonicalize_bootstrap_address(address)
            with _on_the_loopback():
                local = services.canonicalize_bootstrap_address(address)
        except ConnectionError as e:
            raise RayConnectionError(f"no Ray cluster found for address `{address}`: {e}") from None
        targets = [str(where)] if local == where else [str(where), str(local)]
    deadline = time.monotonic() + timeout
    while True:
        for i, target in enumerate(targets):
            if _answers(target, max(0.05, min(2.0, deadline - time.monotonic()))):
                return i == 1
        if time.monotonic() >= deadline:
            shown = f"`{address}`" + (f" (at {' or '.join(targets)})" if targets != [address] else "")
            raise RayConnectionError(
                f"no Ray cluster answered at {shown} within {timeout:g} s (connect_timeout): "
                "is the address right, and is the cluster up and reachable from here?"
            )
        time.sleep(min(0.25, max(0.0, deadline - time.monotonic())))


def _answers(target: str, timeout: float) -> bool:
    """Whether a gRPC server answers at ``HOST:PORT`` within ``timeout`` seconds: the
    TCP connection made and, unless Ray's TLS is on, the server's HTTP/2 SETTINGS frame
    received in reply to ours."""
    host, _, port = target.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout) as conn:
            if os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true"):
                return True
            conn.sendall(_HTTP2_PREFACE)
            header = b""
            while len(header) < 9:
                chunk = conn.recv(9 - len(header))
                if not chunk:
                    return False
                header += chunk
            return header[3] == 0x04
    except (OSError, ValueError):
        return False


def plan_parts(
    house: HouseLike | None = None,
    workers: int = 1,
    parts: int | None = None,
    seeds: int = 1,
    learner: str = _native.DEFAULT_LEARNER,
    max_memory: int | None = None,
) -> list[Part]:
    """The parts of a distributed training: ``parts`` contiguous ranges of humans of
    nearly equal size (default ``4 * workers``, more if a part would need more than
    ``max_memory`` bytes, at most one human a part). ``parts`` is from 2 to the house's
    humans, as ``train`` takes it (one part would be a whole training, which the merge
    does not take: ``househelper.train`` trains it), else ``ValueError`` with the core's
    message. Raises ``ValueError`` naming the bytes when a part cannot fit in
    ``max_memory``. ``house`` is a ``House`` or a layout file's path (the default house
    when ``None``)."""
    house = house_arg(house)
    humans = len(house.free_cells)
    _check_workers(workers)
    if parts is not None:
        parts = _check_parts(parts, house)

    def split(count: int) -> list[Part]:
        size, extra = divmod(humans, count)
        out, first = [], 0
        for i in range(count):
            last = first + size + (i < extra) - 1
            part = f"{first}-{last}" if last > first else str(first)
            out.append(Part(i, first, last, _native.training_bytes(house, part, seeds, learner)))
            first = last + 1
        return out

    count = parts if parts is not None else min(PARTS_PER_WORKER * workers, humans)
    plan = split(count)
    while parts is None and max_memory is not None and _largest(plan).bytes > max_memory and count < humans:
        count = min(2 * count, humans)
        plan = split(count)
    biggest = _largest(plan)
    if max_memory is not None and biggest.bytes > max_memory:
        advice = "give more parts" if len(biggest) > 1 else "a part is one human already: give more memory"
        raise ValueError(
            f"part {biggest.index + 1}/{len(plan)} (humans {biggest.humans}) needs {_mib(biggest.bytes)} "
            f"({biggest.bytes} bytes), more than the memory limit of {_mib(max_memory)} ({max_memory} bytes) "
            f"per worker; {advice}"
        )
    return plan


@dataclass(frozen=True)
class _PartResult:
    """What a part's task sends back: its part file's bytes and what it played."""

    data: bytes
    episodes: int
    pid: int
    node: str


def _train_part(episodes: float | None, seeds: int | None, humans: str, options: dict[str, Any]) -> _PartResult:
    """A Ray task: trains the humans ``humans`` in this worker process (the GIL
    released) into a part file in a temporary folder and returns its bytes, so that no
    folder need be shared with the driver."""
    import ray

    with tempfile.TemporaryDirectory(prefix="househelper-part-") as tmp:
        out = Path(tmp, "part.sqlite")
        trained = _native.train(episodes, seeds, humans=humans, out=out, **options)
        return _PartResult(
            data=out.read_bytes(),
            episodes=_episodes(trained),
            pid=os.getpid(),
            node=ray.get_runtime_context().get_node_id(),
        )


def train(
    episodes: float | None = None,
    seeds: int | None = None,
    *,
    seed: int | None = None,
    house: HouseLike | None = None,
    threads: int | None = None,
    eval_episodes: float | None = None,
    max_memory: int | None = None,
    out: str | os.PathLike[str] | None = None,
    force: bool = False,
    experience: str | os.PathLike[str] | None = None,
    strict: bool = False,
    resume: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    address: str | None = None,
    parts: int | None = None,
    max_retries: int = 3,
    object_store_memory: int | None = None,
    progress: Callable[[Progress], None] | None = None,
    quiet: bool = False,
    connect_timeout: float = CONNECT_TIMEOUT,
    **config: Any,
) -> _native.Training:
    """Trains as ``househelper.train`` does, with the same arguments and the same bits,
    spread over Ray: the humans split into parts (``plan_parts``), each trained in a
    Ray task by the native trainer (``threads`` threads, default 1, in its own
    process), at most ``workers`` at once (default: this machine's cores, or the
    cluster's CPUs); each part's file comes back to this process as it is done, and the
    parts are merged into the policy file ``out`` (required), whose ``Training`` is
    returned. ``experience`` and ``resume`` are refused: the native trainer learns
    those in one piece.

    ``address=None`` starts a local Ray of ``workers`` CPUs (unless this process is
    already connected to one); ``"auto"``, ``"HOST:PORT"`` or ``"ray://HOST:PORT"``
    joins a cluster.
    ``max_memory`` is the bytes one worker may give a part: a part that needs more is
    refused up front (``ValueError`` naming the bytes), and Ray is told each part's
    bytes so that it places it on a node with that much memory free. A part whose
    worker dies is tried again, up to ``max_retries`` times. ``progress`` is called with
    a ``Progress`` at the start, after each part and after the merge; without it, a line
    is printed to standard error for each, unless ``quiet``.

    Everything that can be checked is checked before Ray starts, in the trainer's own
    words: the arguments, every setting, ``out`` (``FileExistsError`` unless ``force``,
    and with ``force`` only a policy file is replaced) and each part's memory (on a
    cluster without ``workers``, once the parts are planned from its CPUs, before any
    part runs). Ray is as
    ``ray_session`` has it: a local Ray on the loopback address alone, and a cluster
    that does not answer within ``connect_timeout`` seconds is a ``RayConnectionError``
    naming its address. Without Ray installed, raises ``RayExtraError``."""
    _need("ray", "distributed.train()")
    import ray

    for name, given in (("experience", experience), ("resume", resume)):
        if given is not None:
            raise ValueError(
                f"distributed.train() spreads the parts of a fresh training; a training with {name}= is "
                "learnt in one piece: use househelper.train()"
            )
    if "humans" in config:
        raise TypeError("distributed.train() spreads every human over its parts: do not give humans=")
    if out is None:
        raise TypeError("distributed.train() needs out=, the policy file the parts are merged into")
    plan_house = house_arg(house)
    house = None if house is None else plan_house
    if parts is not None:
        parts = _check_parts(parts, plan_house)
    if workers is not None:
        _check_workers(workers)
    if not _is_whole(max_retries) or max_retries < 0:
        raise ValueError(f"max_retries `{max_retries!r}` must be a whole number of at least 0")
    if object_store_memory is not None and (not _is_whole(object_store_memory) or object_store_memory < 1):
        raise ValueError(f"object_store_memory `{object_store_memory!r}` must be a whole number of bytes")
    if address is not None and not isinstance(address, str):
        raise TypeError(f"address `{address!r}` must be a string: \"auto\", \"HOST:PORT\" or \"ray://HOST:PORT\"")
    _check_connect_timeout(connect_timeout)
    threads = 1 if threads is None else threads
    options: dict[str, Any] = {
        "seed": seed,
        "house": house,
        "threads": threads,
        "eval_episodes": eval_episodes,
        "max_memory": max_memory,
        **config,
    }
    if max_memory is not None and not _is_bytes(max_memory):
        raise ValueError(f"max_memory `{max_memory!r}` must be a whole number of bytes")
    # The trainer's own checks of the settings and of `out` (as the merge checks it),
    # all before Ray starts, rather than in the first part's task or after every part;
    # the parts' memory is checked once they are planned.
    _check_training(episodes, seeds, "0", {**options, "max_memory": None, "out": out, "force": force})
    folder = Path(out).resolve().parent
    plan_seeds = 1 if seeds is None else seeds
    learner = str(config.get("learner", _native.DEFAULT_LEARNER))
    address = None if address == "local" else address
    local = address is None and not ray.is_initialized()
    if local and workers is None:
        workers = os.cpu_count() or 1
    plan = None if workers is None else plan_parts(plan_house, workers, parts, plan_seeds, learner, max_memory)
    if plan is not None:
        _check_training(episodes, seeds, _largest(plan).humans, options)

    report = progress if progress is not None else (_ignore if quiet else _print)
    with ray_session(address, workers if local else None, object_store_memory, quiet, connect_timeout) as session:
        if workers is None:
            workers = max(1, int(ray.cluster_resources().get("CPU", 1) // threads))
        if plan is None:
            plan = plan_parts(plan_house, workers, parts, plan_seeds, learner, max_memory)
            _check_training(episodes, seeds, _largest(plan).humans, options)
        _check_nodes_fit(plan)
        report(Progress("started", 0, len(plan), 0, 0.0, session.seconds))
        parts_of = len(plan)

        def submit(part: Part) -> ray.ObjectRef[_PartResult]:
            # Ray places the task where its bytes fit, and runs it again if its worker
            # dies; the task is named after its part in Ray's messages and process titles.
            ref: ray.ObjectRef[_PartResult] = _part_task(part, parts_of).options(
                max_retries=max_retries,
                num_cpus=threads,
                memory=max(part.bytes, 1),
                name=_task_name(part, parts_of),
            ).remote(episodes, seeds, part.humans, options)
            return ref

        clock = time.perf_counter()
        # The parts wait beside `out`, so that no other disk need hold them.
        with tempfile.TemporaryDirectory(prefix=".househelper-parts-", dir=folder) as tmp:
            paths = _run_parts(plan, workers, Path(tmp), clock, session.seconds, report, submit)
            trained = _native.merge(paths, out, force=force)
        seconds = time.perf_counter() - clock
        report(Progress("merged", parts_of, parts_of, _episodes(trained), seconds, session.seconds, path=trained.path))
        return trained


def _check_parts(parts: float, house: _native.House) -> int:
    """``parts`` checked by the core's rule (``_native.check_parts``: from 2 to the
    house's humans), as an ``int``. One part is a whole training, which the merge does
    not take: ``househelper.train`` trains it."""
    try:
        return _native.check_parts(parts, house)
    except ValueError as e:
        if parts == 1:
            raise ValueError(f"{e}; for one part use househelper.train()") from None
        raise


def _check_workers(workers: object) -> None:
    if not _is_whole(workers) or workers < 1:  # type: ignore[operator]
        raise ValueError(f"workers `{workers!r}` must be a whole number of at least 1")


def _is_whole(n: object) -> bool:
    return isinstance(n, int) and not isinstance(n, bool)


def _is_bytes(n: object) -> bool:
    """A count of bytes as the trainer takes it: a whole number (a float too, without a
    fraction) of at least 0."""
    if isinstance(n, bool) or not isinstance(n, (int, float)):
        return False
    return n >= 0 and (not isinstance(n, float) or n.is_integer())


def _check_training(episodes: float | None, seeds: int | None, humans: str, options: dict[str, Any]) -> None:
    """Checks a training of the part ``humans`` as the trainer does, without training
    (``_native.check_training``: the same request, checked in the same place)."""
    _native.check_training(episodes, seeds, humans=humans, **options)


def _task_name(part: Part, parts: int) -> str:
    """The name of ``part``'s task, in Ray's messages and its worker's process title."""
    return f"househelper part {part.index + 1}/{parts}"


def _part_task(part: Part, parts: int) -> Any:
    """The Ray remote function that trains ``part``: ``_train_part`` under the part's
    task name, which Ray takes from the function for some of its messages (the task
    ``options(name=...)`` gives the rest)."""
    import ray

    def trainer(episodes: float | None, seeds: int | None, humans: str, options: dict[str, Any]) -> _PartResult:
        return _train_part(episodes, seeds, humans, options)

    trainer.__name__ = trainer.__qualname__ = _task_name(part, parts)
    return ray.remote(trainer)


def _run_parts(
    plan: list[Part],
    workers: int,
    folder: Path,
    clock: float,
    ray_seconds: float,
    report: Callable[[Progress], None],
    submit: Callable[[Part], ray.ObjectRef[_PartResult]],
) -> list[Path]:
    """Sends the parts, at most ``workers`` at a time, and writes each part's file into
    ``folder`` as it comes back; on an error, cancels the parts still running and
    raises the error the task raised."""
    import ray

    waiting = list(reversed(plan))
    running: dict[ray.ObjectRef[_PartResult], Part] = {}
    paths: list[Path] = []
    episodes = 0
    try:
        while waiting or running:
            while waiting and len(running) < workers:
                part = waiting.pop()
                running[submit(part)] = part
            [ref], _ = ray.wait(list(running), num_returns=1)
            part = running.pop(ref)
            try:
                result = ray.get(ref)
            except ray.exceptions.RayTaskError as e:
                # The trainer's own error (a refused setting, say), not the wrapper.
                raise (e.cause if isinstance(e.cause, Exception) else e) from None
            path = folder / f"part-{part.index:04d}.sqlite"
            path.write_bytes(result.data)
            paths.append(path)
            episodes += result.episodes
            report(
                Progress(
                    "part", len(paths), len(plan), episodes, time.perf_counter() - clock, ray_seconds,
                    part=part, worker_pid=result.pid, node=result.node,
                )
            )
    finally:
        for ref in running:
            ray.cancel(ref, force=True)
    return sorted(paths)


def _check_nodes_fit(plan: list[Part]) -> None:
    """Refuses a plan whose largest part needs more memory than any live Ray node has."""
    import ray

    biggest = _largest(plan)
    nodes: list[dict[str, Any]] = ray.nodes()  # type: ignore[no-untyped-call]
    room = max((node["Resources"].get("memory", 0.0) for node in nodes if node.get("Alive")), default=0.0)
    if biggest.bytes > room:
        raise ValueError(
            f"part {biggest.index + 1}/{len(plan)} (humans {biggest.humans}) needs {_mib(biggest.bytes)} "
            f"({biggest.bytes} bytes), more than any Ray node's memory ({_mib(int(room))} at most); give more parts"
        )


def _largest(plan: list[Part]) -> Part:
    return max(plan, key=lambda p: (p.bytes, -p.index))


def _episodes(trained: _native.Training) -> int:
    """The episodes a training played, over its runs: a part's, only its humans' (its
    curves count those alone)."""
    return sum(int(run.curves.episodes.sum()) for run in trained.runs)


def _mib(n: int) -> str:
    return f"{n / (1 << 20):.2f} MiB"


def _print(step: Progress | SliceProgress) -> None:
    print(step.line(), file=sys.stderr, flush=True)


def _ignore(step: Progress | SliceProgress) -> None:
    pass


# -- The slices of a policy planned on demand, planned as Ray tasks.


@dataclass(frozen=True)
class SliceProgress:
    """One step of ``plan_slices`` over Ray, as it hands it to ``progress``: ``event``
    is ``"started"`` (Ray is up, no task done), ``"task"`` (a task's slices planned) or
    ``"added"`` (the policy file written with every task's slices)."""

    event: str
    tasks_done: int
    tasks: int
    #: The (human, ball) slices the tasks done were given.
    slices: int
    #: Wall seconds since the first task was sent, Ray's start-up not included.
    seconds: float
    #: The process id of the worker that planned the task (on ``"task"``).
    worker_pid: int | None = None
    #: What the file holds now (on ``"added"``): ``househelper plan --json``'s dict.
    planned: dict[str, Any] | None = None

    def line(self) -> str:
        """The line ``plan_slices`` prints for this step when no ``progress`` is given."""
        if self.event == "started":
            return f"househelper: planning slices in {self.tasks} Ray tasks"
        if self.event == "task":
            return f"househelper: {self.tasks_done}/{self.tasks} tasks done, {self.slices:,} slices, {self.seconds:.1f} s"
        added = self.planned or {}
        return (
            f"househelper: {added.get('phases_added', 0)} phases added after {self.seconds:.1f} s; "
            f"the file holds {added.get('phases', 0)} phases"
        )


@dataclass(frozen=True)
class _SlicesResult:
    """What a slices task sends back: its copy of the policy file with its slices."""

    data: bytes
    pid: int
    planned: int


def _plan_task(policy: bytes, slices: list[tuple[int, int]], run: int | None, max_memory: int | None) -> _SlicesResult:
    """A Ray task: plans ``slices`` into a copy of the policy file (its bytes, from the
    object store, so that no folder need be shared with the driver) and returns the
    copy's bytes."""
    with tempfile.TemporaryDirectory(prefix="househelper-slices-") as tmp:
        copy = Path(tmp, "policy.sqlite")
        copy.write_bytes(policy)
        done = _native.plan_slices(copy, slices=slices, run=run, max_memory=max_memory)
        return _SlicesResult(copy.read_bytes(), os.getpid(), done["phases_planned"])


def _slice_tasks(slices: list[tuple[int, int]], tasks: int) -> list[list[tuple[int, int]]]:
    """``slices`` in at most ``tasks`` groups of whole humans (a human's slices share its
    held phase, planned once in the task that has them), of nearly equal numbers of
    slices, in order."""
    humans: dict[int, list[tuple[int, int]]] = {}
    for pair in slices:
        humans.setdefault(pair[0], []).append(pair)
    groups: list[list[tuple[int, int]]] = []
    per = len(slices) / max(1, min(tasks, len(humans)))
    for mine in humans.values():
        if not groups or (len(groups[-1]) >= per and len(groups) < tasks):
            groups.append([])
        groups[-1].extend(mine)
    return groups


def plan_slices(
    path: str | os.PathLike[str],
    *,
    humans: list[Any] | None = None,
    balls: list[Any] | None = None,
    run: int | None = None,
    workers: int | None = None,
    address: str | None = None,
    tasks: int | None = None,
    max_memory: int | None = None,
    max_retries: int = 3,
    object_store_memory: int | None = None,
    progress: Callable[[SliceProgress], None] | None = None,
    quiet: bool = False,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> dict[str, Any]:
    """Plans the (human, ball) slices of the policy planned on demand at ``path`` as
    ``househelper.plan_slices`` does (the same ``humans``, ``balls``, ``run`` and
    ``max_memory``, a task's slice cache), spread over Ray: the slices split into
    ``tasks`` groups of whole humans (default: 4 a worker), each planned in a Ray task
    into a copy of the file, at most ``workers`` at once (default: this machine's cores,
    or the cluster's CPUs); the copies come back to this process and their slices are
    added to ``path`` (``househelper.add_slices``). The file is the one
    ``househelper.plan_slices`` writes for the same slices, its ``created_at`` aside.
    Returns its dict (``househelper plan --json``'s). A task whose worker dies is tried
    again, up to ``max_retries`` times; ``progress`` is called with a ``SliceProgress``
    at the start, after each task and after the file is written (without it a line is
    printed to standard error for each, unless ``quiet``).

    The file and the cells are checked before Ray starts (``SituationError``,
    ``PolicyFileError``, ``FileNotFoundError``), and Ray is as ``ray_session`` has it (a
    local Ray on the loopback alone). Without Ray installed, raises ``RayExtraError``."""
    _need("ray", "distributed.plan_slices()")
    import ray

    for name, value in (("workers", workers), ("tasks", tasks)):
        if value is not None and (not _is_whole(value) or value < 1):
            raise ValueError(f"{name} `{value!r}` must be a whole number of at least 1")
    if not _is_whole(max_retries) or max_retries < 0:
        raise ValueError(f"max_retries `{max_retries!r}` must be a whole number of at least 0")
    if max_memory is not None and not _is_bytes(max_memory):
        raise ValueError(f"max_memory `{max_memory!r}` must be a whole number of bytes")
    _check_connect_timeout(connect_timeout)
    wanted = _native.slices_of(path, humans=humans, balls=balls)
    # The run is checked before Ray starts too: a plan of no slice reads it and writes nothing.
    _native.plan_slices(path, slices=[], run=run)
    report = progress if progress is not None else (_ignore if quiet else _print)
    address = None if address == "local" else address
    local = address is None and not ray.is_initialized()
    if local and workers is None:
        workers = os.cpu_count() or 1
    with ray_session(address, workers if local else None, object_store_memory, quiet, connect_timeout):
        if workers is None:
            workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        groups = _slice_tasks(wanted, tasks if tasks is not None else PARTS_PER_WORKER * workers)
        report(SliceProgress("started", 0, len(groups), 0, 0.0))
        clock = time.perf_counter()
        policy = ray.put(Path(path).read_bytes())
        task = ray.remote(_plan_task).options(max_retries=max_retries, num_cpus=1, name="househelper slices")
        waiting = list(reversed(groups))
        running: dict[Any, list[tuple[int, int]]] = {}
        done = 0
        slices = 0
        phases_planned = 0
        folder = Path(path).resolve().parent
        try:
            with tempfile.TemporaryDirectory(prefix=".househelper-slices-", dir=folder) as tmp:
                copies: list[Path] = []
                while waiting or running:
                    while waiting and len(running) < workers:
                        group = waiting.pop()
                        running[task.remote(policy, group, run, max_memory)] = group
                    [ref], _ = ray.wait(list(running), num_returns=1)
                    group = running.pop(ref)
                    try:
                        result: _SlicesResult = ray.get(ref)
                    except ray.exceptions.RayTaskError as e:
                        raise (e.cause if isinstance(e.cause, Exception) else e) from None
                    copy = Path(tmp, f"slices-{len(copies):04d}.sqlite")
                    copy.write_bytes(result.data)
                    copies.append(copy)
                    phases_planned += result.planned
                    done, slices = done + 1, slices + len(group)
                    report(SliceProgress("task", done, len(groups), slices, time.perf_counter() - clock, result.pid))
                planned = _native.add_slices(path, copies, run=run)
        finally:
            for ref in running:
                ray.cancel(ref, force=True)
        # As one plan counts them: the phases asked for (each slice's, and each human's
        # held phase) that the file held before.
        asked = len(set(wanted)) + len({human for human, _ in wanted})
        planned["slices"], planned["phases_present"] = len(wanted), asked - planned["phases_added"]
        planned["phases_planned"] = phases_planned
        report(SliceProgress("added", done, len(groups), slices, time.perf_counter() - clock, planned=planned))
        return planned
