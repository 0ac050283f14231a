#include "geometry/shaft.h"

#include "geometry/polygon.h"

namespace penumbra {

bool Shaft::may_intersect(const std::vector<Vec3>& poly, double tolerance) const {
  for (const HalfSpace& h : planes) {
    bool all_out = true;
    for (const Vec3& p : poly)
      if (dot(p - h.point, h.normal) > tolerance) {
        all_out = false;
        break;
      }
    if (all_out) return false;
  }
  return true;
}

Shaft make_point_shaft(const Vec3& x, const std::vector<Vec3>& target) {
  Shaft s;
  Vec3 c = polygon_centroid(target);
  Vec3 n = newell_normal(target);
  n = normalize(n);
  if (dot(x - c, n) < 0) n = -n;
  s.planes.push_back({c, n});  // the target's plane, on x's side
  for (std::size_t k = 0; k < target.size(); ++k) {
    const Vec3& a = target[k];
    const Vec3& b = target[(k + 1) % target.size()];
    Vec3 pn = cross(a - x, b - x);
    if (length_squared(pn) == 0) continue;
    pn = normalize(pn);
    if (dot(c - x, pn) < 0) pn = -pn;
    s.planes.push_back({x, pn});
  }
  return s;
}

}  // namespace penumbra
