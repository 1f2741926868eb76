"""Concurrency: many Python threads on one ``Policy`` give one thread's answers, and
``train`` lets other Python threads run while it learns."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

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


def test_train_lets_other_threads_run() -> None:
    ticks = 0
    done = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not done.is_set():
            ticks += 1
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    try:
        before = ticks
        start = time.perf_counter()
        training = hh.train(1_000_000, 1, seed=5, eval_episodes=100)
        seconds = time.perf_counter() - start
        during = ticks - before
    finally:
        done.set()
        counter.join()
    assert len(training) == 1
    # The other thread woke about once a millisecond throughout: with the GIL held it
    # would not have run at all until train returned.
    assert seconds > 0.05, "training long enough to tell"
    assert during >= 20, f"the other thread ran {during} times in {seconds:.2f} s of training"
