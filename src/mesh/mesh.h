// The element mesh handed from the mesh module to basis and transport: per
// face, triangles in the face's plane. Vertices belong to one face (a vertex
// where two faces meet exists once per face, at the same position), so values
// interpolated on one face never mix with a neighbour across a crease.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::mesh {

// Degree of the discontinuity an element edge lies on (-1: none, the edge is
// an ordinary mesh edge; 0, 1, 2: critical curve of that degree). Face
// boundary edges are marked kBoundary.
constexpr std::int8_t kNoCurve = -1;
constexpr std::int8_t kBoundary = -2;

struct Element {
  int face = -1;
  std::array<int, 3> v{};  // vertex indices, counter-clockwise seen from the front
  std::array<std::int8_t, 3> edge_degree{kNoCurve, kNoCurve, kNoCurve};  // edge k = v[k]->v[k+1]
  double area = 0;
  Vec3 centroid;
};

struct Vertex {
  Vec3 position;
  Vec2 local;  // in the face's frame
  int face = -1;
};

struct Mesh {
  std::vector<Vertex> vertices;
  std::vector<Element> elements;
  std::vector<std::vector<int>> face_elements;  // element indices per face
  std::vector<std::vector<int>> face_vertices;  // vertex indices per face
  double min_angle_degrees = 0;                 // smallest triangle angle in the mesh
};

// Fills area and centroid of every element, the per-face index lists and the
// minimum angle from vertices and elements; checks that every element has
// positive area and is counter-clockwise in its face's frame.
void finish_mesh(Mesh& mesh, std::size_t face_count);

// The uniform baseline mesher: every face is triangulated so that no element
// edge is longer than `max_edge` (metres), by constrained Delaunay refinement
// with a 20-degree minimum angle where the polygon allows it (not near corners
// sharper than that, nor on faces whose boundary splits did not settle with
// their neighbours', uniform_mesher.cpp). Faces of one object (object >= 0)
// conform along shared edges and T-junctions: the same points, equal to the
// bit, lie on a shared part in both faces' meshes. Deterministic, whatever the
// thread count. Throws InputError unless max_edge is positive and finite.
Mesh uniform_mesh(const scene::Scene& scene, double max_edge);

// What the uniform mesher did, for statistics and tests.
struct UniformMeshStats {
  int rounds = 0;                            // meshing passes until faces agreed
  std::size_t shared_points = 0;             // boundary splits handed to neighbours
  std::size_t faces_with_boundary_kept = 0;  // meshed at last without boundary splitting
  std::size_t halved_faces = 0;              // boundary halvings to meet max_edge (none seen)
};
Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats);

// Default element size for a scene: its diagonal / 16.
double default_max_edge(const scene::Scene& scene);

}  // namespace penumbra::mesh
