// The 2-D polygon services built on CGAL: simplicity test, triangulation of
// a simple (possibly non-convex) polygon, and the test whether one planar
// polygon hides a box from a point. Kept in one translation unit so CGAL's
// compile cost is paid once.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/vec.h"

namespace penumbra {

// True if the closed polygon has no self-intersections and no repeated
// vertices (CGAL::Polygon_2::is_simple, exact predicates).
bool polygon_is_simple(const std::vector<Vec2>& poly);

// Triangles (indices into `poly`) covering a simple polygon exactly, by a
// constrained Delaunay triangulation of its boundary. Counter-clockwise.
std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec2>& poly);

// True if every segment from x to a point of `box` crosses the simple
// polygon `local` (vertices in the face-local frame `f`) at least `margin`
// inside its boundary, with x and every corner of the box more than
// `margin` from its plane, on opposite sides: the polygon alone hides the
// whole box from x. Conservative: false whenever that is not certain.
//
// Why it is exact: the segments from x to the box cross the plane in the
// central projection of the box, which (the box lying wholly beyond the
// plane) is the convex hull H of its eight projected corners; H lies inside
// the polygon with the margin iff its corners do, no polygon vertex lies in
// H grown by the margin, and no polygon edge crosses an edge of H (two
// segments that do not cross are nearest at an end point of one of them,
// which the first two checks cover).
bool box_hidden_by_polygon(const Vec3& x, const Bounds3& box, const Frame& f,
                           const std::vector<Vec2>& local, double margin);

// The same from a convex polygon of apices to the convex hull of `target`:
// true if every segment from a point of conv(from) to a point of
// conv(target) crosses the polygon `local` at least `margin` inside it, with
// every point of `from` more than `margin` on one side of its plane and every
// point of `target` more than `margin` on the other. Exact for the same
// reason: such a segment crosses the plane inside the convex hull of the
// crossings of the segments between the two sets' points (for a fixed end,
// the crossings of the other end's hull are the central projection of it,
// the hull of its points' crossings). So the polygon alone hides the whole
// of `target` from the whole of `from` (an emitter from an occluder behind a
// wall).
bool polygon_hidden_by_polygon(std::span<const Vec3> from, std::span<const Vec3> target, const Frame& f,
                               const std::vector<Vec2>& local, double margin);

}  // namespace penumbra
