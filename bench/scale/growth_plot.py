#!/usr/bin/env python3
"""Log-log plot of the two-pass solve's CPU time and peak memory against the
generated offices' size, from the measured figures in
docs/results/scale/two_pass_growth.csv (docs/PERFORMANCE.md, "Two passes"
and "The gather cache"), with the least-squares exponent of each series.

    /usr/bin/python3 bench/scale/growth_plot.py

writes docs/results/scale/two_pass_growth.png.
"""
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(ROOT, "docs", "results", "scale", "two_pass_growth.csv")


def slope(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def main():
    rows = list(csv.DictReader(open(DATA)))
    runs = sorted({r["run"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for run in runs:
        pts = sorted((int(r["faces"]), float(r["cpu_s"]), float(r["peak_mb"])) for r in rows if r["run"] == run)
        n = [p[0] for p in pts]
        for ax, k, name in ((axes[0], 1, "CPU s"), (axes[1], 2, "peak MB")):
            y = [p[k] for p in pts]
            ax.loglog(n, y, "o-", label=f"{run} (n^{slope(n, y):.2f})")
            ax.set_xlabel("input faces")
            ax.set_ylabel(name)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper left", fontsize=7)
    # The goal's slope for reference, through the cheapest smallest run.
    first = min((int(r["faces"]), float(r["cpu_s"])) for r in rows)
    axes[0].loglog([first[0], 10 * first[0]], [first[1], first[1] * 10 ** 1.2], "k--", alpha=0.5,
                   label="n^1.2 (goal)")
    axes[0].legend(loc="upper left", fontsize=7)
    fig.suptitle("Two passes on the generated offices (discontinuity mesh, quadratic, T = 0.03)")
    fig.tight_layout()
    out = os.path.join(ROOT, "docs", "results", "scale", "two_pass_growth.png")
    fig.savefig(out, dpi=90)
    print("wrote", out)


if __name__ == "__main__":
    main()
