// Stratified sample points on triangles, used for visibility estimates.
#pragma once

#include <vector>

#include "geometry/vec.h"
#include "util/rng.h"

namespace penumbra {

// Maps the unit square onto the triangle (a, b, c) with uniform density
// (Shirley's square-to-triangle warp, sqrt on the first coordinate).
inline Vec3 square_to_triangle(double u, double v, const Vec3& a, const Vec3& b, const Vec3& c) {
  double s = std::sqrt(u);
  return a * (1 - s) + b * (s * (1 - v)) + c * (s * v);
}

// n x n jittered strata of the unit square mapped onto the triangle.
void stratified_triangle_samples(const Vec3& a, const Vec3& b, const Vec3& c, int n, Rng& rng,
                                 std::vector<Vec3>& out);

}  // namespace penumbra
