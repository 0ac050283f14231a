// Convex hulls and clipping of the back-projection (exact_direct_internal.h):
// exact hulls on doubles with the filtered kernel, hulls in doubles for the
// culling cone, Sutherland-Hodgman clipping.
#include <CGAL/convex_hull_2.h>

#include <iterator>

#include "transport/exact_direct_internal.h"

namespace penumbra::transport::backprojection {

std::size_t filtered_hull(const std::vector<Vec2>& pts, std::vector<FilteredPoint2>& in,
                          std::vector<FilteredPoint2>& hull, std::vector<Vec2>& out) {
  in.clear();
  hull.clear();
  for (const Vec2& p : pts) in.emplace_back(p.x, p.y);
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(hull));
  if (hull.size() < 3) return 0;
  for (const FilteredPoint2& p : hull) out.push_back({p.x(), p.y()});
  return hull.size();
}

bool hull_contains_all(const Vec2* hull, std::size_t count, const std::vector<Vec2>& pts) {
  for (const Vec2& q : pts) {
    const FilteredPoint2 qp(q.x, q.y);
    for (std::size_t i = 0; i < count; ++i) {
      const Vec2& a = hull[i];
      const Vec2& b = hull[(i + 1) % count];
      if (CGAL::orientation(FilteredPoint2(a.x, a.y), FilteredPoint2(b.x, b.y), qp) ==
          CGAL::RIGHT_TURN)
        return false;
    }
  }
  return true;
}

namespace {

double cross2(const Vec2& o, const Vec2& a, const Vec2& b) { return cross(a - o, b - o); }

}  // namespace

std::vector<Vec2> convex_hull_double(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(),
            [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Vec2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

std::array<Vec3, 3> spanning_triangle(const std::vector<Vec3>& piece) {
  std::array<Vec3, 3> best{piece[0], piece[1], piece[2]};
  double best_area = -1;
  for (std::size_t i = 1; i + 1 < piece.size(); ++i)
    for (std::size_t j = i + 1; j < piece.size(); ++j) {
      double a = length_squared(cross(piece[i] - piece[0], piece[j] - piece[0]));
      if (a > best_area) {
        best_area = a;
        best = {piece[0], piece[i], piece[j]};
      }
    }
  return best;
}

double to_double_tight(const Exact::FT& v, double scale) {
  const CGAL::Interval_nt<false>& i = v.approx();
  double lo = i.inf(), hi = i.sup();
  if (hi - lo <= 1e-15 * std::max({std::abs(lo), std::abs(hi), scale})) return 0.5 * (lo + hi);
  return CGAL::to_double(v.exact());
}

ExactPolygon2 exact_hull(const std::vector<Vec2>& pts) {
  std::vector<ExactPoint2> in;
  in.reserve(pts.size());
  for (const Vec2& p : pts) in.emplace_back(p.x, p.y);
  std::vector<ExactPoint2> hull;
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(hull));
  if (hull.size() < 3) return {};
  return ExactPolygon2(hull.begin(), hull.end());
}

std::vector<Vec2> clip_half_plane(const std::vector<Vec2>& poly, double a, double b, double c) {
  std::vector<Vec2> out;
  const std::size_t k = poly.size();
  for (std::size_t i = 0; i < k; ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % k];
    double fp = a + b * p.x + c * p.y, fq = a + b * q.x + c * q.y;
    if (fp >= 0) out.push_back(p);
    if ((fp >= 0) != (fq >= 0)) out.push_back(p + (q - p) * (fp / (fp - fq)));
  }
  return out;
}

void clip_in_place(std::vector<Vec3>& poly, std::vector<Vec3>& scratch, std::vector<double>& dist,
                   const Vec3& point, const Vec3& normal) {
  const std::size_t k = poly.size();
  dist.resize(k);
  bool all_in = true;
  for (std::size_t i = 0; i < k; ++i) {
    dist[i] = dot(poly[i] - point, normal);
    all_in = all_in && dist[i] >= 0;
  }
  if (all_in) return;
  scratch.clear();
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t j = (i + 1) % k;
    const Vec3& a = poly[i];
    const Vec3& b = poly[j];
    const double da = dist[i], db = dist[j];
    if (da >= 0) scratch.push_back(a);
    if ((da >= 0) != (db >= 0)) {
      double t = da / (da - db);
      scratch.push_back(a + (b - a) * t);
    }
  }
  poly.swap(scratch);
}

ExactPolygon2 front_polygon(const Vec3& x, const Vec3& n, const Frame& ef, const EmitterData& ed) {
  double a = dot(ef.origin - x, n), b = dot(ef.u, n), c = dot(ef.v, n);
  double pad = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
  std::vector<Vec2> box{{ed.lo_x - pad, ed.lo_y - pad},
                        {ed.hi_x + pad, ed.lo_y - pad},
                        {ed.hi_x + pad, ed.hi_y + pad},
                        {ed.lo_x - pad, ed.hi_y + pad}};
  return exact_hull(clip_half_plane(box, a, b, c));
}

}  // namespace penumbra::transport::backprojection
