"""Two evaluation stages of one spec compared game by game (issue 13: experiments/studies/distillation/distill-power.yaml).

For every instance of stage A (each seed and number of pursuers of the sweep), the instance of
stage B with the same coordinates; their `eval.parquet` files are matched on `seed` (the same
games), and the per-game difference of `pursuer_reward` (B - A) gives the cell's mean
difference and its standard error. Prints every cell, then each seed's difference of the sums
of its cells' means with its standard error and z (where the sweep has a `seed` coordinate),
then the difference of the sums of all the cells' means with its standard error (the cells are
independent games) and z.

A or B may name several stages, comma-separated (draws of one setting: experiments/
distill-reroll.yaml): each game's reward is then the mean over those stages' instances of the
cell, and the standard errors are those of the games alone (the draws' own spread is not in
them). With several stages on a side, it also prints each stage's sum of the cells' means,
the draws' standard error of the difference of the two sides' mean sums (from the spread of
each side's sums: sqrt(var_A / k_A + var_B / k_B), a side of one stage adding nothing), and z
against both errors together, sqrt(games^2 + draws^2).

    scripts/py experiments/studies/distillation/paired-diff.py SPEC A B   (run where `mmots` is on PATH; pyarrow: the
    libtorch venv of scripts/env.sh has it, ~/.cache/mmots/torch-2.13.0/bin/python)
    scripts/py experiments/studies/distillation/paired-diff.py SPEC A1,A2,A3 B1,B2,B3
"""
import math
import sys

import pyarrow.parquet as pq

import rollout


def main():
    spec, a, b = sys.argv[1:4]
    a, b = a.split(","), b.split(",")
    files = dict(rollout.outputs(spec, "eval.parquet"))
    total, var = 0.0, 0.0
    seeds = {}
    coords = rollout.sweep_points(spec, files, a[0])

    read = {}

    def instance(inst):
        """One instance's reward by game, read once."""
        if inst not in read:
            if inst not in files:
                sys.exit(f"{spec}: no `{inst}`")
            t = pq.read_table(files[inst], columns=["seed", "pursuer_reward"]).to_pydict()
            read[inst] = dict(zip(t["seed"], t["pursuer_reward"]))
        return read[inst]

    def rewards(stages, coord):
        """Each game's reward, the mean over the stages' instances at `coord`."""
        games = None
        for stage in stages:
            inst = stage + coord
            r = instance(inst)
            if games is None:
                games = {g: 0.0 for g in r}
            if sorted(r) != sorted(games):
                sys.exit(f"{inst} and {stages[0] + coord} played other games")
            for g, x in r.items():
                games[g] += x / len(stages)
        return games

    for coord in coords:
        x, y = rewards(a, coord), rewards(b, coord)
        if sorted(x) != sorted(y):
            sys.exit(f"{a[0] + coord} and {b[0] + coord} played other games")
        d = [y[g] - x[g] for g in sorted(x)]
        n = len(d)
        m = sum(d) / n
        v = sum((e - m) ** 2 for e in d) / (n - 1) / n if n > 1 else 0.0
        total += m
        var += v
        seed = [c for c in coord[1:-1].split(",") if c.startswith("seed=")]
        if seed:
            t = seeds.setdefault(seed[0], [0.0, 0.0])
            t[0] += m
            t[1] += v
        print(f"{coord}: {m:+.0f} (standard error {math.sqrt(v):.0f}, {n} games)")
    for seed, (t, v) in sorted(seeds.items()):
        s = math.sqrt(v)
        print(f"{seed}: {t:+.0f}, standard error {s:.0f}, z {t / s if s > 0 else float('nan'):.2f}")
    se = math.sqrt(var)
    z = total / se if se > 0 else float("nan")
    print(f"sum of the cells: {','.join(b)} - {','.join(a)} = {total:+.0f}, standard error {se:.0f}, z {z:.2f}")
    if len(a) > 1 or len(b) > 1:
        draws = 0.0
        for side in (a, b):
            sums = [sum(sum(instance(st + c).values()) / len(instance(st + c)) for c in coords) for st in side]
            print("  " + ", ".join(f"{st} {x:+.0f}" for st, x in zip(side, sums)))
            if len(sums) > 1:
                mean = sum(sums) / len(sums)
                draws += sum((x - mean) ** 2 for x in sums) / (len(sums) - 1) / len(sums)
        both = math.sqrt(var + draws)
        print(f"draws' standard error {math.sqrt(draws):.0f}; games and draws together {both:.0f}, z {total / both:.2f}")


if __name__ == "__main__":
    main()
