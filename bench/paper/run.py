#!/usr/bin/env python3
"""Heckbert 1992's three experiments (fig. 13, fig. 14 top and bottom), each on
a uniform and a discontinuity mesh with Gouraud elements, direct light only so
that the exact back-projection is the reference.

    python3 bench/paper/run.py [--penumbra build/release/src/app/penumbra] [--out docs/results]

For each scene and mesh it runs `penumbra solve`, renders the solution with
and without the mesh/critical-curve overlay, probes a 60 x 60 grid on the
floor and compares with `penumbra reference` at the same points: the RMS
difference relative to the RMS of the reference (a point-sampled L2 error of
the floor's radiosity). Writes results.csv and the PNGs into --out.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# (key, scene, label); every scene runs on the meshes of RUNS.
EXPERIMENTS = [
    ("a", "paper_a_square_light", "nearby square light (fig. 14 top)"),
    ("b", "paper_b_distant_light", "distant small light (fig. 14 bottom)"),
    ("c", "paper_c_touching", "nearly touching occluder (fig. 13)"),
]
# (name, --mesh, --max-edge): uniform at about the paper's 1,600 elements and
# four times finer, and the discontinuity mesh with a coarse size bound.
RUNS = [
    ("uniform", "uniform", 0.23),
    ("uniform_fine", "uniform", 0.115),
    ("discontinuity", "discontinuity", 0.5),
]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stderr}")
    return r.stdout


def floor_grid(path, n=60):
    with open(path, "w") as f:
        f.write("x,y,z,nx,ny,nz\n")
        for i in range(n):
            for j in range(n):
                x = -1.5 + 3.0 * (i + 0.5) / n
                z = -1.5 + 3.0 * (j + 0.5) / n
                f.write(f"{x},0,{z},0,1,0\n")


def read_b(csv_text):
    rows = list(csv.DictReader(csv_text.splitlines()))
    return [float(r["B_r"]) for r in rows]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--penumbra", default=os.path.join(ROOT, "build/release/src/app/penumbra"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/results"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="penumbra_paper_")  # solutions, not kept
    points = os.path.join(work, "floor_points.csv")
    floor_grid(points)
    rows = []
    for key, scene, label in EXPERIMENTS:
        scene_path = os.path.join(ROOT, "scenes", scene + ".json")
        ref = read_b(run([args.penumbra, "reference", scene_path, points]))
        ref_rms = math.sqrt(sum(v * v for v in ref) / len(ref))
        for name, mesh, edge in RUNS:
            out = os.path.join(work, f"{key}_{name}")
            t0 = time.time()
            run([args.penumbra, "solve", scene_path, "-o", out, "--mesh", mesh, "--basis", "gouraud",
                 "--direct-only", "--max-edge", str(edge), "--no-image", "--threads", "1"])
            wall = time.time() - t0
            stats = json.load(open(os.path.join(out, "stats.json")))
            png = os.path.join(args.out, f"{key}_{name}.png")
            run([args.penumbra, "render", out, "-o", png, "--width", "384", "--height", "384",
                 "--spp-side", "3"])
            overlay = "mesh,critical" if mesh == "discontinuity" else "mesh"
            run([args.penumbra, "render", out, "-o", os.path.join(args.out, f"{key}_{name}_mesh.png"),
                 "--width", "384", "--height", "384", "--overlay", overlay])
            got = read_b(run([args.penumbra, "probe", out, points]))
            err = math.sqrt(sum((g - r) ** 2 for g, r in zip(got, ref)) / len(ref)) / ref_rms
            rows.append({"scene": key, "label": label, "run": name, "mesh": mesh, "max_edge": edge,
                         "elements": stats["elements"], "critical_segments": stats["critical_segments"],
                         "seconds_total": round(stats["seconds"]["total"], 4),
                         "seconds_wall": round(wall, 3),
                         "relative_rms_error": round(err, 5)})
            print(rows[-1], flush=True)
    with open(os.path.join(args.out, "results.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
