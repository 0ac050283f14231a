#!/usr/bin/env python3
"""Across one penumbra of the distant light (scenes/paper_b_distant_light.json):
the exact direct radiosity against discontinuity + linear with and without the
mesher's layers (`--no-layers`), at max-edge 0.5, 0.25 and 0.125, direct light
only, and the two meshes seen from above at 0.125.

    /usr/bin/python3 bench/paper/penumbra_profile.py [--penumbra build/release/src/app/penumbra] [--out docs/results]

Writes OUT/b_penumbra_profile.png (radiosity along a 10 mm line across the
shadow edge of the triangle's right edge, halfway along it) and
OUT/b_layers_with.png, OUT/b_layers_without.png (6 mm of floor, mesh in blue).
Needs matplotlib (Debian's python3-matplotlib).
"""
import argparse
import csv
import math
import os
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENE = os.path.join(ROOT, "scenes", "paper_b_distant_light.json")
# The shadow corners of the triangle's right edge on the floor (x, z), and
# the point halfway between them where the profile crosses the penumbra.
A, B = (0.074, 0.633), (0.485, -0.500)
EDGES = [0.5, 0.25, 0.125]
HALF_WIDTH = 0.005  # m each side of the shadow edge
SAMPLES = 801


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def values(path):
    with open(path) as f:
        return [float(r["B_r"]) for r in csv.DictReader(f)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--penumbra", default=os.path.join(ROOT, "build/release/src/app/penumbra"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/results"))
    args = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    work = tempfile.mkdtemp(prefix="penumbra_profile_")
    ux, uz = B[0] - A[0], B[1] - A[1]
    length = math.hypot(ux, uz)
    ux, uz = ux / length, uz / length
    mid = ((A[0] + B[0]) / 2, (A[1] + B[1]) / 2)
    offsets = [(i / (SAMPLES - 1) * 2 - 1) * HALF_WIDTH for i in range(SAMPLES)]
    points = os.path.join(work, "line.csv")
    with open(points, "w") as f:
        f.write("x,y,z,nx,ny,nz\n")
        for o in offsets:
            f.write(f"{mid[0] - uz * o},0,{mid[1] + ux * o},0,1,0\n")
    run([args.penumbra, "reference", SCENE, points, "-o", os.path.join(work, "exact.csv")])
    exact = values(os.path.join(work, "exact.csv"))

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    mm = [1000 * o for o in offsets]
    for ax, layers in zip(axes, (False, True)):
        ax.plot(mm, exact, "k", lw=2.5, label="exact")
        for edge in EDGES:
            out = os.path.join(work, f"{'with' if layers else 'without'}_{edge}")
            cmd = [args.penumbra, "solve", SCENE, "-o", out, "--mesh", "discontinuity", "--basis",
                   "linear", "--direct-only", "--max-edge", str(edge), "--no-image"]
            if not layers:
                cmd.append("--no-layers")
            run(cmd)
            run([args.penumbra, "probe", out, points, "-o", os.path.join(out, "probe.csv")])
            ax.plot(mm, values(os.path.join(out, "probe.csv")), lw=1, label=f"max-edge {edge}")
        ax.set_title("discontinuity + linear, " + ("with layers" if layers else "--no-layers"))
        ax.set_xlabel("mm across the shadow edge")
        ax.set_xlim(-3.5, 1.5)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("B, W/m²")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "b_penumbra_profile.png"), dpi=90)

    # The two meshes at 0.125 from above, 6 mm of floor around the line.
    for layers in (True, False):
        out = os.path.join(work, f"{'with' if layers else 'without'}_0.125")
        run([args.penumbra, "render", out, "-o",
             os.path.join(args.out, f"b_layers_{'with' if layers else 'without'}.png"),
             "--overlay", "mesh", "--eye", str(mid[0]), "0.03", str(mid[1]), "--look-at",
             str(mid[0]), "0", str(mid[1]), "--up", str(ux), "0", str(uz), "--fov", "12",
             "--width", "400", "--height", "400"])
    print("wrote", os.path.join(args.out, "b_penumbra_profile.png"))


if __name__ == "__main__":
    main()
