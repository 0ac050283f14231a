#!/usr/bin/env python3
"""The stored solution against the path-traced reference on the Cornell box.

For each method (mesh, basis, size, link tolerance) solves the Cornell box
with all bounces, probes the stored solution (B as the basis interpolates
it, `penumbra probe`) at the reference's points and prints the RMS over
points of the relative error |B - B_ref| / |B_ref| (RGB vector norms), the
relative RMS (sqrt of sum |B - B_ref|^2 over sum |B_ref|^2), the median and
90th percentile of the relative error, the
CPU seconds of the whole solve (children's user + system time) and its peak
memory. The reference is `penumbra reference --total` output (CSV with
B_r.. and B_se_r..); its own RMS relative standard error is printed too: an
error near it is not resolved.

    /usr/bin/python3 bench/scale/cornell_target.py REFERENCE.csv POINTS.csv [--exclude-lamp-band M] [--only LABEL]

--only LABEL runs the one method of that label.

--exclude-lamp-band M leaves out the ceiling points within M metres of the
lamp's outline, where the lamp (1 mm under the ceiling) casts a sharp
shadow of reflected light that no mesh edge follows yet: a diagnostic of
the rest, not the measure.
"""
import csv
import json
import math
import os
import resource
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(ROOT, "build", "release", "src", "app", "penumbra")
SCENE = os.path.join(ROOT, "scenes", "cornell_box.json")

METHODS = [
    # (label, solve arguments)
    ("uniform constant", ["--mesh", "uniform", "--basis", "constant"]),
    ("discontinuity linear", ["--mesh", "discontinuity", "--basis", "linear"]),
    ("discontinuity linear, t 0.3", ["--mesh", "discontinuity", "--basis", "linear", "--link-tolerance", "0.3"]),
    ("discontinuity linear 0.05", ["--mesh", "discontinuity", "--basis", "linear", "--max-edge", "0.05"]),
    ("discontinuity linear 0.05, t 0.3", ["--mesh", "discontinuity", "--basis", "linear", "--max-edge", "0.05", "--link-tolerance", "0.3"]),
    ("discontinuity linear 0.035", ["--mesh", "discontinuity", "--basis", "linear", "--max-edge", "0.035"]),
    ("discontinuity quadratic", ["--mesh", "discontinuity", "--basis", "quadratic"]),
    ("discontinuity quadratic, t 0.3", ["--mesh", "discontinuity", "--basis", "quadratic", "--link-tolerance", "0.3"]),
    ("discontinuity quadratic 0.08, t 0.3", ["--mesh", "discontinuity", "--basis", "quadratic", "--max-edge", "0.08", "--link-tolerance", "0.3"]),
    ("discontinuity quadratic 0.05", ["--mesh", "discontinuity", "--basis", "quadratic", "--max-edge", "0.05"]),
    ("discontinuity linear, dense", ["--mesh", "discontinuity", "--basis", "linear", "--transport", "dense"]),
    ("discontinuity linear, 1 reflector", ["--mesh", "discontinuity", "--basis", "linear", "--secondary-sources", "1"]),
    ("discontinuity quadratic, 1 reflector", ["--mesh", "discontinuity", "--basis", "quadratic", "--secondary-sources", "1"]),
    ("discontinuity quadratic, 2 reflectors", ["--mesh", "discontinuity", "--basis", "quadratic", "--secondary-sources", "2"]),
    ("discontinuity quadratic, 4 reflectors", ["--mesh", "discontinuity", "--basis", "quadratic", "--secondary-sources", "4"]),
    # Two passes: a global 0.05 m solution gathered at every DOF, or at
    # the gather cache's records (docs/architecture.md, "Two passes").
    ("two passes 0.05, every point", ["--indirect-mesh", "0.05", "--gather-accuracy", "0"]),
    ("two passes 0.05, accuracy 0.05", ["--indirect-mesh", "0.05", "--gather-accuracy", "0.05"]),
    ("two passes 0.05, accuracy 0.1", ["--indirect-mesh", "0.05", "--gather-accuracy", "0.1"]),
    ("two passes 0.05, accuracy 0.2", ["--indirect-mesh", "0.05", "--gather-accuracy", "0.2"]),
]


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


# The lamp's outline on the ceiling (x, z), from the OBJ; it hangs 1 mm below.
LAMP = (0.213, 0.343, 0.227, 0.332)


def near_lamp(r, band):
    """A ceiling point within `band` metres outside the lamp's outline."""
    if band <= 0 or abs(float(r["y"]) - 0.5487) > 1e-3:
        return False
    x, z = float(r["x"]), float(r["z"])
    return LAMP[0] - band <= x <= LAMP[1] + band and LAMP[2] - band <= z <= LAMP[3] + band


def main():
    band = 0.0
    if "--exclude-lamp-band" in sys.argv:
        k = sys.argv.index("--exclude-lamp-band")
        band = float(sys.argv[k + 1])
        del sys.argv[k:k + 2]
        print(f"(diagnostic: ceiling points within {band} m of the lamp's outline left out)")
    only = None
    if "--only" in sys.argv:
        k = sys.argv.index("--only")
        only = sys.argv[k + 1]
        del sys.argv[k:k + 2]
    ref = read(sys.argv[1])
    src = [r for r in ref if r["face"] != "-1"]
    se = []
    for r in src:
        b = [float(r[f"B_{c}"]) for c in "rgb"]
        s = [float(r[f"B_se_{c}"]) for c in "rgb"]
        se.append(math.sqrt(sum(x * x for x in s)) / math.sqrt(sum(x * x for x in b)))
    print(f"reference: {len(src)} points, RMS relative SE {100 * math.sqrt(sum(x * x for x in se) / len(se)):.3f}%")
    normals = sys.argv[2] if len(sys.argv) > 2 else None
    if normals is None:
        sys.exit("usage: cornell_target.py REFERENCE.csv POINTS.csv (the points the reference was made at)")
    print("| method | unknowns | CPU s | peak MB | RMS of relative error | relative RMS | median | 90th pct |")
    print("|---|---|---|---|---|---|---|---|")
    for label, args in METHODS:
        if only is not None and label != only:
            continue
        out = tempfile.mkdtemp(prefix="penumbra_target_")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run([BIN, "solve", SCENE, "-o", out, "--no-image"] + args, capture_output=True, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode:
            print(f"| {label} | failed: {p.stderr.strip()[-200:]} |")
            continue
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        with open(os.path.join(out, "stats.json")) as f:
            st = json.load(f)
        probe = os.path.join(out, "probe.csv")
        subprocess.run([BIN, "probe", out, normals, "-o", probe], check=True, capture_output=True)
        rows = read(probe)
        errs = []
        num = den = 0.0
        for r, q in zip(ref, rows):
            if r["face"] == "-1" or q["face"] == "-1" or near_lamp(r, band):
                continue
            b = [float(r[f"B_{c}"]) for c in "rgb"]
            a = [float(q[f"B_{c}"]) for c in "rgb"]
            e2 = sum((x - y) ** 2 for x, y in zip(a, b))
            n2 = sum(x * x for x in b)
            errs.append(math.sqrt(e2 / n2))
            num += e2
            den += n2
        rms = math.sqrt(sum(e * e for e in errs) / len(errs))
        errs.sort()
        print(f"| {label} | {st['dofs']:,} | {cpu:.1f} | {st['peak_rss_bytes'] / 1e6:.0f} | {100 * rms:.2f}% | "
              f"{100 * math.sqrt(num / den):.2f}% | {100 * errs[len(errs) // 2]:.2f}% | "
              f"{100 * errs[int(0.9 * len(errs))]:.2f}% |", flush=True)


if __name__ == "__main__":
    main()
