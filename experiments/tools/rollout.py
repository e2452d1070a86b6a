"""What the scripts of this folder share: a spec's output files as `mmots outputs` lists them,
a rollout's `data.parquet` read into columns, its scenario, and where the evader is at each
(game, step).

Imported by far-pursuers.py, far-probe.py, penalty-causes.py, worst-stretches.py,
cell-games.py, data-penalties.py, draw-captures.py, paired-diff.py and pooled.py (run them as
`scripts/py SCRIPT.py`, which puts this folder on the import path).
"""

import json
import subprocess
import sys

import pyarrow.parquet as pq


def outputs(spec, name):
    """(instance, path) of every output file called `name` in SPEC's lockfile, in the order
    `mmots outputs SPEC` lists them (`mmots` on PATH)."""
    out = subprocess.run(["mmots", "outputs", spec], capture_output=True, text=True, check=True).stdout
    rows = [line.split() for line in out.splitlines()]
    return [(f[0], f[3]) for f in rows if len(f) == 4 and f[1] == name]


def of_stage(instance, stage):
    """Whether `instance` is the stage itself or a point of its sweep, `stage[...]`."""
    return instance == stage or instance.startswith(stage + "[")


def stage_outputs(spec, name, stage):
    """`outputs(spec, name)` of the instances of one stage; exits naming the spec and the stage
    when there is none."""
    rows = [(i, p) for i, p in outputs(spec, name) if of_stage(i, stage)]
    if not rows:
        sys.exit(f"{spec}: no {name} of a stage `{stage}`")
    return rows


def sweep_points(spec, files, stage, name="eval.parquet"):
    """The sweep coordinates (`[seed=0,pursuers=1]`, ...; "" for a stage without a sweep) of the
    instances of `stage` among `files` (`dict(outputs(spec, name))`), sorted; exits naming the
    spec and the stage when there is none."""
    points = sorted(i[len(stage):] for i in files if of_stage(i, stage))
    if not points:
        sys.exit(f"{spec}: no {name} of a stage `{stage}`")
    return points


def read(path, columns):
    """The columns of a rollout's `data.parquet` as a dict of lists, and its scenario (the
    `mmots.scenario` metadata, a dict)."""
    f = pq.ParquetFile(path)
    return f.read(columns=columns).to_pydict(), json.loads(f.metadata.metadata[b"mmots.scenario"])


def evader_positions(t):
    """(game, step) -> the evader's (x, y), from a table `read` with the episode, role, step, x
    and y columns."""
    return {(t["episode"][k], t["step"][k]): (t["x"][k], t["y"][k]) for k in range(len(t["episode"])) if t["role"][k] == "evader"}
