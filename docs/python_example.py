"""A penumbra profile with the Python module (docs/usage.md, "Python").

Solves the paper's scene (a) (a square light over a triangle over a floor,
scenes/paper_a_square_light.json) for its direct light with linear elements,
once on a discontinuity mesh and once on a uniform mesh of the same element
size, probes B along a line of the floor that crosses the shadow, and plots
both against the exact direct light, with the critical curves the line
crosses. Run from the source tree after building:

    PYTHONPATH=build/release/python /usr/bin/python3 docs/python_example.py [OUT.png]
"""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import penumbra  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "out" / "penumbra_profile.png"

scene = penumbra.load_scene(ROOT / "scenes" / "paper_a_square_light.json")
floor = 0  # the first polygon of the file
max_edge = 0.25

discontinuity = penumbra.solve(scene, mesh="discontinuity", basis="linear", max_edge=max_edge,
                               direct_only=True)
uniform = penumbra.solve(scene, mesh="uniform", basis="linear", max_edge=max_edge,
                         direct_only=True)
print(discontinuity)
print(uniform)

# The profile: the floor line z = z0 from x = -1.6 to 1.6, through lit floor,
# penumbra and umbra.
z0 = 0.05
x = np.linspace(-1.6, 1.6, 801)
points = np.column_stack([x, np.zeros_like(x), np.full_like(x, z0)])
faces = np.full(len(x), floor)
exact_b, _, _ = penumbra.reference(scene, points, faces=faces)
dm_b, _, _ = discontinuity.probe(points, faces=faces)
um_b, _, _ = uniform.probe(points, faces=faces)

# Where the line crosses the floor's critical segments (world end points a, b).
seg = discontinuity.critical_segments
crossings = []
for a, b, f, degree in zip(seg["a"], seg["b"], seg["face"], seg["degree"]):
    if f != floor or (a[2] - z0) * (b[2] - z0) > 0 or a[2] == b[2]:
        continue
    t = (z0 - a[2]) / (b[2] - a[2])
    crossings.append((a[0] + t * (b[0] - a[0]), degree))

fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
for cx, degree in crossings:
    ax.axvline(cx, color="0.85" if degree == 2 else "0.6", lw=0.8, zorder=0)
ax.plot(x, exact_b[:, 0], color="black", lw=2.2, label="exact direct light (back-projection)")
ax.plot(x, dm_b[:, 0], color="tab:red", lw=1.2, label="linear, discontinuity mesh")
ax.plot(x, um_b[:, 0], color="tab:blue", lw=1.2, ls="--", label="linear, uniform mesh")
ax.set_xlabel(f"x on the floor at z = {z0} (m)")
ax.set_ylabel("radiosity B, red channel (W/m²)")
ax.set_title(f"Penumbra profile, paper scene (a), direct light, max-edge {max_edge} m\n"
             "(grey: critical curves the line crosses)")
ax.set_xlim(x[0], x[-1])
ax.set_ylim(bottom=0)
ax.legend(loc="lower left", fontsize=8)
fig.tight_layout()
out.parent.mkdir(parents=True, exist_ok=True)
fig.savefig(out)

error = lambda b: np.sqrt(np.mean((b[:, 0] - exact_b[:, 0]) ** 2)) / exact_b[:, 0].max()
print(f"RMS error along the line, relative to the largest B: discontinuity "
      f"{100 * error(dm_b):.3f}%, uniform {100 * error(um_b):.3f}%")
print(f"wrote {out}")
