"""Two sides of draws compared cell by cell on capture rate and penalty steps (issue 13: part (c)
of the adoption rules of experiments/studies/distillation/distill-rounds8-draws.yaml and distill-rounds12.yaml).

A and B each name one or more evaluation stages of SPEC, comma-separated (the draws of one
setting), as experiments/studies/distillation/paired-diff.py takes them. For every instance of A's first stage (each
seed and number of pursuers of the sweep) it prints, for each side, the mean over the side's
stages of the capture rate, of the collision penalty steps a game and of the contact ends
(collision, boundary and core ends, all pursuers together) a game, read from each instance's
`eval.parquet`; then the largest fall of a capture rate from A to B.

    scripts/py experiments/studies/distillation/draw-captures.py SPEC A1,A2,... B1,B2,...   (run where `mmots` is on
    PATH; pyarrow: the libtorch venv of scripts/env.sh has it)
"""
import sys

import pyarrow.parquet as pq

import rollout

COLUMNS = ["captured", "collision_penalty_steps", "collisions", "boundary", "vortex_ends"]


def main():
    spec, a, b = sys.argv[1:4]
    a, b = a.split(","), b.split(",")
    files = dict(rollout.outputs(spec, "eval.parquet"))
    coords = rollout.sweep_points(spec, files, a[0])

    def side(stages, coord):
        """(capture rate, collision penalty steps a game, contact ends a game), means of the stages."""
        sums = [0.0, 0.0, 0.0]
        for stage in stages:
            inst = stage + coord
            if inst not in files:
                sys.exit(f"{spec}: no `{inst}`")
            t = pq.read_table(files[inst], columns=COLUMNS).to_pydict()
            n = len(t["captured"])
            sums[0] += sum(t["captured"]) / n
            sums[1] += sum(t["collision_penalty_steps"]) / n
            sums[2] += (sum(t["collisions"]) + sum(t["boundary"]) + sum(t["vortex_ends"])) / n
        return [x / len(stages) for x in sums]

    worst = 0.0
    for coord in coords:
        (ca, pa, ea), (cb, pb, eb) = side(a, coord), side(b, coord)
        worst = min(worst, cb - ca)
        print(f"{coord}: captures {ca:.3f} -> {cb:.3f} ({cb - ca:+.3f}); collision penalty steps a game "
              f"{pa:.2f} -> {pb:.2f}; contact ends a game {ea:.3f} -> {eb:.3f}")
    print(f"largest fall of a capture rate: {-worst:.3f}")


if __name__ == "__main__":
    main()
