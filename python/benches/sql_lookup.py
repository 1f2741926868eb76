#!/usr/bin/env python3
"""A policy planned on demand answered in plain SQL (a benchmark and a check, not a
test): ``meta.action_sql`` against ``Policy.best_action`` on random situations of the
slices the file holds, with the time of each, the bytes on disk a stored state, and
the time to read one stored slice from Python.

    househelper layout --default --refine 4 > r4.toml
    househelper train --learner model --episodes 1000 --eval-episodes 2 --layout r4.toml --out r4.sqlite
    python python/benches/sql_lookup.py --policy r4.sqlite --situations 10000

It exits non-zero if the query and Python disagree on any situation.
"""

from __future__ import annotations

import argparse
import os
import random
import sqlite3
import statistics
import sys
import time

import househelper as hh

NAMES = {None: None, 0: "up", 1: "down", 2: "left", 3: "right"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", required=True, help="a policy file planned on demand")
    parser.add_argument("--situations", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    db = sqlite3.connect(f"file:{args.policy}?mode=ro", uri=True)
    (sql,) = db.execute("SELECT value FROM meta WHERE key = 'action_sql'").fetchone()
    (layout,) = db.execute("SELECT value FROM meta WHERE key = 'layout_toml'").fetchone()
    house = hh.House.from_toml_text(layout)
    k = house.obstacles
    headings = house.walk in ("heading", "goal")
    phases = db.execute("SELECT human_x, human_y, ball_x, ball_y FROM slices").fetchall()
    (rows,) = db.execute("SELECT sum(rows) FROM slices").fetchone()
    (states,) = db.execute("SELECT sum(length(actions)) FROM phases").fetchone()
    size = os.path.getsize(args.policy)
    print(f"{args.policy}: {len(phases)} phases, {rows} live states ({states} in all), {size} bytes: "
          f"{size / rows:.2f} bytes a live state, {size / states:.2f} a state")  # fmt: skip

    start = time.perf_counter()
    policy = hh.Policy.load(args.policy)
    print(f"Policy.load: {time.perf_counter() - start:.3f} s")
    free = house.free_cells
    names = [f"obstacle{i}" if i > 1 else "obstacle" for i in range(1, k + 1)]
    sql_times, py_times, first = [], [], []
    seen: set[tuple[int, int, object]] = set()
    asked = agreed = 0
    while asked < args.situations:
        hx, hy, bx, by = rng.choice(phases)
        ball = None if bx is None else (bx, by)
        robot = rng.choice(free)
        obstacles = rng.sample(free, k)
        heads = [rng.choice([-1, 0, 1, 2, 3]) for _ in obstacles] if headings else []
        if robot in obstacles or robot == (hx, hy) or robot == ball:
            continue
        values: dict[str, object] = {"robot_x": robot[0], "robot_y": robot[1], "human_x": hx, "human_y": hy,
                                     "ball_x": bx, "ball_y": by}  # fmt: skip
        for name, cell, head in zip(names, obstacles, heads or [None] * k, strict=True):
            values[f"{name}_x"], values[f"{name}_y"] = cell
            if headings:
                values[f"{name}_heading"] = head
        t = time.perf_counter()
        row = db.execute(sql, values).fetchone()
        sql_times.append(time.perf_counter() - t)
        if row is None or row[0] is None:
            continue  # no step starts from it (an obstacle's body on the human or the ball)
        kw = {"headings": [NAMES.get(h) for h in heads]} if headings else {}
        key = (hx, hy, ball)
        t = time.perf_counter()
        got = policy.best_action(robot, None, (hx, hy), ball, obstacles=obstacles, **kw)
        (py_times if key in seen else first).append(time.perf_counter() - t)
        seen.add(key)
        asked += 1
        agreed += int(got) == row[0]
    us = lambda xs: statistics.median(xs) * 1e6  # noqa: E731
    print(f"{asked} situations: the query and Python agree on {agreed}; SQL median {us(sql_times):.1f} us, "
          f"Python median {us(py_times):.2f} us; first decision in a slice (read from the file) "
          f"median {statistics.median(first) * 1e3:.1f} ms, max {max(first) * 1e3:.1f} ms "
          f"({len(first)} slices), none planned: {policy.slices_planned == 0}")  # fmt: skip
    sys.exit(0 if agreed == asked and policy.slices_planned == 0 else 1)


if __name__ == "__main__":
    main()
