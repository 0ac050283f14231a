#include "geometry/lambert.h"

#include "geometry/polygon.h"

namespace penumbra {

double lambert_edge_term(const Vec3& x, const Vec3& n, const Vec3& p, const Vec3& q) {
  Vec3 a = p - x, b = q - x;
  Vec3 c = cross(a, b);
  double cl = length(c);
  if (cl == 0) return 0;  // degenerate (collinear with x) edge adds nothing
  double angle = std::atan2(cl, dot(a, b));
  // With counter-clockwise order seen from the front, a polygon facing x
  // yields a negative raw sum; flip so the factor is positive.
  return -angle * dot(n, c) / (cl * 2.0 * kPi);
}

namespace {
double contour_sum(const Vec3& x, const Vec3& n, const Vec3* contour, std::size_t k) {
  double sum = 0;
  for (std::size_t i = 0; i < k; ++i) sum += lambert_edge_term(x, n, contour[i], contour[(i + 1) % k]);
  return sum;
}
}  // namespace

double lambert_contour_sum(const Vec3& x, const Vec3& n, const std::vector<Vec3>& contour) {
  return contour_sum(x, n, contour.data(), contour.size());
}

double point_polygon_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& poly) {
  if (poly.size() < 3) return 0;
  Vec3 pn = newell_normal(poly);
  if (dot(x - poly[0], pn) <= 0) return 0;  // x behind the one-sided polygon
  // The hot path (every element pair of the transport matrix): a polygon
  // wholly above x's tangent plane needs no clipping and no allocation.
  bool above = true, below = true;
  for (const Vec3& p : poly) {
    double h = dot(p - x, n);
    above = above && h >= 0;
    below = below && h <= 0;
  }
  if (below) return 0;
  if (above) return std::max(0.0, contour_sum(x, n, poly.data(), poly.size()));
  std::vector<Vec3> clipped = clip_polygon(poly, x, n);
  if (clipped.size() < 3) return 0;
  return std::max(0.0, lambert_contour_sum(x, n, clipped));
}

}  // namespace penumbra
