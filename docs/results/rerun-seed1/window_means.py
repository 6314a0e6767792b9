#!/usr/bin/python3
"""Per-agent means of learner.csv columns over windows of updates: the numbers of docs/RESULTS.md, "A second look
at seed 1".

  window_means.py LEARNER_CSV LO:HI [LO:HI ...]   (rows with LO < updates <= HI; four agents)
"""

import csv
import sys
path, windows = sys.argv[1], sys.argv[2:]
rows = list(csv.DictReader(open(path)))
for w in windows:
    lo, hi = map(int, w.split(":"))
    sel = [r for r in rows if lo < int(r["updates"]) <= hi]
    mean = lambda c: sum(float(r[c]) for r in sel) / len(sel)
    print(path, w, *(f"{k}=" + "/".join(f"{mean(f'{k}_{j}'):.2f}" for j in range(4))
                     for k in ("greedy_a2", "greedy_sat", "q")),
          "gap=" + "/".join(f"{mean(f'target_max_{j}') - mean(f'q_{j}'):.2f}" for j in range(4)))
