#!/usr/bin/env python3
"""Accuracy and cost study: Heckbert 1992's figure 2 in 3-D.

    python3 bench/accuracy/run.py [--penumbra build/release/src/app/penumbra]
                                  [--out docs/results/accuracy] [--scenes a,b,c,d] [--quick]

Eight methods, {uniform, discontinuity} mesh x {constant, Gouraud, linear,
quadratic} elements, over a range of --max-edge, on
  (a) a triangle under a nearby square light   (scenes/paper_a_square_light.json)
  (b) a triangle under a distant small light   (scenes/paper_b_distant_light.json)
  (c) a nearly touching occluder               (scenes/paper_c_touching.json)
all direct light only (`--direct-only`) against the exact back-projection
(`penumbra error OUT --reference exact`), and
  (d) the Cornell box with interreflection against a fine discontinuity +
      quadratic solution, whose own convergence is measured too.
The error is the L2 norm of the difference of the reflected radiosity B - E
over all faces, relative to the reference's (docs/usage.md, `error`).

Writes OUT/study.csv (one row per run: elements, DOFs, L2 error, seconds per
stage, peak memory), OUT/<scene>_error_vs_elements.png and
OUT/<scene>_error_vs_time.png (log-log), and OUT/headline.json (at equal
error, the DOF and time ratios of uniform + constant to discontinuity +
linear). The plots need Debian's python3-matplotlib (apt-get install
python3-matplotlib, then run with /usr/bin/python3); without it the CSV is
still written, and `--plot-only` redraws from it later.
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
           for basis in ("constant", "gouraud", "linear", "quadratic")]
# --max-edge ranges (metres), halving. Scenes (a)-(c) have a 4 m floor; the
# Cornell box is 0.56 m across.
EDGES = {
    "a": [1.0, 0.5, 0.25, 0.125, 0.0625],
    "b": [1.0, 0.5, 0.25, 0.125, 0.0625],
    "c": [1.0, 0.5, 0.25, 0.125, 0.0625],
    "d": [0.16, 0.08, 0.04],
}
QUICK_EDGES = {"a": [0.5, 0.25, 0.125], "b": [0.5, 0.25, 0.125], "c": [0.5, 0.25, 0.125],
               "d": [0.16, 0.08]}
# The Cornell reference: discontinuity mesh + quadratic elements at this
# size, and at twice it to show how far the reference itself has converged.
CORNELL_REFERENCE_EDGE = 0.03
CORNELL_REFERENCE_BASIS = "quadratic"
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
         "--level", str(args.level), "--threads", str(args.threads)])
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
    """x (elements, DOFs or seconds) where a method's error curve crosses
    `target`, by log-log interpolation between the two runs around it.
    Returns (x, how): how is "interpolated"; "upper bound" when even the
    coarsest run is below the target (x is that run's); "extrapolated" along
    the finest two runs when no run reaches it, if they still converge (slope
    steeper than -0.1) and the target is within 10x of the last run's x;
    otherwise (None, "not reached")."""
    pts = sorted(((r[x_key], r["relative_l2"]) for r in rows if r["relative_l2"]), key=lambda p: p[0])
    pts = [(math.log(x), math.log(e)) for x, e in pts if x > 0 and e > 0]
    if not pts:
        return None, "no runs"
    lt = math.log(target)
    if all(e <= lt for _, e in pts):
        return math.exp(pts[0][0]), "upper bound"
    for (x0, e0), (x1, e1) in zip(pts, pts[1:]):
        if e0 > lt >= e1:
            return math.exp(x0 + (lt - e0) * (x1 - x0) / (e1 - e0)), "interpolated"
    if len(pts) >= 2:
        (x0, e0), (x1, e1) = pts[-2], pts[-1]
        slope = (e1 - e0) / (x1 - x0) if x1 != x0 else 0
        if slope < -0.1:
            x = x1 + (lt - e1) / slope
            if x - x1 <= math.log(10):
                return math.exp(x), "extrapolated"
    return None, "not reached"


def plot(rows, key, label, out_dir):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no plots (apt-get install python3-matplotlib)", file=sys.stderr)
        return
    styles = {"constant": ":", "gouraud": "--", "linear": "-", "quadratic": "-."}
    colours = {"uniform": "tab:blue", "discontinuity": "tab:red"}
    markers = {"constant": "o", "gouraud": "s", "linear": "^", "quadratic": "D"}
    for x_key, x_label, name in (("elements", "elements", "error_vs_elements"),
                                 ("seconds_total", "total time, s", "error_vs_time")):
        fig, ax = plt.subplots(figsize=(5.2, 4.2), dpi=110)
        for mesh, basis in METHODS:
            pts = sorted((r[x_key], r["relative_l2"]) for r in rows
                         if r["scene"] == key and r["mesh"] == mesh and r["basis"] == basis
                         and r["relative_l2"])
            if not pts:
                continue
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], styles[basis], marker=markers[basis],
                      markersize=3.5, color=colours[mesh], label=f"{mesh} + {basis}")
        ax.set_xlabel(x_label)
        ax.set_ylabel("relative L2 error of B - E")
        ax.set_title(f"({key}) {label}", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, f"{key}_{name}.png"))
        plt.close(fig)


def numeric(row):
    out = {}
    for k, v in row.items():
        try:
            out[k] = float(v) if k in ("max_edge", "relative_l2", "absolute_l2") or "seconds" in k \
                else int(v)
        except ValueError:
            out[k] = v
    return out


def headline_of(rows, scenes):
    headline = {}
    for key in scenes:
        uc = [r for r in rows if r["scene"] == key and r["mesh"] == "uniform" and r["basis"] == "constant"]
        dl = [r for r in rows if r["scene"] == key and r["mesh"] == "discontinuity" and r["basis"] == "linear"]
        dq = [r for r in rows if r["scene"] == key and r["mesh"] == "discontinuity" and r["basis"] == "quadratic"]
        if not uc or not dl:
            continue
        h = {"target_relative_l2": TARGET_ERROR}
        for x_key in ("elements", "dofs", "seconds_total"):
            xu, hu = at_error(uc, x_key, TARGET_ERROR)
            xd, hd = at_error(dl, x_key, TARGET_ERROR)
            xq, hq = at_error(dq, x_key, TARGET_ERROR)
            h[x_key] = {"uniform_constant": xu, "uniform_constant_how": hu,
                        "discontinuity_linear": xd, "discontinuity_linear_how": hd,
                        "ratio": (xu / xd) if xu and xd else None,
                        "discontinuity_quadratic": xq, "discontinuity_quadratic_how": hq,
                        "ratio_quadratic": (xu / xq) if xu and xq else None}
        finest = min(r["max_edge"] for r in uc)
        eu = [r["relative_l2"] for r in uc if r["max_edge"] == finest]
        ed = [r["relative_l2"] for r in dl if r["max_edge"] == finest]
        eq = [r["relative_l2"] for r in dq if r["max_edge"] == finest]
        if eu and ed and ed[0]:
            h["finest_max_edge"] = finest
            h["error_ratio_at_finest_max_edge"] = eu[0] / ed[0]
        if eu and eq and eq[0]:
            h["error_ratio_quadratic_at_finest_max_edge"] = eu[0] / eq[0]
        headline[key] = h
    return headline


def tables(rows):
    """The markdown tables of docs/RESULTS.md: per scene, error (DOFs) per
    method and max-edge, and the factor by which each method's error falls
    per halving of max-edge."""
    methods = [(m, b) for m in ("uniform", "discontinuity")
               for b in ("constant", "gouraud", "linear", "quadratic")]
    out = []
    for key in sorted({r["scene"] for r in rows}):
        edges = sorted({r["max_edge"] for r in rows if r["scene"] == key}, reverse=True)
        out.append(f"**({key})** relative L2 error of B - E (DOFs):\n")
        out.append("| method | " + " | ".join(f"h = {e:g}" for e in edges) + " |")
        out.append("|---" * (len(edges) + 1) + "|")
        for m, b in methods:
            cells = []
            for e in edges:
                r = [x for x in rows if x["scene"] == key and x["mesh"] == m and x["basis"] == b
                     and x["max_edge"] == e]
                cells.append(f"{100 * r[0]['relative_l2']:.3g}% ({r[0]['dofs']:,})" if r else "")
            out.append(f"| {m} + {b} | " + " | ".join(cells) + " |")
        out.append("")
        out.append(f"**({key})** error falls per halving of max-edge (x):\n")
        out.append("| method | " + " | ".join(f"{a:g} to {b:g}" for a, b in zip(edges, edges[1:])) + " |")
        out.append("|---" * len(edges) + "|")
        for m, b in methods:
            err = {}
            for x in rows:
                if x["scene"] == key and x["mesh"] == m and x["basis"] == b:
                    err[x["max_edge"]] = x["relative_l2"]
            cells = [f"{err[a] / err[c]:.2f}" if a in err and c in err and err[c] > 0 else ""
                     for a, c in zip(edges, edges[1:])]
            out.append(f"| {m} + {b} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def replot(args):
    with open(os.path.join(args.out, "study.csv")) as f:
        rows = [numeric(r) for r in csv.DictReader(f) if r["reference"] != "reference"]
    scenes = sorted({r["scene"] for r in rows})
    for key in scenes:
        plot(rows, key, SCENES[key][1], args.out)
    headline = headline_of(rows, scenes)
    with open(os.path.join(args.out, "headline.json"), "w") as f:
        json.dump(headline, f, indent=2)
    print(json.dumps(headline, indent=2))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--penumbra", default=os.path.join(ROOT, "build/release/src/app/penumbra"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/results/accuracy"))
    ap.add_argument("--scenes", default="a,b,c,d")
    ap.add_argument("--threads", type=int, default=0)
    # Quadrature level of `penumbra error`: 1 is within 2% of the settled
    # error on the coarsest uniform meshes of (b), where a sharp shadow cuts
    # through elements, and within 0.3% elsewhere (docs/usage.md, error).
    ap.add_argument("--level", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="three sizes per scene, for a smoke run")
    ap.add_argument("--keep", help="keep the solutions in this folder")
    ap.add_argument("--tables", action="store_true",
                    help="print the markdown tables of OUT/study.csv (docs/RESULTS.md) and stop")
    ap.add_argument("--plot-only", action="store_true",
                    help="only redraw the plots and the headline from OUT/study.csv")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.tables:
        with open(os.path.join(args.out, "study.csv")) as f:
            print(tables([numeric(r) for r in csv.DictReader(f) if r["reference"] != "reference"]))
        return
    if args.plot_only:
        replot(args)
        return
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
                stats, wall = solve(args, scene, out, "discontinuity", CORNELL_REFERENCE_BASIS, edge,
                                    False)
                print(f"reference {edge}: {stats['dofs']} DOFs, {wall:.1f} s", flush=True)
            err = error(args, ref2, ref)
            reference_rows.append(row_of(key, "discontinuity", CORNELL_REFERENCE_BASIS,
                                         2 * CORNELL_REFERENCE_EDGE, stats, wall, err, "reference"))
            print(f"reference self-convergence: {err['summary']['relative']:.4%}", flush=True)
            reference = ref
        for mesh, basis in METHODS:
            for edge in edges[key]:
                out = os.path.join(work, f"{key}_{mesh}_{basis}_{edge}")
                stats, wall = solve(args, scene, out, mesh, basis, edge, direct_only)
                err = error(args, out, reference)
                rows.append(row_of(key, mesh, basis, edge, stats, wall, err,
                                   "exact" if key != "d" else "fine discontinuity + quadratic"))
                r = rows[-1]
                print(f"({key}) {mesh:13s} {basis:8s} h={edge:<8g} dofs={r['dofs']:<7d} "
                      f"err={r['relative_l2']:.4%} t={r['seconds_total']:.2f}s", flush=True)
        plot(rows, key, label, args.out)
    fields = list(rows[0].keys())
    with open(os.path.join(args.out, "study.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(reference_rows + rows)
    headline = headline_of(rows, args.scenes.split(","))
    with open(os.path.join(args.out, "headline.json"), "w") as f:
        json.dump(headline, f, indent=2)
    print(json.dumps(headline, indent=2))


if __name__ == "__main__":
    main()
