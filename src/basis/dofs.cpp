#include "basis/dofs.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace penumbra::basis {

namespace {

// Union-find over element corners (3 e + k).
struct Groups {
  std::vector<int> parent;
  explicit Groups(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

int corner_of(const mesh::Element& el, int vertex) {
  for (int k = 0; k < 3; ++k)
    if (el.v[k] == vertex) return k;
  return -1;
}

double corner_angle(const mesh::Mesh& m, const mesh::Element& el, int k) {
  const Vec2& p = m.vertices[el.v[k]].local;
  Vec2 a = m.vertices[el.v[(k + 1) % 3]].local - p;
  Vec2 b = m.vertices[el.v[(k + 2) % 3]].local - p;
  return std::atan2(std::abs(cross(a, b)), dot(a, b));
}

}  // namespace

Dofs linear_dofs(const mesh::Mesh& m) {
  const std::size_t ne = m.elements.size();
  Groups groups(3 * ne);
  // Corners on a degree-0 curve or the face boundary: their DOF's point is
  // inset. An edge seen by one element is on the face boundary.
  std::vector<std::uint8_t> on_jump(3 * ne, 0);
  for (const auto& els : m.face_elements) {
    std::unordered_map<std::uint64_t, std::pair<int, int>> edges;  // key -> (element, edge)
    edges.reserve(els.size() * 2);
    std::vector<int> seen_once;
    for (int e : els) {
      const auto& el = m.elements[e];
      for (int k = 0; k < 3; ++k) {
        auto key = edge_key(el.v[k], el.v[(k + 1) % 3]);
        auto [it, fresh] = edges.try_emplace(key, e, k);
        if (fresh) continue;
        auto [e2, k2] = it->second;
        it->second = {-1, -1};  // matched
        if (e2 < 0) throw std::logic_error("linear_dofs: an edge shared by more than two elements");
        const auto& other = m.elements[e2];
        bool jump = el.edge_degree[k] == 0 || other.edge_degree[k2] == 0;
        for (int v : {el.v[k], el.v[(k + 1) % 3]}) {
          int c1 = 3 * e + corner_of(el, v), c2 = 3 * e2 + corner_of(other, v);
          if (jump) {
            on_jump[c1] = on_jump[c2] = 1;
          } else {
            groups.unite(c1, c2);
          }
        }
      }
    }
    for (const auto& [key, ek] : edges) {
      if (ek.first < 0) continue;  // interior edge
      on_jump[3 * ek.first + ek.second] = 1;
      on_jump[3 * ek.first + (ek.second + 1) % 3] = 1;
    }
  }

  // Corners around each vertex, by element.
  std::vector<std::vector<int>> around(m.vertices.size());
  for (std::size_t e = 0; e < ne; ++e)
    for (int k = 0; k < 3; ++k) around[m.elements[e].v[k]].push_back(int(3 * e + k));

  Dofs d;
  d.corner.assign(ne, {-1, -1, -1});
  std::vector<int> dof_of_root(3 * ne, -1);
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    auto& cs = around[v];
    std::sort(cs.begin(), cs.end());
    const std::size_t first = d.vertex.size();
    for (int c : cs) {
      int root = groups.find(c);
      if (dof_of_root[root] < 0) {
        dof_of_root[root] = d.count();
        d.vertex.push_back(int(v));
        d.face.push_back(m.vertices[v].face);
        d.element.push_back(-1);
        d.point.push_back(m.vertices[v].position);
        d.local.push_back(m.vertices[v].local);
        d.support_area.push_back(0);
        d.split.push_back(0);
      }
      d.corner[c / 3][c % 3] = dof_of_root[root];
    }
    const std::size_t last = d.vertex.size();
    if (last - first > 1)
      for (std::size_t j = first; j < last; ++j) d.split[j] = 1;

    // Per DOF of this vertex: support, widest element, shortest edge, inset.
    for (std::size_t j = first; j < last; ++j) {
      int widest = -1;
      double widest_angle = -1, shortest = INFINITY;
      bool inset = false;
      for (int c : cs) {
        if (std::size_t(d.corner[c / 3][c % 3]) != j) continue;
        const auto& el = m.elements[c / 3];
        d.support_area[j] += el.area / 3;
        inset = inset || on_jump[c];
        double angle = corner_angle(m, el, c % 3);
        if (angle > widest_angle) {
          widest_angle = angle;
          widest = c / 3;
        }
        const Vec3& p = m.vertices[v].position;
        shortest = std::min({shortest, length(m.vertices[el.v[(c % 3 + 1) % 3]].position - p),
                             length(m.vertices[el.v[(c % 3 + 2) % 3]].position - p)});
      }
      d.element[j] = widest;
      if (!inset || widest < 0) continue;
      const auto& el = m.elements[widest];
      Vec2 c2 = (m.vertices[el.v[0]].local + m.vertices[el.v[1]].local + m.vertices[el.v[2]].local) *
                (1.0 / 3);
      Vec3 dir = el.centroid - m.vertices[v].position;
      Vec2 dir2 = c2 - m.vertices[v].local;
      double len = length(dir), len2 = length(dir2);
      if (len <= 0 || len2 <= 0) continue;
      double step = kInset * shortest;
      d.point[j] = m.vertices[v].position + dir * (step / len);
      d.local[j] = m.vertices[v].local + dir2 * (step / len2);
    }
  }
  return d;
}

std::vector<Rgb> dof_averages(const mesh::Mesh& m, const Dofs& d,
                              const std::vector<Rgb>& element_values) {
  std::vector<Rgb> sum(d.count());
  std::vector<double> weight(d.count(), 0);
  for (std::size_t e = 0; e < m.elements.size(); ++e)
    for (int k = 0; k < 3; ++k) {
      int j = d.corner[e][k];
      sum[j] += element_values[e] * m.elements[e].area;
      weight[j] += m.elements[e].area;
    }
  for (int j = 0; j < d.count(); ++j)
    if (weight[j] > 0) sum[j] = sum[j] * (1.0 / weight[j]);
  return sum;
}

}  // namespace penumbra::basis
