"""Does the evader-distance entry make a far pursuer slow? The distilled actors' mean speed command
on a rollout's own observations, as recorded and with eq 14's evader distance / diagonal capped.

Usage: scripts/py experiments/studies/distillation/far-probe.py DATA.parquet ACTOR_0 ACTOR_1  (a rollout's `data.parquet`
and the two pursuer actors of the model that played it, `expert-pursuer_0.safetensors` and
`expert-pursuer_1.safetensors` of a `distill` or `maisac` instance; `mmots outputs SPEC` names
them; the libtorch venv of scripts/env.sh has torch and pyarrow:
~/.cache/mmots/torch-2.13.0/bin/python). Pursuer k plays actor k mod 2, as in the
evaluations. For the pursuer rows after step 30, binned by the distance to the evader, it
prints the mean speed command v = (a_v + 1) / 2 x 3 m/s and its share below 1.2 m/s, with the
observation as recorded and with entry 16 (evader_distance/diagonal) capped at 100 m and 150 m.
Then, for the slow far rows (at least 250 m from the evader, commanded below 1.2 m/s), the
mean command and the share still slow with each group of entries set to its mean over the
rows within 100 m of the evader, one group at a time: which entries make them slow.
"""

import json
import math
import struct
import sys

import torch

import rollout

DISTANCE = 16  # evader_distance/diagonal in the pursuer's observation (mmots.obs_names.pursuer)
LAYERS = ["actor.layer0", "actor.layer1", "actor.layer2"]
GROUPS = {
    "beams and min beam": list(range(16)) + [17],
    "evader distance (eq 14's and the goal distance)": [16, 34],
    "current (world and body frame)": [18, 19, 30, 31],
    "heading (angle, sin, cos)": [20, 26, 27],
    "evader bearing (angle, sin, cos)": [21, 28, 29],
    "body velocities": [23, 24, 25],
    "own position": [32, 33],
    "nearest teammate": [35, 36, 37],
    "nearest vortex's danger region": [38, 39, 40],
}


def load(path):
    b = open(path, "rb").read()
    n = struct.unpack("<Q", b[:8])[0]
    header = json.loads(b[8 : 8 + n])
    out = {}
    for k, v in header.items():
        if k != "__metadata__":
            s, e = v["data_offsets"]
            out[k] = torch.frombuffer(bytearray(b[8 + n + s : 8 + n + e]), dtype=torch.float32).view(v["shape"])
    return out


def mean_action(w, o):
    x = o
    for i, k in enumerate(LAYERS):
        x = x @ w[k + ".weight"].T + w[k + ".bias"]
        if i < len(LAYERS) - 1:
            x = torch.relu(x)
    return torch.tanh(x[:, :2])


def main():
    data, actors = sys.argv[1], [load(p) for p in sys.argv[2:4]]
    t, sc = rollout.read(data, ["episode", "agent", "role", "step", "x", "y", "obs"])
    diagonal = math.hypot(*sc["area"])
    n = len(t["episode"])
    evader = rollout.evader_positions(t)
    rows = []
    for k in range(n):
        if t["role"][k] == "pursuer" and t["step"][k] >= 30:
            ex, ey = evader[(t["episode"][k], t["step"][k])]
            rows.append((k, math.hypot(t["x"][k] - ex, t["y"][k] - ey)))
    def speed(o, ks):
        which = torch.tensor([t["agent"][k] % 2 for k in ks])
        a = torch.zeros(len(ks), 2)
        for j in (0, 1):
            a[which == j] = mean_action(actors[j], o[which == j])
        return (a[:, 0] + 1) / 2 * 3

    for lo, hi in [(0, 100), (100, 200), (200, 250), (250, 300), (300, 1000)]:
        ks = [k for k, d in rows if lo <= d < hi]
        if not ks:
            continue
        obs = torch.tensor([t["obs"][k] for k in ks])
        out = []
        for cap in [None, 100, 150]:
            o = obs.clone()
            if cap:
                o[:, DISTANCE] = torch.clamp(o[:, DISTANCE], max=cap / diagonal)
            v = speed(o, ks)
            out.append(f"{'as recorded' if cap is None else f'capped at {cap} m'}: v {v.mean():.2f}, below 1.2 {(v < 1.2).float().mean():.3f}")
        print(f"{lo}-{hi} m ({len(ks)} rows): " + " | ".join(out))
    near = torch.tensor([t["obs"][k] for k, d in rows if d < 100]).mean(0)
    far = [k for k, d in rows if d >= 250]
    obs = torch.tensor([t["obs"][k] for k in far])
    v = speed(obs, far)
    slow = v < 1.2
    ks = [k for k, s in zip(far, slow.tolist()) if s]
    obs = obs[slow]
    print(f"slow far rows: {len(ks)} of {len(far)} (v {v[slow].mean():.2f}); with one group set to the near rows' mean:")
    for name, idx in GROUPS.items():
        o = obs.clone()
        o[:, idx] = near[idx]
        w = speed(o, ks)
        print(f"  {name}: v {w.mean():.2f}, still below 1.2 {(w < 1.2).float().mean():.2f}")
    for i in (38, 39, 40):
        print(f"  entry {i} mean: slow far rows {obs[:, i].mean():.2f}, within 100 m {near[i]:.2f}")


if __name__ == "__main__":
    main()
