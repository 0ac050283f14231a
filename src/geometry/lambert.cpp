#include "geometry/lambert.h"

#include "geometry/polygon.h"

namespace penumbra {

double lambert_contour_sum(const Vec3& x, const Vec3& n, const std::vector<Vec3>& contour) {
  double sum = 0;
  const std::size_t k = contour.size();
  for (std::size_t i = 0; i < k; ++i) {
    Vec3 a = contour[i] - x, b = contour[(i + 1) % k] - x;
    Vec3 c = cross(a, b);
    double cl = length(c);
    if (cl == 0) continue;  // degenerate (collinear with x) edge adds nothing
    double angle = std::atan2(cl, dot(a, b));
    sum += angle * dot(n, c) / cl;
  }
  // With counter-clockwise order seen from the front, a polygon facing x
  // yields a negative raw sum; flip so the factor is positive.
  return -sum / (2.0 * kPi);
}

double point_polygon_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& poly) {
  if (poly.size() < 3) return 0;
  Vec3 pn = newell_normal(poly);
  if (dot(x - poly[0], pn) <= 0) return 0;  // x behind the one-sided polygon
  std::vector<Vec3> clipped = clip_polygon(poly, x, n);
  if (clipped.size() < 3) return 0;
  return std::max(0.0, lambert_contour_sum(x, n, clipped));
}

}  // namespace penumbra
