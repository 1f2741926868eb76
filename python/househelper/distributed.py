"""Training spread over Ray: the humans split into parts, each part trained by the native
trainer in a Ray task, and the parts merged into one policy file, the same bits as one
process (``pip install ./python[ray]``)."""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import _native

if TYPE_CHECKING:
    import ray

__all__ = ["Part", "Progress", "RaySession", "plan_parts", "ray_session", "train"]

#: Parts per worker when ``parts`` is not given: a few, so that a slow or retried part
#: holds up little, each small in memory.
PARTS_PER_WORKER = 4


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
) -> Iterator[RaySession]:
    """Ray for the length of the ``with``: the one this process is already connected to
    (left running), else a new local Ray of ``num_cpus`` CPUs when ``address`` is
    ``None`` (on this machine's loopback address, no dashboard, shut down at the end),
    else the cluster at ``address`` (``"auto"``, ``"HOST:PORT"`` or ``"ray://HOST:PORT"``,
    disconnected at the end). Ray's usage statistics are off unless
    ``RAY_USAGE_STATS_ENABLED`` says otherwise. ``quiet`` keeps Ray's own messages to
    warnings and errors and, in a Ray it starts, leaves its workers' output in Ray's
    logs instead of printing it here."""
    import ray

    if ray.is_initialized():
        yield RaySession(started=False, seconds=0.0)
        return
    # Set before Ray starts: a local Ray and its workers then send nothing off this machine.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    level = logging.WARNING if quiet else logging.INFO
    clock = time.perf_counter()
    if address is None:
        ray.init(
            address="local",
            num_cpus=num_cpus,
            object_store_memory=object_store_memory,
            include_dashboard=False,
            logging_level=level,
            log_to_driver=not quiet,
            _node_ip_address="127.0.0.1",
        )
    else:
        ray.init(address=address, logging_level=level)
    try:
        yield RaySession(started=address is None, seconds=time.perf_counter() - clock)
    finally:
        ray.shutdown()


def plan_parts(
    house: _native.House | None = None,
    workers: int = 1,
    parts: int | None = None,
    seeds: int = 1,
    learner: str = "q",
    max_memory: int | None = None,
) -> list[Part]:
    """The parts of a distributed training: ``parts`` contiguous ranges of humans of
    nearly equal size (default ``4 * workers``, more if a part would need more than
    ``max_memory`` bytes, at most one human a part). Raises ``ValueError`` naming the
    bytes when a part cannot fit in ``max_memory``."""
    house = house if house is not None else _native.House.default()
    humans = len(house.free_cells)
    if workers < 1:
        raise ValueError(f"workers `{workers}` must be at least 1")
    if parts is not None and not 1 <= parts <= humans:
        raise ValueError(f"parts `{parts}` must be between 1 and {humans}, the house's humans")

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
    house: _native.House | None = None,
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
    already connected to one); ``"auto"`` or ``"ray://HOST:PORT"`` joins a cluster.
    ``max_memory`` is the bytes one worker may give a part: a part that needs more is
    refused up front (``ValueError`` naming the bytes), and Ray is told each part's
    bytes so that it places it on a node with that much memory free. A part whose
    worker dies is tried again, up to ``max_retries`` times. ``progress`` is called with
    a ``Progress`` at the start, after each part and after the merge; without it, a line
    is printed to standard error for each, unless ``quiet``."""
    import ray

    for name, given in (("experience", experience), ("resume", resume)):
        if given is not None:
            raise ValueError(
                f"distributed.train() spreads the parts of a fresh training; a training with {name}= is "
                "learnt in one piece: use househelper.train()"
            )
    if "humans" in config:
        raise TypeError("distributed.train() spreads every human over its parts: do not give humans=")
    if parts == 1:
        raise ValueError("parts=1 trains the whole table in one task: use househelper.train(), or at least 2 parts")
    if out is None:
        raise TypeError("distributed.train() needs out=, the policy file the parts are merged into")
    # Refused before Ray starts, rather than after every part is trained.
    if Path(out).exists() and not force:
        raise FileExistsError(f"`{out}` already exists; pass force=True to replace it")
    folder = Path(out).resolve().parent
    if not folder.is_dir():
        raise FileNotFoundError(f"output folder `{folder}` does not exist")
    plan_house = house if house is not None else _native.House.default()
    plan_seeds = 1 if seeds is None else seeds
    learner = str(config.get("learner", "q"))
    threads = 1 if threads is None else threads
    local = address is None and not ray.is_initialized()
    if local and workers is None:
        workers = os.cpu_count() or 1
    plan = None if workers is None else plan_parts(plan_house, workers, parts, plan_seeds, learner, max_memory)

    report = progress if progress is not None else (_ignore if quiet else _print)
    options: dict[str, Any] = {
        "seed": seed,
        "house": house,
        "threads": threads,
        "eval_episodes": eval_episodes,
        "max_memory": max_memory,
        **config,
    }
    with ray_session(address, workers if local else None, object_store_memory, quiet) as session:
        if workers is None:
            workers = max(1, int(ray.cluster_resources().get("CPU", 1) // threads))
        if plan is None:
            plan = plan_parts(plan_house, workers, parts, plan_seeds, learner, max_memory)
        _check_nodes_fit(plan)
        report(Progress("started", 0, len(plan), 0, 0.0, session.seconds))
        task = ray.remote(_train_part)
        parts_of = len(plan)

        def submit(part: Part) -> ray.ObjectRef[_PartResult]:
            # Ray places the task where its bytes fit, and runs it again if its worker dies.
            return task.options(
                max_retries=max_retries,
                num_cpus=threads,
                memory=max(part.bytes, 1),
                name=f"househelper part {part.index + 1}/{parts_of}",
            ).remote(episodes, seeds, part.humans, options)

        clock = time.perf_counter()
        # The parts wait beside `out`, so that no other disk need hold them.
        with tempfile.TemporaryDirectory(prefix=".househelper-parts-", dir=folder) as tmp:
            paths = _run_parts(plan, workers, Path(tmp), clock, session.seconds, report, submit)
            trained = _native.merge(paths, out, force=force)
        seconds = time.perf_counter() - clock
        report(Progress("merged", parts_of, parts_of, _episodes(trained), seconds, session.seconds, path=trained.path))
        return trained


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


def _print(step: Progress) -> None:
    print(step.line(), file=sys.stderr, flush=True)


def _ignore(step: Progress) -> None:
    pass
