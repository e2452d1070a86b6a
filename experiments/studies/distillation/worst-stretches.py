"""A rollout's long penalty stretches: every (game, pursuer) with at least 20 collision
penalty steps of eq 18, with where it started (clearance and distance to the evader at step 0),
the step its first penalty step came, the distance to the evader then, and its mean speed
command over the 30 steps before and over its penalty steps.

Usage: scripts/py experiments/studies/distillation/worst-stretches.py DATA.parquet [...]  (a rollout's `data.parquet`;
`mmots outputs SPEC` names it; pyarrow: ~/.cache/mmots/torch-2.13.0/bin/python)
"""
import collections
import math
import sys

import rollout


def main():
    for path in sys.argv[1:]:
        stretches(path)


def stretches(path):
    t, _ = rollout.read(path, ["episode", "agent", "role", "step", "x", "y", "action_v", "clearance", "reward_collision"])
    ev = rollout.evader_positions(t)
    by = collections.defaultdict(list)
    for k in range(len(t["episode"])):
        if t["role"][k] == "pursuer":
            by[(t["episode"][k], t["agent"][k])].append(k)

    def dist(k):
        ex, ey = ev[(t["episode"][k], t["step"][k])]
        return math.hypot(t["x"][k] - ex, t["y"][k] - ey)

    print(path)
    for (game, agent), ks in sorted(by.items()):
        pen = [k for k in ks if t["reward_collision"][k] < 0]
        if len(pen) < 20:
            continue
        k0, kp = ks[0], pen[0]
        pre = [k for k in ks if t["step"][kp] - 30 <= t["step"][k] < t["step"][kp]]
        v_pre = sum(t["action_v"][k] for k in pre) / max(1, len(pre))
        v_pen = sum(t["action_v"][k] for k in pen) / len(pen)
        print(
            f"  game {game} pursuer {agent}: {len(pen)} steps from step {t['step'][kp]}; at step 0 clearance "
            f"{t['clearance'][k0]:.0f} m, evader {dist(k0):.0f} m; at the first {dist(kp):.0f} m; speed command "
            f"{v_pre:.2f} m/s before, {v_pen:.2f} during"
        )


if __name__ == "__main__":
    main()
