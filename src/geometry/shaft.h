// Conservative shaft culling (after Haines and Wallace, "Shaft culling for
// efficient ray-traced radiosity", 1991): the convex hull of a point and a
// convex polygon as a set of planes; a polygon entirely outside one of them
// cannot block any segment from the point to the polygon.
#pragma once

#include <vector>

#include "geometry/vec.h"

namespace penumbra {

struct HalfSpace {
  Vec3 point, normal;  // inside: dot(p - point, normal) >= 0
};

struct Shaft {
  std::vector<HalfSpace> planes;
  // False only if `poly` certainly misses the shaft's interior: all its
  // vertices lie outside one plane or on it within `tolerance` (a polygon
  // that only touches the shaft's boundary cannot block a ray inside it).
  bool may_intersect(const std::vector<Vec3>& poly, double tolerance) const;
};

// Shaft from point x to the convex polygon `target` (any orientation).
Shaft make_point_shaft(const Vec3& x, const std::vector<Vec3>& target);

}  // namespace penumbra
