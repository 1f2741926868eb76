"""Settings sweeps with Ray Tune: one trial per (settings, seed), each the native
trainer in chunks reporting its learning curve, and ``python -m househelper.sweep
CONFIG.toml`` to run one from a file and write its results table and best policy file
(``pip install ./python[ray]``)."""

from __future__ import annotations

import argparse
import csv
import functools
import itertools
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import _native
from .._house import HouseLike, house_arg
from ..distributed import CONNECT_TIMEOUT, _check_training, _need, ray_session

if TYPE_CHECKING:
    from ray.tune import ResultGrid
    from ray.tune.schedulers import TrialScheduler

__all__ = [
    "POLICY_FILE",
    "STATUSES",
    "SWEEP_FILE",
    "TABLE_COLUMNS",
    "TRIAL_FILE",
    "draw_settings",
    "main",
    "sweep",
    "write_table",
]

#: The name of the policy file in each trial's checkpoint folder.
POLICY_FILE = "policy.sqlite"
#: Beside it, the trial's episodes and seconds so far (JSON).
TRIAL_FILE = "trial.json"
#: In the sweep's folder (``storage_path / name``), what the sweep was given (JSON),
#: which a resumed sweep must be given again.
SWEEP_FILE = "househelper-sweep.json"
#: A trial's ``status`` in the table: all its episodes trained, stopped by the scheduler
#: before its last chunk, failed, or not done when the sweep was stopped (it resumes).
STATUSES = ("finished", "stopped_early", "error", "unfinished")

#: The results table's columns after the settings' own (one column per swept setting,
#: by name, before these).
TABLE_COLUMNS = [
    "variant",
    "seed",
    "episodes",
    "greedy_success",
    "greedy_collision",
    "exact_success",
    "steps",
    "seconds",
    "status",
    "stopped_early",
    "policy",
    "error",
]


def sweep(
    param_space: Mapping[str, Any],
    episodes: float,
    seeds: int | Sequence[int] = 1,
    *,
    address: str | None = None,
    scheduler: TrialScheduler | None = None,
    house: HouseLike | None = None,
    chunks: int = 10,
    eval_episodes: float | None = None,
    num_samples: int = 1,
    sample_seed: int | None = None,
    max_concurrent_trials: int | None = None,
    workers: int | None = None,
    storage_path: str | os.PathLike[str] | None = None,
    name: str = "househelper-sweep",
    exact: bool | None = None,
    max_failures: int = 0,
    object_store_memory: int | None = None,
    quiet: bool = False,
    resume: bool = False,
    force: bool = False,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> ResultGrid:
    """Runs one Ray Tune trial per (settings, seed) and returns Tune's ``ResultGrid``.

    ``param_space`` maps settings keywords of ``househelper.train`` (``alpha``,
    ``exploration``, ``max_steps``, ...) to values or Tune search spaces
    (``tune.grid_search``, or a sampled domain: ``tune.choice``, ``tune.uniform``,
    ``tune.loguniform``, ``tune.randint``, ...). Its settings are drawn first, as Tune
    would (every grid point, ``num_samples`` times, each sampled domain drawn anew,
    from ``sample_seed``'s generator), and each drawn setting is then trained once per
    seed of ``seeds`` (master seeds, or a count ``n`` for seeds ``1..n``), so that
    every seed of a setting trains the same values. A trial's config is its settings,
    ``seed`` and ``variant``, the index of its settings.

    A trial trains one run of ``episodes`` episodes on ``house`` (a ``House`` or a
    layout file's path; the default house when ``None``) in ``chunks`` chunks
    (the first fresh, each next one resuming the trial's policy file, the same bits as
    one go) and reports after each chunk, under ``training_iteration``: ``success`` and
    ``collision``, the rates of the latest block of its learning curve (the metric
    Tune and ``scheduler`` rank by, ``mode="max"``: give the scheduler no metric of its
    own), ``greedy_success`` and ``greedy_collision``, the greedy evaluation of the
    file so far (``eval_episodes`` episodes), ``episodes``, ``steps`` and ``seconds``
    so far, ``finished`` (whether all its episodes are done), and after the last chunk
    ``exact_success`` from ``househelper eval`` (``exact=None``: when that command
    line is found, in ``HOUSEHELPER_BIN`` or on ``PATH``; ``True``: required;
    ``False``: never).

    Each trial asks Tune for 1 CPU and its training's bytes of memory. Its policy file
    is its checkpoint (``POLICY_FILE`` in ``Result.checkpoint``'s folder, the latest
    kept); a trial that fails is restarted from it up to ``max_failures`` times. Tune's
    files go under ``storage_path`` (default: a new temporary folder, kept; on a
    cluster, a folder every node sees). Ray: as ``distributed.ray_session``
    (``address=None`` starts a local Ray of ``workers`` CPUs, default this machine's
    cores, on the loopback address alone; a cluster must answer within
    ``connect_timeout`` seconds).

    The sweep's folder is ``storage_path / name``; an existing one is refused unless
    ``resume`` or ``force``. A sweep stopped before its end (Ctrl-C: Tune then saves
    its state and returns the grid, with the trials not done in it) continues with
    ``resume=True`` and the same arguments, through Tune's own restore: its finished,
    stopped and failed trials are kept, the trials it was training continue from their
    last checkpoint (the same bits as one go) and the others start. Tune's saved state
    is unpickled, so resume only a folder that no one else can write to. ``force=True``
    deletes the sweep's folder and starts over. Trials reuse their worker processes
    (Tune's ``reuse_actors``). What every trial shares (``episodes``,
    ``eval_episodes``, ``house``, ``seeds``) is checked by the trainer before Ray
    starts; a swept setting it refuses fails its own trial (an ``error`` row). Without
    Ray Tune installed, raises ``RayExtraError``."""
    _need("ray.tune", "sweep()")
    from ray import tune

    if not isinstance(chunks, int) or isinstance(chunks, bool) or chunks < 1:
        raise ValueError(f"chunks `{chunks!r}` must be a whole number of at least 1")
    seed_list = list(range(1, seeds + 1)) if isinstance(seeds, int) else [int(s) for s in seeds]
    if not seed_list:
        raise ValueError("seeds must name at least one seed")
    for reserved in ("seed", "variant"):
        if reserved in param_space:
            raise ValueError(f"param_space may not set `{reserved}`: give the seeds as seeds=...")
    if resume and force:
        raise ValueError("resume=True continues a sweep and force=True deletes it: give one of them")
    if resume and storage_path is None:
        raise ValueError("resume=True needs storage_path=, the folder that holds the sweep to resume")
    variants = draw_settings(param_space, num_samples, sample_seed)
    house = house_arg(house)
    # The trainer's own checks of what every trial shares: episodes, evaluation
    # episodes, house and seeds (a swept setting it refuses fails its own trial).
    for seed in seed_list:
        _check_training(int(episodes), 1, "0", {"seed": seed, "house": house, "threads": 1, "eval_episodes": eval_episodes})
    cli = _command_line(exact)
    storage = Path(storage_path) if storage_path is not None else Path(tempfile.mkdtemp(prefix="househelper-sweep-"))
    storage = storage.resolve()
    experiment = storage / name
    given = {
        "episodes": int(episodes),
        "seeds": seed_list,
        "chunks": chunks,
        "eval_episodes": eval_episodes,
        "exact": cli is not None,
        "num_samples": num_samples,
        "sample_seed": sample_seed,
        "house": house.to_toml(),
        # Settings drawn afresh (no sample_seed) differ from run to run: the resumed
        # sweep trains the settings Tune saved.
        "settings": variants if sample_seed is not None or not _sampled(param_space) else None,
    }
    if resume:
        _check_resumable(experiment, given)
    elif experiment.exists():
        if not force:
            raise FileExistsError(
                f"`{experiment}` already holds a sweep; pass resume=True to continue it or force=True to start over"
            )
        _delete_sweep(experiment)
    storage.mkdir(parents=True, exist_ok=True)
    memory = max(_native.training_bytes(house, None, 1, str(v.get("learner", _native.DEFAULT_LEARNER))) for v in variants)
    trainable = tune.with_resources(
        tune.with_parameters(
            _trial,
            episodes=int(episodes),
            house=house,
            chunks=chunks,
            eval_episodes=eval_episodes,
            cli=cli,
        ),
        {"cpu": 1, "memory": memory},
    )
    # Grid over (settings, seed); each setting's value read from its drawn variant.
    space: dict[str, Any] = {
        "variant": tune.grid_search(list(range(len(variants)))),
        "seed": tune.grid_search(seed_list),
    }
    for key in dict.fromkeys(k for v in variants for k in v):
        space[key] = tune.sample_from(functools.partial(_setting_of, variants, key))
    if quiet:
        # Tune warns when saving checkpoints (each a trial's policy file) takes seconds.
        os.environ.setdefault("TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S", "0")
    with ray_session(address, workers or os.cpu_count(), object_store_memory, quiet, connect_timeout):
        if resume:
            tuner = tune.Tuner.restore(str(experiment), trainable, resume_unfinished=True, resume_errored=False)
        else:
            tuner = tune.Tuner(
                trainable,
                param_space=space,
                tune_config=tune.TuneConfig(
                    metric="success",
                    mode="max",
                    scheduler=scheduler,
                    max_concurrent_trials=max_concurrent_trials,
                    reuse_actors=True,
                ),
                run_config=tune.RunConfig(
                    name=name,
                    storage_path=str(storage),
                    verbose=0 if quiet else 1,
                    checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
                    failure_config=tune.FailureConfig(max_failures=max_failures),
                ),
            )
            experiment.mkdir(parents=True, exist_ok=True)
            Path(experiment, SWEEP_FILE).write_text(json.dumps(given, indent=1, sort_keys=True, default=_plain) + "\n")
        return tuner.fit()


def _sampled(param_space: Mapping[str, Any]) -> bool:
    """Whether ``param_space`` has a sampled domain (``tune.choice``, ...)."""
    from ray.tune.search.sample import Domain

    return any(isinstance(v, Domain) for v in param_space.values())


def _check_resumable(experiment: Path, given: dict[str, Any]) -> None:
    """Refuses to resume a folder that holds no stopped sweep of these arguments."""
    from ray import tune

    saved_file = experiment / SWEEP_FILE
    if not saved_file.is_file() or not tune.Tuner.can_restore(str(experiment)):
        raise FileNotFoundError(f"`{experiment}` holds no sweep to resume")
    saved = json.loads(saved_file.read_text())
    # JSON's own spelling of what was given (tuples as lists, ...), to compare with.
    now = json.loads(json.dumps(given, default=_plain))
    differ = [k for k in sorted(now) if k != "settings" and saved.get(k) != now[k]]
    if saved.get("settings") is not None and now["settings"] is not None and saved["settings"] != now["settings"]:
        differ.append("settings")
    if differ:
        raise ValueError(
            f"the sweep in `{experiment}` was given other {', '.join(differ)}: resume it with the arguments it was "
            "started with"
        )


def _plain(value: Any) -> Any:
    """A numpy number (a drawn setting) as the Python number JSON writes."""
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"{value!r} is not a JSON value")


def _delete_sweep(experiment: Path) -> None:
    """Deletes a sweep's folder, only if it is one (Tune's state or ``SWEEP_FILE`` in it)."""
    from ray import tune

    if not (experiment / SWEEP_FILE).is_file() and not tune.Tuner.can_restore(str(experiment)):
        raise FileExistsError(f"`{experiment}` exists and is not a sweep's folder: it is not deleted")
    shutil.rmtree(experiment)


def _setting_of(variants: list[dict[str, Any]], key: str, spec: Any) -> Any:
    """Setting ``key`` of the trial's variant, as Tune's ``sample_from`` resolves it."""
    return variants[spec.config.variant].get(key)


def draw_settings(
    param_space: Mapping[str, Any], num_samples: int = 1, sample_seed: int | None = None
) -> list[dict[str, Any]]:
    """The settings a sweep trains, as Tune's basic search draws them: for each of
    ``num_samples`` samples, every point of the grid (``tune.grid_search`` values, the
    last key varying fastest), with each sampled domain (``tune.choice``, ...) drawn
    anew from a generator seeded with ``sample_seed`` (fresh entropy when ``None``);
    plain values as they are."""
    _need("ray.tune", "draw_settings()")
    import numpy as np
    from ray.tune.search.sample import Domain

    if num_samples < 1:
        raise ValueError(f"num_samples `{num_samples}` must be at least 1")
    grids = {k: list(v["grid_search"]) for k, v in param_space.items() if isinstance(v, dict) and set(v) == {"grid_search"}}
    rng = np.random.default_rng(sample_seed)
    drawn = []
    for _ in range(num_samples):
        for point in itertools.product(*grids.values()):
            chosen = dict(zip(grids, point))
            drawn.append(
                {
                    k: chosen[k] if k in grids else v.sample(random_state=rng) if isinstance(v, Domain) else v
                    for k, v in param_space.items()
                }
            )
    return drawn


def _trial(
    config: dict[str, Any],
    *,
    episodes: int,
    house: _native.House,
    chunks: int,
    eval_episodes: float | None,
    cli: str | None,
) -> None:
    """One Tune trial: trains the configuration's run in chunks of whole blocks, each
    chunk's policy file reported to Tune as the trial's checkpoint (which Tune keeps
    under its storage path, from whichever node); a trial Tune restarts continues its
    last checkpoint, the same bits as one go."""
    from ray import tune

    settings = dict(config)
    seed = int(settings.pop("seed"))
    settings.pop("variant", None)
    block = int(settings.get("block", 10_000))
    # Epsilon falls over 80% of the whole training's episodes unless set, not of the
    # first chunk's: the trial is then the same bits as `househelper train` in one go.
    if settings.get("epsilon_episodes") is None:
        settings["epsilon_episodes"] = max(episodes * 4 // 5, 1)
    # Whole blocks a chunk, so that the latest block reported is never a partial one.
    chunk = max(block, math.ceil(episodes / chunks / block) * block)
    with tempfile.TemporaryDirectory(prefix="househelper-trial-") as work:
        path = Path(work, POLICY_FILE)
        progress = Path(work, TRIAL_FILE)
        done, seconds = 0, 0.0
        restored = tune.get_checkpoint()
        if restored is not None:
            with restored.as_directory() as folder:
                shutil.copyfile(Path(folder, POLICY_FILE), path)
                shutil.copyfile(Path(folder, TRIAL_FILE), progress)
            state = json.loads(progress.read_text())
            done, seconds = int(state["episodes"]), float(state["seconds"])
        while done < episodes:
            n = min(chunk, episodes - done)
            clock = time.perf_counter()
            if done == 0:
                trained = _native.train(
                    n, 1, seed=seed, house=house, threads=1, eval_episodes=eval_episodes, out=path, force=True, **settings
                )
            else:
                trained = _native.train(n, resume=path, threads=1, eval_episodes=eval_episodes)
            seconds += time.perf_counter() - clock
            done += n
            run = trained.default
            curves = run.curves
            metrics: dict[str, Any] = {
                "episodes": done,
                "steps": run.steps,
                "seconds": seconds,
                "success": float(curves.success_rate[-1]),
                "collision": float(curves.collision_rate[-1]),
                "greedy_success": run.evaluation["success"],
                "greedy_collision": run.evaluation["collision"],
                "finished": done >= episodes,
            }
            if done >= episodes and cli is not None:
                metrics["exact_success"] = _exact_success(cli, path, str(trained.config.get("start", "uniform")))
            progress.write_text(json.dumps({"episodes": done, "seconds": seconds}))
            tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(work))


def _command_line(exact: bool | None) -> str | None:
    """The ``househelper`` command line for the exact evaluation, as ``exact`` asks."""
    if exact is False:
        return None
    found = os.environ.get("HOUSEHELPER_BIN") or shutil.which("househelper")
    if found is None and exact:
        raise FileNotFoundError(
            "exact=True needs the `househelper` command line (`cargo install --path .`) on PATH or in HOUSEHELPER_BIN"
        )
    return found


def _exact_success(cli: str, path: Path, start: str) -> float:
    """The exact success probability of a policy file's default run, from ``househelper
    eval`` (its dynamic programming; one sampled episode, which is not used)."""
    done = subprocess.run(
        [cli, "eval", str(path), "--json", "--episodes", "1", "--start", start],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"`househelper eval {path}` failed: {done.stderr.strip()}")
    return float(json.loads(done.stdout)["exact_success"])


def write_table(results: ResultGrid, path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Writes ``results`` as a CSV table, one row a trial (by ``variant``, then
    ``seed``): its swept settings (one column each), then ``TABLE_COLUMNS``: the figures of the trial's
    latest checkpoint (of its last report when it has none), ``status`` (one of
    ``STATUSES``: ``finished``, all its episodes trained; ``stopped_early``, stopped by
    the scheduler before its last chunk; ``error``; ``unfinished``, not done when the
    sweep was stopped), ``stopped_early`` (whether that is its status), ``policy`` its
    checkpoint's policy file, the one the figures are of, and ``error`` its error's type
    and first line; returns the rows."""
    rows: list[dict[str, Any]] = []
    saved = _saved_trials(results)
    for i in range(len(results)):
        result = results[i]
        trial = saved.get(str(result.path)) if saved is not None else None
        config = dict(result.config or (trial.config if trial is not None else None) or {})
        checkpoint, metrics = result.checkpoint, result.metrics or {}
        for kept, kept_metrics in result.best_checkpoints or []:
            if checkpoint is not None and kept.path == checkpoint.path:
                metrics = kept_metrics
        if result.error:
            status = "error"
        elif metrics.get("finished", False):
            status = "finished"
        elif (trial.status if trial is not None else "TERMINATED") == "TERMINATED":
            status = "stopped_early"
        else:
            status = "unfinished"
        rows.append(
            {
                **{k: v for k, v in sorted(config.items()) if k not in ("seed", "variant")},
                "variant": config.get("variant"),
                "seed": config.get("seed"),
                "episodes": metrics.get("episodes"),
                "greedy_success": metrics.get("greedy_success"),
                "greedy_collision": metrics.get("greedy_collision"),
                "exact_success": metrics.get("exact_success"),
                "steps": metrics.get("steps"),
                "seconds": metrics.get("seconds"),
                "status": status,
                "stopped_early": status == "stopped_early",
                "policy": str(Path(checkpoint.path, POLICY_FILE)) if checkpoint else None,
                "error": _first_line(result.error) if result.error else None,
            }
        )
    # By settings, then seed (Tune's own order changes when a sweep is resumed).
    rows.sort(key=lambda r: (r["variant"] is None, r["variant"] or 0, r["seed"] is None, r["seed"] or 0))
    columns = list(dict.fromkeys(k for row in rows for k in row))
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        writer.writerows({k: "" if v is None else v for k, v in row.items()} for row in rows)
    return rows


def _saved_trials(results: ResultGrid) -> dict[str, Any] | None:
    """The trials of ``results`` as Tune saved the sweep's state at its end, by their
    folder: their status there (``TERMINATED``, ``ERROR``; ``PENDING`` or ``RUNNING``
    for a trial a stopped sweep had not done, which the grid itself, once Tune has
    stopped every trial, calls ``TERMINATED`` too) and their config (which the grid
    leaves empty for a trial that never started); ``None`` when the state cannot be
    read."""
    from ray.tune import ExperimentAnalysis

    try:
        analysis = ExperimentAnalysis(results.experiment_path, storage_filesystem=results.filesystem)
    except Exception:  # noqa: BLE001 - Tune's state unreadable: the grid alone is used
        return None
    return {str(trial.path): trial for trial in analysis.trials}


def _first_line(error: BaseException) -> str:
    """The trial's own error, not Ray's wrapper of it: its type and its message's first
    line."""
    cause = getattr(error, "cause", None)
    shown = cause if isinstance(cause, BaseException) else error
    lines = str(shown).strip().splitlines()
    return f"{type(shown).__name__}: {lines[0] if lines else ''}"


def _space(name: str, value: Any) -> Any:
    """A TOML value of ``[params]`` as Tune takes it: ``{grid = [...]}``,
    ``{choice = [...]}``, ``{uniform = [lo, hi]}``, ``{loguniform = [lo, hi]}``,
    ``{randint = [lo, hi]}``, or a plain value (fixed)."""
    from ray import tune

    if not isinstance(value, dict):
        return value
    spaces: dict[str, Callable[[Any], Any]] = {
        "grid": tune.grid_search,
        "choice": tune.choice,
        "uniform": lambda b: tune.uniform(*b),
        "loguniform": lambda b: tune.loguniform(*b),
        "randint": lambda b: tune.randint(*b),
    }
    if len(value) != 1 or next(iter(value)) not in spaces:
        raise ValueError(f"params.{name} must be a value or one of {{{' | '.join(f'{k} = [...]' for k in spaces)}}}")
    [(kind, arg)] = value.items()
    return spaces[kind](arg)


def _scheduler(table: Mapping[str, Any] | None, chunks: int) -> TrialScheduler | None:
    """``[scheduler]``: ``kind = "asha"`` (with ``grace_period``, ``reduction_factor``,
    ``max_t``, in chunks; default ``max_t`` all of them) or ``"fifo"`` (none)."""
    if table is None:
        return None
    from ray.tune.schedulers import ASHAScheduler

    options = dict(table)
    kind = options.pop("kind", "asha")
    if kind == "fifo":
        return None
    if kind != "asha":
        raise ValueError(f"scheduler kind `{kind}` must be one of asha, fifo")
    scheduler = ASHAScheduler(
        time_attr="training_iteration",
        max_t=int(options.pop("max_t", chunks)),
        grace_period=int(options.pop("grace_period", 1)),
        reduction_factor=float(options.pop("reduction_factor", 2)),
    )
    if options:
        unknown = ", ".join(f"`{k}`" for k in sorted(options))
        raise ValueError(f"[scheduler] has unknown key(s) {unknown}: asha takes grace_period, reduction_factor, max_t")
    return scheduler


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m househelper.sweep CONFIG.toml [--force | --resume]``: runs the sweep
    CONFIG describes and writes its results table and its best finished trial's policy
    file (by greedy success). Returns 0 when every trial is done; a sweep stopped before
    its end (Ctrl-C) writes its table with its unfinished trials marked, no best file,
    and returns 130 (``--resume`` continues it); 1 when no trial finished."""
    parser = argparse.ArgumentParser(
        prog="python -m househelper.sweep",
        description="Sweep training settings with Ray Tune; writes a CSV table and the best trial's policy file.",
    )
    parser.add_argument("config", type=Path, help="the sweep's TOML file (see docs/ray.md)")
    again = parser.add_mutually_exclusive_group()
    again.add_argument(
        "--force", action="store_true", help="replace an existing table or best policy file, and start the sweep over"
    )
    again.add_argument(
        "--resume", action="store_true", help="continue the sweep stopped before, keeping its finished trials"
    )
    args = parser.parse_args(argv)
    with open(args.config, "rb") as f:
        config = tomllib.load(f)
    here = args.config.resolve().parent
    known = {
        "episodes", "seeds", "chunks", "eval_episodes", "samples", "sample_seed", "address", "workers", "layout", "storage",
        "table", "best", "exact", "quiet", "params", "scheduler", "max_concurrent_trials", "connect_timeout",
    }  # fmt: skip
    unknown = sorted(set(config) - known)
    if unknown:
        parser.error(f"{args.config}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    if "episodes" not in config:
        parser.error(f"{args.config}: needs `episodes`")
    table = here / config.get("table", "sweep.csv")
    best = here / config.get("best", "best.sqlite")
    if not args.resume:
        for target in (table, best):
            if target.exists() and not args.force:
                parser.error(f"`{target}` already exists; pass --force to replace it (or --resume to continue its sweep)")
    chunks = int(config.get("chunks", 10))
    # Beside CONFIG unless it says otherwise, so that a stopped sweep can be resumed.
    storage = here / config.get("storage", "trials")
    name = "househelper-sweep"
    if not args.resume and not args.force and (storage / name).exists():
        parser.error(f"`{storage / name}` already holds a sweep; pass --resume to continue it or --force to start over")
    if args.resume and not (storage / name / SWEEP_FILE).is_file():
        parser.error(f"`{storage / name}` holds no sweep to resume")
    _need("ray.tune", "python -m househelper.sweep")
    results = sweep(
        {k: _space(k, v) for k, v in config.get("params", {}).items()},
        config["episodes"],
        config.get("seeds", 1),
        address=config.get("address"),
        scheduler=_scheduler(config.get("scheduler"), chunks),
        house=_native.House.from_toml(here / config["layout"]) if "layout" in config else None,
        chunks=chunks,
        eval_episodes=config.get("eval_episodes"),
        num_samples=int(config.get("samples", 1)),
        sample_seed=config.get("sample_seed"),
        max_concurrent_trials=config.get("max_concurrent_trials"),
        workers=config.get("workers"),
        storage_path=storage,
        name=name,
        exact=config.get("exact"),
        quiet=bool(config.get("quiet", False)),
        resume=args.resume,
        force=args.force,
        connect_timeout=float(config.get("connect_timeout", CONNECT_TIMEOUT)),
    )
    rows = write_table(results, table)
    unfinished = [r for r in rows if r["status"] == "unfinished"]
    if unfinished:
        # A best file of an earlier sweep (replaced with --force) is not this one's.
        best.unlink(missing_ok=True)
        print(
            f"sweep stopped: {len(unfinished)} of {len(rows)} trials unfinished (status `unfinished` in {table}); "
            f"no best file written; continue it with: python -m househelper.sweep {args.config} --resume",
            file=sys.stderr,
        )
        return 130
    ranked = [r for r in rows if r["status"] == "finished"]
    if not ranked:
        best.unlink(missing_ok=True)
        print(f"no trial finished; table in {table}", file=sys.stderr)
        return 1
    top = max(ranked, key=lambda r: (r["greedy_success"], -r["greedy_collision"]))
    shutil.copyfile(top["policy"], best)
    print(f"{len(rows)} trials: table in {table}; best (greedy success {top['greedy_success']:.4f}) in {best}")
    print(f"trial folders under {results.experiment_path}")
    return 0

