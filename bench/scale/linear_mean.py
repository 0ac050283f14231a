#!/usr/bin/env python3
"""How much light each basis carries: the mean signed error of H.

Solves a scene with each method, gathers H at the points (`penumbra probe`)
and prints, against a path-traced reference (`penumbra reference --total`),
the mean, median and RMS of the signed relative error (H - H_ref) / H_ref
over the points' channels above 1e-3 W/m^2, with the CPU seconds of the
solve. A mean below zero is light the solution does not carry.

    /usr/bin/python3 bench/scale/linear_mean.py empty [--paths N]
    /usr/bin/python3 bench/scale/linear_mean.py cornell

`empty`: the shipped Cornell box without its two blocks (written to a
scratch folder from scenes/cornell_box.obj), where the radiosity is smooth
on every face and the basis' own bias shows alone, at the 300 points of
bench/scale/empty_box_points.csv (10 x 10 on the floor, the ceiling and the
back wall); its reference is
bench/scale/empty_box_reference.csv (131,072 paths a point), made again
with --paths N. `cornell`: the shipped box at bench/scale/cornell_points.csv
against bench/scale/cornell_reference.csv.
"""
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(ROOT, "build", "release", "src", "app", "penumbra")
HERE = os.path.join(ROOT, "bench", "scale")

EMPTY = [
    ("uniform constant 0.1", ["--mesh", "uniform", "--basis", "constant", "--max-edge", "0.1"]),
    ("uniform quadratic 0.1", ["--mesh", "uniform", "--basis", "quadratic", "--max-edge", "0.1"]),
]
for h in ("0.1", "0.05", "0.025"):
    EMPTY.append((f"uniform linear {h}, plain", ["--mesh", "uniform", "--basis", "linear", "--max-edge", h, "--no-mean-correction"]))
    EMPTY.append((f"uniform linear {h}", ["--mesh", "uniform", "--basis", "linear", "--max-edge", h]))

CORNELL = [
    ("discontinuity constant", ["--basis", "constant"]),
    ("discontinuity quadratic", ["--basis", "quadratic"]),
    ("discontinuity linear, plain", ["--basis", "linear", "--no-mean-correction"]),
    ("discontinuity linear", ["--basis", "linear"]),
    ("discontinuity linear, dense, plain", ["--basis", "linear", "--transport", "dense", "--no-mean-correction"]),
    ("discontinuity linear, dense", ["--basis", "linear", "--transport", "dense"]),
    ("discontinuity linear 0.05, plain", ["--basis", "linear", "--max-edge", "0.05", "--no-mean-correction"]),
    ("discontinuity linear 0.05", ["--basis", "linear", "--max-edge", "0.05"]),
]


def empty_box(folder):
    """scenes/cornell_box.obj without the objects short_block and tall_block."""
    out, keep = [], True
    with open(os.path.join(ROOT, "scenes", "cornell_box.obj")) as f:
        for line in f:
            if line.startswith("o "):
                keep = line.split()[1] not in ("short_block", "tall_block")
            if keep:
                out.append(line)
    with open(os.path.join(folder, "box.obj"), "w") as f:
        f.writelines(out)
    for name in ("cornell_box.mtl",):
        with open(os.path.join(ROOT, "scenes", name)) as src, open(os.path.join(folder, name), "w") as dst:
            dst.write(src.read())
    scene = os.path.join(folder, "box.obj")
    points = os.path.join(HERE, "empty_box_points.csv")
    return scene, points


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    which = sys.argv[1] if len(sys.argv) > 1 else "empty"
    with tempfile.TemporaryDirectory() as tmp:
        if which == "empty":
            scene, points = empty_box(tmp)
            reference = os.path.join(HERE, "empty_box_reference.csv")
            if "--paths" in sys.argv:
                paths = sys.argv[sys.argv.index("--paths") + 1]
                subprocess.run([BIN, "reference", scene, points, "--total", "--paths", paths, "-o", reference], check=True)
            methods = EMPTY
        else:
            scene = os.path.join(ROOT, "scenes", "cornell_box.json")
            points = os.path.join(HERE, "cornell_points.csv")
            reference = os.path.join(HERE, "cornell_reference.csv")
            methods = CORNELL
        ref = read(reference)
        print("| method | unknowns | CPU s | mean | median | RMS |")
        print("|---|---|---|---|---|---|")
        for label, args in methods:
            out = os.path.join(tmp, "out")
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            p = subprocess.run([BIN, "solve", scene, "-o", out, "--no-image"] + args, capture_output=True, text=True)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            if p.returncode != 0:
                print(label, "failed:", p.stderr.strip())
                continue
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            probe = os.path.join(tmp, "probe.csv")
            subprocess.run([BIN, "probe", out, points, "-o", probe], check=True, capture_output=True)
            got = read(probe)
            errors = []
            for r, g in zip(ref, got):
                for c in "rgb":
                    h = float(r["H_" + c])
                    if h > 1e-3:
                        errors.append((float(g["H_" + c]) - h) / h)
            with open(os.path.join(out, "stats.json")) as f:
                dofs = next((line.split(":")[1].strip(" ,\n") for line in f if '"dofs"' in line), "?")
            rms = (sum(e * e for e in errors) / len(errors)) ** 0.5
            print(f"| {label} | {dofs} | {cpu:.2f} | {100 * statistics.mean(errors):+.2f}% | "
                  f"{100 * statistics.median(errors):+.2f}% | {100 * rms:.2f}% |")


if __name__ == "__main__":
    main()
