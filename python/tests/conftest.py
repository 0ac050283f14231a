"""Shared scenes and paths for the tests of the penumbra Python module.

CTest runs them with PYTHONPATH naming the built module's folder,
PENUMBRA_BINARY the command line and PENUMBRA_SOURCE_DIR the source tree
(python/CMakeLists.txt).
"""

import json
import os
import pathlib
import shutil

import pytest

SOURCE_DIR = pathlib.Path(
    os.environ.get("PENUMBRA_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))

# A point light of intensity I (W/sr per channel) at height H over a 4 x 4
# plate facing it: the exact irradiance at a plate point at distance r is
# E = I cos^3(theta) / H^2 = I H / r^3.
POINT_LIGHT = (0.2, 1.0, 0.1)
INTENSITY = (3.0, 2.0, 1.0)
PLATE_REFLECTANCE = (0.5, 0.4, 0.3)

# The same light over a square occluder at half its height: the shadow on
# the floor is the occluder's square scaled by 2 about the foot of the light.
OCCLUDER_HEIGHT = 0.5
OCCLUDER_HALF = 0.25


def write_json(path, data):
    path.write_text(json.dumps(data, indent=1))
    return path


@pytest.fixture(scope="module")
def plate_scene(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plate")
    return write_json(folder / "plate.json", {
        "materials": {"white": {"reflectance": list(PLATE_REFLECTANCE)}},
        "polygons": [{
            "vertices": [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]],
            "material": "white",
            "object": "plate",
        }],
        "point_lights": [{"position": list(POINT_LIGHT), "intensity": list(INTENSITY)}],
    })


@pytest.fixture(scope="module")
def occluder_scene(tmp_path_factory):
    folder = tmp_path_factory.mktemp("occluder")
    h, a = OCCLUDER_HEIGHT, OCCLUDER_HALF
    return write_json(folder / "occluder.json", {
        "materials": {
            "floor": {"reflectance": [0.6, 0.6, 0.6]},
            "card": {"reflectance": [0.3, 0.3, 0.3]},
        },
        "polygons": [
            {"vertices": [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]],
             "material": "floor", "object": "floor"},
            # Facing up, towards the light.
            {"vertices": [[-a, h, -a], [-a, h, a], [a, h, a], [a, h, -a]],
             "material": "card", "object": "card"},
        ],
        "point_lights": [{"position": [0, 1, 0], "intensity": [1, 1, 1]}],
    })


@pytest.fixture(scope="module")
def cli():
    binary = os.environ.get("PENUMBRA_BINARY")
    if not binary:
        candidate = SOURCE_DIR / "build" / "release" / "src" / "app" / "penumbra"
        binary = str(candidate) if candidate.exists() else shutil.which("penumbra")
    if not binary:
        pytest.skip("the penumbra command line is not built")
    return binary
