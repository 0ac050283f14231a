#!/usr/bin/env python3
"""Precision and cost of the path-traced reference on the Cornell box.

Runs `penumbra reference scenes/cornell_box.json POINTS --total --paths N`
on the 691 points of cornell_points.py for each N, and prints per N the RMS
over points and channels of H's relative standard error, the CPU seconds
(the child's user + system time: the machines are shared, so wall time
says little), the vertices per path and, against an independent run at the
largest N (--seed 2), the RMS of the differences in units of their
combined standard error (about 1.07 if the standard errors are right:
Student's t with 15 degrees of freedom). Writes bench/reference/results.csv
and a Markdown table on stdout.

    python3 bench/reference/run.py [--paths 4096,16384,65536,262144] [--bin PATH]
"""
import argparse
import csv
import math
import os
import re
import resource
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCENE = os.path.join(ROOT, "scenes", "cornell_box.json")


def run(binary, points, paths, seed, out):
    args = [binary, "reference", SCENE, points, "--total", "--paths", str(paths),
            "--seed", str(seed), "-o", out]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(args, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{p.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    m = re.search(r"([0-9.]+) vertices per path", p.stderr)
    with open(out) as f:
        rows = [r for r in csv.DictReader(f) if r["face"] != "-1"]
    return cpu, float(m.group(1)) if m else float("nan"), rows


def rms_relative_se(rows):
    s = [(float(r["H_se_" + c]) / float(r["H_" + c])) ** 2
         for r in rows for c in "rgb" if float(r["H_" + c]) > 0]
    return math.sqrt(sum(s) / len(s))


def rms_z(a, b):
    z = []
    for ra, rb in zip(a, b):
        for c in "rgb":
            se = math.hypot(float(ra["H_se_" + c]), float(rb["H_se_" + c]))
            if se > 0:
                z.append(((float(ra["H_" + c]) - float(rb["H_" + c])) / se) ** 2)
    return math.sqrt(sum(z) / len(z))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--paths", default="4096,16384,65536,262144")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "release", "src", "app",
                                                  "penumbra"))
    args = ap.parse_args()
    ns = [int(n) for n in args.paths.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        points = os.path.join(tmp, "points.csv")
        with open(points, "w") as f:
            subprocess.run([sys.executable, os.path.join(HERE, "cornell_points.py")], stdout=f,
                           check=True)
        results = {}
        for n in ns:
            results[n] = run(args.bin, points, n, 1, os.path.join(tmp, f"h_{n}.csv"))
            print(f"N {n}: {100 * rms_relative_se(results[n][2]):.3f}% in "
                  f"{results[n][0]:.1f} CPU s", file=sys.stderr)
        check = run(args.bin, points, max(ns), 2, os.path.join(tmp, "check.csv"))
    table = []
    for n in ns:
        cpu, vertices, rows = results[n]
        table.append({"paths": n, "points": len(rows),
                      "rms_relative_se_percent": round(100 * rms_relative_se(rows), 4),
                      "cpu_seconds": round(cpu, 1), "vertices_per_path": vertices,
                      "rms_z_vs_seed2": round(rms_z(rows, check[2]), 3)})
    with open(os.path.join(HERE, "results.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    print("| paths N | RMS relative SE of H | CPU s | vertices per path | RMS z vs seed 2 |")
    print("|---:|---:|---:|---:|---:|")
    for t in table:
        print(f"| {t['paths']:,} | {t['rms_relative_se_percent']:.3f}% | {t['cpu_seconds']:.1f} "
              f"| {t['vertices_per_path']:.2f} | {t['rms_z_vs_seed2']:.2f} |")


if __name__ == "__main__":
    main()
