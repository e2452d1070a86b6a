"""How much a training loss moves over the last fifth of a budget: the rule of
experiments/studies/cql/cql-lagrange.yaml's header (issue 13, criterion 3).

For each budget N and each vehicle column of a `loss.csv` (step, then one loss per vehicle):
the relative change between the loss at the last logged step at or before 0.8 N and at the
last one at or before N, and the change along the least-squares line over (0.8 N, N]
(slope x 0.2 N over the mean loss there). The criterion holds at N when both are below 10 %
for every vehicle.

    scripts/py experiments/studies/cql/loss-level.py LOSS.csv [N1,N2,...]   (default: the last step)
"""
import csv
import sys


def movement(rows, col, n):
    pts = [(r[0], r[col]) for r in rows if 0.8 * n < r[0] <= n]
    start = [r[col] for r in rows if r[0] <= 0.8 * n][-1]
    end = pts[-1][1]
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    slope = sum((p[0] - mx) * (p[1] - my) for p in pts) / sum((p[0] - mx) ** 2 for p in pts)
    return start, end, (end - start) / start, slope * 0.2 * n / my


def main():
    with open(sys.argv[1]) as f:
        table = list(csv.reader(f))
    head, rows = table[0], [[float(x) for x in r] for r in table[1:]]
    budgets = [int(b) for b in sys.argv[2].split(",")] if len(sys.argv) > 2 else [int(rows[-1][0])]
    last = int(rows[-1][0])
    for n in budgets:
        if n > last:
            sys.exit(f"{sys.argv[1]}: budget {n} is beyond the last step it logs ({last})")
        parts, level = [], True
        for col in range(1, len(head)):
            a, b, ends, line = movement(rows, col, n)
            level &= abs(ends) < 0.1 and abs(line) < 0.1
            parts.append(f"{head[col]}: {a:.2f} -> {b:.2f} ({100 * ends:+.1f} %), line {100 * line:+.1f} %")
        print(f"{n}: {'; '.join(parts)}; {'level' if level else 'not level'}")


if __name__ == "__main__":
    main()
