// Planar polygons in 3-D: normals, areas, planarity, face-local 2-D frames,
// clipping against a plane.
#pragma once

#include <utility>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// Newell's normal: robust for non-convex polygons; its length is twice the area.
Vec3 newell_normal(const std::vector<Vec3>& poly);
double polygon_area(const std::vector<Vec3>& poly);
Vec3 polygon_centroid(const std::vector<Vec3>& poly);  // area centroid
double polygon_diameter(const std::vector<Vec3>& poly);  // largest vertex distance
// Largest distance of a vertex from the plane through the centroid with the
// Newell normal.
double planarity_deviation(const std::vector<Vec3>& poly);
Bounds3 polygon_bounds(const std::vector<Vec3>& poly);

// Face-local frame: origin at the face's first vertex, u along its first edge,
// v = n x u, n the unit normal (docs/conventions.md, "Face-local 2-D coordinates").
struct Frame {
  Vec3 origin, u, v, n;
  static Frame of_polygon(const std::vector<Vec3>& poly);
  Vec2 to_local(const Vec3& p) const { return {dot(p - origin, u), dot(p - origin, v)}; }
  Vec3 to_world(const Vec2& q) const { return origin + u * q.x + v * q.y; }
  double height(const Vec3& p) const { return dot(p - origin, n); }
};

std::vector<Vec2> to_local(const Frame& f, const std::vector<Vec3>& poly);

// Keeps the part of `poly` where dot(p - point, normal) >= 0 (Sutherland-Hodgman;
// for a non-convex polygon the result may have degenerate bridge edges, which
// contribute nothing to contour integrals such as Lambert's formula).
std::vector<Vec3> clip_polygon(const std::vector<Vec3>& poly, const Vec3& point,
                               const Vec3& normal);

// 2-D helpers.
double signed_area(const std::vector<Vec2>& poly);
// Whether the closed polygon turns right at none of its vertices (the turn
// at p[i + 1], cross(p[i + 1] - p[i], p[i + 2] - p[i]) in doubles, is never
// negative): convex and counter-clockwise, straight turns allowed.
bool is_convex_ccw(const std::vector<Vec2>& poly);
// The same turns, none right or none left: convex either way round.
bool is_convex(const std::vector<Vec2>& poly);
bool point_in_polygon(const std::vector<Vec2>& poly, const Vec2& p);  // even-odd
double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b);

// The y range of segment a-b over the x range [x0, x1] (its ends clamped to
// the segment; a vertical segment: its whole y range): the rows a segment
// passes in one column of a grid walked column by column.
std::pair<double, double> segment_y_range(const Vec2& a, const Vec2& b, double x0, double x1);
double distance_to_boundary(const std::vector<Vec2>& poly, const Vec2& p);

}  // namespace penumbra
