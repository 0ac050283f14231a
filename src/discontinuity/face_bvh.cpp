#include "discontinuity/face_bvh.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "geometry/polygon.h"

namespace penumbra::discontinuity {
namespace {

constexpr int kLeafSize = 4;

struct PreparedRegion {
  Vec3 point, normal;
  std::vector<Vec3> edge_points, edge_normals;  // outward, in the region's plane
  Bounds3 bounds;
};

PreparedRegion prepare(const PlanarRegion& region) {
  PreparedRegion r;
  r.point = region.polygon.front();
  r.normal = region.normal;
  Vec3 centre;
  for (const Vec3& p : region.polygon) {
    centre += p;
    r.bounds.extend(p);
  }
  centre = centre / double(region.polygon.size());
  const std::size_t n = region.polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = region.polygon[i];
    const Vec3& b = region.polygon[(i + 1) % n];
    Vec3 m = cross(b - a, region.normal);
    const double len = length(m);
    if (!(len > 0)) continue;  // a repeated vertex bounds nothing
    m = m / len;
    if (dot(centre - a, m) > 0) m = -m;
    r.edge_points.push_back(a);
    r.edge_normals.push_back(m);
  }
  return r;
}

bool may_meet(const Bounds3& b, const PreparedRegion& r, double tolerance) {
  if (b.lo.x > r.bounds.hi.x + tolerance || b.hi.x < r.bounds.lo.x - tolerance ||
      b.lo.y > r.bounds.hi.y + tolerance || b.hi.y < r.bounds.lo.y - tolerance ||
      b.lo.z > r.bounds.hi.z + tolerance || b.hi.z < r.bounds.lo.z - tolerance)
    return false;
  double lo, hi;
  plane_range(b, r.point, r.normal, lo, hi);
  if (lo > tolerance || hi < -tolerance) return false;
  for (std::size_t i = 0; i < r.edge_points.size(); ++i) {
    plane_range(b, r.edge_points[i], r.edge_normals[i], lo, hi);
    if (lo > tolerance) return false;  // wholly outside this edge
  }
  return true;
}

}  // namespace

FaceBvh::FaceBvh(const scene::Scene& scene) {
  const int n = int(scene.faces.size());
  face_bounds.resize(std::size_t(n));
  std::vector<Vec3> centres(static_cast<std::size_t>(n));
  std::vector<double> areas(static_cast<std::size_t>(n));
  for (int f = 0; f < n; ++f) {
    areas[std::size_t(f)] = scene.faces[std::size_t(f)].area;
    face_bounds[std::size_t(f)] = polygon_bounds(scene.faces[std::size_t(f)].vertices);
    centres[std::size_t(f)] =
        (face_bounds[std::size_t(f)].lo + face_bounds[std::size_t(f)].hi) * 0.5;
  }
  order.resize(std::size_t(n));
  std::iota(order.begin(), order.end(), 0);
  if (n > 0) {
    nodes.reserve(std::size_t(2 * n));
    build(0, n, centres, areas);
  }
}

int FaceBvh::build(int first, int count, const std::vector<Vec3>& centres,
                   const std::vector<double>& areas) {
  const int id = int(nodes.size());
  nodes.push_back({});
  Bounds3 b, cb;
  double largest = 0;
  for (int i = first; i < first + count; ++i) {
    b.extend(face_bounds[std::size_t(order[std::size_t(i)])]);
    cb.extend(centres[std::size_t(order[std::size_t(i)])]);
    largest = std::max(largest, areas[std::size_t(order[std::size_t(i)])]);
  }
  nodes[std::size_t(id)].bounds = b;
  nodes[std::size_t(id)].faces = count;
  nodes[std::size_t(id)].largest_area = largest;
  if (count <= kLeafSize) {
    nodes[std::size_t(id)].first = first;
    nodes[std::size_t(id)].count = count;
    return id;
  }
  const Vec3 d = cb.diagonal();
  const int axis = d.x >= d.y && d.x >= d.z ? 0 : (d.y >= d.z ? 1 : 2);
  const int half = count / 2;
  // Median split by centre; ties broken by face index so the tree (and so the
  // order of query results) does not depend on the standard library.
  auto begin = order.begin() + first;
  std::nth_element(begin, begin + half, begin + count, [&](int a, int c) {
    const double ka = centres[std::size_t(a)][axis], kc = centres[std::size_t(c)][axis];
    return ka < kc || (ka == kc && a < c);
  });
  const int left = build(first, half, centres, areas);
  const int right = build(first + half, count - half, centres, areas);
  nodes[std::size_t(id)].left = left;
  nodes[std::size_t(id)].right = right;
  return id;
}

void FaceBvh::query_region(const PlanarRegion& region, double tolerance, std::vector<int>& out,
                           std::uint64_t* boxes_tested) const {
  if (nodes.empty() || region.polygon.size() < 3) return;
  const PreparedRegion r = prepare(region);
  std::uint64_t tested = 0;
  find_face(
      [&](const Bounds3& box) {
        ++tested;
        return may_meet(box, r, tolerance);
      },
      [&](int f) {
        out.push_back(f);
        return false;
      });
  if (boxes_tested) *boxes_tested += tested;
}

// Does segment a + u (b - a), u in [0, 1], pass through box `bx` grown by
// `tol`? (Slab test; a zero direction component is inside or outside its
// slab for the whole segment.)
bool FaceBvh::segment_meets(const Bounds3& bx, const Vec3& a, const Vec3& b, double tol) {
  double lo = 0, hi = 1;
  for (int k = 0; k < 3; ++k) {
    const double o = a[k], d = b[k] - a[k], l = bx.lo[k] - tol, h = bx.hi[k] + tol;
    if (d == 0) {
      if (o < l || o > h) return false;
      continue;
    }
    double t0 = (l - o) / d, t1 = (h - o) / d;
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  return true;
}

void FaceBvh::query_half_spaces(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                                double tolerance, std::vector<int>& out) const {
  find_face(
      [&](const Bounds3& box) {
        for (std::size_t i = 0; i < points.size(); ++i) {
          double lo, hi;
          plane_range(box, points[i], normals[i], lo, hi);
          if (hi < -tolerance) return false;
        }
        return true;
      },
      [&](int f) {
        out.push_back(f);
        return false;
      });
}

void FaceBvh::query_segment(const Vec3& a, const Vec3& b, double tolerance,
                            std::vector<int>& out) const {
  any_on_segment(a, b, tolerance, [&](int f) {
    out.push_back(f);
    return false;
  });
}

}  // namespace penumbra::discontinuity
