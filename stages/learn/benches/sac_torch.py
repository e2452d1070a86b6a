"""The same SAC update as benches/sac.rs in PyTorch (twin 256-256 critics, batch 256, 23
inputs, 2 actions, one thread), timed over 300 updates after 30 of warm-up, then again with
subnormals flushed to zero. Run by scripts/bench-learn beside the Rust benchmark."""
import math
import time

import torch
from torch import nn

torch.set_num_threads(1)
torch.manual_seed(0)
OBS, ACT, H, B = 23, 2, 256, 256


def mlp(i, o):
    return nn.Sequential(nn.Linear(i, H), nn.ReLU(), nn.Linear(H, H), nn.ReLU(), nn.Linear(H, o))


actor, q1, q2 = mlp(OBS, 2 * ACT), mlp(OBS + ACT, 1), mlp(OBS + ACT, 1)
t1, t2 = mlp(OBS + ACT, 1), mlp(OBS + ACT, 1)
t1.load_state_dict(q1.state_dict())
t2.load_state_dict(q2.state_dict())
log_alpha = torch.tensor([math.log(0.2)], requires_grad=True)
opt_a = torch.optim.Adam(actor.parameters(), lr=3e-4)
opt_q = torch.optim.Adam(list(q1.parameters()) + list(q2.parameters()), lr=3e-4)
opt_al = torch.optim.Adam([log_alpha], lr=3e-4)
N = 10_000
data = [torch.rand(N, OBS) * 2 - 1, torch.rand(N, ACT) * 2 - 1, torch.rand(N, 1) * 2 - 1, torch.rand(N, OBS) * 2 - 1, (torch.rand(N, 1) < 0.01).float()]


def sample(o):
    mean, log_std = actor(o).chunk(2, 1)
    log_std = log_std.clamp(-20, 2)
    std = log_std.exp()
    eps = torch.randn_like(mean)
    u = mean + std * eps
    a = torch.tanh(u)
    logp = (-0.5 * eps.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(1, keepdim=True) - torch.log(1 - a.pow(2) + 1e-6).sum(1, keepdim=True)
    return a, logp


def update():
    idx = torch.randint(0, N, (B,))
    o, a, r, n, d = (x[idx] for x in data)
    alpha = log_alpha.exp().detach()
    with torch.no_grad():
        a2, lp2 = sample(n)
        na = torch.cat([n, a2], 1)
        y = r + (1 - d) * 0.99 * (torch.min(t1(na), t2(na)) - alpha * lp2)
    oa = torch.cat([o, a], 1)
    lq = 0.5 * (q1(oa) - y).pow(2).mean() + 0.5 * (q2(oa) - y).pow(2).mean()
    opt_q.zero_grad()
    lq.backward()
    opt_q.step()
    an, lp = sample(o)
    oan = torch.cat([o, an], 1)
    la = (alpha * lp - torch.min(q1(oan), q2(oan))).mean()
    opt_a.zero_grad()
    la.backward()
    opt_a.step()
    lal = -(log_alpha * (lp.detach() - ACT)).mean()
    opt_al.zero_grad()
    lal.backward()
    opt_al.step()
    with torch.no_grad():
        for t, s in zip(list(t1.parameters()) + list(t2.parameters()), list(q1.parameters()) + list(q2.parameters())):
            t.mul_(0.99).add_(0.01 * s)


def timed(label):
    for _ in range(30):
        update()
    times = []
    for _ in range(300):
        t = time.perf_counter()
        update()
        times.append(time.perf_counter() - t)
    times.sort()
    print(f"pytorch sac update (hidden 256, batch 256, 1 thread{label}): median {times[len(times) // 2] * 1e3:.2f} ms, mean {sum(times) / len(times) * 1e3:.2f} ms")


timed("")
# The same with subnormal floats flushed to zero (the Rust update keeps its Adam out of the
# subnormal range; PyTorch's user can get most of that effect with this switch).
if torch.set_flush_denormal(True):
    timed(", set_flush_denormal(True)")
