#include "discontinuity/topology.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <utility>

namespace penumbra::discontinuity {
namespace {

// Points within `tolerance` of an earlier point get its id (a uniform hash
// grid of cell size `tolerance`; the 27 neighbouring cells are searched).
class Welder {
 public:
  Welder(Vec3 origin_, double tolerance_) : origin(origin_), tolerance(tolerance_) {}

  int id(const Vec3& p) {
    const Cell c = cell_of(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(Cell{c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (int k : it->second)
            if (length(points[std::size_t(k)] - p) <= tolerance) return k;
        }
    const int k = int(points.size());
    points.push_back(p);
    grid[c].push_back(k);
    return k;
  }

 private:
  struct Cell {
    std::int64_t x, y, z;
    bool operator==(const Cell&) const = default;
  };
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      std::uint64_t h = std::uint64_t(c.x) * 0x9E3779B97F4A7C15ull;
      h ^= std::uint64_t(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
      h ^= std::uint64_t(c.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
      return std::size_t(h);
    }
  };
  Cell cell_of(const Vec3& p) const {
    const double s = tolerance > 0 ? 1.0 / tolerance : 0.0;
    return {std::int64_t(std::floor((p.x - origin.x) * s)),
            std::int64_t(std::floor((p.y - origin.y) * s)),
            std::int64_t(std::floor((p.z - origin.z) * s))};
  }

  Vec3 origin;
  double tolerance;
  std::vector<Vec3> points;
  std::unordered_map<Cell, std::vector<int>, CellHash> grid;
};

}  // namespace

Topology build_topology(const scene::Scene& scene, double weld_tolerance) {
  Topology t;
  const std::size_t n = scene.faces.size();
  t.face_edges.resize(n);
  t.face_vertices.resize(n);
  const Bounds3 bounds = scene.bounds();
  Welder welder(bounds.empty() ? Vec3{} : bounds.lo, std::max(weld_tolerance, 1e-300));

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

}  // namespace penumbra::discontinuity
