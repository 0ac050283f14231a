// The hierarchy over a mesh's elements (hierarchical_internal.h,
// build_hierarchy): the tree of nodes, per face first and over the faces
// above, with each node's area, centroid, bounding sphere, normal cone and
// boundary, and the per-element data the operator's sums read.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "transport/hierarchical_internal.h"

namespace penumbra::transport::detail {

namespace {

double angle_between(const Vec3& a, const Vec3& b) {
  // Unit vectors; atan2 of |a x b| and a . b is accurate at every angle.
  return std::atan2(length(cross(a, b)), dot(a, b));
}

// Builds the hierarchy's nodes over h.order[begin, end): faces split into
// two groups by their centroids' median along the widest axis while the
// range holds several faces, elements by their centroids' median after that,
// down to one element per leaf.
class TreeBuilder {
 public:
  TreeBuilder(const scene::Scene& s, const mesh::Mesh& m, Hierarchy& h)
      : scene(s), mesh(m), h(h), mark(s.faces.size(), 0) {}

  int build(int begin, int end) {
    const int index = int(h.nodes.size());
    h.nodes.emplace_back();
    {
      Hierarchy::Node& node = h.nodes.back();
      node.begin = begin;
      node.end = end;
      Vec3 weighted;
      for (int k = begin; k < end; ++k) {
        const mesh::Element& el = mesh.elements[std::size_t(h.order[std::size_t(k)])];
        for (int v = 0; v < 3; ++v) node.box.extend(mesh.vertices[std::size_t(el.v[std::size_t(v)])].position);
        weighted += el.centroid * el.area;
        node.area += el.area;
        node.vector_area += scene.faces[std::size_t(el.face)].normal * el.area;
      }
      node.centroid = node.area > 0 ? weighted / node.area : (node.box.lo + node.box.hi) * 0.5;
    }
    if (end - begin == 1) {
      Hierarchy::Node& node = h.nodes[std::size_t(index)];
      const mesh::Element& el = mesh.elements[std::size_t(h.order[std::size_t(begin)])];
      node.face = el.face;
      node.axis = scene.faces[std::size_t(el.face)].normal;
      node.half_angle = 0;
      for (int v = 0; v < 3; ++v)
        node.radius = std::max(
            node.radius, length(mesh.vertices[std::size_t(el.v[std::size_t(v)])].position - node.centroid));
      return index;
    }
    const int mid = split(begin, end);
    const int left = build(begin, mid);
    const int right = build(mid, end);
    Hierarchy::Node& node = h.nodes[std::size_t(index)];
    node.child[0] = left;
    node.child[1] = right;
    const Hierarchy::Node& a = h.nodes[std::size_t(left)];
    const Hierarchy::Node& b = h.nodes[std::size_t(right)];
    // The smaller of two bounds: the children's spheres (tight low in the
    // tree) and the box's farthest corner (the spheres' sum loosens by a
    // little at every level, which cost many more links per point:
    // docs/PERFORMANCE.md, "Smaller choices of the walk").
    double spheres = 0, corners = 0;
    for (const Hierarchy::Node* c : {&a, &b})
      spheres = std::max(spheres, length(c->centroid - node.centroid) + c->radius);
    for (int k = 0; k < 8; ++k) {
      const Vec3 corner = node.box.corner(k);
      corners = std::max(corners, length(corner - node.centroid));
    }
    node.radius = std::min(spheres, corners);
    if (a.face >= 0 && a.face == b.face) {
      node.face = a.face;
      node.axis = a.axis;
      node.half_angle = 0;
    } else {
      Vec3 sum = a.axis * a.area + b.axis * b.area;
      double len = length(sum);
      if (len <= 1e-9 * (a.area + b.area)) {
        node.axis = a.axis;
        node.half_angle = kPi;
      } else {
        node.axis = sum / len;
        node.half_angle = std::min(kPi, std::max(angle_between(node.axis, a.axis) + a.half_angle,
                                                 angle_between(node.axis, b.axis) + b.half_angle));
      }
    }
    node.sin_half = std::sin(node.half_angle);
    node.cos_half = std::cos(node.half_angle);
    return index;
  }

 private:
  static int widest_axis(const Bounds3& b) {
    Vec3 d = b.diagonal();
    return d.x >= d.y && d.x >= d.z ? 0 : (d.y >= d.z ? 1 : 2);
  }
  static double coordinate(const Vec3& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

  int split(int begin, int end) {
    auto first = h.order.begin() + begin, last = h.order.begin() + end;
    std::vector<int> faces;
    for (auto it = first; it != last; ++it) {
      const int f = mesh.elements[std::size_t(*it)].face;
      if (!mark[std::size_t(f)]) {
        mark[std::size_t(f)] = 1;
        faces.push_back(f);
      }
    }
    for (int f : faces) mark[std::size_t(f)] = 0;
    if (faces.size() > 1) {
      // Group whole faces: the face centroids' median along the widest axis.
      std::vector<Vec3> centre(faces.size());
      std::vector<double> area(faces.size(), 0);
      for (std::size_t k = 0; k < faces.size(); ++k) mark[std::size_t(faces[k])] = std::uint32_t(k + 1);
      for (auto it = first; it != last; ++it) {
        const mesh::Element& el = mesh.elements[std::size_t(*it)];
        const std::size_t k = mark[std::size_t(el.face)] - 1;
        centre[k] += el.centroid * el.area;
        area[k] += el.area;
      }
      Bounds3 bounds;
      for (std::size_t k = 0; k < faces.size(); ++k) {
        centre[k] = area[k] > 0 ? centre[k] / area[k] : centre[k];
        bounds.extend(centre[k]);
      }
      const int axis = widest_axis(bounds);
      std::vector<std::size_t> rank(faces.size());
      for (std::size_t k = 0; k < rank.size(); ++k) rank[k] = k;
      const std::size_t half = faces.size() / 2;
      std::nth_element(rank.begin(), rank.begin() + std::ptrdiff_t(half), rank.end(),
                       [&](std::size_t a, std::size_t b) {
                         double ca = coordinate(centre[a], axis), cb = coordinate(centre[b], axis);
                         return ca < cb || (ca == cb && faces[a] < faces[b]);
                       });
      std::vector<std::uint8_t> left(faces.size(), 0);
      for (std::size_t k = 0; k < half; ++k) left[rank[k]] = 1;
      auto mid = std::stable_partition(first, last, [&](int e) {
        return left[mark[std::size_t(mesh.elements[std::size_t(e)].face)] - 1] != 0;
      });
      for (int f : faces) mark[std::size_t(f)] = 0;
      return int(mid - h.order.begin());
    }
    Bounds3 bounds;
    for (auto it = first; it != last; ++it) bounds.extend(mesh.elements[std::size_t(*it)].centroid);
    const int axis = widest_axis(bounds);
    auto mid = first + (end - begin) / 2;
    std::nth_element(first, mid, last, [&](int a, int b) {
      double ca = coordinate(mesh.elements[std::size_t(a)].centroid, axis);
      double cb = coordinate(mesh.elements[std::size_t(b)].centroid, axis);
      return ca < cb || (ca == cb && a < b);
    });
    return int(mid - h.order.begin());
  }

  const scene::Scene& scene;
  const mesh::Mesh& mesh;
  Hierarchy& h;
  std::vector<std::uint32_t> mark;  // per face: scratch
};

// Fills the boundary edges of every planar inner node: its children's,
// less the edges they share (an edge (a, b) of one meets (b, a) of the
// other). Edges that do not cancel (T-junctions) stay: the contour sum is
// linear, so the factor is exact either way; cancelling only keeps the
// lists short (about four times the square root of a node's elements).
void build_boundaries(const mesh::Mesh& mesh, Hierarchy& h) {
  std::vector<std::vector<std::array<int, 2>>> own(h.nodes.size());
  for (std::size_t b = h.nodes.size(); b-- > 0;) {
    Hierarchy::Node& node = h.nodes[b];
    std::vector<std::array<int, 2>>& list = own[b];
    if (node.child[0] < 0) {
      const mesh::Element& el = mesh.elements[std::size_t(h.order[std::size_t(node.begin)])];
      for (int k = 0; k < 3; ++k) list.push_back({el.v[std::size_t(k)], el.v[std::size_t((k + 1) % 3)]});
      continue;
    }
    for (int c : node.child) {
      auto& child = own[std::size_t(c)];
      list.insert(list.end(), child.begin(), child.end());
      std::vector<std::array<int, 2>>().swap(child);
    }
    auto key = [](const std::array<int, 2>& e) {
      return std::pair<int, int>(std::min(e[0], e[1]), std::max(e[0], e[1]));
    };
    std::sort(list.begin(), list.end(), [&](const auto& a, const auto& z) {
      return key(a) < key(z) || (key(a) == key(z) && a < z);
    });
    std::vector<std::array<int, 2>> kept;
    for (std::size_t k = 0; k < list.size();) {
      if (k + 1 < list.size() && key(list[k]) == key(list[k + 1]) && list[k][0] == list[k + 1][1]) {
        k += 2;
        continue;
      }
      kept.push_back(list[k]);
      ++k;
    }
    list.swap(kept);
    node.edge_begin = std::uint32_t(h.edges.size());
    h.edges.insert(h.edges.end(), list.begin(), list.end());
    node.edge_end = std::uint32_t(h.edges.size());
  }
}

}  // namespace

std::shared_ptr<Hierarchy> build_hierarchy(const scene::Scene& s, const mesh::Mesh& mesh,
                                           const basis::Dofs* dofs, bool with_tree) {
  const std::size_t elements = mesh.elements.size();
  auto hp = std::make_shared<Hierarchy>();
  Hierarchy& h = *hp;
  if (!dofs) {
    h.per_element = 1;
    h.element_weights = {1.0};
    h.element_unknowns.resize(elements);
    for (std::size_t e = 0; e < elements; ++e) h.element_unknowns[e] = int(e);
  } else {
    h.per_element = dofs->nodes_per_element();
    h.element_weights = h.per_element == 3 ? std::vector<double>{1.0 / 3, 1.0 / 3, 1.0 / 3}
                                           : std::vector<double>{0, 0, 0, 1.0 / 3, 1.0 / 3, 1.0 / 3};
    h.element_unknowns.resize(elements * std::size_t(h.per_element));
    for (std::size_t e = 0; e < elements; ++e)
      for (int k = 0; k < h.per_element; ++k)
        h.element_unknowns[e * std::size_t(h.per_element) + std::size_t(k)] = dofs->dof_of(e, k);
  }
  h.element_normal.resize(elements);
  h.element_area.resize(elements);
  h.element_centroid.resize(elements);
  for (std::size_t e = 0; e < elements; ++e) {
    h.element_centroid[e] = mesh.elements[e].centroid;
    h.element_normal[e] = s.faces[std::size_t(mesh.elements[e].face)].normal;
    h.element_area[e] = mesh.elements[e].area;
  }

  if (elements > 0 && with_tree) {
    h.order.resize(elements);
    for (std::size_t e = 0; e < elements; ++e) h.order[e] = int(e);
    h.nodes.reserve(2 * elements);
    TreeBuilder(s, mesh, h).build(0, int(elements));
    build_boundaries(mesh, h);
    h.area_prefix.assign(elements + 1, 0.0);
    for (std::size_t k = 0; k < elements; ++k)
      h.area_prefix[k + 1] = h.area_prefix[k] + mesh.elements[std::size_t(h.order[k])].area;
  }
  return hp;
}

}  // namespace penumbra::transport::detail
