"""The penumbra Python module against closed forms, the command line and its
own claims (views without copies, errors as exceptions).

Every solve here is coarse (tens to a few hundred unknowns), so the suite
takes seconds.
"""

import csv
import gc
import io
import json
import re
import subprocess

import numpy as np
import pytest

import penumbra
from conftest import (INTENSITY, OCCLUDER_HALF, OCCLUDER_HEIGHT, PLATE_REFLECTANCE, POINT_LIGHT,
                      SOURCE_DIR, write_json)


def point_light_irradiance(points):
    """E = I cos^3(theta) / h^2 = I h / r^3 on the plate y = 0 (normal +y)."""
    d = np.asarray(points, dtype=float) - np.asarray(POINT_LIGHT)
    h = POINT_LIGHT[1]
    r = np.linalg.norm(d, axis=1)
    return (h / r**3)[:, None] * np.asarray(INTENSITY)[None, :]


def random_plate_points(n, seed):
    rng = np.random.default_rng(seed)
    xz = rng.uniform(-1.9, 1.9, size=(n, 2))
    return np.column_stack([xz[:, 0], np.zeros(n), xz[:, 1]])


# ---------------------------------------------------------------- scenes

def test_load_scene_reports_faces_bounds_materials_and_lights(plate_scene):
    s = penumbra.load_scene(plate_scene)
    assert s.face_count == 1
    assert s.path == str(plate_scene)
    lo, hi = s.bounds
    # The bounds hold the point light too.
    np.testing.assert_array_equal(lo, [-2, 0, -2])
    np.testing.assert_array_equal(hi, [2, 1, 2])
    assert s.diameter == pytest.approx(np.sqrt(4**2 + 1 + 4**2))
    assert s.has_light
    assert [m["name"] for m in s.materials] == ["white"]
    assert s.materials[0]["reflectance"] == PLATE_REFLECTANCE
    assert s.materials[0]["exitance"] == (0, 0, 0)
    np.testing.assert_array_equal(s.face_materials, [0])
    np.testing.assert_array_equal(s.face_normals, [[0, 1, 0]])
    np.testing.assert_array_equal(s.face_areas, [16.0])
    assert s.face_vertices(0).shape == (4, 3)
    with pytest.raises(IndexError):
        s.face_vertices(1)
    assert s.object_names == ["plate"]
    assert s.face_objects.tolist() == [0]
    assert s.face_sources[0].startswith(str(plate_scene))
    (light,) = s.point_lights
    np.testing.assert_array_equal(light["position"], POINT_LIGHT)
    assert light["intensity"] == INTENSITY
    assert s.camera is None
    assert s.warnings == []
    assert "1 faces" in repr(s)


def test_cornell_box_loads_with_its_camera():
    s = penumbra.load_scene(SOURCE_DIR / "scenes" / "cornell_box.json")
    assert s.face_count > 10
    assert s.camera["fov_degrees"] == pytest.approx(39.3)
    assert any(max(m["exitance"]) > 0 for m in s.materials)


def test_scene_warnings_are_python_warnings(tmp_path):
    path = write_json(tmp_path / "extra.json", {
        "materials": {"white": {"reflectance": [0.5, 0.5, 0.5]}},
        "polygons": [{"vertices": [[0, 0, 0], [1, 0, 0], [1, 1, 0]], "material": "white"}],
        "point_lights": [{"position": [0.2, 0.2, 1], "intensity": [1, 1, 1]}],
        "colour": "blue",
    })
    with pytest.warns(UserWarning, match="unknown key 'colour'"):
        s = penumbra.load_scene(path)
    assert len(s.warnings) == 1


# ---------------------------------------------------------------- errors

def test_bad_scene_file_raises_input_error_naming_the_file(tmp_path, cli):
    bad = tmp_path / "broken.json"
    bad.write_text('{"polygons": [ {"vertices": [[0, 0, 0]], ')
    assert issubclass(penumbra.InputError, ValueError)
    with pytest.raises(penumbra.InputError) as caught:
        penumbra.load_scene(bad)
    message = str(caught.value)
    assert str(bad) in message
    # The same message as the command line's, which exits 2.
    run = subprocess.run([cli, "solve", str(bad), "-o", str(tmp_path / "out")],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip() == "penumbra: error: " + message
    with pytest.raises(penumbra.InputError, match="broken.json"):
        penumbra.solve(str(bad))


def test_missing_scene_file_raises_input_error(tmp_path):
    with pytest.raises(penumbra.InputError, match="nowhere.obj"):
        penumbra.load_scene(tmp_path / "nowhere.obj")


@pytest.mark.parametrize("options, message", [
    ({"mesh": "adaptive"}, "mesh: unknown mesh 'adaptive'"),
    ({"basis": "cubic"}, "basis: unknown basis 'cubic'"),
    ({"direct": "guessed"}, "direct: unknown direct light"),
    ({"transport": "sparse"}, "transport: unknown transport"),
    ({"solver": "cg"}, "solver: unknown solver"),
    ({"max_edge": -1.0}, "max_edge: value -1 is not a positive number"),
    ({"link_tolerance": 2.0}, "link_tolerance: value 2 is not in"),
    ({"relaxation": float("nan")}, "relaxation: value nan is not in [0.01, 1.99]"),
    ({"threads": -2}, "threads: value -2 is negative"),
    ({"indirect_mesh": -0.5}, "indirect_mesh: value -0.5 is not a positive number"),
    ({"gather_accuracy": 1.5}, "gather_accuracy: value 1.5 is not in [0, 1]"),
    # Other options a message names are named by their keywords too.
    ({"memory_limit": 1e-9}, "memory_limit: the hierarchical transport of "),
    ({"memory_limit": 1e-9}, "; a coarser mesh (max_edge) or a larger link_tolerance (now 0.15) "
                             "would take less"),
    ({"memory_limit": 1e-9, "transport": "dense"}, "GB; transport = hierarchical stores O(n log n)"),
    ({"solver": "progressive"}, "solver: progressive refinement needs transport = dense (the "),
])
def test_bad_options_raise_input_error(plate_scene, options, message):
    scene = penumbra.load_scene(plate_scene)
    with pytest.raises(penumbra.InputError, match=re.escape(message)):
        penumbra.solve(scene, **options)


def test_two_passes_are_recorded_and_add_nothing_where_nothing_reflects(plate_scene):
    scene = penumbra.load_scene(plate_scene)
    one = penumbra.solve(scene, mesh="uniform", basis="constant")
    two = penumbra.solve(scene, mesh="uniform", basis="constant", indirect_mesh=0.5,
                         gather_accuracy=0.2)
    assert one.options["indirect_mesh"] == 0
    assert two.options["indirect_mesh"] == 0.5
    assert two.options["gather_accuracy"] == 0.2
    # One flat plate sees nothing of itself: no interreflection, so both are
    # the first bounce, to rounding.
    np.testing.assert_allclose(two.radiosity, one.radiosity, rtol=1e-12)


def test_options_are_keyword_only(plate_scene):
    with pytest.raises(TypeError):
        penumbra.solve(penumbra.load_scene(plate_scene), "uniform")


def test_read_solution_of_a_missing_folder_raises_input_error(tmp_path):
    with pytest.raises(penumbra.InputError, match="cannot open solution"):
        penumbra.read_solution(tmp_path / "never_solved")


def test_bad_probe_arrays_raise_input_error(plate_scene):
    sol = penumbra.solve(plate_scene, direct_only=True, max_edge=1.0)
    with pytest.raises(penumbra.InputError, match="shape \\(N, 3\\)"):
        sol.probe(np.zeros((4, 2)), faces=np.zeros(4, dtype=int))
    with pytest.raises(penumbra.InputError, match="not both or neither"):
        sol.probe(np.zeros((1, 3)))
    with pytest.raises(penumbra.InputError, match="zero-length normal"):
        sol.probe(np.zeros((1, 3)), normals=np.zeros((1, 3)))
    with pytest.raises(penumbra.InputError, match="face 3 is not one of the scene's 1 faces"):
        sol.probe(np.zeros((1, 3)), faces=[3])


# ---------------------------------------------------------------- solve

def test_direct_only_constant_elements_match_the_point_light_formula(plate_scene):
    sol = penumbra.solve(plate_scene, mesh="uniform", basis="constant", direct_only=True, max_edge=0.5)
    assert sol.unknowns == "element"
    assert sol.unknown_count == sol.element_count > 32
    # Constant elements are collocated at their centroids; exact direct
    # light is a back-projection, exact up to rounding: 1e-12 relative.
    expected = point_light_irradiance(sol.element_centroids)
    np.testing.assert_allclose(sol.irradiance, expected, rtol=1e-12)
    np.testing.assert_allclose(sol.radiosity, expected * PLATE_REFLECTANCE, rtol=1e-12)
    np.testing.assert_array_equal(sol.reflected, sol.radiosity)  # E = 0
    assert sol.options["direct_only"] and sol.options["max_edge"] == 0.5
    assert sol.max_edge == 0.5


def test_linear_elements_are_collocated_at_the_dofs(plate_scene):
    sol = penumbra.solve(plate_scene, direct_only=True, basis="linear", max_edge=0.5)
    assert sol.unknowns == "dof"
    assert sol.unknown_count == sol.dof_count
    np.testing.assert_allclose(sol.irradiance, point_light_irradiance(sol.dof_points), rtol=1e-12)
    # The DOF nodes are the mesh vertices; the collocation points of those on
    # the boundary are inset by at least ten times the ray tracer's skipped
    # first stretch of a segment (relative to the scene's size: 1e-4 m here),
    # never more than half way to an element's centroid.
    np.testing.assert_array_equal(sol.dof_positions, sol.vertex_positions[sol.dof_vertices])
    inset = np.linalg.norm(sol.dof_points - sol.dof_positions, axis=1)
    on_boundary = np.abs(sol.dof_positions[:, [0, 2]]).max(axis=1) == 2
    assert np.all(inset[~on_boundary] == 0)
    assert np.all((inset[on_boundary] > 0) & (inset[on_boundary] < 1e-3))
    np.testing.assert_array_equal(sol.dof_radiosity, sol.radiosity)
    assert sol.element_dofs.shape == (sol.element_count, 3)
    assert np.all(sol.dof_faces == 0)


def test_quadratic_elements_have_six_dofs_per_element(plate_scene):
    sol = penumbra.solve(plate_scene, direct_only=True, basis="quadratic", max_edge=1.0)
    assert sol.element_dofs.shape == (sol.element_count, 6)
    assert (sol.dof_vertices == -1).sum() > 0  # edge midpoints
    np.testing.assert_allclose(sol.irradiance, point_light_irradiance(sol.dof_points), rtol=1e-12)


def test_mesh_arrays_are_consistent(plate_scene):
    sol = penumbra.solve(plate_scene, mesh="uniform", basis="constant", direct_only=True, max_edge=0.5)
    v = sol.vertex_positions[sol.element_vertices]  # (E, 3 corners, 3)
    np.testing.assert_allclose(sol.element_centroids, v.mean(axis=1), atol=1e-12)
    # Counter-clockwise seen from the front (+y): the normals point up.
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    np.testing.assert_allclose(0.5 * normal[:, 1], sol.element_areas, rtol=1e-9)
    assert sol.element_areas.sum() == pytest.approx(16.0, rel=1e-12)
    assert np.all(sol.element_faces == 0) and np.all(sol.vertex_faces == 0)
    assert sol.unknown_faces.tolist() == sol.element_faces.tolist()
    np.testing.assert_array_equal(sol.unknown_weights, sol.element_areas)
    assert sol.element_edge_degrees.dtype == np.int8
    assert set(np.unique(sol.element_edge_degrees)) <= {-2, -1}  # no curves on a uniform mesh
    assert np.all(np.abs(sol.vertex_positions).max(axis=0) <= [2, 0, 2])
    assert sol.vertex_count == len(sol.vertex_positions)


def test_interreflection_in_a_closed_furnace(tmp_path):
    # A closed cube, every face emitting E and reflecting rho: B = E / (1 - rho)
    # everywhere (the furnace). The hierarchical operator's links are
    # approximate: 1e-3 relative is what the coarse mesh keeps to.
    rho, e = 0.5, 1.0
    corners = {
        "bottom": [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]],
        "top": [[0, 1, 0], [0, 1, 1], [1, 1, 1], [1, 1, 0]],
        "front": [[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]],
        "back": [[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
        "left": [[0, 0, 0], [0, 0, 1], [0, 1, 1], [0, 1, 0]],
        "right": [[1, 0, 0], [1, 1, 0], [1, 1, 1], [1, 0, 1]],
    }
    path = write_json(tmp_path / "furnace.json", {
        "materials": {"glow": {"reflectance": [rho] * 3, "exitance": [e] * 3}},
        # Listed counter-clockwise seen from outside: reversed to face in.
        "polygons": [{"vertices": v[::-1], "material": "glow", "object": name}
                     for name, v in corners.items()],
    })
    sol = penumbra.solve(path, max_edge=0.5, tolerance=1e-9)
    assert sol.converged and sol.iterations > 1
    np.testing.assert_allclose(sol.radiosity, e / (1 - rho), rtol=1e-3)
    assert len(sol.residual_history) == sol.iterations
    assert sol.seconds["total"] > 0


def test_results_do_not_depend_on_the_thread_count(occluder_scene):
    one = penumbra.solve(occluder_scene, max_edge=0.5, threads=1)
    two = penumbra.solve(occluder_scene, max_edge=0.5, threads=2)
    np.testing.assert_array_equal(one.radiosity, two.radiosity)


# ---------------------------------------------------------------- views

def test_arrays_are_read_only_views_that_keep_the_solution_alive(plate_scene):
    sol = penumbra.solve(plate_scene, direct_only=True, basis="linear", max_edge=0.5)
    names = ["vertex_positions", "vertex_faces", "element_vertices", "element_faces",
             "element_edge_degrees", "element_areas", "element_centroids", "element_dofs",
             "dof_positions", "dof_points", "dof_faces", "dof_vertices", "radiosity",
             "irradiance", "reflected", "dof_radiosity"]
    for name in names:
        a = getattr(sol, name)
        assert a.base is sol, name
        assert not a.flags.owndata and not a.flags.writeable, name
        # Two reads are the same memory: nothing is copied.
        b = getattr(sol, name)
        assert a.__array_interface__["data"][0] == b.__array_interface__["data"][0], name
        assert np.shares_memory(a, b), name
        with pytest.raises(ValueError):
            a[...] = 0
    # Columns of the mesh's structs are strided views into them, not
    # packed copies.
    assert sol.vertex_positions.strides[0] > 3 * 8
    assert sol.element_vertices.strides[0] > 3 * 4
    assert sol.element_faces.strides[0] == sol.element_vertices.strides[0]
    # The element's face and vertex indices lie in one struct.
    face_address = sol.element_faces.__array_interface__["data"][0]
    vertex_address = sol.element_vertices.__array_interface__["data"][0]
    assert 0 < vertex_address - face_address < sol.element_faces.strides[0]
    radiosity = sol.radiosity
    expected = radiosity.copy()
    del sol
    gc.collect()
    np.testing.assert_array_equal(radiosity, expected)
    assert isinstance(radiosity.base, penumbra.Solution)


# ---------------------------------------------------------------- probe

def test_probe_matches_the_point_light_formula(plate_scene):
    sol = penumbra.solve(plate_scene, mesh="uniform", basis="constant", direct_only=True, max_edge=0.5)
    points = random_plate_points(50, seed=7)
    normals = np.tile([0.0, 2.0, 0.0], (50, 1))  # normalised as the CSV's are
    b, h, face = sol.probe(points, normals=normals)
    assert b.shape == h.shape == (50, 3) and face.shape == (50,)
    assert np.all(face == 0)
    np.testing.assert_allclose(h, point_light_irradiance(points), rtol=1e-12)
    # B of constant elements is the element's value.
    b_faces, h_faces, _ = sol.probe(points, faces=np.zeros(50, dtype=np.int64))
    np.testing.assert_array_equal(b_faces, b)
    np.testing.assert_array_equal(h_faces, h)
    # A point off every face, and one seen from behind.
    b, h, face = sol.probe([[0, 0.5, 0], [0, 0, 0]], normals=[[0, 1, 0], [0, -1, 0]])
    assert face.tolist() == [-1, -1] and np.isnan(b).all() and np.isnan(h).all()


def test_reference_is_the_exact_direct_light(plate_scene):
    scene = penumbra.load_scene(plate_scene)
    points = random_plate_points(20, seed=3)
    b, h, face = penumbra.reference(scene, points, faces=np.zeros(20, dtype=int))
    np.testing.assert_allclose(h, point_light_irradiance(points), rtol=1e-12)
    np.testing.assert_allclose(b, h * PLATE_REFLECTANCE, rtol=1e-15)


def write_points_csv(path, points, normals):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "z", "nx", "ny", "nz"])
        for p, n in zip(points, normals):
            w.writerow([repr(float(v)) for v in (*p, *n)])


def read_probe_csv(text):
    rows = list(csv.DictReader(io.StringIO(text)))
    b = np.array([[float(r["B_r"]), float(r["B_g"]), float(r["B_b"])] for r in rows])
    h = np.array([[float(r["H_r"]), float(r["H_g"]), float(r["H_b"])] for r in rows])
    return b, h, np.array([int(r["face"]) for r in rows])


def test_solve_write_and_probe_agree_with_the_command_line(tmp_path, cli):
    scene = SOURCE_DIR / "scenes" / "paper_a_square_light.json"
    options = dict(basis="linear", max_edge=0.8, link_tolerance=0.3, seed=5)
    sol = penumbra.solve(scene, **options)
    ours = tmp_path / "python"
    sol.write(ours, image=False)
    for name in ["solution.json", "stats.json", "radiosity.ply", "radiosity.glb"]:
        assert (ours / name).is_file(), name
    assert not (ours / "image.png").exists()
    assert json.loads((ours / "stats.json").read_text())["dofs"] == sol.dof_count

    # The command line with the same options solves the same system: the
    # option mapping is shared (pipeline/arguments.h), and solution.json keeps
    # every double exactly.
    theirs = tmp_path / "cli"
    subprocess.run([cli, "solve", str(scene), "-o", str(theirs), "--basis", "linear",
                    "--max-edge", "0.8", "--link-tolerance", "0.3", "--seed", "5", "--no-image"],
                   check=True, capture_output=True)
    back = penumbra.read_solution(theirs)
    assert back.options == sol.options
    np.testing.assert_array_equal(back.radiosity, sol.radiosity)
    np.testing.assert_array_equal(back.irradiance, sol.irradiance)
    np.testing.assert_array_equal(back.vertex_positions, sol.vertex_positions)
    np.testing.assert_array_equal(back.element_vertices, sol.element_vertices)

    # Probes: the command line's `probe` on its folder, ours on the
    # solution in memory and read back, at floor points lit, in penumbra
    # and in umbra, and one on no face.
    rng = np.random.default_rng(11)
    points = np.column_stack([rng.uniform(-1.5, 1.5, 24), np.zeros(24), rng.uniform(-1.5, 1.5, 24)])
    points = np.vstack([points, [[0, 5, 0]]])
    normals = np.tile([0.0, 1.0, 0.0], (len(points), 1))
    write_points_csv(tmp_path / "points.csv", points, normals)
    run = subprocess.run([cli, "probe", str(theirs), str(tmp_path / "points.csv")],
                         check=True, capture_output=True, text=True)
    cli_b, cli_h, cli_face = read_probe_csv(run.stdout)
    assert "point is on no face" in run.stderr
    for solution in (sol, back):
        b, h, face = solution.probe(points, normals=normals)
        np.testing.assert_array_equal(face, cli_face)
        # %.17g in the CSV round-trips every double; the probe's rays are
        # seeded by the point's index, so the values are the same bits.
        np.testing.assert_array_equal(b, cli_b)
        np.testing.assert_array_equal(h, cli_h)
    assert cli_face[-1] == -1 and (cli_face[:-1] == 0).all()

    # write_solution is Solution.write; read_solution takes the file too.
    again = tmp_path / "again"
    penumbra.write_solution(back, again, image=True)
    assert (again / "image.png").is_file() and (again / "image.exr").is_file()
    np.testing.assert_array_equal(penumbra.read_solution(again / "solution.json").radiosity,
                                  sol.radiosity)


def test_read_solution_refuses_a_changed_scene(tmp_path, occluder_scene):
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(occluder_scene.read_text())
    penumbra.solve(scene_path, max_edge=1.0, direct_only=True).write(tmp_path / "out", image=False)
    data = json.loads(scene_path.read_text())
    data["polygons"].pop()
    write_json(scene_path, data)
    with pytest.raises(penumbra.InputError, match="scene changed since it was solved"):
        penumbra.read_solution(tmp_path / "out")


# ---------------------------------------------------------------- critical curves

def test_critical_segments_outline_the_point_light_shadow(occluder_scene):
    scene = penumbra.load_scene(occluder_scene)
    seg = penumbra.critical_segments(scene)
    on_floor = seg["face"] == 0
    assert on_floor.sum() >= 4
    # The shadow of the card at half the light's height is the card scaled
    # by 2 about the light's foot: the square |x|, |z| <= 2 a on y = 0.
    edge = OCCLUDER_HALF / (1 - OCCLUDER_HEIGHT)
    for key in ("a", "b"):
        ends = seg[key][on_floor]
        np.testing.assert_allclose(ends[:, 1], 0, atol=1e-12)
        np.testing.assert_allclose(np.abs(ends[:, [0, 2]]).max(axis=1), edge, rtol=1e-12)
    lengths = np.linalg.norm(seg["b"] - seg["a"], axis=1)
    # The four sides, once each.
    assert lengths[on_floor].sum() == pytest.approx(8 * edge, rel=1e-12)
    # A point light's shadow edges are degree 0, made by its one vertex and
    # the card's edges.
    assert set(seg["degree"][on_floor]) == {0}
    assert {k for k, f in zip(seg["kind"], on_floor) if f} == {"EV"}
    assert set(seg["emitter"][on_floor]) == {-1}
    assert set(seg["occluder"][on_floor]) == {1}
    # Local end points are in the face's frame.
    assert seg["a_local"].shape == (len(seg["kind"]), 2)
    np.testing.assert_allclose(np.linalg.norm(seg["b_local"] - seg["a_local"], axis=1), lengths,
                               rtol=1e-12)


def test_discontinuity_mesh_follows_the_critical_segments(occluder_scene):
    scene = penumbra.load_scene(occluder_scene)
    sol = penumbra.solve(scene, mesh="discontinuity", basis="linear", max_edge=1.0,
                         direct_only=True)
    assert sol.mesh_kind == "discontinuity"
    mine, theirs = sol.critical_segments, penumbra.critical_segments(scene)
    assert mine["kind"] == theirs["kind"]
    for key in ("face", "a", "b", "degree", "emitter", "occluder"):
        np.testing.assert_array_equal(mine[key], theirs[key])
    # Element edges on the shadow boundary carry its degree.
    assert (sol.element_edge_degrees == 0).any()
    # Linear elements split at the degree-0 curve: B jumps there. Probe just
    # inside and outside the shadow's edge x = 0.5.
    b, h, face = sol.probe([[0.5 - 1e-6, 0, 0.1], [0.5 + 1e-6, 0, 0.1]], faces=[0, 0])
    assert h[0, 0] == 0 and h[1, 0] > 0.5
    assert penumbra.solve(scene, mesh="uniform", max_edge=1.0,
                          direct_only=True).critical_segments["face"].size == 0


def test_calls_leave_the_interpreters_arithmetic_alone(occluder_scene, tmp_path):
    # The ray tracer flushes subnormals to zero on the threads it runs on;
    # the caller's thread gets its own modes back.
    tiny = 5e-324
    sol = penumbra.solve(occluder_scene, max_edge=1.0)
    assert tiny * 1.0 > 0
    sol.probe([[0.1, 0, 0.1]], faces=[0])
    assert tiny * 1.0 > 0
    sol.write(tmp_path / "out")
    penumbra.reference(sol.scene, [[0.1, 0, 0.1]], faces=[0])
    penumbra.critical_segments(sol.scene)
    assert tiny * 1.0 > 0
    assert np.float64(tiny) * np.float64(1.0) > 0


def test_solve_takes_a_scene_or_a_path(plate_scene):
    from_path = penumbra.solve(str(plate_scene), direct_only=True, max_edge=1.0)
    from_scene = penumbra.solve(penumbra.load_scene(plate_scene), direct_only=True, max_edge=1.0)
    np.testing.assert_array_equal(from_path.radiosity, from_scene.radiosity)
    assert from_path.scene.face_count == 1
    with pytest.raises(TypeError, match="expected a penumbra.Scene or a path"):
        penumbra.solve(42)


def test_gouraud_dof_values_are_area_weighted_element_means(plate_scene):
    sol = penumbra.solve(plate_scene, direct_only=True, basis="gouraud", max_edge=0.5)
    assert sol.unknowns == "element" and sol.radiosity.shape == (sol.element_count, 3)
    total = np.zeros((sol.dof_count, 3))
    weight = np.zeros(sol.dof_count)
    for e, dofs in enumerate(sol.element_dofs):
        for d in dofs:
            total[d] += sol.element_areas[e] * sol.radiosity[e]
            weight[d] += sol.element_areas[e]
    np.testing.assert_allclose(sol.dof_radiosity, total / weight[:, None], rtol=1e-12)


def test_solution_reports_its_run_and_options_solve_again():
    scene = SOURCE_DIR / "scenes" / "cornell_box.json"
    sol = penumbra.solve(scene, max_edge=0.2, transport="dense", seed=9, visibility_samples=4,
                         direct="sampled", direct_samples=16)
    assert sol.basis == "quadratic" and sol.mesh_kind == "discontinuity"  # the defaults
    assert sol.scene_path == str(scene)
    assert sol.matrix_rays > 0 and sol.direct_rays > 0
    assert sol.converged and 0 <= sol.residual < 1e-6
    assert sol.residual_history[-1] == sol.residual
    assert sol.options["seed"] == 9 and sol.options["transport"] == "dense"
    assert sol.options["direct"] == "sampled" and sol.options["direct_samples"] == 16
    assert "discontinuity mesh, quadratic basis" in repr(sol)
    # options are solve's keywords: solving with them again gives the same bits.
    again = penumbra.solve(scene, **sol.options)
    np.testing.assert_array_equal(again.radiosity, sol.radiosity)
    assert again.options == sol.options
