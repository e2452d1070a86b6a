"""How fast the pursuers move, and where they pay eq 18's penalty, by their distance to the evader.

Usage: scripts/py experiments/studies/distillation/far-pursuers.py DATA.parquet [...]  (a rollout's `data.parquet`;
`mmots outputs SPEC` names it; the libtorch venv of scripts/env.sh has pyarrow:
~/.cache/mmots/torch-2.13.0/bin/python). For every pursuer row after the first 30 steps of its
game (a game starts at rest, and every vehicle turns first) it bins the distance to the evader
in 50 m bins and prints, per bin: the rows, the mean surge speed, the share of rows below
1.2 m/s, and the rows with r_C < 0 (the collision penalty of eq 18).
"""

import collections
import math
import sys

import rollout

SKIP = 30
SLOW = 1.2


def far(path):
    t, _ = rollout.read(path, ["episode", "role", "step", "x", "y", "surge", "reward_collision"])
    n = len(t["episode"])
    evader = rollout.evader_positions(t)
    bins = collections.defaultdict(lambda: [0, 0.0, 0, 0])
    for k in range(n):
        if t["role"][k] != "pursuer" or t["step"][k] < SKIP:
            continue
        ex, ey = evader[(t["episode"][k], t["step"][k])]
        b = bins[min(int(math.hypot(t["x"][k] - ex, t["y"][k] - ey) // 50), 7)]
        b[0] += 1
        b[1] += t["surge"][k]
        b[2] += t["surge"][k] < SLOW
        b[3] += t["reward_collision"][k] < 0
    print(f"{path}: pursuer rows after step {SKIP}, by the distance to the evader")
    for i in sorted(bins):
        rows, surge, slow, pen = bins[i]
        where = f"{50 * i}+" if i == 7 else f"{50 * i}-{50 * i + 50}"
        print(
            f"  {where:>7} m: {rows:7d} rows, mean surge {surge / rows:.2f} m/s, "
            f"below {SLOW} m/s {slow / rows:.3f}, penalty rows {pen}"
        )


if __name__ == "__main__":
    for p in sys.argv[1:]:
        far(p)
