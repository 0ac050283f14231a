#!/usr/bin/env python3
"""Probe points on the desk tops of a generated office (penumbra generate).

Reads the OBJ beside OFFICE.json, takes every face of material `desk_top`
whose normal points up (the top, at desk height), and puts K points on each
at fixed pseudo-random positions (seed 1: the same points every run), as a
lighting designer's work-plane probes. Writes x,y,z,nx,ny,nz to stdout.

    /usr/bin/python3 bench/scale/desk_points.py OFFICE.json [K] > points.csv
"""
import random
import sys

from offices import office_polygons


def main():
    scene = sys.argv[1]
    k = int(sys.argv[2]) if len(sys.argv) > 2 else 4
    tops = []
    for material, poly in office_polygons(scene):
        if material != "desk_top":
            continue
        a, b, c = poly[0], poly[1], poly[2]
        u = [b[i] - a[i] for i in range(3)]
        v = [c[i] - a[i] for i in range(3)]
        ny = u[2] * v[0] - u[0] * v[2]
        if ny > 0 and abs(a[1] - b[1]) < 1e-9 and abs(a[1] - c[1]) < 1e-9:
            tops.append(poly)
    rng = random.Random(1)
    print("x,y,z,nx,ny,nz")
    for poly in tops:
        for _ in range(k):
            # A convex quad: a random point of a random one of its two
            # triangles, weighted by area, kept 2 cm inside by shrinking
            # towards the centroid.
            cx = sum(p[0] for p in poly) / len(poly)
            cz = sum(p[2] for p in poly) / len(poly)
            t = rng.randrange(len(poly) - 2)
            a, b, c = poly[0], poly[t + 1], poly[t + 2]
            r1, r2 = rng.random(), rng.random()
            if r1 + r2 > 1:
                r1, r2 = 1 - r1, 1 - r2
            x = a[0] + r1 * (b[0] - a[0]) + r2 * (c[0] - a[0])
            z = a[2] + r1 * (b[2] - a[2]) + r2 * (c[2] - a[2])
            x, z = cx + 0.9 * (x - cx), cz + 0.9 * (z - cz)
            print(f"{x:.9g},{a[1]:.9g},{z:.9g},0,1,0")


if __name__ == "__main__":
    main()
