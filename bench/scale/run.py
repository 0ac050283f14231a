#!/usr/bin/env python3
"""Hierarchical against dense interreflection transport over scene sizes.

Solves the Cornell box at shrinking --max-edge with both transports in the
same run (constant elements, default link tolerance), and generated office
interiors (penumbra generate) with the hierarchical one, and writes
bench/scale/results.csv, a log-log plot docs/results/scale/*.png and the
table that docs/PERFORMANCE.md shows. CPU seconds are the children's user +
system time (the machines are shared: compare ratios within one run).

    /usr/bin/python3 bench/scale/run.py [--quick] [--offices 1000,3000]
"""
import argparse
import csv
import json
import math
import os
import resource
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(ROOT, "build", "release", "src", "app", "penumbra")


def run(args):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run([BIN] + args, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"penumbra {' '.join(args)} failed:\n{p.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, p.stderr


def solve(scene, out, extra):
    cpu, _ = run(["solve", scene, "-o", out, "--no-image"] + extra)
    with open(os.path.join(out, "stats.json")) as f:
        stats = json.load(f)
    return cpu, stats


def l2(out, ref):
    _, err = run(["error", out, "--reference", ref])
    with open(os.path.join(out, "error.json")) as f:
        return json.load(f)["summary"]["relative"]


def fit(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    n = len(lx)
    mx, my = sum(lx) / n, sum(ly) / n
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="three Cornell sizes, no offices")
    ap.add_argument("--offices", default="1000,3000,10000", help="generated office face counts")
    ap.add_argument("--dense-limit", type=int, default=12000, help="largest n solved densely")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="penumbra_scale_")
    rows = []
    cornell = os.path.join(ROOT, "scenes", "cornell_box.json")
    sizes = [0.1, 0.05, 0.035] if a.quick else [0.1, 0.07, 0.05, 0.035, 0.025]
    for h in sizes:
        hier = os.path.join(tmp, f"c_h_{h}")
        cpu_h, st_h = solve(cornell, hier, ["--mesh", "uniform", "--basis", "constant", "--max-edge", str(h)])
        row = {"scene": "cornell", "max_edge": h, "n": st_h["dofs"], "faces": 17,
               "cpu_hier": cpu_h, "rss_hier": st_h["peak_rss_bytes"],
               "interreflection_hier": st_h["seconds"]["interreflection"],
               "links": st_h["hierarchy"]["links"], "near": st_h["hierarchy"]["near_entries"],
               "bytes_hier": st_h["hierarchy"]["bytes"],
               "estimated_bytes": st_h["hierarchy"]["estimated_bytes"]}
        if st_h["dofs"] <= a.dense_limit:
            dense = os.path.join(tmp, f"c_d_{h}")
            cpu_d, st_d = solve(cornell, dense, ["--mesh", "uniform", "--basis", "constant", "--max-edge", str(h), "--transport", "dense"])
            row.update({"cpu_dense": cpu_d, "rss_dense": st_d["peak_rss_bytes"],
                        "interreflection_dense": st_d["seconds"]["interreflection"],
                        "l2_vs_dense": l2(hier, dense)})
        rows.append(row)
        print(row, flush=True)
    if not a.quick:
        for faces in [int(x) for x in a.offices.split(",") if x]:
            scene = os.path.join(tmp, f"office_{faces}.json")
            run(["generate", scene, "--faces", str(faces)])
            out = os.path.join(tmp, f"o_h_{faces}")
            # The sun 200 m away makes the default element size (diagonal /
            # 16) metres wide: a fixed 1 m keeps elements per face constant.
            cpu, st = solve(scene, out, ["--mesh", "uniform", "--basis", "constant", "--max-edge", "1.0"])
            row = {"scene": "office", "max_edge": "", "n": st["dofs"], "faces": faces,
                   "cpu_hier": cpu, "rss_hier": st["peak_rss_bytes"],
                   "interreflection_hier": st["seconds"]["interreflection"],
                   "direct_hier": st["seconds"]["direct"],
                   "links": st["hierarchy"]["links"], "near": st["hierarchy"]["near_entries"],
                   "bytes_hier": st["hierarchy"]["bytes"],
                   "estimated_bytes": st["hierarchy"]["estimated_bytes"]}
            rows.append(row)
            print(row, flush=True)
    keys = sorted({k for r in rows for k in r})
    path = os.path.join(ROOT, "bench", "scale", "results.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    c = [r for r in rows if r["scene"] == "cornell"]
    both = [r for r in c if "cpu_dense" in r]
    print("\n| n | links/unknown | near/unknown | hier. bytes (est.) | interreflection s hier. / dense | "
          "peak RSS hier. / dense | L2 vs dense |")
    print("|---|---|---|---|---|---|---|")
    for r in c:
        print(f"| {r['n']:,} | {r['links'] / r['n']:.0f} | {r['near'] / r['n']:.0f} | "
              f"{r['bytes_hier'] / 1e6:.1f} MB ({r['estimated_bytes'] / 1e6:.1f}) | "
              f"{r['interreflection_hier']:.2f} / {r.get('interreflection_dense', float('nan')):.2f} | "
              f"{r['rss_hier'] / 1e6:.0f} / {r.get('rss_dense', float('nan')) / 1e6:.0f} MB | "
              f"{100 * r.get('l2_vs_dense', float('nan')):.3f}% |")
    if len(c) > 1:
        ns = [r["n"] for r in c]
        print(f"\nexponents in n (Cornell): hierarchical bytes {fit(ns, [r['bytes_hier'] for r in c]):.2f}, "
              f"interreflection time {fit(ns, [r['interreflection_hier'] for r in c]):.2f}")
    if len(both) > 1:
        ns = [r["n"] for r in both]
        print(f"dense interreflection time {fit(ns, [r['interreflection_dense'] for r in both]):.2f}")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        os.makedirs(os.path.join(ROOT, "docs", "results", "scale"), exist_ok=True)
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        ax[0].loglog([r["n"] for r in c], [r["interreflection_hier"] for r in c], "o-", label="hierarchical")
        ax[0].loglog([r["n"] for r in both], [r["interreflection_dense"] for r in both], "s-", label="dense")
        ax[0].set_xlabel("unknowns")
        ax[0].set_ylabel("interreflection seconds")
        ax[0].legend()
        ax[1].loglog([r["n"] for r in c], [r["bytes_hier"] for r in c], "o-", label="hierarchical")
        ax[1].loglog([r["n"] for r in both], [4 * r["n"] ** 2 for r in both], "s-", label="dense matrix")
        ax[1].set_xlabel("unknowns")
        ax[1].set_ylabel("bytes")
        ax[1].legend()
        fig.tight_layout()
        fig.savefig(os.path.join(ROOT, "docs", "results", "scale", "cornell_hier_vs_dense.png"), dpi=90)
    except ImportError:
        print("(matplotlib not installed: no plot)")


if __name__ == "__main__":
    main()
