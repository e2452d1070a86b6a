"""How many of a data set's pursuer commands lie at the edge of the action box: the share with
|a| > 0.99 after the scaling CQL's actor sees (speed a = action_v / 1.5 - 1, turn a = action_w
/ 2: `from_command` with the pursuer limits v 0..3 m/s and w_max 2 rad/s that `mmots scenario`
prints). The figure the comment on `ACT_EDGE` in stages/learn/src/sac.rs quotes.

    scripts/py experiments/tools/saturation.py DATA.parquet   (needs pyarrow, e.g. scripts/env.sh's venv)
"""
import sys

import pyarrow.compute as pc
import pyarrow.parquet as pq


def main():
    t = pq.read_table(sys.argv[1], columns=["role", "action_v", "action_w"])
    t = t.filter(pc.equal(t["role"], "pursuer"))
    n = t.num_rows
    for name, col, scale in [("speed", "action_v", lambda v: pc.subtract(pc.divide(v, 1.5), 1.0)),
                             ("turn", "action_w", lambda w: pc.divide(w, 2.0))]:
        a = scale(pc.cast(t[col], "double"))
        k = pc.sum(pc.cast(pc.greater(pc.abs(a), 0.99), "int64")).as_py() or 0
        print(f"{name}: {k} of {n} pursuer commands ({100 * k / n:.1f} %) with |a| > 0.99")


if __name__ == "__main__":
    main()
