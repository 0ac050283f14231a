#!/usr/bin/env python3
"""The whole method on generated offices: one pass against two passes.

For each size, generates the office (`penumbra generate`, seed 1), puts K
probe points on every desk top (desk_points.py), computes the path-traced
reference there (`reference --total`), then solves, one binary, one after
the other:

  uniform      constant elements on the uniform mesh at max-edge 1 m, one
               pass (the scale study's baseline);
  two-pass A   the default method (discontinuity mesh, quadratic elements)
               at max-edge 1 m with `--significance T`, the interreflection
               from `--indirect-mesh 1.0`, its final gather cached at
               `--gather-accuracy A` for each A of --accuracies (0: a
               gather at every DOF);
  one-pass     the same discontinuity mesh solved in one pass (only with
               --one-pass: its operator on the fine mesh is what two
               passes avoid, and it is slow).

Prints, per run, the CPU seconds of the whole solve (the child's user +
system time), peak memory, elements and DOFs, and the stored B at the desk
points against the reference: relative RMS (weighted by B^2, a designer's
average), median and worst of the per-point relative errors of B summed
over channels; for two passes also the DOFs gathered and, when the
accuracies start with 0, the L2 difference of B - E over the surfaces
from that run (`penumbra error`), which the others interpolate.

    /usr/bin/python3 bench/scale/two_pass.py [--sizes 300,1000] [--significance 0.03]
        [--accuracies 0.3] [--points 8] [--paths 65536] [--one-pass] [--out DIR]

(PENUMBRA=BINARY runs another binary than build/release/src/app/penumbra.)
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

from offices import BIN, cpu_of, generate_office

HERE = os.path.dirname(os.path.abspath(__file__))


def desk_errors(reference, probed):
    ref = list(csv.DictReader(open(reference)))
    got = list(csv.DictReader(open(probed)))
    num = den = 0.0
    rel = []
    for r, g in zip(ref, got):
        for c in "rgb":
            R, G = float(r["B_" + c]), float(g["B_" + c])
            num += (G - R) ** 2
            den += R * R
        rs = sum(float(r["B_" + c]) for c in "rgb")
        gs = sum(float(g["B_" + c]) for c in "rgb")
        rel.append(abs(gs - rs) / rs if rs > 0 else 0.0)
    rel.sort()
    return 100 * math.sqrt(num / den), 100 * rel[len(rel) // 2], 100 * rel[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="300,1000")
    ap.add_argument("--significance", default="0.03")
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--paths", type=int, default=65536)
    ap.add_argument("--accuracies", default="0.3")
    ap.add_argument("--one-pass", action="store_true")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    work = a.out or tempfile.mkdtemp(prefix="penumbra-two-pass-")
    os.makedirs(work, exist_ok=True)
    print("| office | run | elements | DOFs | gathered | CPU s | peak MB | desk points | relative RMS | median | worst | L2 from every point |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in [int(x) for x in a.sizes.split(",")]:
        scene = generate_office(work, n)
        points = os.path.join(work, f"desks{n}.csv")
        with open(points, "w") as f:
            subprocess.run([sys.executable, os.path.join(HERE, "desk_points.py"), scene, str(a.points)],
                           check=True, stdout=f)
        reference = os.path.join(work, f"desks{n}_reference.csv")
        subprocess.run([BIN, "reference", scene, points, "--total", "--paths", str(a.paths), "-o",
                        reference], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        runs = [("uniform", ["--mesh", "uniform", "--basis", "constant"])]
        for acc in a.accuracies.split(","):
            runs.append((f"two-pass {acc}", ["--significance", a.significance, "--indirect-mesh", "1.0",
                                             "--gather-accuracy", acc]))
        if a.one_pass:
            runs.append(("one-pass", ["--significance", a.significance]))
        every = None
        for label, extra in runs:
            out = os.path.join(work, f"office{n}_{label}")
            cpu = cpu_of([BIN, "solve", scene, "-o", out, "--max-edge", "1.0", "--no-image"] + extra)
            st = json.load(open(os.path.join(out, "stats.json")))
            probed = out + "_desks.csv"
            subprocess.run([BIN, "probe", out, points, "-o", probed], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            rms, median, worst = desk_errors(reference, probed)
            npts = sum(1 for _ in open(points)) - 1
            gathered = st.get("indirect", {}).get("gathers", "")
            l2 = ""
            if label == "two-pass 0":
                every = out
            elif every and label.startswith("two-pass"):
                subprocess.run([BIN, "error", out, "--reference", every], check=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                e = json.load(open(os.path.join(out, "error.json")))
                l2 = f"{100 * e['summary']['relative']:.3f}%"
            print(f"| {n} | {label} | {st['elements']} | {st['dofs']} | {gathered} | {cpu:.1f} | "
                  f"{st['peak_rss_bytes'] / 1e6:.0f} | {npts} | {rms:.2f}% | {median:.2f}% | {worst:.1f}% | {l2} |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
