"""The Decision Transformer training step of benches/dt.rs in PyTorch: K = 20, width 128,
3 GPT blocks, 1 head, dropout 0.1, batch 64, 23 inputs, 2 actions, a timestep embedding of
6001, AdamW (1e-4, weight decay 1e-4), gradient clip 0.25, one thread. Every token goes
through every block, as in the reference implementation (Chen et al. 2021). Timed over 30
steps after 5 of warm-up. Run by scripts/bench-learn beside the Rust benchmark."""
import math
import time

import torch
from torch import nn

torch.set_num_threads(1)
torch.manual_seed(0)
OBS, ACT, H, K, L, B, T = 23, 2, 128, 20, 3, 64, 6000
P = 0.1


class Block(nn.Module):
    def __init__(self):
        super().__init__()
        self.ln1, self.ln2 = nn.LayerNorm(H), nn.LayerNorm(H)
        self.qkv, self.proj = nn.Linear(H, 3 * H), nn.Linear(H, H)
        self.fc, self.out = nn.Linear(H, 4 * H), nn.Linear(4 * H, H)
        self.drop = nn.Dropout(P)

    def forward(self, x, bias):
        b, n, _ = x.shape
        q, k, v = self.qkv(self.ln1(x)).view(b, n, 3, 1, H).permute(2, 0, 3, 1, 4)
        att = (q @ k.transpose(-2, -1)) / math.sqrt(H) + bias
        y = (self.drop(att.softmax(-1)) @ v).transpose(1, 2).reshape(b, n, H)
        x = x + self.drop(self.proj(y))
        return x + self.drop(self.out(nn.functional.gelu(self.fc(self.ln2(x)), approximate="tanh")))


class DT(nn.Module):
    def __init__(self):
        super().__init__()
        self.et = nn.Embedding(T + 1, H)
        self.er, self.es, self.ea = nn.Linear(1, H), nn.Linear(OBS, H), nn.Linear(ACT, H)
        self.ln_in, self.ln_out = nn.LayerNorm(H), nn.LayerNorm(H)
        self.blocks = nn.ModuleList(Block() for _ in range(L))
        self.head = nn.Linear(H, ACT)
        self.drop = nn.Dropout(P)

    def forward(self, r, s, a, t, mask):
        b = s.shape[0]
        te = self.et(t)
        x = torch.stack([self.er(r) + te, self.es(s) + te, self.ea(a) + te], 2).reshape(b, 3 * K, H)
        x = self.drop(self.ln_in(x))
        keys = mask.unsqueeze(2).expand(b, K, 3).reshape(b, 1, 1, 3 * K)
        bias = (torch.ones(3 * K, 3 * K).tril() * keys - 1) * 1e9
        for blk in self.blocks:
            x = blk(x, bias)
        x = self.ln_out(x).view(b, K, 3, H)[:, :, 1]
        return torch.tanh(self.head(x))


model = DT()
opt = torch.optim.AdamW(model.parameters(), lr=1e-4, weight_decay=1e-4)


def batch():
    return (torch.rand(B, K, 1), torch.rand(B, K, OBS) * 2 - 1, torch.rand(B, K, ACT) * 2 - 1,
            torch.randint(0, 500, (B, K)), torch.ones(B, K))


def step():
    r, s, a, t, m = batch()
    pred = model(r, s, a, t, m)
    loss = ((pred - a).pow(2).sum(-1) * m).sum() / (m.sum() * ACT)
    opt.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), 0.25)
    opt.step()


for _ in range(5):
    step()
n = 30
t0 = time.perf_counter()
for _ in range(n):
    step()
dt = (time.perf_counter() - t0) / n
print(f"pytorch dt step (K=20, width 128, 3 layers, batch 64): {dt * 1e3:.1f} ms ({1 / dt:.2f} steps/s), torch {torch.__version__}")
