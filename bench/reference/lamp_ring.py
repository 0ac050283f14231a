#!/usr/bin/env python3
"""The ceiling around the Cornell box's lamp against the path-traced reference.

The lamp hangs 1 mm under the ceiling and emits downwards, so the ceiling's
light is all reflected, and under the lamp it comes in only through the
1 mm gap: the ceiling's radiosity steps down across a strip a few
millimetres wide along the lamp's outline (docs/contact-curves.md,
"Proximity"). This measures the stored solution there.

    lamp_ring.py points > POINTS.csv
        rings of 12 points (three on each side) 1, 2 and 3 mm (inside the
        proximity strip, 4 mm wide) and 0.5, 1, 2, 3, 5, 7.5 and 10 cm outside
        the lamp's outline, rings 1, 2, 3 mm and 0.5, 1, 2 and 4 cm inside
        it, and the centre
    lamp_ring.py evaluate REFERENCE.csv POINTS.csv BIN [BIN ...] [--scene SCENE]
        solves the Cornell box with each binary, linear and quadratic
        elements at the defaults, probes the stored solution and prints, per
        group of points, the RMS and the worst error. Outside the outline
        the error is relative to the reference at the point (RGB vector
        norms); under it, where B falls to a few per cent of the ceiling's
        level, relative to that level (the mean |B_ref| of the 10 cm ring).
        The reference's standard error is given the same way.

REFERENCE.csv is `penumbra reference SCENE POINTS.csv --total --paths N`;
SCENE is scenes/cornell_box.json unless --scene names another with the
lamp's outline in the same place (tests/data/discontinuity/
cornell_tilted_lamp.json, the lamp tilted 0.5 to 1.5 mm under the ceiling).
"""
import csv
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENE = os.path.join(ROOT, "scenes", "cornell_box.json")
# The lamp's outline on the ceiling (x, z), from the OBJ, and the ceiling's height.
X0, X1, Z0, Z1 = 0.213, 0.343, 0.227, 0.332
CEILING = 0.5488
OUTSIDE = [0.001, 0.002, 0.003, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.10]
INSIDE = [0.001, 0.002, 0.003, 0.005, 0.01, 0.02, 0.04]


def ring(d):
    """Twelve points on the outline offset by d (outwards for d > 0)."""
    x0, x1, z0, z1 = X0 - d, X1 + d, Z0 - d, Z1 + d
    pts = []
    for f in (0.25, 0.5, 0.75):
        pts += [(x0 + f * (x1 - x0), z0), (x1, z0 + f * (z1 - z0)), (x0 + f * (x1 - x0), z1), (x0, z0 + f * (z1 - z0))]
    return pts


def groups():
    """(label, offset, points) in the order the points are written."""
    out = [(f"{100 * d:g} cm outside", d, ring(d)) for d in OUTSIDE]
    out += [(f"{100 * d:g} cm inside", -d, ring(-d)) for d in INSIDE]
    out.append(("centre", None, [(0.5 * (X0 + X1), 0.5 * (Z0 + Z1))]))
    return out


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def vec(r, key):
    return [float(r[f"{key}_{c}"]) for c in "rgb"]


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "points":
        print("x,y,z,nx,ny,nz")
        for _, _, pts in groups():
            for x, z in pts:
                print(f"{x:.6f},{CEILING},{z:.6f},0,-1,0")
        return
    scene = SCENE
    if "--scene" in sys.argv:
        k = sys.argv.index("--scene")
        scene = sys.argv[k + 1]
        del sys.argv[k:k + 2]
    if len(sys.argv) < 5 or sys.argv[1] != "evaluate":
        sys.exit(__doc__)
    ref = read(sys.argv[2])
    points = sys.argv[3]
    level = None
    k = 0
    spans = []
    for label, d, pts in groups():
        spans.append((label, d, k, k + len(pts)))
        if d == OUTSIDE[-1]:
            level = sum(norm(vec(r, "B")) for r in ref[k:k + len(pts)]) / len(pts)
        k += len(pts)
    print(f"ceiling level (mean |B_ref| 10 cm out): {level:.4f}")
    for binary in sys.argv[4:]:
        for basis in ("linear", "quadratic"):
            out = tempfile.mkdtemp(prefix="near-contact_ring_")
            subprocess.run([binary, "solve", scene, "-o", out, "--no-image", "--basis", basis], check=True,
                           capture_output=True)
            probe = os.path.join(out, "probe.csv")
            subprocess.run([binary, "probe", out, points, "-o", probe], check=True, capture_output=True)
            rows = read(probe)
            print(f"\n{binary} {basis}")
            print("| points | n | RMS error | worst | reference SE (RMS) |")
            print("|---|---|---|---|---|")
            sets = {"strip, 1-3 mm out and in": [], "outside, 0.5-10 cm": [], "outside, 0.5-2 cm": [],
                    "inside, 0.5-4 cm": []}
            for label, d, a, b in spans:
                errs, ses = [], []
                for r, q in zip(ref[a:b], rows[a:b]):
                    scale = norm(vec(r, "B")) if d is not None and d > 0 else level
                    e = norm([x - y for x, y in zip(vec(q, "B"), vec(r, "B"))]) / scale
                    errs.append(e)
                    ses.append(norm(vec(r, "B_se")) / scale)
                    if d is None:
                        continue
                    if abs(d) < 0.004:
                        sets["strip, 1-3 mm out and in"].append((e, ses[-1]))
                    elif d > 0:
                        sets["outside, 0.5-10 cm"].append((e, ses[-1]))
                        if d <= 0.02:
                            sets["outside, 0.5-2 cm"].append((e, ses[-1]))
                    else:
                        sets["inside, 0.5-4 cm"].append((e, ses[-1]))
                rms = math.sqrt(sum(e * e for e in errs) / len(errs))
                se = math.sqrt(sum(s * s for s in ses) / len(ses))
                print(f"| {label} | {len(errs)} | {100 * rms:.2f}% | {100 * max(errs):.2f}% | {100 * se:.2f}% |")
            for name, es in sets.items():
                rms = math.sqrt(sum(e * e for e, _ in es) / len(es))
                se = math.sqrt(sum(s * s for _, s in es) / len(es))
                print(f"| **{name}** | {len(es)} | {100 * rms:.2f}% | {100 * max(e for e, _ in es):.2f}% | {100 * se:.2f}% |")


if __name__ == "__main__":
    main()
