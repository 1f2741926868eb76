#!/usr/bin/env python3
"""The paper's real-robot module in miniature: reads situations from a ceiling-camera
tracker as JSON lines on stdin and prints the robot's next move for each.

Each input line is an object with world coordinates in metres::

    {"robot": [0.2, 0.3], "obstacle": [2.7, 0.8], "human": [2.2, 2.3], "ball": [4.1, 2.4]}

``ball`` is ``null`` once the robot holds it; a point may have a third coordinate
(height), which is ignored. A house of several obstacles gives them all as
``"obstacles": [[x, y], ...]`` in place of ``"obstacle"`` (one may be written either
way). For each line the move (``up``, ``down``, ``left``,
``right``, in the grid's directions) is printed on its own line and flushed. A line
that cannot be answered (bad JSON, a point outside the house, two objects in one cell)
prints ``error`` on stdout and the reason, with its line number, on stderr; the
controller goes on and exits with status 1 at the end.

    python controller.py --policy policy.sqlite --cell-size 0.5 [--origin X Y] [--y-up]
    python controller.py --policy flat.sqlite   # a house imported from a map

A policy of a house imported from an occupancy map (``househelper layout --from-map``)
knows its metres: its layout's ``[map]`` table gives the origin, the cell size and the
map frame (``y`` up), so the camera's map coordinates need no flags.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, TextIO

import househelper as hh

OBJECTS = ("robot", "human", "ball")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", required=True, help="the policy file (househelper train --out)")
    parser.add_argument("--run", type=int, default=None, help="a run id of the file (default: its default run)")
    parser.add_argument(
        "--cell-size", type=float, default=None, help="side of a grid cell in metres (not for a house with a [map])"
    )
    parser.add_argument(
        "--origin", type=float, nargs=2, default=None, metavar=("X", "Y"), help="the house's corner in metres (default 0 0)"
    )
    parser.add_argument(
        "--y-up",
        action="store_const",
        const=True,
        default=None,
        help="world y runs upwards (origin is the bottom-left corner)",
    )
    return parser.parse_args(argv)


def move(policy: hh.Policy, grid: hh.GridMap, message: Any) -> hh.Action:
    """The move for one decoded JSON message; ``ValueError`` or ``TypeError`` says what
    is wrong."""
    if not isinstance(message, dict):
        raise ValueError("a line must be a JSON object with robot, obstacle, human and ball")
    present = set(message) | ({"obstacle"} if "obstacles" in message else set())
    missing = [name for name in ("robot", "obstacle", "human", "ball") if name not in present]
    if missing:
        raise ValueError(f"missing {', '.join(missing)}")
    robot, human = (grid.to_cell(_point(message[name], name), name) for name in OBJECTS[:2])
    ball = None if message["ball"] is None else grid.to_cell(_point(message["ball"], "ball"), "ball")
    if "obstacles" in message and "obstacle" in message:
        raise ValueError("give obstacle or obstacles, not both")
    if "obstacles" in message:
        points = message["obstacles"]
        if not isinstance(points, list):
            raise ValueError(f"obstacles must be a list of [x, y] points, not {json.dumps(points)}")
        cells = [grid.to_cell(_point(p, "obstacle"), "obstacle") for p in points]
        return policy.best_action(robot, human=human, ball=ball, obstacles=cells)
    obstacle = grid.to_cell(_point(message["obstacle"], "obstacle"), "obstacle")
    return policy.best_action(robot, obstacle, human, ball)


def _point(value: Any, name: str) -> list[float]:
    if not isinstance(value, list):
        raise ValueError(f"{name} must be a list [x, y] of metres, not {json.dumps(value)}")
    return value


def serve(policy: hh.Policy, grid: hh.GridMap, lines: TextIO, out: TextIO, err: TextIO) -> int:
    """Answers every line; returns the number of lines that failed."""
    failures = 0
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            answer = move(policy, grid, json.loads(line)).label
        except (TypeError, ValueError) as e:  # JSONDecodeError and SituationError are ValueErrors
            failures += 1
            answer = "error"
            print(f"line {number}: {e}", file=err, flush=True)
        print(answer, file=out, flush=True)
    return failures


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        policy = hh.Policy.load(args.policy, run=args.run)
        grid = hh.GridMap(origin=args.origin, cell_size=args.cell_size, house=policy.house, y_up=args.y_up)
        if policy.house.map is not None:
            print(f"metres from the house's [map] table: {grid}", file=sys.stderr)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 1 if serve(policy, grid, sys.stdin, sys.stdout, sys.stderr) else 0


if __name__ == "__main__":
    sys.exit(main())
