// Occluder topology for the critical-curve pass: the geometric edges and
// vertices of each object, welded across the object's faces, so that an edge
// shared by two faces makes one wedge (not two) and its silhouette test sees
// both faces (Heckbert 1992, 2.1: only silhouette edges bound shadows).
#pragma once

#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

// A geometric edge of an object: the edge `index` of face `face` (its first
// owner in face order), and every face of the same object that has an edge
// with the same two end points (within the weld tolerance), in face order.
struct ObjectEdge {
  int face = -1, index = -1;
  Vec3 a, b;
  int vertex_a = -1, vertex_b = -1;  // ObjectVertex ids of the end points
  std::vector<int> faces;
};

// A geometric vertex of an object: vertex `index` of face `face` (its first
// owner), the faces of the object that have it, and its incident edges.
struct ObjectVertex {
  int face = -1, index = -1;
  Vec3 p;
  std::vector<int> faces;
  std::vector<int> edges;  // ObjectEdge ids, ascending
};

struct Topology {
  std::vector<ObjectEdge> edges;                // ordered by (owner face, index)
  std::vector<ObjectVertex> vertices;           // ordered by (owner face, index)
  std::vector<std::vector<int>> face_edges;     // per face, per edge k: ObjectEdge id
  std::vector<std::vector<int>> face_vertices;  // per face, per vertex k: ObjectVertex id
};

// An edge is a silhouette edge for `apex` unless its faces all face it, or
// all face away from it (Heckbert 1992, 2.1); the rules for faces edge-on
// to the apex are at the definition (topology.cpp).
bool is_silhouette(const scene::Scene& scene, const ObjectEdge& edge, const Vec3& apex,
                   double tolerance);

// Welds the vertices of each object within `weld_tolerance` (absolute).
Topology build_topology(const scene::Scene& scene, double weld_tolerance);

}  // namespace penumbra::discontinuity
