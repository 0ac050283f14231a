#include "geometry/polygon.h"

#include <algorithm>

namespace penumbra {

Vec3 newell_normal(const std::vector<Vec3>& poly) {
  Vec3 n;
  const std::size_t k = poly.size();
  for (std::size_t i = 0; i < k; ++i) {
    const Vec3& a = poly[i];
    const Vec3& b = poly[(i + 1) % k];
    n.x += (a.y - b.y) * (a.z + b.z);
    n.y += (a.z - b.z) * (a.x + b.x);
    n.z += (a.x - b.x) * (a.y + b.y);
  }
  return n;
}

double polygon_area(const std::vector<Vec3>& poly) { return 0.5 * length(newell_normal(poly)); }

Vec3 polygon_centroid(const std::vector<Vec3>& poly) {
  // Fan from the first vertex, signed by the polygon normal, so non-convex
  // polygons get the true area centroid.
  Vec3 n = newell_normal(poly);
  Vec3 c;
  double total = 0;
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    double w = dot(cross(poly[i] - poly[0], poly[i + 1] - poly[0]), n);
    c += (poly[0] + poly[i] + poly[i + 1]) * (w / 3.0);
    total += w;
  }
  if (total == 0) {
    Vec3 mean;
    for (const Vec3& p : poly) mean += p;
    return mean / double(poly.size());
  }
  return c / total;
}

double polygon_diameter(const std::vector<Vec3>& poly) {
  double d = 0;
  for (std::size_t i = 0; i < poly.size(); ++i)
    for (std::size_t j = i + 1; j < poly.size(); ++j) d = std::max(d, length(poly[i] - poly[j]));
  return d;
}

double planarity_deviation(const std::vector<Vec3>& poly) {
  Vec3 n = newell_normal(poly);
  double len = length(n);
  if (len == 0) return 0;
  n = n / len;
  Vec3 mean;
  for (const Vec3& p : poly) mean += p;
  mean = mean / double(poly.size());
  double dev = 0;
  for (const Vec3& p : poly) dev = std::max(dev, std::abs(dot(p - mean, n)));
  return dev;
}

Bounds3 polygon_bounds(const std::vector<Vec3>& poly) {
  Bounds3 b;
  for (const Vec3& p : poly) b.extend(p);
  return b;
}

Frame Frame::of_polygon(const std::vector<Vec3>& poly) {
  Frame f;
  f.origin = poly[0];
  f.n = normalize(newell_normal(poly));
  Vec3 e = poly[1] - poly[0];
  e = e - f.n * dot(e, f.n);
  f.u = normalize(e);
  f.v = cross(f.n, f.u);
  return f;
}

std::vector<Vec2> to_local(const Frame& f, const std::vector<Vec3>& poly) {
  std::vector<Vec2> out;
  out.reserve(poly.size());
  for (const Vec3& p : poly) out.push_back(f.to_local(p));
  return out;
}

std::vector<Vec3> clip_polygon(const std::vector<Vec3>& poly, const Vec3& point,
                               const Vec3& normal) {
  std::vector<Vec3> out;
  const std::size_t k = poly.size();
  for (std::size_t i = 0; i < k; ++i) {
    const Vec3& a = poly[i];
    const Vec3& b = poly[(i + 1) % k];
    double da = dot(a - point, normal), db = dot(b - point, normal);
    if (da >= 0) out.push_back(a);
    if ((da >= 0) != (db >= 0)) {
      double t = da / (da - db);
      out.push_back(a + (b - a) * t);
    }
  }
  return out;
}

double signed_area(const std::vector<Vec2>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i)
    a += cross(poly[i], poly[(i + 1) % poly.size()]);
  return 0.5 * a;
}

namespace {

// Whether the closed polygon turns left somewhere, and right somewhere.
struct Turns {
  bool left = false, right = false;
};

Turns turns_of(const std::vector<Vec2>& p, bool stop_at_right) {
  Turns t;
  const std::size_t k = p.size();
  for (std::size_t i = 0; i < k && !(t.right && (stop_at_right || t.left)); ++i) {
    const double c = cross(p[(i + 1) % k] - p[i], p[(i + 2) % k] - p[i]);
    t.left = t.left || c > 0;
    t.right = t.right || c < 0;
  }
  return t;
}

}  // namespace

bool is_convex_ccw(const std::vector<Vec2>& poly) { return !turns_of(poly, true).right; }

bool is_convex(const std::vector<Vec2>& poly) {
  const Turns t = turns_of(poly, false);
  return !(t.left && t.right);
}

bool point_in_polygon(const std::vector<Vec2>& poly, const Vec2& p) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 &a = poly[i], &b = poly[j];
    if ((a.y > p.y) != (b.y > p.y)) {
      double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

std::pair<double, double> segment_y_range(const Vec2& a, const Vec2& b, double x0, double x1) {
  if (a.x == b.x) return {std::min(a.y, b.y), std::max(a.y, b.y)};
  const double xa = std::max(std::min(a.x, b.x), x0), xb = std::min(std::max(a.x, b.x), x1);
  const double ta = std::clamp((xa - a.x) / (b.x - a.x), 0.0, 1.0),
               tb = std::clamp((xb - a.x) / (b.x - a.x), 0.0, 1.0);
  const double ya = a.y + (b.y - a.y) * ta, yb = a.y + (b.y - a.y) * tb;
  return {std::min(ya, yb), std::max(ya, yb)};
}

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  Vec2 ab = b - a;
  double len2 = dot(ab, ab);
  double t = len2 > 0 ? std::clamp(dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return length(p - (a + ab * t));
}

double distance_to_boundary(const std::vector<Vec2>& poly, const Vec2& p) {
  double d = INFINITY;
  for (std::size_t i = 0; i < poly.size(); ++i)
    d = std::min(d, distance_to_segment(p, poly[i], poly[(i + 1) % poly.size()]));
  return d;
}

}  // namespace penumbra
