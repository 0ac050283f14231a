// Pieces shared by the two meshers built on CGAL's constrained Delaunay
// triangulation, mesh_polygon (polygon_cdt.cpp, used by the uniform mesher) and the
// discontinuity mesher's own Ruppert loop (cdt.cpp, refinement_loop.cpp): the
// key of an edge, the smallest angle of a triangle, and the walk along an
// input constraint once insertion and refinement have split it. Internal to the mesh module;
// include it only from .cpp files that include CGAL's triangulation headers
// already (the walk is a template over the triangulation).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <set>
#include <utility>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/vec.h"
#include "mesh/cdt.h"
#include "util/check.h"

namespace penumbra::mesh::detail {

// Checks the input both meshers take and lists its points as cdt.h numbers
// them (the outer corners, the points of each outer edge in order, the
// interior points) with, per point, the outer edge it lies on (-1 inside).
inline void input_points(const CdtInput& in, std::vector<Vec2>& points, std::vector<int>& point_edge) {
  const int n = int(in.outer.size());
  PENUMBRA_CHECK_GE(n, 3);
  PENUMBRA_CHECK(in.edge_points.empty() || int(in.edge_points.size()) == n);
  PENUMBRA_CHECK(in.max_edge > 0 && std::isfinite(in.max_edge));
  PENUMBRA_CHECK(in.min_angle_degrees > 0 && in.min_angle_degrees <= 20.7);
  points = in.outer;
  point_edge.resize(std::size_t(n));
  for (int k = 0; k < n; ++k) point_edge[std::size_t(k)] = k;
  if (!in.edge_points.empty())
    for (int k = 0; k < n; ++k)
      for (const Vec2& p : in.edge_points[std::size_t(k)]) {
        points.push_back(p);
        point_edge.push_back(k);
      }
  points.insert(points.end(), in.interior_points.begin(), in.interior_points.end());
  point_edge.resize(points.size(), -1);
}

// Inserts the input's constraints into `cdt`, whose vertex vh[i] is input
// point i: each outer edge as its chain (corner k, the points of edge k,
// corner k + 1), then the segments. Returns the chains.
template <typename Cdt>
std::vector<std::vector<typename Cdt::Vertex_handle>> insert_input_constraints(
    Cdt& cdt, const CdtInput& in, const std::vector<typename Cdt::Vertex_handle>& vh) {
  const std::size_t n = in.outer.size();
  std::vector<std::vector<typename Cdt::Vertex_handle>> chain(n);
  std::size_t next = n;
  for (std::size_t k = 0; k < n; ++k) {
    chain[k].push_back(vh[k]);
    const std::size_t m = in.edge_points.empty() ? 0 : in.edge_points[k].size();
    for (std::size_t j = 0; j < m; ++j) chain[k].push_back(vh[next++]);
    chain[k].push_back(vh[(k + 1) % n]);
  }
  for (const auto& c : chain)
    for (std::size_t j = 0; j + 1 < c.size(); ++j)
      if (c[j] != c[j + 1]) cdt.insert_constraint(c[j], c[j + 1]);
  for (const auto& s : in.segments) {
    PENUMBRA_CHECK(s[0] >= 0 && s[0] < int(vh.size()) && s[1] >= 0 && s[1] < int(vh.size()));
    if (vh[std::size_t(s[0])] != vh[std::size_t(s[1])])
      cdt.insert_constraint(vh[std::size_t(s[0])], vh[std::size_t(s[1])]);
  }
  return chain;
}

// The key of the undirected edge between vertices numbered a and b.
inline std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

// The smallest interior angle of triangle abc, in degrees.
inline double min_triangle_angle(const Vec2& a, const Vec2& b, const Vec2& c) {
  const std::array<Vec2, 3> p{a, b, c};
  double m = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec2 e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
    m = std::min(m, std::atan2(std::abs(cross(e1, e2)), dot(e1, e2)) * 180 / kPi);
  }
  return m;
}

// Calls visit(a, b) for each constrained edge that makes up the input
// constraint from `from` to `to`, a before b along it. Its pieces after
// splitting are the constrained edges reachable from `from` going forward
// along the segment through vertices on it: Steiner points lie on it up to
// rounding, far within eps. (Following, from each vertex, the constrained
// edge that points most nearly along the segment is not enough: two
// near-coincident constraints of the discontinuity mesher that cross at 1e-8
// radians leave their crossing along refinement's tiny pieces in directions
// that rounding cannot tell apart.) Pieces of another constraint that lie
// within eps of this one, which they then coincide with to eps, are visited
// too; CGAL merges constraints that overlap exactly.
template <typename Cdt, typename Visit>
void walk_constraint(const Cdt& cdt, typename Cdt::Vertex_handle from,
                     typename Cdt::Vertex_handle to, double eps, Visit&& visit) {
  using Vh = typename Cdt::Vertex_handle;
  auto position = [](Vh v) { return Vec2(v->point().x(), v->point().y()); };
  const Vec2 a = position(from), b = position(to), d = b - a;
  std::vector<Vh> stack{from};
  std::set<Vh> queued{from};
  bool reached = false;
  while (!stack.empty()) {
    const Vh cur = stack.back();
    stack.pop_back();
    if (cur == to) {
      reached = true;
      continue;
    }
    typename Cdt::Edge_circulator e = cdt.incident_edges(cur), done = e;
    do {
      if (cdt.is_infinite(*e) || !cdt.is_constrained(*e)) continue;
      const typename Cdt::Face_handle f = e->first;
      Vh w = f->vertex(Cdt::cw(e->second));
      if (w == cur) w = f->vertex(Cdt::ccw(e->second));
      // Forward by the edge's own direction, which rounding gets right
      // however short the edge, and for one direction of it only (the dot
      // products of w - cur and cur - w are exact negatives).
      if (dot(position(w) - position(cur), d) <= 0 || distance_to_segment(position(w), a, b) > eps)
        continue;
      visit(cur, w);
      if (queued.insert(w).second) stack.push_back(w);
    } while (++e != done);
  }
  // The pieces of a constraint connect its ends.
  PENUMBRA_CHECK(reached);
}

}  // namespace penumbra::mesh::detail
