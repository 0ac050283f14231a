// Mesh bookkeeping shared by the uniform and the discontinuity mesher: element
// areas, centroids, per-face lists and the default element size.
#include "mesh/mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "util/check.h"

namespace penumbra::mesh {

void finish_mesh(Mesh& mesh, std::size_t face_count) {
  // The meshers' invariants, by the same test that refuses a damaged file.
  PENUMBRA_CHECK_EQ(mesh_defect(mesh, face_count), std::string());
  mesh.face_elements.assign(face_count, {});
  mesh.face_vertices.assign(face_count, {});
  const int vertex_count = int(mesh.vertices.size());
  for (int i = 0; i < vertex_count; ++i) mesh.face_vertices[mesh.vertices[i].face].push_back(i);
  double min_angle = 180;
  for (int i = 0; i < int(mesh.elements.size()); ++i) {
    Element& e = mesh.elements[i];
    std::array<Vec3, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = mesh.vertices[e.v[k]].position;
    // In the face's frame, where mesh_defect checked it positive (the world
    // coordinates of a sliver can round to collinear points).
    const Vec2 a = mesh.vertices[e.v[0]].local, b = mesh.vertices[e.v[1]].local,
               c = mesh.vertices[e.v[2]].local;
    e.area = 0.5 * cross(b - a, c - a);
    e.centroid = (p[0] + p[1] + p[2]) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
      min_angle = std::min(min_angle, std::atan2(length(cross(e1, e2)), dot(e1, e2)) * 180 / kPi);
    }
    mesh.face_elements[e.face].push_back(i);
  }
  mesh.min_angle_degrees = mesh.elements.empty() ? 0 : min_angle;
}

std::string mesh_defect(const Mesh& mesh, std::size_t face_count) {
  const std::size_t vertex_count = mesh.vertices.size();
  for (std::size_t i = 0; i < vertex_count; ++i) {
    const int f = mesh.vertices[i].face;
    if (f < 0 || std::size_t(f) >= face_count)
      return "vertex " + std::to_string(i) + ": face " + std::to_string(f) + " out of range";
    if (!is_finite(mesh.vertices[i].position))
      return "vertex " + std::to_string(i) + ": non-finite position";
  }
  for (std::size_t i = 0; i < mesh.elements.size(); ++i) {
    const Element& e = mesh.elements[i];
    const std::string where = "element " + std::to_string(i) + ": ";
    if (e.face < 0 || std::size_t(e.face) >= face_count)
      return where + "face " + std::to_string(e.face) + " out of range";
    for (int k = 0; k < 3; ++k) {
      if (e.v[k] < 0 || std::size_t(e.v[k]) >= vertex_count)
        return where + "vertex index " + std::to_string(e.v[k]) + " out of range";
      if (mesh.vertices[std::size_t(e.v[k])].face != e.face)
        return where + "vertex " + std::to_string(e.v[k]) + " lies on another face";
      if (e.edge_degree[k] < kBoundary || e.edge_degree[k] > 2)
        return where + "edge degree " + std::to_string(e.edge_degree[k]) + " not in -2..2";
    }
    const Vec2 a = mesh.vertices[std::size_t(e.v[0])].local, b = mesh.vertices[std::size_t(e.v[1])].local,
               c = mesh.vertices[std::size_t(e.v[2])].local;
    // The area in the face's frame (orthonormal, so it is the area in 3-D):
    // a sliver between three nearly collinear points of an arrangement can
    // have a positive area there that its world coordinates, rounded, lose.
    if (!(cross(b - a, c - a) > 0))
      return where + "no area, or clockwise in the frame of face " + std::to_string(e.face);
  }
  // An edge belongs to one element, or to two on either side of it: the
  // DOFs (basis/dofs.cpp) pair each edge with its one partner. The vertices
  // of an edge are on its elements' face (checked above), so the vertex
  // pair names it.
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * mesh.elements.size());
  for (const Element& e : mesh.elements)
    for (int k = 0; k < 3; ++k) {
      const auto [lo, hi] = std::minmax(e.v[k], e.v[(k + 1) % 3]);
      edges.push_back(std::uint64_t(std::uint32_t(lo)) << 32 | std::uint32_t(hi));
    }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 2; i < edges.size(); ++i)
    if (edges[i] == edges[i - 2])
      return "edge of vertices " + std::to_string(edges[i] >> 32) + " and " +
             std::to_string(edges[i] & 0xFFFFFFFFu) + ": in more than two elements";
  return "";
}

double default_max_edge(const scene::Scene& scene) { return scene.diameter() / 16; }

}  // namespace penumbra::mesh
