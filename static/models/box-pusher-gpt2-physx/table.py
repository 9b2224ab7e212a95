"""Training success (stochastic policy, `metrics.csv`) per 25 epochs of runs side by side.

usage: python3 table.py LABEL=metrics.csv ...
"""
import csv, sys

runs = [a.split("=", 1) for a in sys.argv[1:]]
data = {lab: list(csv.DictReader(open(path))) for lab, path in runs}
n = min(len(r) for r in data.values())
print("| epochs | " + " | ".join(lab for lab, _ in runs) + " |")
print("|---" * (len(runs) + 1) + "|")
for a in range(0, n, 25):
    cells = []
    for lab, _ in runs:
        seg = data[lab][a:min(a + 25, n)]
        cells.append(f"{sum(float(r['success_rate']) for r in seg) / len(seg):.3f}")
    print(f"| {a + 1}–{min(a + 25, n)} | " + " | ".join(cells) + " |")
