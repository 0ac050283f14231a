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

// Per element edge slot 3 e + k (edge k = v[k] -> v[k+1] of element e): the
// slot of the same edge in the other element of its face, or -1 if no other
// element has it (the edge is on the face boundary).
std::vector<int> edge_partners(const mesh::Mesh& m) {
  std::vector<int> partner(3 * m.elements.size(), -1);
  for (const auto& els : m.face_elements) {
    std::unordered_map<std::uint64_t, int> edges;  // key -> first slot, -2 once matched
    edges.reserve(els.size() * 2);
    for (int e : els) {
      const auto& el = m.elements[e];
      for (int k = 0; k < 3; ++k) {
        auto key = edge_key(el.v[k], el.v[(k + 1) % 3]);
        auto [it, fresh] = edges.try_emplace(key, 3 * e + k);
        if (fresh) continue;
        if (it->second < 0)
          throw std::logic_error("dofs: an edge shared by more than two elements");
        partner[3 * e + k] = it->second;
        partner[it->second] = 3 * e + k;
        it->second = -2;
      }
    }
  }
  return partner;
}

// Whether the shared edge of slots s and t lies on a degree-0 curve (either
// side's mark counts).
bool jump_between(const mesh::Mesh& m, int s, int t) {
  return m.elements[s / 3].edge_degree[s % 3] == 0 || m.elements[t / 3].edge_degree[t % 3] == 0;
}

}  // namespace

Dofs linear_dofs(const mesh::Mesh& m, double min_inset) {
  const std::size_t ne = m.elements.size();
  Groups groups(3 * ne);
  // Corners on a degree-0 curve or the face boundary: their DOF's point is
  // inset. An edge seen by one element is on the face boundary.
  std::vector<std::uint8_t> on_jump(3 * ne, 0);
  // Per edge slot: on the face boundary or a degree-0 curve.
  std::vector<std::uint8_t> jump_edge(3 * ne, 0);
  const std::vector<int> partner = edge_partners(m);
  // Vertices where a curve of degree 1 or 2 ends on a degree-0 curve: the
  // foot of an occluder edge standing on the face (a box's vertical edge on
  // the floor), from which the edge's EV wedges and face planes fan out.
  // Along each ray from there the light is nearly constant, from ray to ray
  // it is not: no value at the vertex is right for more than one element,
  // so every element gets its own DOF there (see dofs.h). A curve that
  // passes through (crosses the degree-0 curve) does not end there.
  std::vector<std::uint8_t> has_jump(m.vertices.size(), 0);
  std::vector<std::vector<std::pair<int, Vec2>>> curves_at(m.vertices.size());  // (other end, unit direction)
  for (const auto& el : m.elements)
    for (int k = 0; k < 3; ++k) {
      const std::int8_t degree = el.edge_degree[k];
      const int a = el.v[k], b = el.v[(k + 1) % 3];
      if (degree == 0) has_jump[std::size_t(a)] = has_jump[std::size_t(b)] = 1;
      if (degree <= 0) continue;
      const Vec2 d = m.vertices[std::size_t(b)].local - m.vertices[std::size_t(a)].local;
      const double len = length(d);
      if (!(len > 0)) continue;
      curves_at[std::size_t(a)].push_back({b, d * (1 / len)});
      curves_at[std::size_t(b)].push_back({a, d * (-1 / len)});
    }
  std::vector<std::uint8_t> fan(m.vertices.size(), 0);
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (!has_jump[v]) continue;
    for (const auto& [end, d] : curves_at[v]) {
      bool through = false;
      for (const auto& [end2, d2] : curves_at[v]) through = through || dot(d, d2) < -1 + 1e-9;
      if (!through) fan[v] = 1;
    }
  }
  for (std::size_t e = 0; e < ne; ++e) {
    const auto& el = m.elements[e];
    for (int k = 0; k < 3; ++k) {
      const int slot = int(3 * e + k), other_slot = partner[slot];
      if (other_slot < 0) {
        on_jump[3 * e + k] = 1;
        on_jump[3 * e + (k + 1) % 3] = 1;
        jump_edge[slot] = 1;
        continue;
      }
      if (other_slot < slot) continue;  // each shared edge once
      const auto& other = m.elements[other_slot / 3];
      const bool jump = jump_between(m, slot, other_slot);
      jump_edge[slot] = jump_edge[other_slot] = jump;
      for (int v : {el.v[k], el.v[(k + 1) % 3]}) {
        int c1 = int(3 * e) + corner_of(el, v), c2 = other_slot / 3 * 3 + corner_of(other, v);
        if (jump || fan[std::size_t(v)]) {
          on_jump[c1] = on_jump[c2] = 1;
        } else {
          groups.unite(c1, c2);
        }
      }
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
        d.position.push_back(m.vertices[v].position);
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
      // min_inset off every boundary or degree-0 edge of the DOF's elements
      // at the vertex, not just off the vertex: moving at an angle to an
      // edge, the point gets that much farther from the vertex.
      double need = min_inset;
      for (int c : cs) {
        if (std::size_t(d.corner[c / 3][c % 3]) != j) continue;
        const auto& g = m.elements[c / 3];
        for (const int edge : {c % 3, (c % 3 + 2) % 3}) {  // the two edges at the vertex
          if (!jump_edge[c / 3 * 3 + edge]) continue;
          const Vec2 along = m.vertices[g.v[(edge + 1) % 3]].local - m.vertices[g.v[edge]].local;
          const double sine = std::abs(cross(along, dir2)) / (length(along) * len2);
          if (sine > 1e-9) need = std::max(need, min_inset / sine);
        }
      }
      double step = inset_distance(shortest, need, len);
      d.point[j] = m.vertices[v].position + dir * (step / len);
      d.local[j] = m.vertices[v].local + dir2 * (step / len2);
    }
  }
  return d;
}

Dofs quadratic_dofs(const mesh::Mesh& m, double min_inset) {
  Dofs d = linear_dofs(m, min_inset);
  // Corner functions lambda (2 lambda - 1) integrate to zero over their
  // element; the midpoint functions 4 lambda_i lambda_j to a third of it.
  std::fill(d.support_area.begin(), d.support_area.end(), 0.0);
  const std::size_t ne = m.elements.size();
  d.node.resize(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    d.node[e].fill(-1);
    for (int k = 0; k < 3; ++k) d.node[e][k] = d.corner[e][k];
  }
  const std::vector<int> partner = edge_partners(m);
  for (std::size_t e = 0; e < ne; ++e) {
    const auto& el = m.elements[e];
    for (int k = 0; k < 3; ++k) {
      if (d.node[e][3 + k] >= 0) continue;  // given by the other element of the edge
      const int slot = int(3 * e + k), other_slot = partner[slot];
      const bool own = other_slot < 0 || jump_between(m, slot, other_slot);
      const int j = d.count();
      d.node[e][3 + k] = j;
      if (!own) d.node[other_slot / 3][3 + other_slot % 3] = j;
      const auto& a = m.vertices[el.v[k]];
      const auto& b = m.vertices[el.v[(k + 1) % 3]];
      const Vec3 mid = (a.position + b.position) * 0.5;
      const Vec2 mid2 = (a.local + b.local) * 0.5;
      d.vertex.push_back(-1);
      d.face.push_back(el.face);
      d.element.push_back(int(e));
      d.position.push_back(mid);
      d.point.push_back(mid);
      d.local.push_back(mid2);
      d.support_area.push_back(own ? el.area / 3 : (el.area + m.elements[other_slot / 3].area) / 3);
      d.split.push_back(other_slot >= 0 && own);
      if (!own) continue;
      // On the face boundary or a degree-0 curve: inset towards the centroid
      // of its own element, by kInset of the edge (at least min_inset).
      Vec2 c2 =
          (m.vertices[el.v[0]].local + m.vertices[el.v[1]].local + m.vertices[el.v[2]].local) *
          (1.0 / 3);
      Vec3 dir = el.centroid - mid;
      Vec2 dir2 = c2 - mid2;
      double len = length(dir), len2 = length(dir2);
      if (len <= 0 || len2 <= 0) continue;
      // min_inset off the edge, at the angle the point moves away from it.
      const Vec2 along = b.local - a.local;
      const double sine = std::abs(cross(along, dir2)) / (length(along) * len2);
      double step = inset_distance(length(b.position - a.position),
                                   sine > 1e-9 ? min_inset / sine : min_inset, len);
      d.point[j] = mid + dir * (step / len);
      d.local[j] = mid2 + dir2 * (step / len2);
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
