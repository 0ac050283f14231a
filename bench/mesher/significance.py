#!/usr/bin/env python3
"""What --significance removes and what it costs, per hard scene family.

For one size of each family of bench/mesher/run.py (the same deterministic
scenes) and each significance T, it runs

    penumbra solve SCENE -o DIR --mesh discontinuity --basis linear \
        --direct-only --no-image --max-edge E --significance T --threads 1
    penumbra error DIR --reference exact

one process at a time, and prints per family a markdown table: critical
segments, elements, CPU seconds of the solve (user + system of the child),
its seconds.critical + seconds.mesh, and the L2 error of B - E against the
exact direct light (penumbra error's summary), beside the same at T = 0.

    python3 bench/mesher/significance.py [--penumbra BIN] [--out DIR]
"""
import argparse
import importlib.util
import json
import os
import resource
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("mesher_run", os.path.join(HERE, "run.py"))
mesher_run = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mesher_run)

# (family, size, max-edge): sizes that mesh in seconds at T = 0.
CASES = [("comb", 16, 0.25), ("waffle", 8, 0.25), ("boxes", 40, 0.25), ("ngon", 32, 0.25)]
THRESHOLDS = [0, 0.001, 0.01, 0.05, 0.1]


def run(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode:
        sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--penumbra", default=mesher_run.DEFAULT_BIN)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="penumbra_significance_")
    os.makedirs(out, exist_ok=True)
    for family, n, max_edge in CASES:
        scene = mesher_run.write_scene(a.penumbra, family, n, out)
        print(f"\n{family} {n} (max-edge {max_edge})\n")
        print("| significance | critical segments | elements | CPU s | critical + mesh s | L2 error vs exact |")
        print("|---|---|---|---|---|---|")
        for t in THRESHOLDS:
            folder = os.path.join(out, f"{family}_{n}_t{t}")
            cpu, _ = run([a.penumbra, "solve", scene, "-o", folder, "--mesh", "discontinuity",
                          "--basis", "linear", "--direct-only", "--no-image", "--max-edge", str(max_edge),
                          "--significance", str(t), "--threads", "1"])
            with open(os.path.join(folder, "stats.json")) as f:
                st = json.load(f)
            run([a.penumbra, "error", folder, "--reference", "exact"])
            with open(os.path.join(folder, "error.json")) as f:
                err = json.load(f)
            l2 = err["summary"]["relative"]
            secs = st["seconds"]
            print(f"| {t} | {st['critical_segments']:,} | {st['elements']:,} | {cpu:.2f} | "
                  f"{secs['critical'] + secs['mesh']:.2f} | {100 * l2:.3f}% |", flush=True)


if __name__ == "__main__":
    main()
