#!/usr/bin/env python3
"""The stored solution at points on every kind of surface of an office.

The desk study (two_pass.py) probes work planes, which the direct light
dominates. This one probes every surface: walls, ceiling, floor, the tops
of lamps, the sides and undersides of furniture, the insides of shelves,
where most or all of the light is reflected light. For the generated
office of --faces faces (`penumbra generate`, seed 1) it puts N points on
its faces (half of them one per face drawn uniformly over the faces, so
that small furniture faces count, half drawn by area; emitters left out;
seed 7: the same points every run), computes the path-traced reference
there (`reference --total`, --paths a point), then solves with each of
--indirect-meshes (two passes, the default method at max-edge 1 m with
`--significance 0.03`) and, with --one-pass, the same discontinuity mesh in
one pass, and prints per run: global elements, CPU seconds of the whole
solve (user + system of the child), peak memory, and over the points whose
reference B is at least --floor W/m^2 (darker points are mostly inside
closed gaps, where the reference's own noise dominates), the relative RMS
of B, the median, 90th and 95th percentiles and the worst of the per-point
relative errors of B summed over channels. The reference's own median
relative standard error is printed: an error near it is not resolved.

    /usr/bin/python3 bench/scale/surface_points.py [--faces 300] [--points 300]
        [--paths 262144] [--indirect-meshes 1.0] [--one-pass] [--floor 1.0] [--out DIR]

(PENUMBRA=BINARY runs another binary than build/release/src/app/penumbra:
the comparison of two builds is two runs with the same --out, whose points
and reference are reused.)
"""
import argparse
import csv
import json
import math
import os
import random
import subprocess
import sys
import tempfile

from offices import BIN, cpu_of, generate_office, office_polygons


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def norm(a):
    return math.sqrt(dot(a, a))


def inside(polygon, p, normal):
    """Point-in-polygon for p in the polygon's plane (projected on the
    plane of the two coordinates the normal varies least along)."""
    k = max(range(3), key=lambda i: abs(normal[i]))
    u, v = [i for i in range(3) if i != k]
    x, y = p[u], p[v]
    hit = False
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        if (a[v] > y) != (b[v] > y):
            t = (y - a[v]) / (b[v] - a[v])
            if x < a[u] + t * (b[u] - a[u]):
                hit = not hit
    return hit


def surface_points(scene, count, out):
    emitters = {"sun", "luminaire"}
    faces = [poly for material, poly in office_polygons(scene) if material not in emitters]
    # Newell's normal of each polygon (any winding, concave too) and its
    # fan's triangles for sampling; points the polygon does not contain
    # (a concave face's fan covers its notches) are drawn again.
    shapes = []
    for f in faces:
        n = [0.0, 0.0, 0.0]
        for i in range(len(f)):
            a, b = f[i], f[(i + 1) % len(f)]
            n[0] += (a[1] - b[1]) * (a[2] + b[2])
            n[1] += (a[2] - b[2]) * (a[0] + b[0])
            n[2] += (a[0] - b[0]) * (a[1] + b[1])
        length = norm(n)
        if length == 0:
            continue
        n = tuple(x / length for x in n)
        tris = [(f[0], f[k], f[k + 1]) for k in range(1, len(f) - 1)]
        areas = [norm(cross(sub(b, a), sub(c, a))) / 2 for a, b, c in tris]
        shapes.append((f, n, tris, areas, length / 2))
    rng = random.Random(7)
    out.write("x,y,z,nx,ny,nz\n")
    written = 0
    while written < count:
        if written % 2 == 0:
            f, n, tris, areas, _ = rng.choice(shapes)
        else:
            f, n, tris, areas, _ = rng.choices(shapes, weights=[s[4] for s in shapes])[0]
        a, b, c = rng.choices(tris, weights=areas)[0]
        s, t = rng.random(), rng.random()
        if s + t > 1:
            s, t = 1 - s, 1 - t
        p = tuple(a[j] + s * (b[j] - a[j]) + t * (c[j] - a[j]) for j in range(3))
        if not inside(f, p, n):
            continue
        out.write(",".join(f"{x:.9f}" for x in p + n) + "\n")
        written += 1


def errors(reference, probed, floor):
    num = den = 0.0
    rel, se = [], []
    for r, g in zip(reference, probed):
        try:
            R = [float(r["B_" + c]) for c in "rgb"]
            G = [float(g["B_" + c]) for c in "rgb"]
        except (KeyError, ValueError):
            continue
        if any(math.isnan(x) for x in R + G) or int(r["paths"]) == 0 or sum(R) < floor:
            continue
        num += sum((x - y) ** 2 for x, y in zip(G, R))
        den += sum(x * x for x in R)
        rel.append(abs(sum(G) - sum(R)) / sum(R))
        se.append(sum(float(r["B_se_" + c]) for c in "rgb") / sum(R))
    rel.sort()
    se.sort()
    pick = lambda q: 100 * rel[min(len(rel) - 1, int(q * len(rel)))]
    return len(rel), 100 * math.sqrt(num / den), pick(0.5), pick(0.9), pick(0.95), 100 * rel[-1], 100 * se[len(se) // 2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--faces", type=int, default=300)
    ap.add_argument("--points", type=int, default=300)
    ap.add_argument("--paths", type=int, default=262144)
    ap.add_argument("--indirect-meshes", default="1.0")
    ap.add_argument("--one-pass", action="store_true")
    ap.add_argument("--floor", type=float, default=1.0)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    work = a.out or tempfile.mkdtemp(prefix="penumbra-surfaces-")
    os.makedirs(work, exist_ok=True)
    scene = os.path.join(work, f"office{a.faces}.json")
    if not os.path.exists(scene):
        generate_office(work, a.faces)
    points = os.path.join(work, f"surfaces{a.faces}.csv")
    reference = os.path.join(work, f"surfaces{a.faces}_reference.csv")
    if not os.path.exists(reference):
        with open(points, "w") as f:
            surface_points(scene, a.points, f)
        subprocess.run([BIN, "reference", scene, points, "--total", "--paths", str(a.paths), "-o",
                        reference], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ref = list(csv.DictReader(open(reference)))
    runs = [(f"two passes {m}", ["--significance", "0.03", "--indirect-mesh", m])
            for m in a.indirect_meshes.split(",")]
    if a.one_pass:
        runs.append(("one pass", ["--significance", "0.03"]))
    tag = os.path.basename(BIN) if "PENUMBRA" in os.environ else "build"
    print(f"binary {BIN}")
    print("| run | global elements | CPU s | peak MB | points | relative RMS | median | 90th pct | 95th pct | worst | reference se (median) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for label, extra in runs:
        out = os.path.join(work, f"office{a.faces}_{tag}_{label.replace(' ', '_')}")
        cpu = cpu_of([BIN, "solve", scene, "-o", out, "--max-edge", "1.0", "--no-image"] + extra)
        st = json.load(open(os.path.join(out, "stats.json")))
        probed = out + "_surfaces.csv"
        subprocess.run([BIN, "probe", out, points, "-o", probed], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        n, rms, median, p90, p95, worst, se = errors(ref, list(csv.DictReader(open(probed))), a.floor)
        globals_ = st.get("indirect", {}).get("unknowns", "")
        print(f"| {label} | {globals_} | {cpu:.1f} | {st['peak_rss_bytes'] / 1e6:.0f} | {n} | {rms:.2f}% | "
              f"{median:.2f}% | {p90:.2f}% | {p95:.1f}% | {worst:.0f}% | {se:.2f}% |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
