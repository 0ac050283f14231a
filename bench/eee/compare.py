#!/usr/bin/env python3
# RMS and worst of probe B - reference B (red channel) over the points, of
# the largest reference B. Usage: compare.py REFERENCE.csv PROBE.csv
import csv, sys, math
ref = list(csv.DictReader(open(sys.argv[1])))
got = list(csv.DictReader(open(sys.argv[2])))
top = max(float(r["B_r"]) for r in ref)
e = [(float(g["B_r"]) - float(r["B_r"])) / top for r, g in zip(ref, got)]
rms = math.sqrt(sum(x * x for x in e) / len(e))
print("points %d  RMS %.4f%%  max %.4f%% of the largest B" % (len(e), 100 * rms, 100 * max(abs(x) for x in e)))
