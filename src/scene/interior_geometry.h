// The generated interiors (generate.h): their dimensions, the random streams
// and rational turns that keep them the same bits everywhere, rigid poses,
// the polygon store in integer micrometres, and floor footprints for the
// collision tests. Included only by generate.cpp and interior_*.cpp, which
// are compiled without FMA contraction (scene/CMakeLists.txt).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "util/rng.h"

namespace penumbra::scene::interior {

// ---------------------------------------------------------------- dimensions
// Metres. Rooms are kColumnWidth + [0, kColumnSpread) wide and kRowDepth +
// [0, kRowSpread) deep between wall centre lines.
constexpr double kColumnWidth = 3.6, kColumnSpread = 1.8;
constexpr double kRowDepth = 4.2, kRowSpread = 1.8;
constexpr double kCeiling = 2.8;     // floor to ceiling
constexpr double kPartition = 0.12;  // thickness of interior walls
constexpr double kOuterWall = 0.30;  // thickness of outer walls
constexpr double kDoorWidth = 0.9, kDoorHeight = 2.1;
constexpr double kSill = 0.9, kWindowHead = 2.4;
constexpr double kPanel = 0.6;         // luminaire side
constexpr double kPanelDrop = 0.06;    // gap between ceiling and luminaire top
constexpr double kPanelDepth = 0.04;   // luminaire housing height
constexpr double kPanelSpacing = 2.4;  // about one luminaire per 2.4 m each way
// Faces per room the grid is sized for: about 45 of shell and 255 of furniture.
constexpr double kFacesPerRoom = 300;

// ------------------------------------------------------------- randomness
inline double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

// Centimetres: room sizes and openings are whole centimetres.
inline double round_cm(double x) { return std::round(x * 100) / 100; }

// An independent stream per purpose and index, so that a room's furniture
// does not depend on how many rooms came before it.
inline Rng stream(std::uint64_t seed, std::uint64_t purpose, std::uint64_t index = 0) {
  return Rng(Rng::mix(seed) ^ Rng::mix((purpose << 40) + index + 1));
}

// A rotation (cos, sin) from the rational parametrization of the circle,
// t = tan(angle / 2): exact arithmetic only, the same bits everywhere.
struct Turn {
  double c = 1, s = 0;
};

inline Turn turn_from_half_tangent(double t) {
  const double d = 1 + t * t;
  return {(1 - t * t) / d, 2 * t / d};
}

// Any angle: a half-tangent in [-1, 1) (-90 to 90 degrees) and a quarter turn.
inline Turn random_turn(Rng& rng) {
  Turn r = turn_from_half_tangent(uniform(rng, -1, 1));
  for (std::uint64_t q = rng.next() % 4; q > 0; --q) r = {-r.s, r.c};
  return r;
}

// ---------------------------------------------------------------- poses
// A rigid placement: world = o + ex x + ey y + ez z.
struct Pose {
  Vec3 o, ex{1, 0, 0}, ey{0, 1, 0}, ez{0, 0, 1};
  Vec3 rotate(const Vec3& p) const { return ex * p.x + ey * p.y + ez * p.z; }
  Vec3 apply(const Vec3& p) const { return o + rotate(p); }
};

inline Pose compose(const Pose& outer, const Pose& inner) {
  return {outer.apply(inner.o), outer.rotate(inner.ex), outer.rotate(inner.ey),
          outer.rotate(inner.ez)};
}

// Turned by `r` about the vertical: local x goes to (c, 0, -s), z to (s, 0, c).
inline Pose turned(const Vec3& origin, Turn r) {
  return {origin, {r.c, 0, -r.s}, {0, 1, 0}, {r.s, 0, r.c}};
}

// Tilted about local x: local y goes to (0, c, -s) (top towards -z) if `r.s`
// is positive.
inline Pose tilted(const Vec3& origin, Turn r) {
  return {origin, {1, 0, 0}, {0, r.c, -r.s}, {0, r.s, r.c}};
}

// --------------------------------------------------------------- geometry
// Integer micrometres: the written coordinates, so that equal points are
// equal and the writers need no floating-point formatting.
using Point = std::array<std::int64_t, 3>;

inline Point quantize(const Vec3& p) {
  return {std::llround(p.x * 1e6), std::llround(p.y * 1e6), std::llround(p.z * 1e6)};
}

struct Polygon {
  std::uint32_t first = 0;  // into Geometry::points
  std::uint16_t count = 0;
  std::uint8_t material = 0, object = 0;
};

// Faces of a box [lo, hi], by outward normal; each quad is counter-clockwise
// seen from outside. Corner k is (x: bit 0, y: bit 1, z: bit 2).
enum BoxFace : unsigned {
  kMinusX = 1,
  kPlusX = 2,
  kMinusY = 4,
  kPlusY = 8,
  kMinusZ = 16,
  kPlusZ = 32,
  kAllFaces = 63,
};
constexpr std::array<std::array<int, 4>, 6> kBoxFaceCorners = {{
    {0, 4, 6, 2},  // -x
    {5, 1, 3, 7},  // +x
    {0, 1, 5, 4},  // -y
    {2, 6, 7, 3},  // +y
    {0, 2, 3, 1},  // -z
    {4, 5, 7, 6},  // +z
}};

class Geometry {
 public:
  void polygon(const std::vector<Vec3>& vertices, int material, int object) {
    Polygon p;
    p.first = std::uint32_t(points.size());
    p.count = std::uint16_t(vertices.size());
    p.material = std::uint8_t(material);
    p.object = std::uint8_t(object);
    for (const Vec3& v : vertices) points.push_back(quantize(v));
    polygons.push_back(p);
  }

  // A polygon given in the (x, y) plane of `pose` (local z = 0),
  // counter-clockwise seen from local +z.
  void outline(const Pose& pose, const std::vector<Vec2>& xy, int material, int object) {
    std::vector<Vec3> v;
    for (const Vec2& p : xy) v.push_back(pose.apply({p.x, p.y, 0}));
    polygon(v, material, object);
  }

  // The faces of `mask` of the box [lo, hi] placed by `pose`. `plus_z_material`
  // (if >= 0) is the material of the +z face. A flat box (lo = hi on one axis)
  // gives a single rectangle.
  void box(const Pose& pose, const Vec3& lo, const Vec3& hi, unsigned mask, int material,
           int object, int plus_z_material = -1) {
    std::array<Vec3, 8> corner;
    for (int k = 0; k < 8; ++k)
      corner[k] = pose.apply({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
    for (int f = 0; f < 6; ++f) {
      if (!(mask & (1u << f))) continue;
      std::vector<Vec3> v;
      for (int k : kBoxFaceCorners[f]) v.push_back(corner[k]);
      polygon(v, f == 5 && plus_z_material >= 0 ? plus_z_material : material, object);
    }
  }

  std::vector<Point> points;
  std::vector<Polygon> polygons;
};

// ------------------------------------------------------------ 2-D footprints
// A convex quadrilateral on the floor (x, z), for collision tests.
using Quad = std::array<Vec2, 4>;

inline Quad footprint(const Pose& pose, double x0, double x1, double z0, double z1) {
  Quad q;
  const std::array<Vec2, 4> local = {{{x0, z0}, {x1, z0}, {x1, z1}, {x0, z1}}};
  for (int k = 0; k < 4; ++k) {
    const Vec3 p = pose.apply({local[k].x, 0, local[k].y});
    q[k] = {p.x, p.z};
  }
  return q;
}

// Separating axis test: true if the two convex quads overlap (touching counts).
inline bool overlaps(const Quad& a, const Quad& b) {
  for (const Quad* q : {&a, &b}) {
    for (int k = 0; k < 4; ++k) {
      const Vec2 e = (*q)[(k + 1) % 4] - (*q)[k];
      const Vec2 axis{-e.y, e.x};
      double amin = INFINITY, amax = -INFINITY, bmin = INFINITY, bmax = -INFINITY;
      for (const Vec2& p : a) {
        amin = std::min(amin, dot(p, axis));
        amax = std::max(amax, dot(p, axis));
      }
      for (const Vec2& p : b) {
        bmin = std::min(bmin, dot(p, axis));
        bmax = std::max(bmax, dot(p, axis));
      }
      if (amax < bmin || bmax < amin) return false;
    }
  }
  return true;
}

}  // namespace penumbra::scene::interior
