"""Which libtorch operators change their bytes with a library's kernel choice (docs/guide.md,
"The same bytes on every machine"). Prints one digest per operator (forward, and the gradient
of a sum of them) on fixed inputs, plus ATen's capability; run it under the reproducible mode's
variables and again with one more variable that moves a library's kernel choice, and compare:

    V="MKL_CBWR=COMPATIBLE ATEN_CPU_CAPABILITY=default ONEDNN_MAX_CPU_ISA=SSE41 OMP_NUM_THREADS=1"
    env $V $MMOTS_PYTHON scripts/numeric-probe.py > a
    env $V ONEDNN_MAX_CPU_ISA=AVX2 $MMOTS_PYTHON scripts/numeric-probe.py > b
    diff a b        # the exact GELU and the gradient through it: oneDNN's kernels moved them

(`env` takes the last value of a variable, so the second run has oneDNN's AVX2 kernels.)
"""
import hashlib
import struct

import torch
import torch.nn.functional as F


def digest(t):
    v = t.detach().contiguous().view(-1).tolist()
    return hashlib.sha256(struct.pack(f"<{len(v)}f", *v)).hexdigest()[:12]


def main():
    torch.manual_seed(0)
    out = {"aten": torch.backends.cpu.get_cpu_capability()}
    b, k, hid = 32, 30, 64
    for scale in (1.0, 30.0):
        x = (torch.randn(b, k, hid) * scale).requires_grad_()
        w, bias = torch.randn(3 * hid, hid) * 0.1, torch.randn(3 * hid) * 0.1
        qkv = (x.matmul(w.t()) + bias).view(b, k, 3, 1, hid).permute(2, 0, 3, 1, 4)
        att = qkv[0].matmul(qkv[1].transpose(-2, -1)) * 0.125
        sm = att.softmax(-1)
        y = sm.matmul(qkv[2])
        ln = F.layer_norm(x, [hid])
        ge, gt = F.gelu(x), F.gelu(x, approximate="tanh")
        (g,) = torch.autograd.grad(ge.sum() + gt.sum() + ln.pow(2).sum() + y.pow(2).sum(), x)
        e = torch.nn.Embedding(1001, hid)
        e(torch.randint(0, 1001, (b, k))).pow(2).sum().backward()
        ops = {
            "attention": att, "softmax": sm, "attention-value": y, "layer-norm": ln,
            "gelu-exact": ge, "gelu-tanh": gt, "gradient": g, "embedding-gradient": e.weight.grad,
            "relu": F.relu(x), "tanh": torch.tanh(x), "exp": torch.exp(-x.abs()), "erf": torch.erf(x),
            "mm": (torch.randn(256, 300) * scale) @ torch.randn(300, 64),
            "bmm": torch.bmm(torch.randn(64, 30, 64) * scale, torch.randn(64, 64, 30)),
        }
        for name, t in ops.items():
            out[f"{name}@{scale:g}"] = digest(t)
    for name, d in out.items():
        print(name, d)


if __name__ == "__main__":
    main()
