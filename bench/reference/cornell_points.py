#!/usr/bin/env python3
"""Probe points on the walls of the Cornell box (scenes/cornell_box.obj).

A K x K grid of cell centres (default 12) on each of the five walls (floor,
ceiling, back, left, right), leaving out the floor points under the two
blocks and the ceiling points above the light (enclosed: the 1 mm gap and
the blocks' insides, where no light goes). The left (red) wall is not
planar: it is two triangles split along its diagonal A-C, and a point is
put on its own triangle's plane; the K points on the diagonal itself are
left out: the other triangle passes through them, and the exact
back-projection (which excludes only the receiving face) counts it as an
occluder touching the point, which darkens them to 0 - 5% of their
neighbours' direct light (a degenerate point, not a shadow the solution
should have). With K = 12: 679 points.

    python3 bench/reference/cornell_points.py [K] > points.csv
"""
import sys


def inside(poly, x, z):
    """Even-odd test of (x, z) against a polygon in the floor plane."""
    c = False
    for i in range(len(poly)):
        (x1, z1), (x2, z2) = poly[i], poly[(i + 1) % len(poly)]
        if (z1 > z) != (z2 > z) and x < x1 + (z - z1) * (x2 - x1) / (z2 - z1):
            c = not c
    return c


# The blocks' footprints on the floor (x, z), from the OBJ.
SHORT = [(0.13, 0.065), (0.082, 0.225), (0.24, 0.272), (0.29, 0.114)]
TALL = [(0.423, 0.247), (0.265, 0.296), (0.314, 0.456), (0.472, 0.406)]
# The left wall's corners: A, B on the floor, C, D on the ceiling.
A, B, C, D = (0.5528, 0, 0), (0.5496, 0, 0.5592), (0.556, 0.5488, 0.5592), (0.556, 0.5488, 0)


def points(k):
    pts = []
    g = [(i + 0.5) / k for i in range(k)]
    for a in g:
        for b in g:
            x, z = a * 0.5496, b * 0.5592
            if not (inside(SHORT, x, z) or inside(TALL, x, z)):
                pts.append((x, 0, z, 0, 1, 0))  # floor
            x, z = a * 0.556, b * 0.5592
            if not (0.213 <= x <= 0.343 and 0.227 <= z <= 0.332):
                pts.append((x, 0.5488, z, 0, -1, 0))  # ceiling, not above the light
            pts.append((a * 0.5496, b * 0.5488, 0.5592, 0, 0, -1))  # back
            pts.append((0, b * 0.5488, a * 0.5592, 1, 0, 0))  # right (green)
            if a == b:
                continue  # on the crease A-C: see the docstring
            if a > b:  # left (red): triangle A B C
                p = [A[i] + a * (B[i] - A[i]) + b * (C[i] - B[i]) for i in range(3)]
            else:  # triangle A C D
                p = [A[i] + b * (D[i] - A[i]) + a * (C[i] - D[i]) for i in range(3)]
            pts.append((p[0], p[1], p[2], -1, 0, 0))
    return pts


def main():
    k = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    out = ["x,y,z,nx,ny,nz"]
    out += [",".join("%.9g" % v for v in p) for p in points(k)]
    print("\n".join(out))


if __name__ == "__main__":
    main()
