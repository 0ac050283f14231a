#!/usr/bin/env python3
"""Accuracy and cost study: Heckbert 1992's figure 2 in 3-D.

    python3 bench/accuracy/run.py [--penumbra build/release/src/app/penumbra]
                                  [--out docs/results/accuracy] [--scenes a,b,c,d] [--quick]

Six methods, {uniform, discontinuity} mesh x {constant, Gouraud, linear}
elements, over a range of --max-edge, on
  (a) a triangle under a nearby square light   (scenes/paper_a_square_light.json)
  (b) a triangle under a distant small light   (scenes/paper_b_distant_light.json)
  (c) a nearly touching occluder               (scenes/paper_c_touching.json)
all direct light only (`--direct-only`) against the exact back-projection
(`penumbra error OUT --reference exact`), and
  (d) the Cornell box with interreflection against a fine discontinuity +
      linear solution, whose own convergence is measured too.
The error is the L2 norm of the difference of the reflected radiosity B - E
over all faces, relative to the reference's (docs/usage.md, `error`).

Writes OUT/study.csv (one row per run: elements, DOFs, L2 error, seconds per
stage, peak memory), OUT/<scene>_error_vs_elements.png and
OUT/<scene>_error_vs_time.png (log-log), and OUT/headline.json (at equal
error, the DOF and time ratios of uniform + constant to discontinuity +
linear). Needs python3-matplotlib for the plots (apt-get install
python3-matplotlib); without it the CSV is still written.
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

SCENES = {
    "a": ("paper_a_square_light", "triangle under a nearby square light"),
    "b": ("paper_b_distant_light", "triangle under a distant small light"),
    "c": ("paper_c_touching", "nearly touching occluder"),
    "d": ("cornell_box", "Cornell box, interreflection"),
}
METHODS = [(mesh, basis) for mesh in ("uniform", "discontinuity")
           for basis in ("constant", "gouraud", "linear")]
# --max-edge ranges (metres), halving. Scenes (a)-(c) have a 4 m floor; the
# Cornell box is 0.56 m across.
EDGES = {
    "a": [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125],
    "b": [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125],
    "c": [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125],
    "d": [0.16, 0.08, 0.04, 0.02],
}
QUICK_EDGES = {"a": [0.5, 0.25, 0.125], "b": [0.5, 0.25, 0.125], "c": [0.5, 0.25, 0.125],
               "d": [0.16, 0.08]}
# The Cornell reference: discontinuity mesh + linear elements at this size,
# and at twice it to show how far the reference itself has converged.
CORNELL_REFERENCE_EDGE = 0.0125
TARGET_ERROR = 0.01  # the headline is read at 1% relative L2 error


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    return r.stdout


def solve(args, scene, out, mesh, basis, edge, direct_only):
    cmd = [args.penumbra, "solve", scene, "-o", out, "--mesh", mesh, "--basis", basis,
           "--max-edge", repr(edge), "--no-image", "--threads", str(args.threads)]
    if direct_only:
        cmd.append("--direct-only")
    t0 = time.time()
    run(cmd)
    wall = time.time() - t0
    with open(os.path.join(out, "stats.json")) as f:
        return json.load(f), wall


def error(args, out, reference):
    path = os.path.join(out, "error.json")
    run([args.penumbra, "error", out, "--reference", reference, "-o", path,
         "--threads", str(args.threads)])
    with open(path) as f:
        return json.load(f)


def row_of(key, mesh, basis, edge, stats, wall, err, reference):
    s = stats["seconds"]
    return {
        "scene": key, "mesh": mesh, "basis": basis, "max_edge": edge,
        "elements": stats["elements"], "dofs": stats["dofs"],
        "critical_segments": stats["critical_segments"],
        "relative_l2": err["summary"]["relative"], "absolute_l2": err["summary"]["absolute"],
        "reference": reference,
        "seconds_critical": s["critical"], "seconds_mesh": s["mesh"],
        "seconds_transport": s["transport"], "seconds_solve": s["solve"],
        "seconds_total": s["total"], "seconds_wall": round(wall, 3),
        "peak_rss_bytes": stats["peak_rss_bytes"],
    }


def at_error(rows, x_key, target):
    """x (DOFs or seconds) where the error curve crosses `target`, by
    log-log interpolation between the two runs around it; extrapolated from
    the last two runs (flagged) when the curve does not reach it."""
    pts = sorted(((r[x_key], r["relative_l2"]) for r in rows if r["relative_l2"]), key=lambda p: p[0])
    pts = [(math.log(x), math.log(e)) for x, e in pts if x > 0 and e > 0]
    if len(pts) < 2:
        return None, False
    lt = math.log(target)
    for (x0, e0), (x1, e1) in zip(pts, pts[1:]):
        if (e0 - lt) * (e1 - lt) <= 0 and e0 != e1:
            return math.exp(x0 + (lt - e0) * (x1 - x0) / (e1 - e0)), False
    # Not bracketed: extrapolate along the finest (or coarsest) two points.
    (x0, e0), (x1, e1) = (pts[-2], pts[-1]) if pts[-1][1] > lt else (pts[0], pts[1])
    if e1 == e0:
        return None, True
    return math.exp(x0 + (lt - e0) * (x1 - x0) / (e1 - e0)), True


def plot(rows, key, label, out_dir):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plots (apt-get install python3-matplotlib)", file=sys.stderr)
        return
    styles = {"constant": ":", "gouraud": "--", "linear": "-"}
    colours = {"uniform": "tab:blue", "discontinuity": "tab:red"}
    for x_key, x_label, name in (("elements", "elements", "error_vs_elements"),
                                 ("seconds_total", "total time, s", "error_vs_time")):
        fig, ax = plt.subplots(figsize=(5.2, 4.2), dpi=110)
        for mesh, basis in METHODS:
            pts = sorted((r[x_key], r["relative_l2"]) for r in rows
                         if r["scene"] == key and r["mesh"] == mesh and r["basis"] == basis
                         and r["relative_l2"])
            if not pts:
                continue
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], styles[basis], marker="o",
                      markersize=3.5, color=colours[mesh], label=f"{mesh} + {basis}")
        ax.set_xlabel(x_label)
        ax.set_ylabel("relative L2 error of B - E")
        ax.set_title(f"({key}) {label}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, f"{key}_{name}.png"))
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--penumbra", default=os.path.join(ROOT, "build/release/src/app/penumbra"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/results/accuracy"))
    ap.add_argument("--scenes", default="a,b,c,d")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="three sizes per scene, for a smoke run")
    ap.add_argument("--keep", help="keep the solutions in this folder")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    work = args.keep or tempfile.mkdtemp(prefix="penumbra_accuracy_")
    os.makedirs(work, exist_ok=True)
    edges = QUICK_EDGES if args.quick else EDGES
    rows, reference_rows = [], []
    for key in args.scenes.split(","):
        scene_name, label = SCENES[key]
        scene = os.path.join(ROOT, "scenes", scene_name + ".json")
        direct_only = key != "d"
        reference = "exact"
        if key == "d":
            # The fine reference and one at twice its size: their difference
            # bounds how far the reference is from converged.
            ref = os.path.join(work, "d_reference")
            ref2 = os.path.join(work, "d_reference_coarser")
            for out, edge in ((ref, CORNELL_REFERENCE_EDGE), (ref2, 2 * CORNELL_REFERENCE_EDGE)):
                stats, wall = solve(args, scene, out, "discontinuity", "linear", edge, False)
                print(f"reference {edge}: {stats['dofs']} DOFs, {wall:.1f} s", flush=True)
            err = error(args, ref2, ref)
            reference_rows.append(row_of(key, "discontinuity", "linear", 2 * CORNELL_REFERENCE_EDGE,
                                         stats, wall, err, "reference"))
            print(f"reference self-convergence: {err['summary']['relative']:.4%}", flush=True)
            reference = ref
        for mesh, basis in METHODS:
            for edge in edges[key]:
                out = os.path.join(work, f"{key}_{mesh}_{basis}_{edge}")
                stats, wall = solve(args, scene, out, mesh, basis, edge, direct_only)
                err = error(args, out, reference)
                rows.append(row_of(key, mesh, basis, edge, stats, wall, err,
                                   "exact" if key != "d" else "fine discontinuity + linear"))
                r = rows[-1]
                print(f"({key}) {mesh:13s} {basis:8s} h={edge:<8g} dofs={r['dofs']:<7d} "
                      f"err={r['relative_l2']:.4%} t={r['seconds_total']:.2f}s", flush=True)
        plot(rows, key, label, args.out)
    fields = list(rows[0].keys())
    with open(os.path.join(args.out, "study.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(reference_rows + rows)
    headline = {}
    for key in args.scenes.split(","):
        uc = [r for r in rows if r["scene"] == key and r["mesh"] == "uniform" and r["basis"] == "constant"]
        dl = [r for r in rows if r["scene"] == key and r["mesh"] == "discontinuity" and r["basis"] == "linear"]
        h = {"target_relative_l2": TARGET_ERROR}
        for x_key in ("elements", "dofs", "seconds_total"):
            xu, eu = at_error(uc, x_key, TARGET_ERROR)
            xd, ed = at_error(dl, x_key, TARGET_ERROR)
            h[x_key] = {"uniform_constant": xu, "uniform_constant_extrapolated": eu,
                        "discontinuity_linear": xd, "discontinuity_linear_extrapolated": ed,
                        "ratio": (xu / xd) if xu and xd else None}
        # At the finest common size: the error ratio.
        finest = min(r["max_edge"] for r in uc)
        eu = [r["relative_l2"] for r in uc if r["max_edge"] == finest]
        ed = [r["relative_l2"] for r in dl if r["max_edge"] == finest]
        if eu and ed and ed[0]:
            h["finest_max_edge"] = finest
            h["error_ratio_at_finest_max_edge"] = eu[0] / ed[0]
        headline[key] = h
    with open(os.path.join(args.out, "headline.json"), "w") as f:
        json.dump(headline, f, indent=2)
    print(json.dumps(headline, indent=2))


if __name__ == "__main__":
    main()
