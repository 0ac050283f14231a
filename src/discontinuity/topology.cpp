#include "discontinuity/topology.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <utility>

#include "geometry/point_welder.h"

namespace penumbra::discontinuity {

Topology build_topology(const scene::Scene& scene, double weld_tolerance) {
  Topology t;
  const std::size_t n = scene.faces.size();
  t.face_edges.resize(n);
  t.face_vertices.resize(n);
  const Bounds3 bounds = scene.bounds();
  PointWelder welder(bounds.empty() ? Vec3{} : bounds.lo, std::max(weld_tolerance, 1e-300));

  // (object, welded point) -> ObjectVertex id.
  std::map<std::pair<int, int>, int> vertex_of;
  for (std::size_t f = 0; f < n; ++f) {
    const scene::Face& face = scene.faces[f];
    t.face_vertices[f].resize(face.vertices.size());
    for (std::size_t k = 0; k < face.vertices.size(); ++k) {
      const int w = welder.id(face.vertices[k]);
      auto [it, fresh] = vertex_of.try_emplace({face.object, w}, int(t.vertices.size()));
      if (fresh) t.vertices.push_back({int(f), int(k), face.vertices[k], {}, {}});
      ObjectVertex& v = t.vertices[std::size_t(it->second)];
      if (v.faces.empty() || v.faces.back() != int(f)) v.faces.push_back(int(f));
      t.face_vertices[f][k] = it->second;
    }
  }

  // (lower vertex id, higher vertex id) -> ObjectEdge id. Vertex ids are per
  // object, so the key implies the object.
  std::map<std::pair<int, int>, int> edge_of;
  for (std::size_t f = 0; f < n; ++f) {
    const scene::Face& face = scene.faces[f];
    const std::size_t k_count = face.vertices.size();
    t.face_edges[f].resize(k_count);
    for (std::size_t k = 0; k < k_count; ++k) {
      const int va = t.face_vertices[f][k], vb = t.face_vertices[f][(k + 1) % k_count];
      if (va == vb) {  // welded away (a sub-tolerance edge): not an edge at all
        t.face_edges[f][k] = -1;
        continue;
      }
      auto [it, fresh] =
          edge_of.try_emplace({std::min(va, vb), std::max(va, vb)}, int(t.edges.size()));
      if (fresh) {
        ObjectEdge e;
        e.face = int(f);
        e.index = int(k);
        e.a = face.vertices[k];
        e.b = face.vertices[(k + 1) % k_count];
        e.vertex_a = va;
        e.vertex_b = vb;
        t.edges.push_back(std::move(e));
        t.vertices[std::size_t(va)].edges.push_back(it->second);
        t.vertices[std::size_t(vb)].edges.push_back(it->second);
      }
      ObjectEdge& e = t.edges[std::size_t(it->second)];
      if (e.faces.empty() || e.faces.back() != int(f)) e.faces.push_back(int(f));
      t.face_edges[f][k] = it->second;
    }
  }
  return t;
}

// An edge is a silhouette edge for `apex` unless its faces all face it, or all
// face away from it (2.1). A face whose plane holds the apex (within the
// tolerance) sees it edge-on and votes for neither side; an edge with one
// face, or with one face turned and the other edge-on, bounds the object's
// outline. An edge whose faces are all edge-on casts a wedge lying in their
// plane, with no shadow of positive area beside it: not a silhouette.
bool is_silhouette(const scene::Scene& scene, const ObjectEdge& edge, const Vec3& apex,
                   double tolerance) {
  int front = 0, back = 0, edge_on = 0;
  for (int f : edge.faces) {
    const double h = scene.faces[std::size_t(f)].frame.height(apex);
    if (h > tolerance)
      ++front;
    else if (h < -tolerance)
      ++back;
    else
      ++edge_on;
  }
  if (front > 0 && back > 0) return true;
  if (front + back == 0) return false;
  return edge_on > 0 || edge.faces.size() == 1;
}

}  // namespace penumbra::discontinuity
