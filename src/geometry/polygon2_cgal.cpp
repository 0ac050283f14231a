#include "geometry/polygon2_cgal.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/convex_hull_2.h>

#include <array>
#include <cmath>
#include <iterator>
#include <type_traits>
#include <vector>

#include "geometry/polygon.h"

namespace penumbra {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// No intersections are expected: the polygon is simple.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::No_constraint_intersection_tag>;
}  // namespace

bool polygon_is_simple(const std::vector<Vec2>& poly) {
  if (poly.size() < 3) return false;
  CGAL::Polygon_2<K> p;
  for (const Vec2& v : poly) p.push_back(K::Point_2(v.x, v.y));
  return p.is_simple();
}

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec2>& poly) {
  std::vector<std::array<int, 3>> tris;
  const int k = int(poly.size());
  if (k < 3) return tris;
  if (k == 3) {
    if (signed_area(poly) > 0) return {{0, 1, 2}};
    return {{0, 2, 1}};
  }
  Cdt cdt;
  std::vector<Cdt::Vertex_handle> vh(k);
  for (int i = 0; i < k; ++i) {
    vh[i] = cdt.insert(K::Point_2(poly[i].x, poly[i].y));
    vh[i]->info() = i;
  }
  for (int i = 0; i < k; ++i) cdt.insert_constraint(vh[i], vh[(i + 1) % k]);
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    Vec2 c{0, 0};
    std::array<int, 3> t;
    for (int j = 0; j < 3; ++j) {
      t[j] = f->vertex(j)->info();
      c = c + poly[t[j]] * (1.0 / 3.0);
    }
    if (point_in_polygon(poly, c)) tris.push_back(t);
  }
  return tris;
}

namespace {
// Twice the signed area of (a, b, c): positive if c lies left of a -> b.
double orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Proper or touching intersection of segments ab and cd.
bool segments_meet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d);
  const double o3 = orient(c, d, a), o4 = orient(c, d, b);
  return ((o1 <= 0 && o2 >= 0) || (o1 >= 0 && o2 <= 0)) && ((o3 <= 0 && o4 >= 0) || (o3 >= 0 && o4 <= 0));
}

// Whether the convex hull H of the points `projected` (crossings of the
// segments in question with the polygon's plane, face-local) lies inside
// the polygon `local` at least `margin` from its boundary: its points do, no
// polygon vertex lies in H grown by the margin, and no polygon edge crosses
// an edge of H (two segments that do not cross are nearest at an end point
// of one of them, which the first two checks cover).
template <class Points>
bool hull_inside_polygon(const Points& projected, const std::vector<Vec2>& local, double margin) {
  // Cheapest first: the points' bounding rectangle inside the polygon's,
  // before any point-in-polygon test.
  Vec2 lo = projected[0], hi = projected[0];
  for (const Vec2& q : projected) {
    lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
    hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
  }
  Vec2 plo = local[0], phi = local[0];
  for (const Vec2& p : local) {
    plo = {std::min(plo.x, p.x), std::min(plo.y, p.y)};
    phi = {std::max(phi.x, p.x), std::max(phi.y, p.y)};
  }
  if (lo.x - margin < plo.x || lo.y - margin < plo.y || hi.x + margin > phi.x || hi.y + margin > phi.y)
    return false;
  // On the stack for the eight corners of a box (the hierarchical walk
  // asks this for every node it visits).
  constexpr bool kFixed = std::is_same_v<Points, std::array<Vec2, 8>>;
  using Buffer = std::conditional_t<kFixed, std::array<K::Point_2, 8>, std::vector<K::Point_2>>;
  Buffer in{}, out{};
  if constexpr (!kFixed) {
    in.resize(projected.size());
    out.resize(projected.size());
  }
  for (std::size_t k = 0; k < projected.size(); ++k) {
    const Vec2& q = projected[k];
    if (!point_in_polygon(local, q) || !(distance_to_boundary(local, q) > margin)) return false;
    in[k] = K::Point_2(q.x, q.y);
  }
  const std::size_t n = std::size_t(CGAL::convex_hull_2(in.begin(), in.end(), out.begin()) - out.begin());
  Points hull = projected;  // the same size, to hold the hull
  for (std::size_t k = 0; k < n; ++k) hull[k] = {out[k].x(), out[k].y()};
  // No polygon vertex in the hull grown by the margin (the hull is
  // counter-clockwise: inside means left of every edge). A hull of fewer
  // than three points (seen edge-on) has no inside; its edge is checked
  // against the polygon's below.
  for (const Vec2& p : local) {
    if (n < 3) break;
    bool inside = true;
    for (std::size_t k = 0; k < n && inside; ++k) {
      const Vec2 &a = hull[k], &b = hull[(k + 1) % n];
      inside = orient(a, b, p) > -margin * length(b - a);
    }
    if (inside) return false;
  }
  for (std::size_t i = 0, j = local.size() - 1; i < local.size() && n > 1; j = i++)
    for (std::size_t k = 0; k < n; ++k)
      if (segments_meet(local[j], local[i], hull[k], hull[(k + 1) % n])) return false;
  return true;
}

}  // namespace

bool box_hidden_by_polygon(const Vec3& x, const Bounds3& box, const Frame& f,
                           const std::vector<Vec2>& local, double margin) {
  if (local.size() < 3 || box.empty()) return false;
  const double hx = f.height(x);
  if (!(std::abs(hx) > margin)) return false;
  const double side = hx > 0 ? 1.0 : -1.0;
  // Every corner beyond the plane first.
  std::array<Vec3, 8> corner3;
  std::array<double, 8> height;
  for (int k = 0; k < 8; ++k) {
    corner3[std::size_t(k)] = box.corner(k);
    height[std::size_t(k)] = f.height(corner3[std::size_t(k)]);
    if (!(side * height[std::size_t(k)] < -margin)) return false;  // not wholly beyond the plane
  }
  std::array<Vec2, 8> projected;
  for (std::size_t k = 0; k < 8; ++k)
    projected[k] = f.to_local(x + (corner3[k] - x) * (hx / (hx - height[k])));
  return hull_inside_polygon(projected, local, margin);
}

bool polygon_hidden_by_polygon(std::span<const Vec3> from, std::span<const Vec3> target, const Frame& f,
                               const std::vector<Vec2>& local, double margin) {
  if (local.size() < 3 || from.empty() || target.empty()) return false;
  std::vector<double> hf(from.size()), ht(target.size());
  const double side = f.height(from[0]) > 0 ? 1.0 : -1.0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    hf[i] = f.height(from[i]);
    if (!(side * hf[i] > margin)) return false;  // every apex on one side
  }
  for (std::size_t j = 0; j < target.size(); ++j) {
    ht[j] = f.height(target[j]);
    if (!(side * ht[j] < -margin)) return false;  // every target point beyond
  }
  std::vector<Vec2> projected;
  projected.reserve(from.size() * target.size());
  for (std::size_t i = 0; i < from.size(); ++i)
    for (std::size_t j = 0; j < target.size(); ++j)
      projected.push_back(f.to_local(from[i] + (target[j] - from[i]) * (hf[i] / (hf[i] - ht[j]))));
  return hull_inside_polygon(projected, local, margin);
}

}  // namespace penumbra
