#!/usr/bin/env python3
"""The furnace at a contact: two passes against one.

A closed 1 m room and a kerb standing on its floor (a box 0.4 m long,
1 cm thick, 1.5 cm tall, like a laptop's side), every face of both with
reflectance 0.5 and exitance 1 W/m^2: B = E / (1 - rho) = 2 at every
point, whatever the geometry (the furnace). Probes the kerb's side from
1 mm to 14 mm above the floor at three places along it, and the floor in
front of it from 1 mm to 2 cm away, and solves with the default method at
--max-edge 0.2 in one pass and in two passes at each of --indirect-meshes;
prints, per run, the CPU seconds of the solve and the stored B's largest
departure from 2 on the kerb's foot and on the floor, with the point.

Where a global element of two passes straddles the contact (the graded
global mesh does not follow contact curves), its direct light is the mean
over a part the kerb buries, which no light reaches, and the part in view:
the element's R is too low for what the kerb's foot sees of it.

    /usr/bin/python3 bench/scale/contact_furnace.py [--indirect-meshes 0.2,0.05] [--out DIR]

(PENUMBRA=BINARY runs another binary than build/release/src/app/penumbra.)
"""
import argparse
import csv
import json
import os
import subprocess
import tempfile

from offices import BIN, cpu_of


def box(lo, hi, inside, material, obj):
    """The six faces of the box [lo, hi], facing out (or in)."""
    c = [(hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2])
         for i in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    out = []
    for q in quads:
        v = [list(c[k]) for k in q]
        if inside:
            v.reverse()
        out.append({"vertices": v, "material": material, "object": obj})
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--indirect-meshes", default="0.2,0.05")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    work = a.out or tempfile.mkdtemp(prefix="penumbra-contact-furnace-")
    os.makedirs(work, exist_ok=True)
    scene = os.path.join(work, "furnace_kerb.json")
    polygons = box((0, 0, 0), (1, 1, 1), True, "glow", "room") + \
        box((0.3, 0, 0.5), (0.7, 0.015, 0.51), False, "glow", "kerb")
    with open(scene, "w") as f:
        json.dump({"materials": {"glow": {"reflectance": [0.5] * 3, "exitance": [1] * 3}},
                   "polygons": polygons}, f)
    points = os.path.join(work, "points.csv")
    kinds = []
    with open(points, "w") as f:
        f.write("x,y,z,nx,ny,nz\n")
        for x in (0.35, 0.5, 0.65):
            for y in (0.001, 0.0025, 0.005, 0.0075, 0.01, 0.0125, 0.014):
                f.write(f"{x},{y},0.5,0,0,-1\n")
                kinds.append("kerb")
        for x in (0.35, 0.5, 0.65):
            for d in (0.001, 0.003, 0.006, 0.01, 0.02):
                f.write(f"{x},0,{0.5 - d},0,1,0\n")
                kinds.append("floor")
    print("| run | CPU s | kerb's side: worst B - 2 (at x, height) | floor in front: worst B - 2 (at x, distance) |")
    print("|---|---|---|---|")
    runs = [("one pass", [])] + [(f"two passes {m}", ["--indirect-mesh", m])
                                 for m in a.indirect_meshes.split(",")]
    for label, extra in runs:
        out = os.path.join(work, label.replace(" ", "_"))
        cpu = cpu_of([BIN, "solve", scene, "-o", out, "--max-edge", "0.2", "--no-image"] + extra)
        probed = out + "_points.csv"
        subprocess.run([BIN, "probe", out, points, "-o", probed], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        worst = {"kerb": (0.0, ""), "floor": (0.0, "")}
        for kind, row in zip(kinds, csv.DictReader(open(probed))):
            dev = float(row["B_g"]) - 2
            where = (f"{float(row['x']):.2f}, {1000 * float(row['y']):.1f} mm" if kind == "kerb"
                     else f"{float(row['x']):.2f}, {1000 * (0.5 - float(row['z'])):.0f} mm")
            if abs(dev) > abs(worst[kind][0]):
                worst[kind] = (dev, where)
        print(f"| {label} | {cpu:.1f} | {worst['kerb'][0]:+.4f} ({worst['kerb'][1]}) | "
              f"{worst['floor'][0]:+.4f} ({worst['floor'][1]}) |")


if __name__ == "__main__":
    main()
