"""What the office studies of bench/scale share: the binary, a child's CPU
time, a generated office (`penumbra generate`, seed 1) and its polygons.

(PENUMBRA=BINARY runs another binary than build/release/src/app/penumbra.)
"""
import json
import os
import resource
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("PENUMBRA", os.path.join(ROOT, "build", "release", "src", "app", "penumbra"))


def cpu_of(cmd):
    """Runs cmd; returns its user + system CPU seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def generate_office(folder, faces):
    """Writes folder/office{faces}.json (and its OBJ and MTL); returns its path."""
    scene = os.path.join(folder, f"office{faces}.json")
    subprocess.run([BIN, "generate", scene, "--faces", str(faces)], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return scene


def office_polygons(scene):
    """The faces of the OBJ beside SCENE.json, in order, as (material,
    [vertex (x, y, z), ...])."""
    with open(scene) as f:
        obj = os.path.join(os.path.dirname(scene), json.load(f)["obj"])
    verts, material, out = [], None, []
    with open(obj) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                verts.append(tuple(float(x) for x in w[1:4]))
            elif w[0] == "usemtl":
                material = w[1]
            elif w[0] == "f":
                out.append((material, [verts[int(t.split("/")[0]) - 1] for t in w[1:]]))
    return out
