// Private to the mesh module: the boundary points the uniform and the
// discontinuity mesher share, so that faces of one object conform along the
// edges they share. Implemented in uniform_mesher.cpp (steps 1 and 2 of its
// file comment).
#pragma once

#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::mesh {

// Per face, per edge k (vertices k -> k+1), the world points that split it,
// ordered from vertex k: the corners of the object's other faces lying on it
// (T-junctions), then canonical splits of each piece into parts at most
// max_edge / sqrt(2) long. A point on an edge that two faces share is, to the
// bit, the same in both faces' lists.
std::vector<std::vector<std::vector<Vec3>>> shared_boundary_points(const scene::Scene& scene,
                                                                   double max_edge);

// The world position of a face-local point on (or within rounding of) edge
// `edge` of `face`: its frame position projected onto the world edge, so that
// it lies on the edge a neighbouring face shares.
Vec3 boundary_point_world(const scene::Face& face, int edge, const Vec2& local);

}  // namespace penumbra::mesh
