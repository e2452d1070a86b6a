"""One evaluation stage's cells game by game (issue 13: the costly games behind a cell's mean).

For every instance of STAGE in SPEC (each seed and number of pursuers of the sweep), from its
`eval.parquet`: the capture rate, the mean pursuer reward a game with its standard error, the
interquartile mean, how many games pay any collision penalty step and the most steps one game
pays, the contact ends (collision, boundary and core ends, all pursuers together) a game, and the
mean without the cell's worst game.

    scripts/py experiments/studies/distillation/cell-games.py SPEC STAGE   (run where `mmots` is on PATH; pyarrow: the
    libtorch venv of scripts/env.sh has it)
"""
import math
import sys

import pyarrow.parquet as pq

import rollout


def main():
    spec, stage = sys.argv[1:3]
    for inst, path in rollout.stage_outputs(spec, "eval.parquet", stage):
        t = pq.read_table(path).to_pydict()
        r = t["pursuer_reward"]
        n = len(r)
        m = sum(r) / n
        sd = math.sqrt(sum((x - m) ** 2 for x in r) / (n - 1)) if n > 1 else 0.0
        mid = sorted(r)[n // 4: n - n // 4]
        pen = [c for c in t["collision_penalty_steps"] if c > 0]
        ends = sum(t["collisions"]) + sum(t["boundary"]) + sum(t["vortex_ends"])
        rest = (sum(r) - min(r)) / (n - 1) if n > 1 else float("nan")
        print(f"{inst}: captures {sum(t['captured']) / n:.2f}, mean {m:+.0f} (standard error "
              f"{sd / math.sqrt(n):.0f}), IQM {sum(mid) / len(mid):+.0f}, games with collision penalty "
              f"steps {len(pen)}, the most {max(pen) if pen else 0}, contact ends a game {ends / n:.2f}, "
              f"mean without the worst game {rest:+.0f}")


if __name__ == "__main__":
    main()
