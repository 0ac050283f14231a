#!/usr/bin/env python3
"""How the discontinuity mesher's cost grows on hard scene families.

For every family and size it writes a deterministic JSON scene, then runs

    penumbra lines SCENE -o DIR --max-edge E --threads 1
    penumbra solve SCENE -o DIR --mesh discontinuity --basis linear \
        --direct-only --no-image --max-edge E --threads 1

one process at a time, each timed (wall clock; CPU = user + system of the
child, from resource.getrusage(RUSAGE_CHILDREN) before and after; peak RSS
of the child from os.wait4) and killed after --timeout seconds (recorded as
`timeout`, not waited for). It reads the segment count of lines.json (and
by kind/degree) and the counts of solve's stats.json (critical_segments,
elements, dofs, wedges, Steiner and layer points, seconds.critical, .mesh,
.direct, peak_rss_bytes), writes OUT/results.csv (one row per family and
size) and prints a markdown table per family and the least-squares log-log
growth exponents of lines CPU time and of solve's seconds.mesh against (a)
critical segments and (b) the family's size parameter, over the sizes that
finished (all points, and the largest three).

Families (size parameter n; the floor is z = 0, facing up; lights face down):

    waffle  egg crate: n slats along x crossing n along y, each a closed
            10 mm thick box (6 quads) 0.3 m tall standing on a 2 m floor,
            under a 0.6 m square light at z = 1.   --max-edge 0.25
    comb    one horizontal concave comb polygon with n teeth (4n vertices,
            n <= 63) at z = 0.5, facing up, between a 2 m floor and a
            0.5 m square light at z = 1.          --max-edge 0.25
    ngon    a regular n-gon light (radius 0.3 m, n <= 255) at z = 2 over a
            2 m floor, a 0.2 m triangle occluder at z = 1.  --max-edge 0.25
    boxes   n closed boxes (6 quads, 5-25 cm sides), random positions and
            yaw, a third floating and tilted at random, the rest standing on
            or floating above a 2 m floor, under a 0.5 m square light at
            z = 1.5; random.Random(12345 + n).   --max-edge 0.25
    rooms   `penumbra generate SCENE --faces n --seed 1`.  --max-edge 1.0

Run (2 shared cores: one penumbra at a time, --threads 1):

    python3 bench/mesher/run.py [--out DIR] [--quick] [--families a,b]
        [--sizes family=n1,n2,...] [--timeout 300] [--penumbra BIN]

e.g. `python3 bench/mesher/run.py --quick` (two smallest sizes of every
family) or `python3 bench/mesher/run.py --families comb,ngon --out /tmp/m`.
The scenes stay in OUT/scenes/ and each run's output in OUT/runs/, so a
crash or a timeout can be reproduced from the row's command.
"""
import argparse
import csv
import datetime
import hashlib
import json
import math
import os
import random
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_BIN = os.path.join(ROOT, "build", "release", "src", "app", "penumbra")

# family -> (sizes small to large, --max-edge in metres)
# Largest sizes: the last one finishing in about a minute (binary of
# 2026-12-24, --threads 1, on a loaded machine: ngon 255 12.5 s, rooms 800
# 80 s of lines). The generator's n-gon stops at 255; rooms 1131 took 101 s.
# rooms starts at 200 faces, generate's minimum.
FAMILIES = {
    "waffle": ([1, 2, 4, 8, 12, 16, 20], 0.25),
    "comb": ([2, 4, 8, 16, 32, 63], 0.25),
    "ngon": ([8, 16, 32, 64, 96, 128, 192, 255], 0.25),
    "boxes": ([1, 2, 4, 8, 16, 32, 64, 128], 0.25),
    "rooms": ([200, 283, 400, 566, 800], 1.0),
}

MATERIALS = {
    "white": {"reflectance": [0.7, 0.7, 0.7]},
    "grey": {"reflectance": [0.5, 0.5, 0.5]},
    "lamp": {"reflectance": [0.0, 0.0, 0.0], "exitance": [10.0, 10.0, 10.0]},
}


def r(x):
    return round(x, 10) + 0.0  # +0.0: no "-0.0" in the files


def poly(vertices, material, obj):
    return {"vertices": [[r(c) for c in v] for v in vertices], "material": material, "object": obj}


def floor(half=1.0):
    # Counter-clockwise seen from above: normal +z.
    return poly([(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)], "white", "floor")


def square_light(half, z):
    # Clockwise seen from above: normal -z, towards the floor.
    return poly([(-half, -half, z), (-half, half, z), (half, half, z), (half, -half, z)], "lamp", "light")


def box(center, half, rot, obj, material="grey"):
    """A closed box, 6 outward-facing quads; rot is a 3x3 matrix (rows)."""
    cx, cy, cz = center
    hx, hy, hz = half

    def p(sx, sy, sz):
        l = (sx * hx, sy * hy, sz * hz)
        return tuple(c + sum(rot[i][j] * l[j] for j in range(3)) for i, c in enumerate((cx, cy, cz)))

    # Each face counter-clockwise seen from outside.
    faces = [
        [(-1, -1, -1), (-1, 1, -1), (1, 1, -1), (1, -1, -1)],  # bottom, -z
        [(-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)],  # top, +z
        [(-1, -1, -1), (1, -1, -1), (1, -1, 1), (-1, -1, 1)],  # -y
        [(-1, 1, -1), (-1, 1, 1), (1, 1, 1), (1, 1, -1)],  # +y
        [(-1, -1, -1), (-1, -1, 1), (-1, 1, 1), (-1, 1, -1)],  # -x
        [(1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1)],  # +x
    ]
    return [poly([p(*c) for c in f], material, obj) for f in faces]


IDENTITY = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return ((c, -s, 0), (s, c, 0), (0, 0, 1))


def rot_axis(axis, a):
    x, y, z = axis
    n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    c, s, t = math.cos(a), math.sin(a), 1 - math.cos(a)
    return ((t * x * x + c, t * x * y - s * z, t * x * z + s * y),
            (t * x * y + s * z, t * y * y + c, t * y * z - s * x),
            (t * x * z - s * y, t * y * z + s * x, t * z * z + c))


def matmul(a, b):
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3))


def camera(z):
    return {"eye": [0.0, -3.0, z], "look_at": [0.0, 0.0, 0.3], "up": [0, 0, 1], "fov": 45}


def scene_waffle(n):
    polys = [floor()]
    span, t, h = 1.6, 0.01, 0.3
    for k in range(n):
        c = -span / 2 + span * (k + 0.5) / n
        polys += box((0.0, c, h / 2), (span / 2, t / 2, h / 2), IDENTITY, f"slat_x{k}")
    for k in range(n):
        c = -span / 2 + span * (k + 0.5) / n
        polys += box((c, 0.0, h / 2), (t / 2, span / 2, h / 2), IDENTITY, f"slat_y{k}")
    polys.append(square_light(0.3, 1.0))
    return polys, camera(1.2)


def scene_comb(n):
    assert 1 <= n <= 63, "comb: 4n vertices, at most 255"
    x0, x1, y0, yb, yt, z = -0.6, 0.6, -0.5, -0.4, 0.5, 0.5
    p = (x1 - x0) / (n - 0.5) if n > 1 else (x1 - x0)
    w = p / 2 if n > 1 else (x1 - x0)
    a = [x0 + i * p for i in range(n)]
    b = [ai + w for ai in a]
    b[-1] = x1
    # Counter-clockwise seen from above (normal +z, towards the light).
    v = [(x0, y0, z), (x1, y0, z)]
    for i in range(n - 1, -1, -1):
        v += [(b[i], yt, z), (a[i], yt, z)]
        if i > 0:
            v += [(a[i], yb, z), (b[i - 1], yb, z)]
    # The last tooth's left side ends at (x0, yt); the outline closes to (x0, y0).
    polys = [floor(), poly(v, "grey", "comb"), square_light(0.25, 1.0)]
    return polys, camera(1.5)


def scene_ngon(n):
    assert 3 <= n <= 255
    R, z = 0.3, 2.0
    # Clockwise seen from above: normal -z.
    v = [(R * math.cos(-2 * math.pi * k / n), R * math.sin(-2 * math.pi * k / n), z) for k in range(n)]
    tri = [(-0.1, -0.0577350269, 1.0), (0.1, -0.0577350269, 1.0), (0.0, 0.1154700538, 1.0)]
    polys = [floor(), poly(tri, "grey", "occluder"), poly(v, "lamp", "light")]
    return polys, camera(2.0)


def scene_boxes(n):
    rng = random.Random(12345 + n)
    polys = [floor()]
    for k in range(n):
        half = [rng.uniform(0.025, 0.125) for _ in range(3)]
        x, y = rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8)
        yaw = rot_z(rng.uniform(0, 2 * math.pi))
        kind = k % 3
        if kind == 0:  # standing on the floor
            rot, z = yaw, half[2]
        elif kind == 1:  # floating, upright
            rot, z = yaw, half[2] + rng.uniform(0.05, 0.5)
        else:  # floating, tilted about a random horizontal axis
            a = rng.uniform(0, 2 * math.pi)
            rot = matmul(rot_axis((math.cos(a), math.sin(a), 0), rng.uniform(0.1, 1.2)), yaw)
            z = math.sqrt(sum(h * h for h in half)) + rng.uniform(0.02, 0.5)
        polys += box((x, y, z), half, rot, f"box{k}")
    polys.append(square_light(0.25, 1.5))
    return polys, camera(1.5)


GENERATORS = {"waffle": scene_waffle, "comb": scene_comb, "ngon": scene_ngon, "boxes": scene_boxes}


def write_scene(binary, family, n, folder):
    path = os.path.join(folder, f"{family}_{n}.json")
    if family == "rooms":
        if not os.path.exists(path):
            subprocess.run([binary, "generate", path, "--faces", str(n), "--seed", "1"],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return path
    polys, cam = GENERATORS[family](n)
    text = json.dumps({"materials": MATERIALS, "polygons": polys, "camera": cam}, indent=None) + "\n"
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    return path


def wait_for_binary(binary, seconds=120):
    """The binary may be being rebuilt by someone else: wait for it."""
    end = time.monotonic() + seconds
    while not os.access(binary, os.X_OK) and time.monotonic() < end:
        time.sleep(2)


def binary_id(binary):
    """mtime and short sha256 of the binary (it may be rebuilt between runs)."""
    try:
        with open(binary, "rb") as f:
            sha = hashlib.sha256(f.read()).hexdigest()[:12]
        mtime = datetime.datetime.fromtimestamp(os.stat(binary).st_mtime, datetime.timezone.utc)
        return f"{mtime:%Y-%m-%dT%H:%M:%SZ}/{sha}"
    except OSError:
        return "missing"


def timed_run(cmd, log_path, timeout):
    """Run cmd; returns dict(status, rc, wall, cpu, maxrss_bytes, binary)."""
    wait_for_binary(cmd[0])
    bid = binary_id(cmd[0])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        log.write(" ".join(cmd) + "\n")
        log.flush()
        proc = subprocess.Popen(cmd, stdout=log, stderr=log, stdin=subprocess.DEVNULL,
                                start_new_session=True)
    status, rc, ru = "ok", None, None
    delay = 0.005
    while True:
        pid, st, ru = os.wait4(proc.pid, os.WNOHANG)
        if pid == proc.pid:
            break
        if time.monotonic() - t0 > timeout:
            status = "timeout"
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # the group of the child we started
            except ProcessLookupError:
                pass
            pid, st, ru = os.wait4(proc.pid, 0)
            break
        time.sleep(delay)
        delay = min(delay * 1.5, 0.1)
    wall = time.monotonic() - t0
    proc.returncode = os.waitstatus_to_exitcode(st)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rc = proc.returncode
    if status == "ok" and rc != 0:
        status = f"crash(rc={rc})" if rc < 0 else f"error(rc={rc})"
    return {"status": status, "rc": rc, "wall": wall, "cpu": cpu, "maxrss_bytes": ru.ru_maxrss * 1024,
            "binary": bid}


def read_lines(folder, log_path):
    out = {}
    try:
        with open(os.path.join(folder, "lines.json")) as f:
            segs = json.load(f)["segments"]
        out["lines_segments"] = len(segs)
        kinds = {}
        for s in segs:
            kinds[s["kind"]] = kinds.get(s["kind"], 0) + 1
        for k in ("EV", "VE", "contact", "plane"):
            out[f"lines_{k}"] = kinds.get(k, 0)
        for d in (0, 1, 2):
            out[f"lines_deg{d}"] = sum(1 for s in segs if s["degree"] == d)
    except (OSError, ValueError, KeyError):
        pass
    try:
        with open(log_path) as f:
            m = re.search(r"(\d+) critical segments from (\d+) wedges", f.read())
        if m:
            out["lines_wedges"] = int(m.group(2))
    except OSError:
        pass
    return out


def read_stats(folder):
    try:
        with open(os.path.join(folder, "stats.json")) as f:
            s = json.load(f)
    except (OSError, ValueError):
        return {}
    d = s.get("discontinuity", {})
    sec = s.get("seconds", {})
    deg = d.get("segments_by_degree", [None, None, None])
    return {
        "faces": s.get("faces"),
        "critical_segments": s.get("critical_segments"),
        "contact_segments": s.get("contact_segments"),
        "seg_deg0": deg[0], "seg_deg1": deg[1], "seg_deg2": deg[2],
        "wedges": d.get("wedges"),
        "candidate_pairs": d.get("candidate_pairs"),
        "steiner_points": d.get("steiner_points"),
        "layer_points": d.get("layer_points"),
        "thin_elements": d.get("thin_elements"),
        "unsnapped_faces": d.get("unsnapped_faces"),
        "elements": s.get("elements"),
        "dofs": s.get("dofs"),
        "vertices": s.get("vertices"),
        "min_angle_degrees": s.get("min_angle_degrees"),
        "sec_critical": sec.get("critical"),
        "sec_mesh": sec.get("mesh"),
        "sec_direct": sec.get("direct"),
        "sec_total": sec.get("total"),
        "peak_rss_bytes": s.get("peak_rss_bytes"),
    }


COLUMNS = [
    "family", "n", "max_edge", "input_polygons", "faces",
    "lines_status", "lines_wall", "lines_cpu", "lines_maxrss_bytes", "lines_segments", "lines_wedges",
    "lines_EV", "lines_VE", "lines_contact", "lines_plane", "lines_deg0", "lines_deg1", "lines_deg2",
    "solve_status", "solve_wall", "solve_cpu", "solve_maxrss_bytes",
    "critical_segments", "contact_segments", "seg_deg0", "seg_deg1", "seg_deg2", "wedges",
    "candidate_pairs", "steiner_points", "layer_points", "thin_elements", "unsnapped_faces",
    "elements", "dofs", "vertices", "min_angle_degrees",
    "sec_critical", "sec_mesh", "sec_direct", "sec_total", "peak_rss_bytes", "scene",
    "lines_binary", "solve_binary",
]


def run_one(binary, family, n, max_edge, out, timeout):
    scenes = os.path.join(out, "scenes")
    os.makedirs(scenes, exist_ok=True)
    scene = write_scene(binary, family, n, scenes)
    row = {"family": family, "n": n, "max_edge": max_edge, "scene": scene}
    if family != "rooms":
        with open(scene) as f:
            row["input_polygons"] = len(json.load(f)["polygons"])
    runs = os.path.join(out, "runs", f"{family}_{n}")
    lines_dir, solve_dir = os.path.join(runs, "lines"), os.path.join(runs, "solve")
    for d in (lines_dir, solve_dir):
        os.makedirs(d, exist_ok=True)
        for name in ("lines.json", "stats.json"):  # no stale results from an earlier run
            if os.path.exists(os.path.join(d, name)):
                os.remove(os.path.join(d, name))
    me = ["--max-edge", str(max_edge), "--threads", "1"]
    log = os.path.join(runs, "lines.log")
    res = timed_run([binary, "lines", scene, "-o", lines_dir] + me, log, timeout)
    row.update({"lines_status": res["status"], "lines_wall": res["wall"], "lines_cpu": res["cpu"],
                "lines_maxrss_bytes": res["maxrss_bytes"], "lines_binary": res["binary"]})
    if res["status"] == "ok":
        row.update(read_lines(lines_dir, log))
    log = os.path.join(runs, "solve.log")
    res = timed_run([binary, "solve", scene, "-o", solve_dir, "--mesh", "discontinuity", "--basis", "linear",
                     "--direct-only", "--no-image"] + me, log, timeout)
    row.update({"solve_status": res["status"], "solve_wall": res["wall"], "solve_cpu": res["cpu"],
                "solve_maxrss_bytes": res["maxrss_bytes"], "solve_binary": res["binary"]})
    if res["status"] == "ok":
        row.update(read_stats(solve_dir))
    return row


def fit(xs, ys):
    """Least-squares slope of log y on log x; (slope, points) or (None, k)."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys)
           if x is not None and y is not None and x > 0 and y > 0]
    k = len(pts)
    if k < 2:
        return None, k
    mx = sum(p[0] for p in pts) / k
    my = sum(p[1] for p in pts) / k
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    if sxx == 0:
        return None, k
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx, k


def fmt(v, digits=3):
    if v is None or v == "":
        return "-"
    if isinstance(v, float):
        if v == 0:
            return "0"
        if abs(v) >= 100:
            return f"{v:.0f}"
        return f"{v:.{digits}g}"
    return str(v)


def report(family, rows):
    bins = sorted({w.get(k) for w in rows for k in ("lines_binary", "solve_binary") if w.get(k)})
    print(f"\n### {family} (--max-edge {rows[0]['max_edge']})\n")
    print("binary " + ", ".join(bins) + (" (REBUILT DURING THE FAMILY: times not comparable)" if len(bins) > 1 else "") + "\n")
    head = ["n", "faces", "lines", "lines CPU s", "lines wall s", "lines RSS MB", "crit. segs", "wedges",
            "elements", "steiner", "layer pts", "s critical", "s mesh", "s direct", "solve CPU s",
            "peak RSS MB", "status"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for w in rows:
        st = w.get("lines_status", "-")
        if w.get("solve_status") != st:
            st = f"{st}/{w.get('solve_status')}"
        mb = lambda b: None if b in (None, "") else b / 2**20
        print("| " + " | ".join(fmt(x) for x in [
            w["n"], w.get("faces"), w.get("lines_segments"), w.get("lines_cpu"), w.get("lines_wall"),
            mb(w.get("lines_maxrss_bytes")), w.get("critical_segments"), w.get("wedges"), w.get("elements"),
            w.get("steiner_points"), w.get("layer_points"), w.get("sec_critical"), w.get("sec_mesh"),
            w.get("sec_direct"), w.get("solve_cpu"), mb(w.get("peak_rss_bytes")), st]) + " |")
    ok_l = [w for w in rows if w.get("lines_status") == "ok"]
    ok_s = [w for w in rows if w.get("solve_status") == "ok"]
    print()
    for label, sel, key in (("lines CPU", ok_l, "lines_cpu"), ("seconds.mesh", ok_s, "sec_mesh"),
                            ("seconds.critical", ok_s, "sec_critical")):
        # Critical segments from solve's stats, or lines.json's count where solve did not finish.
        segs = [w.get("critical_segments") or w.get("lines_segments") for w in sel]
        ys = [w.get(key) for w in sel]
        ns = [w["n"] for w in sel]
        parts = []
        for xl, xs in (("critical segments", segs), ("n", ns)):
            e_all, k_all = fit(xs, ys)
            e_top, k_top = fit(xs[-3:], ys[-3:]) if len(xs) > 3 else (None, 0)
            s = f"vs {xl}: {fmt(e_all) if e_all is not None else '-'} ({k_all} pts)"
            if e_top is not None:
                s += f", largest 3: {fmt(e_top)}"
            parts.append(s)
        print(f"- {label} exponent " + "; ".join(parts))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="output folder (default: a fresh temporary one)")
    ap.add_argument("--quick", action="store_true", help="only the two smallest sizes of each family")
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated, of " + ",".join(FAMILIES))
    ap.add_argument("--sizes", action="append", default=[], metavar="FAMILY=N1,N2",
                    help="override a family's sizes (repeatable)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per penumbra run (default 300)")
    ap.add_argument("--penumbra", default=DEFAULT_BIN, help="penumbra binary")
    a = ap.parse_args()

    families = [f for f in a.families.split(",") if f]
    for f in families:
        if f not in FAMILIES:
            ap.error(f"unknown family {f!r}")
    sizes = {f: list(FAMILIES[f][0]) for f in families}
    for s in a.sizes:
        f, _, ns = s.partition("=")
        if f not in FAMILIES:
            ap.error(f"unknown family {f!r} in --sizes")
        sizes[f] = [int(x) for x in ns.split(",") if x]
    if a.quick:
        sizes = {f: v[:2] for f, v in sizes.items()}
    out = a.out or tempfile.mkdtemp(prefix="penumbra_mesher_")
    os.makedirs(out, exist_ok=True)
    binary = os.path.abspath(a.penumbra)
    print(f"# penumbra mesher growth; binary {binary}; out {out}; timeout {a.timeout:g} s", flush=True)

    rows = []
    csv_path = os.path.join(out, "results.csv")
    for f in families:
        if f not in sizes:
            continue
        for n in sizes[f]:
            row = run_one(binary, f, n, FAMILIES[f][1], out, a.timeout)
            rows.append(row)
            print(f"  {f} n={n}: lines {row['lines_status']} {row['lines_cpu']:.2f} s CPU,"
                  f" solve {row['solve_status']} {row['solve_cpu']:.2f} s CPU,"
                  f" {row.get('critical_segments')} segments, {row.get('elements')} elements",
                  file=sys.stderr, flush=True)
            tmp = csv_path + ".tmp"
            with open(tmp, "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
                w.writeheader()
                for x in rows:
                    w.writerow({k: x.get(k, "") for k in COLUMNS})
            os.replace(tmp, csv_path)
    for f in families:
        fr = [w for w in rows if w["family"] == f]
        if fr:
            report(f, fr)
    print(f"\nwrote {csv_path}")


if __name__ == "__main__":
    main()
