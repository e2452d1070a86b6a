"""One model's games pooled over several validation sets, cell by cell (issue 13, criterion 2's
mean: a cell's mean over 200 games still moves by a few hundred from one set to the next).

For each SPEC:STAGE pair, every instance of STAGE (each seed and number of pursuers of the
sweep) and its `eval.parquet`; the games of the same cell (the same coordinates) are pooled
over the pairs, which must hold other games (other seeds). Prints per cell the games, the mean
of `pursuer_reward` with its standard error, the share of games with any collision penalty
step, and the capture rate; then, per cell, the mean of each set, so that the spread between
sets can be read beside the pooled standard error. The caller names pairs of one model; the
script checks only that the games differ.

    scripts/py experiments/studies/distillation/pooled.py SPEC:STAGE [...]   (run where `mmots` is on PATH; pyarrow: the
    libtorch venv of scripts/env.sh has it, ~/.cache/mmots/torch-2.13.0/bin/python)
"""
import collections
import math
import sys

import pyarrow.parquet as pq

import rollout


def main():
    pooled = collections.defaultdict(list)
    per_set = collections.defaultdict(list)
    seeds = collections.defaultdict(set)
    for pair in sys.argv[1:]:
        spec, stage = pair.split(":")
        found = 0
        for inst, path in rollout.outputs(spec, "eval.parquet"):
            if rollout.of_stage(inst, stage):
                cell = inst[len(stage) :]
                t = pq.read_table(path, columns=["seed", "pursuer_reward", "captured", "collision_penalty_steps"]).to_pydict()
                if seeds[cell] & set(t["seed"]):
                    sys.exit(f"{pair}{cell}: games already pooled from another pair")
                seeds[cell] |= set(t["seed"])
                rows = list(zip(t["pursuer_reward"], t["captured"], t["collision_penalty_steps"]))
                pooled[cell] += rows
                per_set[cell].append(sum(r for r, _, _ in rows) / len(rows))
                found += 1
        if not found:
            sys.exit(f"{spec}: no eval.parquet of a stage `{stage}`")
    total, var = 0.0, 0.0
    for cell in sorted(pooled):
        rows = pooled[cell]
        n = len(rows)
        m = sum(r for r, _, _ in rows) / n
        v = sum((r - m) ** 2 for r, _, _ in rows) / (n - 1) / n
        total += m
        var += v
        pen = sum(p > 0 for _, _, p in rows) / n
        cap = sum(bool(c) for _, c, _ in rows) / n
        sets = " ".join(f"{x:+.0f}" for x in per_set[cell])
        print(f"{cell}: {n} games, mean {m:+.0f} (standard error {math.sqrt(v):.0f}), games with penalty steps {pen:.3f}, capture rate {cap:.3f}; by set {sets}")
    print(f"sum of the cells' means {total:+.0f} (standard error {math.sqrt(var):.0f})")


if __name__ == "__main__":
    main()
