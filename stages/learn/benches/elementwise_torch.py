"""ReLU's backward against the ops that can stand in for it, in PyTorch on this project's
libtorch (the venv of scripts/env.sh), one thread, on a [4, 64, 64] tensor: the hidden layer of
the quick profile's twin critics for two pursuers (batch 64, width 64). Why `mmots_learn::relu`
multiplies by a mask (stages/learn/src/lib.rs). Run each numeric mode as scripts/bench-learn
sets it, e.g.

    MKL_CBWR=COMPATIBLE ATEN_CPU_CAPABILITY=default $MMOTS_PYTHON stages/learn/benches/elementwise_torch.py
"""
import time

import torch

torch.set_num_threads(1)
x = torch.randn(4, 64, 64)
g = torch.randn(4, 64, 64)
y = torch.relu(x)
m = y > 0
mf = m.float()
out = torch.empty(4, 64, 64)


def bench(name, f, n=20000):
    for _ in range(200):
        f()
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    print(f"{name:36s} {(time.perf_counter() - t0) / n * 1e6:8.2f} us")


bench("relu", lambda: torch.relu(x))
bench("threshold_backward (relu's backward)", lambda: torch.ops.aten.threshold_backward(g, y, 0.0))
bench("gt into a float tensor (the mask)", lambda: torch.gt(x, 0, out=out))
bench("mul by the float mask", lambda: g * mf)
bench("where(mask, g, 0)", lambda: torch.where(m, g, 0.0))
bench("masked_fill", lambda: g.masked_fill(~m, 0.0))
bench("add", lambda: g + x)
