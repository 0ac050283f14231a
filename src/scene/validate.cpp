// The rules a scene must obey (docs/conventions.md; docs/scene-format.md
// "Validation"). Each failure is an InputError naming where and which rule,
// so a user can fix the file without reading the code.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "geometry/polygon.h"
#include "geometry/polygon2_cgal.h"
#include "scene/loaders.h"
#include "util/error.h"

namespace penumbra::scene {
namespace {

std::string format(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string format(const Rgb& c) {
  // Appended piece by piece: GCC 12 misreads the chain of + here, once
  // inlined, as an overlapping copy (-Werror=restrict).
  std::string s = "(";
  s += format(c[0]);
  s += ", ";
  s += format(c[1]);
  s += ", ";
  s += format(c[2]);
  s += ")";
  return s;
}

std::string format(const Vec3& p) {
  return "(" + format(p.x) + ", " + format(p.y) + ", " + format(p.z) + ")";
}

bool lexicographic_less(const Vec3& a, const Vec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

bool is_finite(const Rgb& c) {
  return std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2]);
}

}  // namespace

void check_coordinates(const Vec3& p, const std::string& where, const std::string& what) {
  if (!is_finite(p)) throw InputError(where, "non-finite coordinate in " + what + " " + format(p));
  if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > kMaxCoordinate)
    throw InputError(where, what + " " + format(p) + " lies beyond 1e15 m of the origin (rule: " +
                                "coordinates within what single-precision rays resolve)");
}

void validate_polygon(const std::vector<Vec3>& vertices, const std::string& where) {
  const std::size_t n = vertices.size();
  if (n < 3)
    throw InputError(where, "polygon has fewer than 3 vertices (" + std::to_string(n) + ")");
  for (std::size_t i = 0; i < n; ++i)
    check_coordinates(vertices[i], where, "vertex " + std::to_string(i + 1));

  std::vector<Vec3> sorted = vertices;
  std::sort(sorted.begin(), sorted.end(), lexicographic_less);
  const std::size_t distinct =
      std::size_t(std::unique(sorted.begin(), sorted.end()) - sorted.begin());
  if (distinct < 3)
    throw InputError(
        where, "polygon has fewer than 3 distinct vertices (" + std::to_string(distinct) + ")");

  // Order of the geometric rules: area before planarity (the Newell plane of a
  // zero-area polygon is undefined), planarity before simplicity (simplicity
  // is decided in the polygon's plane).
  const double diameter = polygon_diameter(vertices);
  const double area = polygon_area(vertices);
  if (!(area > kZeroAreaTolerance * diameter * diameter))
    throw InputError(where, "zero-area polygon (area " + format(area) +
                                " <= 1e-12 * diameter^2, "
                                "diameter " +
                                format(diameter) + ")");

  const double deviation = planarity_deviation(vertices);
  if (deviation > kPlanarityTolerance * diameter)
    throw InputError(where, "non-planar polygon: a vertex is " + format(deviation) +
                                " from its plane, more than 1e-5 * diameter (" +
                                format(kPlanarityTolerance * diameter) +
                                "); split it into planar parts (e.g. triangles)");

  // A repeated vertex makes the polygon non-simple; say which, and keep the
  // frame below well defined (its first edge must have a length).
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (vertices[i] == vertices[j])
        throw InputError(where, "self-intersecting polygon: vertices " + std::to_string(i + 1) +
                                    " and " + std::to_string(j + 1) + " coincide " +
                                    format(vertices[i]));

  // Simplicity is decided in two frames: the polygon's own, and that of its
  // canonical form, which merge_coplanar_faces gives the face and in which
  // finish_face triangulates it. The exact test sees the rounded local
  // coordinates, which differ between frames: a vertex on another edge
  // (a polygon that touches itself) may be a rounding error off it in one
  // frame and on it in the other, where the triangulation of the boundary
  // would fail.
  // Canonical form may also drop a vertex and so make an edge cross another.
  const std::vector<Vec3> canonical = canonical_polygon(vertices);
  if (!polygon_is_simple(to_local(Frame::of_polygon(vertices), vertices)) ||
      !polygon_is_simple(to_local(Frame::of_polygon(canonical), canonical)))
    throw InputError(where,
                     "self-intersecting polygon: its edges cross or touch when projected to "
                     "its plane");
}

void validate_material(const Material& material, const std::string& reflectance_where,
                       const std::string& exitance_where, std::vector<std::string>& warnings) {
  const Rgb& rho = material.reflectance;
  if (!is_finite(rho))
    throw InputError(reflectance_where, "non-finite reflectance " + format(rho) + " of material '" +
                                            material.name + "'");
  for (int c = 0; c < 3; ++c)
    if (!(rho[c] >= 0 && rho[c] <= 1))
      throw InputError(reflectance_where, "reflectance " + format(rho) + " of material '" +
                                              material.name +
                                              "' outside [0, 1] (rule: 0 <= rho <= 1 per channel)");
  if (rho[0] == 1 || rho[1] == 1 || rho[2] == 1) {
    // Appended piece by piece (GCC 12 misreads a long chain of + as an
    // overlapping copy).
    std::string w = reflectance_where;
    w += ": reflectance ";
    w += format(rho);
    w += " of material '";
    w += material.name;
    w += "' is 1 in some channel: such a face absorbs nothing; solve refuses faces of "
         "reflectance 1 that only see each other (the light could never leave them; "
         "docs/scene-format.md)";
    warnings.push_back(std::move(w));
  }
  const Rgb& m = material.exitance;
  if (!is_finite(m))
    throw InputError(exitance_where,
                     "non-finite exitance " + format(m) + " of material '" + material.name + "'");
  for (int c = 0; c < 3; ++c)
    if (m[c] < 0)
      throw InputError(exitance_where, "negative exitance " + format(m) + " of material '" +
                                           material.name + "' (rule: emission >= 0)");
}

void validate_point_light(const PointLight& light, const std::string& where) {
  check_coordinates(light.position, where, "point light position");
  if (!is_finite(light.intensity))
    throw InputError(where, "non-finite point light intensity " + format(light.intensity));
  for (int c = 0; c < 3; ++c)
    if (light.intensity[c] < 0)
      throw InputError(where, "negative intensity " + format(light.intensity) +
                                  " of a point light (rule: intensity >= 0)");
}

void validate_camera(const Camera& camera, const std::string& where) {
  if (!is_finite(camera.up) || !std::isfinite(camera.fov_degrees))
    throw InputError(where, "non-finite number in camera");
  check_coordinates(camera.eye, where, "camera eye");
  check_coordinates(camera.look_at, where, "camera look_at");
  const Vec3 direction = camera.look_at - camera.eye;
  if (length(direction) == 0)
    throw InputError(
        where, "camera direction has zero length (eye equals look_at " + format(camera.eye) + ")");
  if (length(camera.up) == 0) throw InputError(where, "camera up vector has zero length");
  // Parallel within rounding: the sine of the angle below ~1e-12 leaves no
  // usable image plane.
  if (length(cross(normalize(direction), normalize(camera.up))) <= 1e-12)
    throw InputError(where, "camera up vector is parallel to the view direction");
  if (!(camera.fov_degrees > 0 && camera.fov_degrees < 180))
    throw InputError(where,
                     "camera fov " + format(camera.fov_degrees) + " outside (0, 180) degrees");
}

void validate_scene(const Scene& scene) {
  if (scene.faces.empty()) throw InputError(scene.path, "scene has no polygons");
  if (!scene.has_light())
    throw InputError(scene.path,
                     "scene has no light: no face has a material with exitance > 0 and there "
                     "is no point light");
}

}  // namespace penumbra::scene
