// The two 2-D polygon services built on CGAL: simplicity test and
// triangulation of a simple (possibly non-convex) polygon. Kept in one
// translation unit so CGAL's compile cost is paid once.
#pragma once

#include <array>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// True if the closed polygon has no self-intersections and no repeated
// vertices (CGAL::Polygon_2::is_simple, exact predicates).
bool polygon_is_simple(const std::vector<Vec2>& poly);

// Triangles (indices into `poly`) covering a simple polygon exactly, by a
// constrained Delaunay triangulation of its boundary. Counter-clockwise.
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec2>& poly);

}  // namespace penumbra
