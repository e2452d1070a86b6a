"""Two evaluation stages of one spec compared game by game (issue 13: experiments/distill-power.yaml).

For every instance of stage A (each seed and number of pursuers of the sweep), the instance of
stage B with the same coordinates; their `eval.parquet` files are matched on `seed` (the same
games), and the per-game difference of `pursuer_reward` (B - A) gives the cell's mean
difference and its standard error. Prints every cell, then each seed's difference of the sums
of its cells' means with its standard error and z (where the sweep has a `seed` coordinate),
then the difference of the sums of all the cells' means with its standard error (the cells are
independent games) and z.

    python experiments/paired-diff.py SPEC A B   (run where `mmots` is on PATH; pyarrow: the
    libtorch venv of scripts/env.sh has it, ~/.cache/mmots/torch-2.13.0/bin/python)
"""
import math
import subprocess
import sys

import pyarrow.parquet as pq


def main():
    spec, a, b = sys.argv[1:4]
    out = subprocess.run(["mmots", "outputs", spec], capture_output=True, text=True, check=True).stdout
    files = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) == 4 and f[1] == "eval.parquet":
            files[f[0]] = f[3]
    total, var = 0.0, 0.0
    seeds = {}
    cells = sorted(i for i in files if i.startswith(a + "["))
    if not cells:
        sys.exit(f"{spec}: no eval.parquet of a stage `{a}`")
    for inst in cells:
        other = b + inst[len(a):]
        if other not in files:
            sys.exit(f"{spec}: `{inst}` has no `{other}`")
        x = pq.read_table(files[inst], columns=["seed", "pursuer_reward"]).to_pydict()
        y = pq.read_table(files[other], columns=["seed", "pursuer_reward"]).to_pydict()
        by_seed = dict(zip(y["seed"], y["pursuer_reward"]))
        if sorted(by_seed) != sorted(x["seed"]):
            sys.exit(f"{inst} and {other} played other games")
        d = [by_seed[s] - r for s, r in zip(x["seed"], x["pursuer_reward"])]
        n = len(d)
        m = sum(d) / n
        v = sum((e - m) ** 2 for e in d) / (n - 1) / n if n > 1 else 0.0
        total += m
        var += v
        seed = [c for c in inst[len(a) + 1:-1].split(",") if c.startswith("seed=")]
        if seed:
            t = seeds.setdefault(seed[0], [0.0, 0.0])
            t[0] += m
            t[1] += v
        print(f"{inst[len(a):]}: {m:+.0f} (standard error {math.sqrt(v):.0f}, {n} games)")
    for seed, (t, v) in sorted(seeds.items()):
        s = math.sqrt(v)
        print(f"{seed}: {t:+.0f}, standard error {s:.0f}, z {t / s if s > 0 else float('nan'):.2f}")
    se = math.sqrt(var)
    z = total / se if se > 0 else float("nan")
    print(f"sum of the cells: {b} - {a} = {total:+.0f}, standard error {se:.0f}, z {z:.2f}")


if __name__ == "__main__":
    main()
