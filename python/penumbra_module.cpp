// The `penumbra` Python module (pybind11): scenes, solves with the options of
// `penumbra solve` (pipeline/arguments.h, shared with the command line), solved
// folders written and read back as the command line does
// (output/solve_folder.h), probes, critical segments, and the mesh and
// solution arrays as NumPy views of the solution's own vectors.
//
// Ownership: a Scene and a Solution are held by shared pointers; a Solution
// keeps its Scene alive, and every array view keeps its Solution alive (the
// view's base object), so a view never outlives the vectors it reads. Views
// are read only: the vectors are the solution's state, and writing through a
// view would make it disagree with itself (B = E + R).
//
// Errors: InputError becomes penumbra.InputError (a ValueError) with the
// library's message (what()), which names an option by its field, the same
// name as the keyword; the command line prints the same message with the
// option's flag in place of the field.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <tbb/global_control.h>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "basis/basis.h"
#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "output/probe.h"
#include "output/solution_io.h"
#include "output/solve_folder.h"
#include "scene/scene.h"
#include "pipeline/arguments.h"
#include "pipeline/pipeline.h"
#include "util/error.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace penumbra;

namespace {

// The views below read Vec3, Vec2 and Rgb as packed doubles.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_standard_layout_v<Vec3>);
static_assert(sizeof(Vec2) == 2 * sizeof(double) && std::is_standard_layout_v<Vec2>);
static_assert(sizeof(Rgb) == 3 * sizeof(double) && std::is_standard_layout_v<Rgb>);
static_assert(std::is_standard_layout_v<mesh::Element> && std::is_standard_layout_v<mesh::Vertex>);

using ScenePtr = std::shared_ptr<const scene::Scene>;

// A solution with the scene it was solved from (probes, writing a folder
// and critical segments in world coordinates need both).
struct SolvedScene {
  ScenePtr scene;
  pipeline::Solution solution;
};
using SolvedPtr = std::shared_ptr<SolvedScene>;

// Limits oneTBB's worker threads for the duration of a call (0: all cores),
// as the option threads does for a command.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads) {
    if (threads < 0)
      throw OptionError("threads", "value " + std::to_string(threads) + " is negative");
    if (threads > 0)
      limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  }

 private:
  std::optional<tbb::global_control> limit;
};

// Restores the calling thread's SSE control word when a library call
// returns: the ray tracer sets flush-to-zero and denormals-are-zero on every
// thread that traces (raytrace::set_ray_thread_flags), the caller's
// included when oneTBB runs work on it, and the interpreter's own arithmetic
// must not inherit them.
class KeepFloatModes {
 public:
#if defined(__SSE__)
  KeepFloatModes() : csr(_mm_getcsr()) {}
  ~KeepFloatModes() { _mm_setcsr(csr); }

 private:
  unsigned csr;
#endif
};

// Scene warnings (unknown parameters, ...) as Python warnings; an error if a
// warnings filter turns them into exceptions.
void warn_all(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings)
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0) throw py::error_already_set();
}

ScenePtr load_scene(const fs::path& path) {
  scene::Scene s;
  {
    py::gil_scoped_release release;
    KeepFloatModes modes;
    s = scene::load_scene(path.string());
  }
  warn_all(s.warnings);
  return std::make_shared<const scene::Scene>(std::move(s));
}

// A read-only array over memory that `owner` keeps alive: `count` rows of
// `columns` values of type T, the first at `first`, rows `row_bytes` apart
// (a column of a vector of structs). columns 0: a 1-D array.
template <class T>
py::array view(const T* first, std::size_t count, std::size_t columns, std::size_t row_bytes,
               py::handle owner) {
  std::vector<py::ssize_t> shape{py::ssize_t(count)}, strides{py::ssize_t(row_bytes)};
  if (columns > 0) {
    shape.push_back(py::ssize_t(columns));
    strides.push_back(py::ssize_t(sizeof(T)));
  }
  // An empty vector may have no storage; numpy then owns a zero-size block.
  py::array a = count == 0 ? py::array(py::dtype::of<T>(), shape)
                           : py::array(py::dtype::of<T>(), shape, strides, first, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// (N, 3) doubles of a vector of Vec3 or Rgb, without a copy.
template <class V>
py::array triples(const std::vector<V>& v, py::handle owner) {
  static_assert(sizeof(V) == 3 * sizeof(double));
  return view(reinterpret_cast<const double*>(v.data()), v.size(), 3, sizeof(V), owner);
}

template <class T>
py::array column(const std::vector<T>& v, py::handle owner) {
  return view(v.data(), v.size(), 0, sizeof(T), owner);
}

// Copies of small per-face tables.
template <class F>
py::array_t<double> rows3(std::size_t n, F&& f) {
  py::array_t<double> a({py::ssize_t(n), py::ssize_t(3)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 v = f(i);
    m(i, 0) = v.x;
    m(i, 1) = v.y;
    m(i, 2) = v.z;
  }
  return a;
}

py::tuple rgb_tuple(const Rgb& c) { return py::make_tuple(c[0], c[1], c[2]); }
py::array_t<double> vec3_array(const Vec3& v) {
  py::array_t<double> a(3);
  auto m = a.mutable_unchecked<1>();
  m(0) = v.x;
  m(1) = v.y;
  m(2) = v.z;
  return a;
}

// The options of a run as solve's keyword arguments spell them.
py::dict options_dict(const pipeline::RunOptions& o) {
  py::dict d;
  d["mesh"] = o.mesh;
  d["basis"] = basis::kind_name(o.basis);
  d["max_edge"] = o.max_edge;
  d["significance"] = o.critical.significance;
  d["contact"] = o.critical.contact;
  d["eee"] = o.critical.eee;
  d["layers"] = o.layers;
  d["mean_correction"] = o.transport.mean_correction;
  d["secondary_sources"] = o.secondary_sources;
  d["direct_only"] = o.transport.direct_only;
  d["direct"] = o.transport.direct == transport::DirectMode::kExact ? "exact" : "sampled";
  d["direct_samples"] = o.transport.direct_samples;
  d["visibility_samples"] = o.transport.visibility_samples;
  d["transport"] = o.transport.kind == transport::TransportKind::kDense ? "dense" : "hierarchical";
  d["link_tolerance"] = o.transport.link_tolerance;
  d["receiver_groups"] = o.transport.receiver_groups;
  d["indirect_mesh"] = o.indirect_mesh;
  d["gather_accuracy"] = o.gather_accuracy;
  d["memory_limit"] = o.transport.memory_limit_bytes / 1e9;
  d["solver"] = o.solver.method == solve::Method::kSor ? "sor" : "progressive";
  d["relaxation"] = o.solver.relaxation;
  d["tolerance"] = o.solver.tolerance;
  d["seed"] = o.transport.seed;
  d["threads"] = o.threads;
  return d;
}

// Critical segments as arrays, end points also in world coordinates
// (Face::frame).
py::dict segments_dict(const scene::Scene& scene,
                       const std::vector<discontinuity::CriticalSegment>& segments) {
  const std::size_t n = segments.size();
  py::array_t<int> face(n), degree(n), emitter(n), occluder(n);
  py::array_t<double> a_local({py::ssize_t(n), py::ssize_t(2)}),
      b_local({py::ssize_t(n), py::ssize_t(2)});
  auto fm = face.mutable_unchecked<1>(), dm = degree.mutable_unchecked<1>(),
       em = emitter.mutable_unchecked<1>(), om = occluder.mutable_unchecked<1>();
  auto am = a_local.mutable_unchecked<2>(), bm = b_local.mutable_unchecked<2>();
  py::list kind;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& s = segments[i];
    fm(i) = s.face;
    dm(i) = s.degree;
    em(i) = s.emitter;
    om(i) = s.occluder;
    am(i, 0) = s.a.x;
    am(i, 1) = s.a.y;
    bm(i, 0) = s.b.x;
    bm(i, 1) = s.b.y;
    kind.append(discontinuity::curve_kind_name(s.kind));
  }
  py::dict d;
  d["face"] = face;
  d["a"] = rows3(n, [&](std::size_t i) {
    return scene.faces[segments[i].face].frame.to_world(segments[i].a);
  });
  d["b"] = rows3(n, [&](std::size_t i) {
    return scene.faces[segments[i].face].frame.to_world(segments[i].b);
  });
  d["a_local"] = a_local;
  d["b_local"] = b_local;
  d["degree"] = degree;
  d["kind"] = kind;
  d["emitter"] = emitter;
  d["occluder"] = occluder;
  return d;
}

// Probe points from arrays: positions (N, 3) with unit normals (N, 3), or
// with face indices (N,) whose normals are taken. Normals are normalised as
// read_probe_points does, so the same numbers give the same points as a CSV.
std::vector<output::ProbePoint> probe_points(const scene::Scene& scene, const py::object& points,
                                             const py::object& normals, const py::object& faces) {
  auto p = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(points);
  if (!p || p.ndim() != 2 || p.shape(1) != 3)
    throw InputError("points", "expected an array of shape (N, 3)");
  const py::ssize_t n = p.shape(0);
  if (normals.is_none() == faces.is_none())
    throw InputError("points", "give either normals (N, 3) or faces (N,), not both or neither");
  std::vector<output::ProbePoint> out(n);
  auto pv = p.unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    out[i].position = {pv(i, 0), pv(i, 1), pv(i, 2)};
    out[i].line = int(i);
    if (!is_finite(out[i].position))
      throw InputError("points", "row " + std::to_string(i) + ": non-finite coordinate");
  }
  if (!normals.is_none()) {
    auto nr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(normals);
    if (!nr || nr.ndim() != 2 || nr.shape(0) != n || nr.shape(1) != 3)
      throw InputError("normals", "expected an array of shape (N, 3) with N = " +
                                      std::to_string(n) + " as the points");
    auto nv = nr.unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i) {
      Vec3 v{nv(i, 0), nv(i, 1), nv(i, 2)};
      if (!is_finite(v))
        throw InputError("normals", "row " + std::to_string(i) + ": non-finite number");
      const double largest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
      if (largest == 0)
        throw InputError("normals", "row " + std::to_string(i) + ": zero-length normal");
      out[i].normal = normalize(v / largest);
    }
  } else {
    auto fr = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(faces);
    if (!fr || fr.ndim() != 1 || fr.shape(0) != n)
      throw InputError("faces", "expected an array of shape (N,) with N = " + std::to_string(n) +
                                    " as the points");
    auto fv = fr.unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) {
      long long f = fv(i);
      if (f < 0 || f >= (long long)scene.faces.size())
        throw InputError("faces", "row " + std::to_string(i) + ": face " + std::to_string(f) +
                                      " is not one of the scene's " +
                                      std::to_string(scene.faces.size()) + " faces");
      out[i].normal = scene.faces[f].normal;
    }
  }
  return out;
}

// (B (N, 3), H (N, 3), face (N,)): nan and -1 for a point on no face.
py::tuple probe_arrays(const std::vector<output::ProbeResult>& rows) {
  const std::size_t n = rows.size();
  py::array_t<double> b({py::ssize_t(n), py::ssize_t(3)}), h({py::ssize_t(n), py::ssize_t(3)});
  py::array_t<int> face(n);
  auto bm = b.mutable_unchecked<2>(), hm = h.mutable_unchecked<2>();
  auto fm = face.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    fm(i) = rows[i].face;
    for (int c = 0; c < 3; ++c) {
      bm(i, c) = rows[i].face < 0 ? NAN : rows[i].radiosity[c];
      hm(i, c) = rows[i].face < 0 ? NAN : rows[i].irradiance[c];
    }
  }
  return py::make_tuple(b, h, face);
}

SolvedPtr solve_scene(ScenePtr scene, const pipeline::SolveArguments& arguments) {
  pipeline::RunOptions options = pipeline::run_options(arguments);
  auto solved = std::make_shared<SolvedScene>();
  solved->scene = std::move(scene);
  {
    py::gil_scoped_release release;
    KeepFloatModes modes;
    ThreadLimit limit(arguments.threads);
    solved->solution = pipeline::run(*solved->scene, options);
  }
  return solved;
}

// solve()'s first argument: a Scene, or a path to load one from.
ScenePtr scene_argument(const py::object& scene) {
  if (py::isinstance<scene::Scene>(scene)) return scene.cast<std::shared_ptr<scene::Scene>>();
  if (py::isinstance<py::str>(scene) || py::hasattr(scene, "__fspath__"))
    return load_scene(scene.cast<fs::path>());
  throw py::type_error("scene: expected a penumbra.Scene or a path");
}

fs::path solution_file(const fs::path& path) {
  return fs::is_directory(path) ? path / "solution.json" : path;
}

}  // namespace

PYBIND11_MODULE(penumbra, m) {
  m.doc() =
      "Penumbra: radiosity with discontinuity meshing (Heckbert 1992). Lengths in metres, "
      "exitance, radiosity and irradiance in W/m^2, point light intensity in W/sr. "
      "docs/usage.md, 'Python'.";

  // Bad input: a ValueError with the library's message, which names an
  // option by its field, the keyword ("max_edge: value -1 is not a positive
  // number"; util/error.h).
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input_error(e.what());
    }
  });

  // ---- Scene
  py::class_<scene::Scene, std::shared_ptr<scene::Scene>>(
      m, "Scene", "A loaded, validated and merged scene (load_scene).")
      .def_property_readonly("path", [](const scene::Scene& s) { return s.path; })
      .def_property_readonly("face_count", [](const scene::Scene& s) { return s.faces.size(); })
      .def_property_readonly(
          "bounds",
          [](const scene::Scene& s) {
            Bounds3 b = s.bounds();
            return py::make_tuple(vec3_array(b.lo), vec3_array(b.hi));
          },
          "(lo, hi): the corners of the bounding box, metres")
      .def_property_readonly("diameter", &scene::Scene::diameter, "length of the bounds' diagonal")
      .def_property_readonly("has_light", &scene::Scene::has_light)
      .def_property_readonly(
          "materials",
          [](const scene::Scene& s) {
            py::list out;
            for (const auto& mat : s.materials) {
              py::dict d;
              d["name"] = mat.name;
              d["reflectance"] = rgb_tuple(mat.reflectance);
              d["exitance"] = rgb_tuple(mat.exitance);
              out.append(d);
            }
            return out;
          },
          "list of {name, reflectance (r, g, b), exitance (r, g, b) W/m^2}")
      .def_property_readonly(
          "face_materials",
          [](const scene::Scene& s) {
            py::array_t<int> a(s.faces.size());
            for (std::size_t i = 0; i < s.faces.size(); ++i) a.mutable_at(i) = s.faces[i].material;
            return a;
          },
          "(F,) material index per face")
      .def_property_readonly(
          "face_objects",
          [](const scene::Scene& s) {
            py::array_t<int> a(s.faces.size());
            for (std::size_t i = 0; i < s.faces.size(); ++i) a.mutable_at(i) = s.faces[i].object;
            return a;
          },
          "(F,) object index per face")
      .def_property_readonly(
          "face_normals",
          [](const scene::Scene& s) {
            return rows3(s.faces.size(), [&](std::size_t i) { return s.faces[i].normal; });
          },
          "(F, 3) unit normal per face (its front side)")
      .def_property_readonly(
          "face_areas",
          [](const scene::Scene& s) {
            py::array_t<double> a(s.faces.size());
            for (std::size_t i = 0; i < s.faces.size(); ++i) a.mutable_at(i) = s.faces[i].area;
            return a;
          },
          "(F,) area per face, m^2")
      .def_property_readonly(
          "face_sources",
          [](const scene::Scene& s) {
            std::vector<std::string> out;
            for (const auto& f : s.faces) out.push_back(f.source);
            return out;
          },
          "'file:line' of each face's (first) polygon")
      .def(
          "face_vertices",
          [](const scene::Scene& s, long long face) {
            if (face < 0 || face >= (long long)s.faces.size())
              throw py::index_error("face " + std::to_string(face) + " out of range");
            const auto& v = s.faces[face].vertices;
            return rows3(v.size(), [&](std::size_t i) { return v[i]; });
          },
          py::arg("face"), "(k, 3) vertices of a face, counter-clockwise seen from its front")
      .def_property_readonly("object_names", [](const scene::Scene& s) { return s.object_names; })
      .def_property_readonly(
          "point_lights",
          [](const scene::Scene& s) {
            py::list out;
            for (const auto& l : s.point_lights) {
              py::dict d;
              d["position"] = vec3_array(l.position);
              d["intensity"] = rgb_tuple(l.intensity);
              d["source"] = l.source;
              out.append(d);
            }
            return out;
          },
          "list of {position, intensity (r, g, b) W/sr, source}")
      .def_property_readonly(
          "camera",
          [](const scene::Scene& s) -> py::object {
            if (!s.camera) return py::none();
            py::dict d;
            d["eye"] = vec3_array(s.camera->eye);
            d["look_at"] = vec3_array(s.camera->look_at);
            d["up"] = vec3_array(s.camera->up);
            d["fov_degrees"] = s.camera->fov_degrees;
            return d;
          },
          "{eye, look_at, up, fov_degrees}, or None")
      .def_property_readonly("warnings", [](const scene::Scene& s) { return s.warnings; })
      .def("__repr__", [](const scene::Scene& s) {
        return "<penumbra.Scene '" + s.path + "': " + std::to_string(s.faces.size()) + " faces, " +
               std::to_string(s.materials.size()) + " materials, " +
               std::to_string(s.point_lights.size()) + " point lights>";
      });

  // ---- Solution
  py::class_<SolvedScene, SolvedPtr>(
      m, "Solution",
      "A solved run (solve, read_solution). The array properties are read-only views of the "
      "solution's memory (no copy), which keep the solution alive.")
      .def_property_readonly(
          "scene",
          [](const SolvedScene& s) { return std::const_pointer_cast<scene::Scene>(s.scene); })
      .def_property_readonly("scene_path",
                             [](const SolvedScene& s) { return s.solution.scene_path; })
      .def_property_readonly(
          "options", [](const SolvedScene& s) { return options_dict(s.solution.options); },
          "the run's options, as solve's keyword arguments")
      .def_property_readonly(
          "basis", [](const SolvedScene& s) { return basis::kind_name(s.solution.options.basis); })
      .def_property_readonly("mesh_kind",
                             [](const SolvedScene& s) { return s.solution.options.mesh; })
      .def_property_readonly(
          "max_edge", [](const SolvedScene& s) { return s.solution.max_edge; },
          "the element size used, metres")
      .def_property_readonly("element_count",
                             [](const SolvedScene& s) { return s.solution.mesh.elements.size(); })
      .def_property_readonly("vertex_count",
                             [](const SolvedScene& s) { return s.solution.mesh.vertices.size(); })
      .def_property_readonly("dof_count",
                             [](const SolvedScene& s) { return s.solution.dofs.count(); })
      .def_property_readonly("unknown_count",
                             [](const SolvedScene& s) { return pipeline::unknown_count(s.solution); })
      .def_property_readonly(
          "unknowns",
          [](const SolvedScene& s) {
            return basis::solves_on_dofs(s.solution.options.basis) ? "dof" : "element";
          },
          "'element' (constant, gouraud) or 'dof' (linear, quadratic): what radiosity, "
          "irradiance and reflected are per")
      .def_property_readonly("iterations",
                             [](const SolvedScene& s) { return s.solution.iterations; })
      .def_property_readonly("residual", [](const SolvedScene& s) { return s.solution.residual; })
      .def_property_readonly("converged", [](const SolvedScene& s) { return s.solution.converged; })
      .def_property_readonly("residual_history",
                             [](const SolvedScene& s) { return s.solution.residual_history; })
      .def_property_readonly("matrix_rays",
                             [](const SolvedScene& s) { return s.solution.matrix_rays; })
      .def_property_readonly("direct_rays",
                             [](const SolvedScene& s) { return s.solution.direct_rays; })
      .def_property_readonly(
          "seconds",
          [](const SolvedScene& s) {
            const auto& t = s.solution.seconds;
            py::dict d;
            d["critical"] = t.critical;
            d["mesh"] = t.mesh;
            d["transport"] = t.transport;
            d["direct"] = t.direct;
            d["interreflection"] = t.interreflection;
            d["solve"] = t.solve;
            d["total"] = t.total;
            return d;
          },
          "wall-clock seconds by stage (0 for a solution read back)")
      // Mesh.
      .def_property_readonly(
          "vertex_positions",
          [](py::object self) {
            const auto& v = self.cast<const SolvedScene&>().solution.mesh.vertices;
            return view(v.empty() ? nullptr : &v[0].position.x, v.size(), 3, sizeof(mesh::Vertex),
                        self);
          },
          "(V, 3) float64 view: mesh vertex positions (a vertex belongs to one face)")
      .def_property_readonly(
          "vertex_faces",
          [](py::object self) {
            const auto& v = self.cast<const SolvedScene&>().solution.mesh.vertices;
            return view(v.empty() ? nullptr : &v[0].face, v.size(), 0, sizeof(mesh::Vertex), self);
          },
          "(V,) int32 view: the face of each vertex")
      .def_property_readonly(
          "element_vertices",
          [](py::object self) {
            const auto& e = self.cast<const SolvedScene&>().solution.mesh.elements;
            return view(e.empty() ? nullptr : &e[0].v[0], e.size(), 3, sizeof(mesh::Element), self);
          },
          "(E, 3) int32 view: vertex indices per element, counter-clockwise seen from the front")
      .def_property_readonly(
          "element_faces",
          [](py::object self) {
            const auto& e = self.cast<const SolvedScene&>().solution.mesh.elements;
            return view(e.empty() ? nullptr : &e[0].face, e.size(), 0, sizeof(mesh::Element), self);
          },
          "(E,) int32 view: the face of each element")
      .def_property_readonly(
          "element_edge_degrees",
          [](py::object self) {
            const auto& e = self.cast<const SolvedScene&>().solution.mesh.elements;
            return view(e.empty() ? nullptr : &e[0].edge_degree[0], e.size(), 3,
                        sizeof(mesh::Element), self);
          },
          "(E, 3) int8 view: degree of the critical curve under edge k = v[k] -> v[k+1] "
          "(-1 none, -2 face boundary)")
      .def_property_readonly(
          "element_areas",
          [](py::object self) {
            const auto& e = self.cast<const SolvedScene&>().solution.mesh.elements;
            return view(e.empty() ? nullptr : &e[0].area, e.size(), 0, sizeof(mesh::Element), self);
          },
          "(E,) float64 view: element areas, m^2")
      .def_property_readonly(
          "element_centroids",
          [](py::object self) {
            const auto& e = self.cast<const SolvedScene&>().solution.mesh.elements;
            return view(e.empty() ? nullptr : &e[0].centroid.x, e.size(), 3, sizeof(mesh::Element),
                        self);
          },
          "(E, 3) float64 view: element centroids (the collocation points of constant elements)")
      // DOFs.
      .def_property_readonly(
          "element_dofs",
          [](py::object self) {
            const auto& d = self.cast<const SolvedScene&>().solution.dofs;
            if (!d.node.empty())
              return view(d.node[0].data(), d.node.size(), 6, sizeof(d.node[0]), self);
            return view(d.corner.empty() ? nullptr : d.corner[0].data(), d.corner.size(), 3,
                        sizeof(d.corner[0]), self);
          },
          "(E, 3) int32 view (E, 6 for quadratic: corners, then edge midpoints): the DOF of "
          "each node of each element")
      .def_property_readonly(
          "dof_positions",
          [](py::object self) {
            return triples(self.cast<const SolvedScene&>().solution.dofs.position, self);
          },
          "(D, 3) float64 view: DOF nodes (vertex or edge midpoint)")
      .def_property_readonly(
          "dof_points",
          [](py::object self) {
            return triples(self.cast<const SolvedScene&>().solution.dofs.point, self);
          },
          "(D, 3) float64 view: DOF collocation points (inset off boundaries and degree-0 curves)")
      .def_property_readonly(
          "dof_faces",
          [](py::object self) {
            return column(self.cast<const SolvedScene&>().solution.dofs.face, self);
          },
          "(D,) int32 view: the face of each DOF")
      .def_property_readonly(
          "dof_vertices",
          [](py::object self) {
            return column(self.cast<const SolvedScene&>().solution.dofs.vertex, self);
          },
          "(D,) int32 view: the mesh vertex of each DOF (-1: an edge midpoint)")
      // Values.
      .def_property_readonly(
          "radiosity",
          [](py::object self) {
            return triples(self.cast<const SolvedScene&>().solution.radiosity, self);
          },
          "(U, 3) float64 view: B = E + R per unknown (element or DOF, see unknowns), W/m^2")
      .def_property_readonly(
          "irradiance",
          [](py::object self) {
            return triples(self.cast<const SolvedScene&>().solution.irradiance, self);
          },
          "(U, 3) float64 view: H at each collocation point, W/m^2")
      .def_property_readonly(
          "reflected",
          [](py::object self) {
            return triples(self.cast<const SolvedScene&>().solution.reflected, self);
          },
          "(U, 3) float64 view: R, the reflected radiosity per unknown, W/m^2")
      .def_property_readonly(
          "dof_radiosity",
          [](py::object self) {
            return triples(self.cast<const SolvedScene&>().solution.nodal_radiosity, self);
          },
          "(D, 3) float64 view: B per DOF (Gouraud averages, or the solved values; the "
          "display values of radiosity.ply)")
      .def_property_readonly(
          "unknown_faces",
          [](const SolvedScene& s) {
            const int n = pipeline::unknown_count(s.solution);
            py::array_t<int> a(n);
            for (int i = 0; i < n; ++i) a.mutable_at(i) = pipeline::unknown_face(s.solution, i);
            return a;
          },
          "(U,) int32 copy: the face of each unknown")
      .def_property_readonly(
          "unknown_weights",
          [](const SolvedScene& s) {
            const int n = pipeline::unknown_count(s.solution);
            py::array_t<double> a(n);
            for (int i = 0; i < n; ++i) a.mutable_at(i) = pipeline::unknown_weight(s.solution, i);
            return a;
          },
          "(U,) float64 copy: the integral of each unknown's basis function, m^2 "
          "(sum of weights times H over a face is its absorbed power over rho)")
      .def_property_readonly(
          "critical_segments",
          [](const SolvedScene& s) { return segments_dict(*s.scene, s.solution.critical); },
          "the critical segments the mesh followed (empty for a uniform mesh): as "
          "critical_segments()")
      .def(
          "probe",
          [](const SolvedScene& s, const py::object& points, const py::object& normals,
             const py::object& faces, int threads) {
            auto pts = probe_points(*s.scene, points, normals, faces);
            std::vector<output::ProbeResult> rows;
            {
              py::gil_scoped_release release;
              KeepFloatModes modes;
              ThreadLimit limit(threads);
              rows = output::probe(*s.scene, s.solution, pts);
            }
            return probe_arrays(rows);
          },
          py::arg("points"), py::arg("normals") = py::none(), py::arg("faces") = py::none(),
          py::arg("threads") = 0,
          "B and H at surface points, as `penumbra probe`: points (N, 3) with normals (N, 3) "
          "or face indices (N,). Returns (B (N, 3), H (N, 3), face (N,)); a point on no face "
          "has face -1 and nan values.")
      .def(
          "write",
          [](const SolvedScene& s, const fs::path& out, bool image) {
            py::gil_scoped_release release;
            KeepFloatModes modes;
            output::write_solve_folder(out, *s.scene, s.solution, image);
          },
          py::arg("out"), py::arg("image") = true,
          "write the folder `penumbra solve -o OUT` writes (solution.json, stats.json, "
          "radiosity.ply, radiosity.glb, and with image image.png and image.exr)")
      .def("__repr__", [](const SolvedScene& s) {
        return "<penumbra.Solution of '" + s.solution.scene_path + "': " + s.solution.options.mesh +
               " mesh, " + basis::kind_name(s.solution.options.basis) + " basis, " +
               std::to_string(s.solution.mesh.elements.size()) + " elements, " +
               std::to_string(pipeline::unknown_count(s.solution)) + " unknowns>";
      });

  // ---- Functions
  m.def(
      "load_scene",
      [](const fs::path& path) { return std::const_pointer_cast<scene::Scene>(load_scene(path)); },
      py::arg("path"),
      "Load an OBJ, JSON, glTF or GLB scene (validated, coplanar faces merged); its warnings "
      "are issued as UserWarning. Raises InputError naming the file, line or face.");

  const pipeline::SolveArguments defaults;
  m.def(
      "solve",
      [](const py::object& scene, const std::string& mesh, const std::string& basis,
         double max_edge, double significance, bool contact, bool eee, bool layers,
         bool mean_correction, int secondary_sources, double indirect_mesh, double gather_accuracy,
         bool direct_only,
         const std::string& direct, int direct_samples, int visibility_samples,
         const std::string& transport, double link_tolerance, bool receiver_groups, double memory_limit,
         const std::string& solver, double relaxation, double tolerance, std::uint64_t seed,
         int threads) {
        pipeline::SolveArguments a;
        a.mesh = mesh;
        a.basis = basis;
        a.max_edge = max_edge;
        a.significance = significance;
        a.contact = contact;
        a.eee = eee;
        a.layers = layers;
        a.mean_correction = mean_correction;
        a.secondary_sources = secondary_sources;
        a.indirect_mesh = indirect_mesh;
        a.gather_accuracy = gather_accuracy;
        a.direct_only = direct_only;
        a.direct = direct;
        a.direct_samples = direct_samples;
        a.visibility_samples = visibility_samples;
        a.transport = transport;
        a.link_tolerance = link_tolerance;
        a.receiver_groups = receiver_groups;
        a.memory_limit = memory_limit;
        a.solver = solver;
        a.relaxation = relaxation;
        a.tolerance = tolerance;
        a.seed = seed;
        a.threads = threads;
        return solve_scene(scene_argument(scene), a);
      },
      py::arg("scene"), py::kw_only(), py::arg("mesh") = defaults.mesh,
      py::arg("basis") = defaults.basis, py::arg("max_edge") = defaults.max_edge,
      py::arg("significance") = defaults.significance, py::arg("contact") = defaults.contact,
      py::arg("eee") = defaults.eee, py::arg("layers") = defaults.layers,
      py::arg("mean_correction") = defaults.mean_correction,
      py::arg("secondary_sources") = defaults.secondary_sources,
      py::arg("indirect_mesh") = defaults.indirect_mesh,
      py::arg("gather_accuracy") = defaults.gather_accuracy,
      py::arg("direct_only") = defaults.direct_only,
      py::arg("direct") = defaults.direct, py::arg("direct_samples") = defaults.direct_samples,
      py::arg("visibility_samples") = defaults.visibility_samples,
      py::arg("transport") = defaults.transport,
      py::arg("link_tolerance") = defaults.link_tolerance,
      py::arg("receiver_groups") = defaults.receiver_groups,
      py::arg("memory_limit") = defaults.memory_limit, py::arg("solver") = defaults.solver,
      py::arg("relaxation") = defaults.relaxation, py::arg("tolerance") = defaults.tolerance,
      py::arg("seed") = defaults.seed, py::arg("threads") = defaults.threads,
      "Mesh and solve a scene (a Scene, or a path to load one from), as `penumbra solve`: each "
      "keyword is the command-line option of the same name, with its default (contact=False "
      "is --no-contact, eee=False --no-eee, layers=False --no-layers, mean_correction=False --no-mean-correction, receiver_groups=False --no-receiver-groups, memory_limit in GB, max_edge=0 the default "
      "size). Raises InputError for bad options or input.");

  m.def(
      "write_solution",
      [](const SolvedScene& s, const fs::path& out, bool image) {
        py::gil_scoped_release release;
        KeepFloatModes modes;
        output::write_solve_folder(out, *s.scene, s.solution, image);
      },
      py::arg("solution"), py::arg("out"), py::arg("image") = true,
      "Solution.write: the folder `penumbra solve -o OUT` writes.");

  m.def(
      "read_solution",
      [](const fs::path& path) {
        auto solved = std::make_shared<SolvedScene>();
        scene::Scene scene;
        {
          py::gil_scoped_release release;
          KeepFloatModes modes;
          solved->solution = output::read_solution(solution_file(path));
          scene = output::load_solution_scene(solved->solution);
        }
        warn_all(scene.warnings);
        solved->scene = std::make_shared<const scene::Scene>(std::move(scene));
        return solved;
      },
      py::arg("path"),
      "Read a solved folder (or its solution.json) back, with the scene it names, as `penumbra "
      "probe` does. Raises InputError if it is missing, malformed, or the scene changed.");

  m.def(
      "reference",
      [](const scene::Scene& scene, const py::object& points, const py::object& normals,
         const py::object& faces, int threads) {
        auto pts = probe_points(scene, points, normals, faces);
        std::vector<output::ProbeResult> rows;
        {
          py::gil_scoped_release release;
          KeepFloatModes modes;
          ThreadLimit limit(threads);
          rows = output::reference(scene, pts);
        }
        return probe_arrays(rows);
      },
      py::arg("scene"), py::arg("points"), py::arg("normals") = py::none(),
      py::arg("faces") = py::none(), py::arg("threads") = 0,
      "Exact direct light at surface points, as `penumbra reference`: (B = E + rho H_direct, "
      "H_direct, face), shapes as Solution.probe.");

  m.def(
      "critical_segments",
      [](const scene::Scene& scene, double significance, double max_edge, bool contact, int threads) {
        pipeline::SolveArguments a;
        a.significance = significance;
        a.max_edge = max_edge;
        a.contact = contact;
        a.threads = threads;
        discontinuity::CriticalOptions co = pipeline::run_options(a).critical;
        co.element_size = max_edge > 0 ? max_edge : mesh::default_max_edge(scene);
        std::vector<discontinuity::CriticalSegment> segments;
        {
          py::gil_scoped_release release;
          KeepFloatModes modes;
          ThreadLimit limit(threads);
          segments = discontinuity::critical_segments(scene, co);
        }
        return segments_dict(scene, segments);
      },
      py::arg("scene"), py::kw_only(), py::arg("significance") = defaults.significance,
      py::arg("max_edge") = defaults.max_edge, py::arg("contact") = defaults.contact,
      py::arg("threads") = defaults.threads,
      "The critical segments of the scene's direct light, as `penumbra lines` finds them: a "
      "dict of arrays over S segments: face (S,), a and b (S, 3) world end points, a_local and "
      "b_local (S, 2) in the face's frame, degree (S,), kind (list of 'EV', 'VE', 'contact', "
      "'plane'), emitter (S,; a face, -1 - k for point light k, INT_MIN for contact) and "
      "occluder (S,). significance > 0 drops insignificant (emitter, occluder) pairs; its power "
      "bound is per element of max_edge (0: the default size), docs/significance.md.");

  m.attr("__version__") = "0.1.0";
}
