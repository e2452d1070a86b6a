"""What each pursuer penalty step of eq 18 was near: a wall, an obstacle, a teammate, the evader.

Usage: scripts/py experiments/tools/penalty-causes.py DATA.parquet [...]  (a rollout's `data.parquet`;
`mmots outputs SPEC` names it; the libtorch venv of scripts/env.sh has pyarrow:
~/.cache/mmots/torch-2.13.0/bin/python). For every pursuer row with r_C < 0 it tests, from the
positions after that step and the scenario in the file's metadata, which hazards are within
the safe distance l_min; a step near two counts under both joined by '+', one near none of them
(the clearance is that of the step's start) as '?'. Prints the counts, the steps per game with
any, and the worst (game, pursuer) pairs.
"""

import collections
import sys

import rollout

COLUMNS = ["episode", "agent", "role", "step", "x", "y", "reward_collision"]


def causes(path):
    t, sc = rollout.read(path, COLUMNS)
    w, h = sc["area"]
    lmin = sc["reward"]["safe_distance"]
    n = len(t["episode"])
    at = collections.defaultdict(dict)
    for k in range(n):
        at[(t["episode"][k], t["step"][k])][t["agent"][k]] = (t["x"][k], t["y"][k], t["role"][k])
    by_cause, per_game, per_pursuer = collections.Counter(), collections.Counter(), collections.Counter()
    for k in range(n):
        if t["role"][k] != "pursuer" or t["reward_collision"][k] >= 0:
            continue
        e, s, a, x, y = t["episode"][k], t["step"][k], t["agent"][k], t["x"][k], t["y"][k]
        near = set()
        if min(x, y, w - x, h - y) <= lmin:
            near.add("wall")
        for o in sc["obstacles"]:
            if ((x - o["x"]) ** 2 + (y - o["y"]) ** 2) ** 0.5 - o["radius"] <= lmin:
                near.add("obstacle")
        for b, (bx, by, role) in at[(e, s)].items():
            if b != a and ((x - bx) ** 2 + (y - by) ** 2) ** 0.5 <= lmin:
                near.add("teammate" if role == "pursuer" else "evader")
        by_cause["+".join(sorted(near)) or "?"] += 1
        per_game[e] += 1
        per_pursuer[(e, a)] += 1
    games = len(set(t["episode"]))
    print(f"{path}: {games} games, {sum(per_game.values())} pursuer penalty steps of eq 18")
    print("  near:", dict(by_cause.most_common()))
    print("  steps in the games with any:", sorted(per_game.values(), reverse=True))
    print("  worst (game, pursuer):", per_pursuer.most_common(5))


if __name__ == "__main__":
    for p in sys.argv[1:]:
        causes(p)
