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
#include "util/check.h"

namespace penumbra::mesh::detail {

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
