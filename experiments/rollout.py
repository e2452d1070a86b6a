"""What the rollout scripts of this folder share: a rollout's `data.parquet` read into columns,
its scenario, and where the evader is at each (game, step).

Imported by far-pursuers.py, far-probe.py and penalty-causes.py (run them as `python
experiments/NAME.py`, which puts this folder on the import path).
"""

import json

import pyarrow.parquet as pq


def read(path, columns):
    """The columns of a rollout's `data.parquet` as a dict of lists, and its scenario (the
    `mmots.scenario` metadata, a dict)."""
    f = pq.ParquetFile(path)
    return f.read(columns=columns).to_pydict(), json.loads(f.metadata.metadata[b"mmots.scenario"])


def evader_positions(t):
    """(game, step) -> the evader's (x, y), from a table `read` with the episode, role, step, x
    and y columns."""
    return {(t["episode"][k], t["step"][k]): (t["x"][k], t["y"][k]) for k in range(len(t["episode"])) if t["role"][k] == "evader"}
