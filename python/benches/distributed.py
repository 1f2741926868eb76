"""5e7 episodes of the default house: ``househelper.train`` in one process against
``househelper.distributed.train`` on 2 local Ray workers (2 and 8 parts), Ray's
start-up and the merge timed apart; the files compared row for row. Usage (the
package installed with the ray extra, run outside python/): python
python/benches/distributed.py [EPISODES]"""

import sqlite3
import sys
import tempfile
import time
from pathlib import Path

import househelper as hh
from househelper import distributed

episodes = float(sys.argv[1]) if len(sys.argv) > 1 else 5e7
folder = Path(tempfile.mkdtemp(prefix="hh-distributed-"))


def rows(path: Path) -> list[tuple[object, ...]]:
    with sqlite3.connect(path) as db:
        return db.execute("SELECT * FROM q_values").fetchall() + db.execute(
            "SELECT run_id, episodes, steps, visited_states, evaluation FROM runs"
        ).fetchall()


clock = time.perf_counter()
one = hh.train(episodes, out=folder / "one.sqlite")
print(f"one process: {time.perf_counter() - clock:.1f} s wall (learning {one.default.seconds:.1f} s)")
reference = rows(folder / "one.sqlite")
for parts in [2, 8]:
    steps: list[distributed.Progress] = []
    clock = time.perf_counter()
    distributed.train(episodes, out=folder / f"ray-{parts}.sqlite", workers=2, parts=parts, progress=steps.append)
    total = time.perf_counter() - clock
    ray_up = steps[0].ray_seconds
    merged = steps[-1].seconds
    merge = merged - steps[-2].seconds
    print(
        f"2 workers, {parts} parts: {total:.1f} s wall in all; Ray start-up {ray_up:.1f} s, "
        f"parts and merge {merged:.1f} s (the merge after the last part {merge:.1f} s), "
        f"the rest (shutdown) {total - ray_up - merged:.1f} s"
    )
    assert rows(folder / f"ray-{parts}.sqlite") == reference, "the same rows as one process"
print("every file has the rows of the one-process file")
