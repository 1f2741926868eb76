#!/usr/bin/env python3
"""Speed of a policy planned on demand from Python (a benchmark, not a test): the first
``best_action`` in a (human, ball) slice the file lacks (which plans it: its human's
held phase and its fetch phase), and the later ones in planned slices.

    househelper layout --default --refine 4 > r4.toml
    househelper train --learner model --episodes 1000 --eval-episodes 2 --layout r4.toml --out r4.sqlite
    python python/benches/on_demand.py --policy r4.sqlite --slices 5

A house of several obstacles takes them as ``obstacles=[...]``, and one whose obstacles
walk with headings (SPEC §10) a heading each, drawn at random (``headings=[...]``):

    househelper train --learner model --on-demand --episodes 1e5 --eval-episodes 10 \
        --layout crates/core/layouts/two-heading.toml --out two-heading.sqlite
    python python/benches/on_demand.py --policy two-heading.sqlite --slices 5

Targets (issue 23): the first decision in a new slice at most 1 s on the default house
refined by 4, every later one at most 2 us, peak memory at most 1 GB. The load average
is printed with the figures: other work on the machine slows every one of them.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time
import timeit

import numpy as np

import househelper as hh


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", required=True, help="a policy file planned on demand")
    parser.add_argument("--slices", type=int, default=5, help="new slices to time a first decision in")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    clock = time.perf_counter()
    policy = hh.Policy.load(args.policy)
    loaded = time.perf_counter() - clock
    house = policy.house
    assert policy.on_demand, "not a policy planned on demand"
    k = house.obstacles
    free = list(house.free_cells)
    balls = list(house.ball_cells)
    names = [None, "up", "down", "left", "right"]
    rng = np.random.default_rng(args.seed)
    firsts, situations = [], []
    for _ in range(args.slices):
        human, robot, *rest = (free[i] for i in rng.choice(len(free), 3 + k, replace=False))
        obstacles, ball = rest[:k], rest[k]
        ball = balls[rng.integers(len(balls))] if rng.random() < 0.5 else ball
        step = 1
        while ball in (human, robot, *obstacles):
            ball = free[(free.index(human) + step) % len(free)]
            step += 1
        situation = {"robot": robot, "obstacles": obstacles, "human": human, "ball": ball}
        if house.walk == "heading":
            situation["headings"] = [names[i] for i in rng.integers(len(names), size=k)]
        before = policy.slices_planned
        start = time.perf_counter()
        policy.best_action(**situation)
        firsts.append(time.perf_counter() - start)
        print(f"first decision in slice of human {human}, ball {ball}: {firsts[-1]:.3f} s "
              f"({policy.slices_planned - before} phase(s) planned)")
        situations.append(situation)
    later = []
    for situation in situations:
        n = 200_000
        later.append(timeit.timeit(lambda s=situation: policy.best_action(**s), number=n) / n)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"Policy.load: {loaded:.3f} s; first decisions: median {statistics.median(firsts):.3f} s, "
          f"max {max(firsts):.3f} s; later ones: median {statistics.median(later) * 1e6:.2f} us; "
          f"peak RSS {rss:.0f} MB; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
