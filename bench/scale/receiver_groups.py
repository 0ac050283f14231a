#!/usr/bin/env python3
"""Receiver groups against every point walking alone, on generated offices.

For each size, generates the office (`penumbra generate`, seed 1), then
solves it twice in one run, one binary, one after the other: with receiver
groups (the default) and with `--no-receiver-groups`, constant elements on
the uniform mesh at max-edge 1 m (the scale study's setting). Prints, per
run, the CPU seconds of the whole solve (the child's user + system time),
peak memory, matrix rays, links, nodes dropped by points and by groups, and
the L2 difference of B - E between the two solutions (`penumbra error`).

    /usr/bin/python3 bench/scale/receiver_groups.py [--sizes 1000,3000] [--threads N] [--out DIR]

(PENUMBRA=BINARY runs another binary than build/release/src/app/penumbra.)
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

from offices import BIN, cpu_of, generate_office


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1000,3000")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    work = a.out or tempfile.mkdtemp(prefix="penumbra-groups-")
    os.makedirs(work, exist_ok=True)
    threads = ["--threads", str(a.threads)] if a.threads else []
    print("| office | run | unknowns | CPU s | peak MB | matrix rays | links | dropped by points / by groups | groups | L2 from alone |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in [int(x) for x in a.sizes.split(",")]:
        scene = generate_office(work, n)
        rows = {}
        for label, extra in (("groups", []), ("alone", ["--no-receiver-groups"])):
            out = os.path.join(work, f"office{n}_{label}")
            cpu = cpu_of([BIN] + threads + ["solve", scene, "-o", out, "--mesh", "uniform", "--basis",
                                            "constant", "--max-edge", "1.0", "--no-image"] + extra)
            rows[label] = (out, cpu, json.load(open(os.path.join(out, "stats.json"))))
        err = subprocess.run([BIN, "error", rows["groups"][0], "--reference", rows["alone"][0]],
                             check=True, capture_output=True, text=True).stderr
        l2 = re.search(r"L2 error of B - E against [^:]*: ([0-9.]+)%", err)
        for label in ("groups", "alone"):
            _, cpu, st = rows[label]
            h = st["hierarchy"]
            print(f"| {n} | {label} | {st['dofs']} | {cpu:.1f} | {st['peak_rss_bytes'] / 1e6:.0f} | "
                  f"{st['rays']['matrix'] / 1e6:.1f} M | {h['links'] / 1e6:.2f} M | "
                  f"{h['hidden_nodes'] / 1e6:.2f} M / {h['group_hidden'] / 1e6:.2f} M | {h['receiver_groups']} | "
                  f"{(l2.group(1) + '%') if label == 'groups' and l2 else '—'} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
