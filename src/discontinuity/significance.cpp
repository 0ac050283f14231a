#include "discontinuity/significance.h"

#include <algorithm>
#include <cmath>

#include "discontinuity/face_bvh.h"
#include "geometry/lambert.h"
#include "geometry/polygon.h"

namespace penumbra::discontinuity {
namespace {

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = length_squared(ab);
  const double t = len2 > 0 ? std::clamp(dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return a + ab * t;
}

}  // namespace

namespace {

// The squared length of the gap between two boxes along each axis: at most
// the squared distance between any point of one and any point of the other.
double box_gap_squared(const Bounds3& a, const Bounds3& b) {
  const Vec3 gap{std::max({0.0, b.lo.x - a.hi.x, a.lo.x - b.hi.x}),
                 std::max({0.0, b.lo.y - a.hi.y, a.lo.y - b.hi.y}),
                 std::max({0.0, b.lo.z - a.hi.z, a.lo.z - b.hi.z})};
  return length_squared(gap);
}

// A node is left out of a search for the largest value only when its bound
// is below the best so far by this much more than rounding could move it.
constexpr double kBoundMargin = 1e-9;

}  // namespace

Vec3 closest_point_on_face(const scene::Face& face, const Vec3& p) {
  const Vec2 q = face.frame.to_local(p);
  if (point_in_polygon(face.local, q)) return face.frame.to_world(q);
  Vec3 best = face.vertices[0];
  double best_d = INFINITY;
  for (std::size_t k = 0; k < face.vertices.size(); ++k) {
    const Vec3 c =
        closest_on_segment(p, face.vertices[k], face.vertices[(k + 1) % face.vertices.size()]);
    const double d = length_squared(c - p);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

double emitter_reference_factor(const scene::Scene& scene, int emitter, const FaceBvh* bvh) {
  const scene::Face& e = scene.faces[std::size_t(emitter)];
  const Vec3 centroid = polygon_centroid(e.vertices);
  double best = 0;
  auto look = [&](int f) {
    if (f == emitter) return false;
    const scene::Face& r = scene.faces[std::size_t(f)];
    const Vec3 x = closest_point_on_face(r, centroid);
    best = std::max(best, point_polygon_form_factor(x, r.normal, e.vertices));
    return false;
  };
  if (!bvh) {
    for (std::size_t f = 0; f < scene.faces.size(); ++f) look(int(f));
    return best;
  }
  // The factor from a point x to E is at most A_E / (pi d^2), d the least
  // distance from x to E, at least the gap between their boxes; a node
  // whose bound is below the best so far (by a margin far above rounding)
  // holds no face that would raise it.
  const Bounds3 be = polygon_bounds(e.vertices);
  bvh->search(
      centroid,
      [&](const Bounds3& box) {
        const double d2 = box_gap_squared(be, box);
        return !(d2 > 0) || e.area / (kPi * d2) * (1 + kBoundMargin) >= best;
      },
      look, nullptr);
  return best;
}

double emitter_pair_bound(const scene::Scene& scene, int emitter, int occluder) {
  const scene::Face& e = scene.faces[std::size_t(emitter)];
  const scene::Face& o = scene.faces[std::size_t(occluder)];
  // The least height of the occluder's part in front of the emitter's plane:
  // height is linear, so over a polygon its least value is at a vertex; a
  // polygon reaching the plane has 0.
  double h = INFINITY;
  for (const Vec3& p : o.vertices) h = std::min(h, std::max(0.0, e.frame.height(p)));
  if (!(h > 0)) return 1;
  return std::min(1.0, e.area / (kPi * h * h));
}

double emitter_power_bound(double emitter_area, const Bounds3& be, double area,
                           const Bounds3& bo) {
  const double d2 = box_gap_squared(be, bo);
  // A_E F(E -> O) is at most A_E (F <= 1) and, by reciprocity, A_O; with
  // both cosines at most 1 and every distance at least d, at most
  // A_E A_O / (pi d^2).
  const double bound = std::min(emitter_area, area);
  return d2 > 0 ? std::min(bound, emitter_area * area / (kPi * d2)) : bound;
}

double emitter_power_bound(const scene::Scene& scene, int emitter, int occluder) {
  const scene::Face& e = scene.faces[std::size_t(emitter)];
  const scene::Face& o = scene.faces[std::size_t(occluder)];
  return emitter_power_bound(e.area, polygon_bounds(e.vertices), o.area,
                             polygon_bounds(o.vertices));
}

double point_light_reference(const scene::Scene& scene, const Vec3& x, const FaceBvh* bvh) {
  double best = 0;
  auto look = [&](int f) {
    const scene::Face& r = scene.faces[std::size_t(f)];
    const Vec3 p = closest_point_on_face(r, x);
    const Vec3 d = x - p;
    const double r2 = length_squared(d);
    if (!(r2 > 0)) return false;
    const double c = dot(d, r.normal) / std::sqrt(r2);
    if (c > 0) best = std::max(best, c / r2);
    return false;
  };
  if (!bvh) {
    for (std::size_t f = 0; f < scene.faces.size(); ++f) look(int(f));
    return best;
  }
  // cos / r^2 is at most 1 / d^2, d the distance from x to a node's box.
  bvh->search(
      x,
      [&](const Bounds3& box) {
        const double d2 = distance_squared(box, x);
        return !(d2 > 0) || (1 + kBoundMargin) / d2 >= best;
      },
      look, nullptr);
  return best;
}

double point_light_pair_bound(const scene::Scene& scene, const Vec3& x, int occluder) {
  const Vec3 p = closest_point_on_face(scene.faces[std::size_t(occluder)], x);
  const double d2 = length_squared(p - x);
  return d2 > 0 ? 1 / d2 : INFINITY;
}

double point_light_power_bound(const Vec3& x, double area, const Bounds3& box) {
  const double d2 = distance_squared(box, x);
  return d2 > 0 ? std::min(2 * kPi, area / d2) : 2 * kPi;
}

double point_light_power_bound(const scene::Scene& scene, const Vec3& x, int occluder) {
  const scene::Face& o = scene.faces[std::size_t(occluder)];
  const double d2 = length_squared(closest_point_on_face(o, x) - x);
  // A plane polygon's solid angle is at most a hemisphere's, and at most
  // its area over the square of its nearest distance.
  return d2 > 0 ? std::min(2 * kPi, o.area / d2) : 2 * kPi;
}

}  // namespace penumbra::discontinuity
