#!/usr/bin/env python3
"""Speed of the Python lookups (a benchmark, not a test): one ``best_action`` call (its
positions as tuples, as numpy row slices, as tuples of numpy integers, and a
situation dict as keywords), one ``act`` call on an observation, ``best_actions`` on
1,000,000 rows and ``Policy.load`` of a full default-house policy.

    python python/benches/lookups.py --policy policy.sqlite     # a file from `househelper train --episodes 5e6`
    python python/benches/lookups.py --train /tmp/x.sqlite      # train one first (5e6 episodes, ~10 s)

Targets: best_action at most 1 us, best_actions at least 10 M lookups/s,
Policy.load under 1 s. The machine's load average is printed with the figures: other
work on the machine slows every one of them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import timeit

import numpy as np

import househelper as hh


def random_situations(house: hh.House, n: int, seed: int = 1) -> np.ndarray:
    """``n`` random live situations as an ``(n, 8)`` int64 batch (ball held 1 in 44)."""
    rng = np.random.default_rng(seed)
    free = np.array(house.free_cells, dtype=np.int64)
    balls = np.array(house.ball_cells, dtype=np.int64)
    out = np.empty((0, 8), dtype=np.int64)
    while len(out) < n:
        m = 2 * n
        r, o, h = (free[rng.integers(len(free), size=m)] for _ in range(3))
        b = balls[rng.integers(len(balls), size=m)]
        held = rng.integers(len(balls) + 1, size=m) == 0
        b[held] = -1
        same = lambda a, c: (a == c).all(axis=1)  # noqa: E731
        ok = ~same(r, o) & ~same(r, h) & ~same(o, h) & (held | (~same(b, r) & ~same(b, h)))
        out = np.concatenate([out, np.hstack([r, o, h, b])[ok]])
    return out[:n]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--policy", help="a policy file of the default house")
    group.add_argument("--train", metavar="OUT", help="train 5e6 episodes into OUT first (replaces it)")
    parser.add_argument("--rows", type=int, default=1_000_000)
    args = parser.parse_args()
    path = args.policy
    if args.train:
        t = time.perf_counter()
        hh.train(5e6, out=args.train, force=True)
        print(f"trained 5e6 episodes and wrote {args.train} in {time.perf_counter() - t:.1f} s")
        path = args.train

    print(f"load average before: {os.getloadavg()[0]:.2f}")
    loads = []
    for _ in range(5):
        t = time.perf_counter()
        policy = hh.Policy.load(path)
        loads.append(time.perf_counter() - t)
    print(
        f"Policy.load: min {min(loads):.3f} s, median {statistics.median(loads):.3f} s "
        f"({policy.visited_states:,} stored states, {policy.house.state_count:,} dense)"
    )

    calls = 200_000
    house = policy.house
    row = np.array([[0, 0, 5, 1, 4, 4, 8, 4]], dtype=np.int64)
    env = {
        "p": policy,
        "r": (0, 0),
        "o": (5, 1),
        "h": (4, 4),
        "b": (8, 4),
        # Positions as a camera's integer array gives them: row slices.
        "nr": row[0, 0:2],
        "no": row[0, 2:4],
        "nh": row[0, 4:6],
        "nb": row[0, 6:8],
        "ir": tuple(np.int64(v) for v in (0, 0)),
        "io": tuple(np.int64(v) for v in (5, 1)),
        "ih": tuple(np.int64(v) for v in (4, 4)),
        "ib": tuple(np.int64(v) for v in (8, 4)),
        "s": house.decode(house.encode((0, 0), (5, 1), (4, 4), (8, 4))),
        "state": house.encode((0, 0), (5, 1), (4, 4), (8, 4)),
    }
    cases = [
        ("best_action(robot=, obstacle=, human=, ball=)", "p.best_action(robot=r, obstacle=o, human=h, ball=b)"),
        ("best_action(r, o, h, b) positional", "p.best_action(r, o, h, b)"),
        ("best_action(**situation) (a dict of House.decode)", "p.best_action(**s)"),
        ("best_action of numpy row slices arr[0, 0:2]", "p.best_action(nr, no, nh, nb)"),
        ("best_action of tuples of numpy int64", "p.best_action(ir, io, ih, ib)"),
        ("q_values(r, o, h, b)", "p.q_values(r, o, h, b)"),
        ("act(observation)", "p.act(state)"),
    ]
    for label, stmt in cases:
        runs = timeit.repeat(stmt, globals=env, number=calls, repeat=5)
        print(f"{label}: {min(runs) / calls * 1e9:.0f} ns per call (best of 5 x {calls:,})")

    batch = random_situations(policy.house, args.rows)
    policy.best_actions(batch[:1000])
    times = []
    for _ in range(5):
        t = time.perf_counter()
        policy.best_actions(batch)
        times.append(time.perf_counter() - t)
    best = min(times)
    print(
        f"best_actions on {args.rows:,} rows: {best * 1e3:.1f} ms, {args.rows / best / 1e6:.1f} M lookups/s "
        f"(best of 5; median {args.rows / statistics.median(times) / 1e6:.1f} M/s)"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
