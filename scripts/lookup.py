"""Times of looking up a big policy file: one human's part loaded with
``Policy.load(humans=)``, lookups answered from the file (``max_memory`` too small),
lookups in memory. Usage: python scripts/lookup.py POLICY_FILE"""

import resource
import sys
import time

import numpy as np

import househelper as hh

path = sys.argv[1]
t = time.perf_counter()
from_file = hh.Policy.load(path, max_memory=1 << 20)
print(f"open, answered from the file: {time.perf_counter() - t:.3f} s (from_file={from_file.from_file})")
house = from_file.house
rng = np.random.default_rng(1)
situations = []
while len(situations) < 2000:
    r, o, h = (house.free_cells[i] for i in rng.choice(len(house.free_cells), 3, replace=False))
    b = house.ball_cells[rng.integers(len(house.ball_cells))]
    if b not in (r, o, h):
        situations.append((r, o, h, b))
t = time.perf_counter()
for s in situations:
    from_file.best_action(*s)
print(f"lookups from the file: {(time.perf_counter() - t) / len(situations) * 1e6:.1f} us each")
human = house.free_cells[len(house.free_cells) // 3]
t = time.perf_counter()
part = hh.Policy.load(path, humans=[human])
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(f"Policy.load of one human of {len(house.free_cells)}: {time.perf_counter() - t:.3f} s, peak RSS {peak:.0f} MB")
mine = [(r, o, human, b) for r, o, _, b in situations if human not in (r, o, b)]
t = time.perf_counter()
for s in mine * 10:
    part.best_action(*s)
print(f"lookups in memory: {(time.perf_counter() - t) / (10 * len(mine)) * 1e6:.2f} us each")
