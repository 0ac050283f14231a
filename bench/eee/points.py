#!/usr/bin/env python3
# Probe points across the EEE curves of a lines.json (docs/PERFORMANCE.md, "EEE events"):
# at +-1, 3, 6 mm from every other chord's middle, along its normal, on a
# receiver in the plane y = 0 (the skew strips' floor).
# Usage: points.py LINES.json POINTS.csv
import json, math, sys
j = json.load(open(sys.argv[1]))
out = ["x,y,z,nx,ny,nz"]
for c in j["eee_curves"]:
    p = c["points"]
    for k in range(0, len(p) - 1, 2):
        a, b = p[k], p[k + 1]
        m = [(a[i] + b[i]) / 2 for i in range(3)]
        d = [b[0] - a[0], b[2] - a[2]]
        l = math.hypot(*d)
        n = [-d[1] / l, d[0] / l]
        for s in (-6e-3, -3e-3, -1e-3, 1e-3, 3e-3, 6e-3):
            out.append("%.9f,0,%.9f,0,1,0" % (m[0] + s * n[0], m[2] + s * n[1]))
open(sys.argv[2], "w").write("\n".join(out) + "\n")
print(len(out) - 1, "points")
