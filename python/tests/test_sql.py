"""The policy file through plain SQL, as a robot controller without Python's package
reads it: the documented one-SELECT lookup, with the system's SQLite (Python's
``sqlite3`` module), is a primary-key search and agrees with ``Policy``."""

from __future__ import annotations

import re
import sqlite3
from pathlib import Path

import househelper as hh

#: The lookup of docs/policy-file.md, with parameters.
LOOKUP = (
    "SELECT action FROM policy "
    "WHERE robot_x = ? AND robot_y = ? AND obstacle_x = ? AND obstacle_y = ? "
    "AND human_x = ? AND human_y = ? AND holding = ? AND ball_x IS ? AND ball_y IS ?"
)


#: A plan step reading `q_values`: SQLite before 3.36 says `SEARCH TABLE q_values`.
READS_Q_VALUES = re.compile(r"^(SEARCH|SCAN)( TABLE)? q_values\b(.*)$")


def test_the_documented_lookup_is_an_index_search(policy_path: Path) -> None:
    with sqlite3.connect(f"file:{policy_path}?mode=ro", uri=True) as db:
        for args in [(0, 0, 5, 1, 4, 4, 0, 8, 4), (0, 0, 5, 1, 4, 4, 1, None, None)]:
            plan = [row[3] for row in db.execute("EXPLAIN QUERY PLAN " + LOOKUP, args)]
            reads = [m for m in map(READS_Q_VALUES.match, plan) if m]
            assert len(reads) == 1, f"SQLite {sqlite3.sqlite_version}: {plan}"
            how, _, rest = reads[0].groups()
            assert how == "SEARCH", f"SQLite {sqlite3.sqlite_version} scans q_values: {plan}"
            key = "(run_id=? AND human_x=? AND human_y=? AND robot_x=? AND robot_y=? AND obstacle_x=? AND obstacle_y=? AND holding=?)"
            assert rest.strip() == f"USING PRIMARY KEY {key}", plan


def test_the_documented_lookup_gives_the_policys_moves(policy_path: Path, policy: hh.Policy) -> None:
    house = policy.house
    checked = 0
    with sqlite3.connect(f"file:{policy_path}?mode=ro", uri=True) as db:
        for state in range(0, house.state_count, 997):
            d = house.decode(state)
            try:
                expect = policy.best_action(d["robot"], d["obstacle"], d["human"], d["ball"])
            except hh.SituationError:
                continue  # not a situation a step starts from
            ball = d["ball"] or (None, None)
            args = (*d["robot"], *d["obstacle"], *d["human"], int(d["holding"]), *ball)
            row = db.execute(LOOKUP, args).fetchone()
            # No row: a situation training never visited, whose move is 0 (up).
            assert (row[0] if row else 0) == expect, d
            checked += 1
    assert checked > 500


def test_the_lookup_of_two_obstacles_is_an_index_search(tmp_path: Path) -> None:
    text = hh.House.default().to_toml().split("[start]")[0] + "[obstacles]\ncount = 2\n"
    out = tmp_path / "two.sqlite"
    hh.train(3000, house=hh.House.from_toml_text(text), eval_episodes=10, out=out)
    lookup = (
        "SELECT action FROM policy WHERE robot_x = 0 AND robot_y = 0 AND obstacle_x = 3 AND obstacle_y = 0 "
        "AND obstacle2_x = 5 AND obstacle2_y = 1 AND human_x = 4 AND human_y = 4 AND holding = 0 "
        "AND ball_x IS 8 AND ball_y IS 4"
    )
    with sqlite3.connect(f"file:{out}?mode=ro", uri=True) as db:
        plan = [row[3] for row in db.execute("EXPLAIN QUERY PLAN " + lookup)]
        reads = [m for m in map(READS_Q_VALUES.match, plan) if m]
        assert len(reads) == 1 and reads[0].group(1) == "SEARCH", plan
        key = (
            "(run_id=? AND human_x=? AND human_y=? AND robot_x=? AND robot_y=? AND obstacle_x=? AND obstacle_y=? "
            "AND obstacle2_x=? AND obstacle2_y=? AND holding=?)"
        )
        assert reads[0].group(3).strip() == f"USING PRIMARY KEY {key}", plan
        assert db.execute("SELECT value FROM meta WHERE key = 'obstacles'").fetchone() == ("2",)
