"""Concurrency: many Python threads on one ``Policy`` give one thread's answers, and
``train`` lets other Python threads run while it learns."""

from __future__ import annotations

import _thread
import signal
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import househelper as hh


def live_rows(house: hh.House, n: int, seed: int) -> np.ndarray:
    """``n`` random live situations as ``(N, 8)`` rows (ball ``-1, -1`` when held)."""
    rng = np.random.default_rng(seed)
    env = hh.Simulator(house, seed=seed)
    rows = []
    for _ in range(n):
        env.reset()
        s = env.situation()
        ball = (-1, -1) if s["ball"] is None or rng.random() < 0.3 else s["ball"]
        rows.append([*s["robot"], *s["obstacle"], *s["human"], *ball])
    return np.array(rows, dtype=np.int64)


def test_many_threads_on_one_policy_answer_as_one_thread(policy: hh.Policy) -> None:
    rows = live_rows(policy.house, 4000, seed=3)
    expect_batch = policy.best_actions(rows).tolist()

    def one(r: np.ndarray) -> int:
        ball = None if r[6] == -1 else (int(r[6]), int(r[7]))
        return int(policy.best_action((int(r[0]), int(r[1])), (int(r[2]), int(r[3])), (int(r[4]), int(r[5])), ball))

    expect_single = [one(r) for r in rows]
    assert expect_single == expect_batch

    def worker(k: int) -> tuple[list[int], list[int]]:
        part = rows[k::8]
        return [one(r) for r in part], policy.best_actions(rows).tolist()

    with ThreadPoolExecutor(max_workers=8) as pool:
        results = list(pool.map(worker, range(8)))
    for k, (single, batch) in enumerate(results):
        assert single == expect_single[k::8], f"thread {k}: best_action differs"
        assert batch == expect_batch, f"thread {k}: best_actions differs"


#: Episodes of the training that another thread interrupts: seconds of work, never
#: done before the interrupt when the GIL is released (it comes after some
#: milliseconds), and done, the test failed, when it is held.
LONG_TRAINING = 20_000_000


def test_train_lets_other_threads_run() -> None:
    """Another Python thread runs while ``train`` works: it counts 20 of its own ticks
    (1 ms sleeps) while the main thread is inside the call, then interrupts the
    training as Ctrl-C would. With the GIL held through the training it could tick at
    most about once at the call's edges, never 20 times inside: the training would
    run to its end and return instead of raising. No clock is read."""
    inside = threading.Event()
    stop = threading.Event()
    ticks = 0

    def tick() -> None:
        nonlocal ticks
        while not stop.is_set():
            if not inside.wait(timeout=0.05):
                continue
            while inside.is_set() and ticks < 20:
                time.sleep(0.001)
                ticks += inside.is_set()
            if ticks == 20:
                _thread.interrupt_main()
                return

    ticker = threading.Thread(target=tick)
    # Python's own Ctrl-C handler, whatever an earlier test left (Ray Tune installs its
    # own, which would swallow the interrupt).
    handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    ticker.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            inside.set()
            try:
                hh.train(LONG_TRAINING, 1, seed=5, eval_episodes=100)
            finally:
                inside.clear()
    finally:
        stop.set()
        ticker.join()
        signal.signal(signal.SIGINT, handler)
    assert ticks == 20, f"the other thread ticked {ticks} times inside train"
