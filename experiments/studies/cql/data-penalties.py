"""How often a rollout's pursuers paid a penalty (issue 13: what an offline learner's critic can
learn about hazards from its data set).

For every instance of STAGE in SPEC (a `rollout` stage), from its `data.parquet`: the pursuer
rows, and how many of them carry a collision penalty (eq 18's r_C < 0) and a current penalty
(eq 21's r_T < 0).

    scripts/py experiments/studies/cql/data-penalties.py SPEC STAGE   (run where `mmots` is on PATH; pyarrow: the
    libtorch venv of scripts/env.sh has it)
"""
import sys

import pyarrow.parquet as pq

import rollout


def main():
    spec, stage = sys.argv[1:3]
    for inst, path in rollout.stage_outputs(spec, "data.parquet", stage):
        t = pq.read_table(path, columns=["role", "reward_collision", "reward_vortex"]).to_pydict()
        rows = [i for i, r in enumerate(t["role"]) if r == "pursuer"]
        coll = sum(1 for i in rows if t["reward_collision"][i] < 0)
        cur = sum(1 for i in rows if t["reward_vortex"][i] < 0)
        print(f"{inst}: {len(rows)} pursuer rows, {coll} with a collision penalty "
              f"({100 * coll / len(rows):.2f} %), {cur} with a current penalty ({100 * cur / len(rows):.2f} %)")


if __name__ == "__main__":
    main()
