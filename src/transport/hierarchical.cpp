#include "transport/hierarchical.h"

#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "basis/mean_correction.h"
#include "geometry/lambert.h"
#include "geometry/polygon2_cgal.h"
#include "geometry/sampling.h"
#include "transport/hierarchical_internal.h"
#include "transport/kernel_internal.h"
#include "transport/higher_order_transport.h"
#include "util/check.h"
#include "util/error.h"
#include "util/progress.h"

namespace penumbra::transport {

double memory_limit(const TransportOptions& o) {
  if (o.memory_limit_bytes > 0) return o.memory_limit_bytes;
  const double pages = double(sysconf(_SC_PHYS_PAGES)), page = double(sysconf(_SC_PAGE_SIZE));
  return 0.75 * pages * page;
}

double dense_transport_bytes(int n) { return double(n) * double(n) * sizeof(float); }

void gather(const Transport& t, const std::vector<Rgb>& r, std::vector<Rgb>& g) {
  const int n = t.n;
  g.assign(std::size_t(n), Rgb{});
  if (t.hierarchy) {
    if (t.mean_correction) t.hierarchy->gather(t.mean_correction->corrected(r), g);
    else t.hierarchy->gather(r, g);
    return;
  }
  if (t.dense_matrix.empty()) return;
  tbb::parallel_for(0, n, [&](int i) {
    const float* row = &t.dense_matrix[std::size_t(i) * n];
    Rgb s;
    for (int j = 0; j < n; ++j)
      if (row[j] != 0) s += r[j] * double(row[j]);
    g[i] = s;
  });
}

std::vector<Hierarchy::Sums> Hierarchy::node_sums(const std::vector<Rgb>& r) const {
  const std::size_t elements = order.size();
  // Element means of R in the basis, then every node's sums from the leaves
  // up (nodes are numbered parents before children).
  std::vector<Sums> sums(nodes.size());
  std::vector<Rgb> mean(elements);
  tbb::parallel_for(std::size_t(0), elements, [&](std::size_t e) {
    Rgb m;
    for (int k = 0; k < per_element; ++k) {
      const double w = element_weights[std::size_t(k)];
      if (w != 0) m += r[std::size_t(element_unknowns[e * std::size_t(per_element) + k])] * w;
    }
    mean[e] = m * element_area[e];
  });
  for (std::size_t b = nodes.size(); b-- > 0;) {
    const Node& node = nodes[b];
    Sums& out = sums[b];
    if (node.child[0] < 0) {
      const std::size_t e = std::size_t(order[std::size_t(node.begin)]);
      out.s = mean[e];
      for (int c = 0; c < 3; ++c) {
        out.q[std::size_t(c)] = element_centroid[e] * mean[e][c];
        out.p[std::size_t(c)] = element_normal[e] * mean[e][c];
      }
    } else {
      const Sums& a = sums[std::size_t(node.child[0])];
      const Sums& z = sums[std::size_t(node.child[1])];
      out.s = a.s + z.s;
      for (std::size_t c = 0; c < 3; ++c) {
        out.q[c] = a.q[c] + z.q[c];
        out.p[c] = a.p[c] + z.p[c];
      }
    }
  }
  return sums;
}

Rgb Hierarchy::row_value(const std::vector<Link>& row_links, const std::vector<Entry>& row_entries,
                         const std::vector<Rgb>& r, const std::vector<Sums>& sums) const {
  Rgb total;
  for (const Entry& en : row_entries) total += r[en.column] * double(en.k);
  for (const Link& l : row_links) {
    const Node& node = nodes[l.node];
    const Sums& sb = sums[l.node];
    const Vec3 w{l.w[1], l.w[2], l.w[3]};
    for (std::size_t c = 0; c < 3; ++c) {
      if (node.face >= 0) {
        // g(c_b) S_b + grad g(c_b) . (Q_b - S_b c_b)
        const Vec3 moment = sb.q[c] - node.centroid * sb.s[int(c)];
        total[int(c)] += double(l.w[0]) * sb.s[int(c)] + dot(w, moment);
      } else {
        total[int(c)] += dot(w, sb.p[c]);
      }
    }
  }
  return total;
}

void Hierarchy::gather(const std::vector<Rgb>& r, std::vector<Rgb>& g) const {
  const std::vector<Sums> sums = node_sums(r);
  const int n = int(links.size());
  tbb::parallel_for(0, n, [&](int i) {
    g[std::size_t(i)] = row_value(links[std::size_t(i)], entries[std::size_t(i)], r, sums);
  });
}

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
    // little at every level, which measured about twice the links per
    // point at 15k elements).
    double spheres = 0, corners = 0;
    for (const Hierarchy::Node* c : {&a, &b})
      spheres = std::max(spheres, length(c->centroid - node.centroid) + c->radius);
    for (int k = 0; k < 8; ++k) {
      const Vec3 corner{(k & 1) ? node.box.hi.x : node.box.lo.x, (k & 2) ? node.box.hi.y : node.box.lo.y,
                        (k & 4) ? node.box.hi.z : node.box.lo.z};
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

// One collocation point's walk of the hierarchy.
struct Receiver {
  Vec3 x, n;
  int face = -1;
};

// What the walk decides for a node.
enum class Visit { kSkip, kLink, kNear, kOpen };

// Faces that hid a node from the current point, most recent first: the
// nodes behind one wall are tried against it before a ray looks for
// another occluder.
constexpr int kOccluderCache = 4;

// Nodes of at least this many elements look for an occluder with a ray of
// their own. (Measured on the generated 1,000-face office, constant
// elements at max-edge 1: matrix rays 203 M without the test, 130 M with a
// ray for every inner node, 117 M from 16 elements, 118 M from 64, which
// spends the fewest closest-hit rays and took the least time.)
constexpr int kRayTestElements = 64;

class Walker {
 public:
  Walker(const scene::Scene& s, const Hierarchy& h, const raytrace::RayScene& rays, double tolerance,
         const std::vector<float>* reach)
      : scene(s),
        h(h),
        rays(rays),
        tolerance(tolerance),
        reach(reach),
        slack(1e-9 * s.diameter()),
        margin(4 * rays.epsilon()) {}

  // Calls link(b) for the nodes kept as links and near(e) for the elements
  // integrated exactly, in a fixed order. Nodes that one face hides whole
  // from the point (box_hidden_by_polygon) are dropped with their subtree:
  // every shadow ray to them would be blocked, so they would add nothing.
  // Counts the nodes dropped so and the rays that looked for occluders.
  struct Counts {
    std::uint64_t hidden = 0, rays = 0;
  };
  // The largest ratio of radius to distance at which node b is linked: the
  // tolerance, widened for nodes whose light is faint (contribution_scale).
  double ratio(int b) const { return reach ? tolerance * double((*reach)[std::size_t(b)]) : tolerance; }

  template <class OnLink, class OnNear>
  Counts walk(const Receiver& r, OnLink&& link, OnNear&& near) const {
    std::vector<int> stack{0};
    std::array<int, kOccluderCache> occluders;
    occluders.fill(-1);
    Counts counts;
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      const Hierarchy::Node& node = h.nodes[std::size_t(b)];
      const Visit visit = classify(r, node, b);
      if (visit != Visit::kSkip && is_hidden(r, node, occluders, counts.rays)) {
        ++counts.hidden;
        continue;
      }
      switch (visit) {
        case Visit::kSkip:
          break;
        case Visit::kLink:
          if (!link(b)) {  // refused: partly visible and still large
            stack.push_back(node.child[1]);
            stack.push_back(node.child[0]);
          }
          break;
        case Visit::kNear:
          near(h.order[std::size_t(node.begin)]);
          break;
        case Visit::kOpen:
          stack.push_back(node.child[1]);
          stack.push_back(node.child[0]);
          break;
      }
    }
    return counts;
  }

 private:
  // Is the node's box hidden whole from r by one face? The faces that hid
  // earlier nodes are tried first, then the face a ray from r towards the
  // box's centre hits first (if it is not the node's own).
  bool is_hidden(const Receiver& r, const Hierarchy::Node& node,
                 std::array<int, kOccluderCache>& occluders, std::uint64_t& rays_used) const {
    auto hides = [&](int f) {
      const scene::Face& face = scene.faces[std::size_t(f)];
      return box_hidden_by_polygon(r.x, node.box, face.frame, face.local, margin);
    };
    for (int k = 0; k < kOccluderCache && occluders[std::size_t(k)] >= 0; ++k) {
      if (!hides(occluders[std::size_t(k)])) continue;
      std::rotate(occluders.begin(), occluders.begin() + k, occluders.begin() + k + 1);
      return true;
    }
    // A small node costs few rays of its own, not many more than looking
    // for its occluder would: only the faces already found are tried on it.
    if (node.end - node.begin < kRayTestElements) return false;
    const Vec3 centre = (node.box.lo + node.box.hi) * 0.5;
    const Vec3 d = centre - r.x;
    const double dist = length(d);
    if (!(dist > 2 * margin)) return false;
    const Vec3 dir = d / dist;
    ++rays_used;
    const raytrace::Hit hit = rays.intersect(r.x + dir * margin, dir, dist);
    if (!hit.found || hit.face == r.face || !hides(hit.face)) return false;
    std::rotate(occluders.begin(), occluders.end() - 1, occluders.end());
    occluders[0] = hit.face;
    return true;
  }

  Visit classify(const Receiver& r, const Hierarchy::Node& node, int b) const {
    if (r.face >= 0 && node.face == r.face) return Visit::kSkip;  // coplanar: no exchange
    // The box's extent along the receiver's normal, relative to its plane.
    const Vec3 centre = (node.box.lo + node.box.hi) * 0.5, half = node.box.diagonal() * 0.5;
    const double mid = dot(r.n, centre - r.x);
    const double spread = std::abs(r.n.x) * half.x + std::abs(r.n.y) * half.y + std::abs(r.n.z) * half.z;
    if (mid + spread <= slack) return Visit::kSkip;  // all behind the receiver's plane
    // Is the receiver in front of every element of the node?
    const Vec3 to_x = r.x - node.centroid;
    const double distance = length(to_x);
    bool facing;
    if (node.face >= 0) {
      const scene::Face& f = scene.faces[std::size_t(node.face)];
      const double side = dot(f.normal, r.x - f.vertices[0]);
      if (side <= slack) return Visit::kSkip;  // behind the node's plane
      facing = true;
    } else if (distance > node.radius) {
      // The angle a between the cone's axis and the direction to x against
      // theta = half-angle + the node's angular radius s seen from x: all
      // elements face away if a >= pi/2 + theta, all face x if
      // a < pi/2 - theta. Compared as cosines (cos a = axis . u), with
      // sin theta and cos theta from the node's stored sine and cosine of its
      // half-angle and sin s = radius / distance: no inverse trigonometry.
      const double sin_s = std::min(1.0, node.radius / distance);
      const double cos_s = std::sqrt(std::max(0.0, 1 - sin_s * sin_s));
      const double sin_t = node.sin_half * cos_s + node.cos_half * sin_s;
      const double cos_t = node.cos_half * cos_s - node.sin_half * sin_s;
      const double cos_a = dot(node.axis, to_x) / distance;
      const bool acute = cos_t >= 0 && sin_t >= 0;  // theta <= pi/2
      if (acute && cos_a <= -sin_t) return Visit::kSkip;
      facing = acute && cos_t > 0 && cos_a > sin_t;
    } else {
      facing = false;
    }
    if (node.child[0] < 0) return Visit::kNear;
    if (facing && mid - spread >= -slack && node.radius <= ratio(b) * distance) return Visit::kLink;
    return Visit::kOpen;
  }

  const scene::Scene& scene;
  const Hierarchy& h;
  const raytrace::RayScene& rays;
  double tolerance;
  const std::vector<float>* reach;  // per node, null: 1 everywhere
  double slack, margin;
};

// A link whose shadow rays are neither all blocked nor all free is refused
// (its node opened) while the node's radius exceeds this fraction of the
// link tolerance times its distance: one visible fraction for a partly
// hidden node ignores how the hidden part's radiosity differs from the rest.
// (Measured on the Cornell box at link tolerance 0.25 against the dense
// transport: 0.43% L2 without the refusal, 0.21% at 0.5, 0.24% at 0.25 for
// 11% more rays.)
constexpr double kPartialRatio = 0.5;

// A link found partly visible (and kept) traces this many times its rays
// again. Measured on the furnace with a block (discontinuity mesh, max-edge
// 1/3), the worst DOF's deviation from B = 2: linear 0.202% without, under
// the 0.2% bound with; quadratic 0.230% without, 0.242% with (ray noise of
// the P2 estimator: its test runs 64 rays per pair, where both transports
// are at 0.034%).
constexpr int kPartialRays = 4;

// Contribution-weighted refinement (Hanrahan, Salzman and Aupperle 1991
// refine a link by its factor times its source's radiosity, "BF", not by
// its size alone). Before the operator is built the direct term is known at
// every collocation point, so each element's reflected radiosity can be
// estimated as
//     R^_e = max over channels of rho_e (max of H_direct over its points + H_amb),
// H_amb the ambient irradiance of the classic estimate (Cohen, Chen, Wallace
// and Greenberg 1988): the area mean of rho H_direct, times 1 / (1 - mean
// rho) for the bounces after it. A node's R^ is its elements' largest, and
// R_ref is the area mean of R^_e over the scene. A link's error grows as its
// factor F ~ (r/D)^2 times R^ times the first-order remainder (r/D)^2, so a
// node whose light is faint (R^_b < R_ref) keeps the error of a node of
// R_ref at ratio tolerance if it is linked at
//     r / D <= tolerance (R_ref / R^_b)^(1/4),
// widened at most kMaxReach times (a node as bright as R_ref or brighter is
// linked exactly as before). Its shadow rays follow its share of the light
// the same way: the strata of factor f become those of f min(1, R^/R_ref),
// and a near-field element whose weighted share is under one ray traces one.
// The estimate only steers where the work goes: every value stays the
// estimator it was (exact factors, unbiased visibility). The widening is
// detail::faint_node_reach, at most detail::kMaxReach.

struct ContributionScale {
  std::vector<float> reach;           // per node: factor >= 1 on the tolerance
  std::vector<float> node_weight;     // per node: min(1, R^_b / R_ref)
  std::vector<float> element_weight;  // per element: min(1, R^_e / R_ref)
};

ContributionScale contribution_scale(const scene::Scene& s, const mesh::Mesh& mesh, const Hierarchy& h,
                                     const std::vector<Rgb>& direct) {
  const std::size_t elements = h.element_area.size();
  const std::size_t per = std::size_t(h.per_element);
  std::vector<Rgb> peak(elements);
  Rgb reflected, reflectance;
  double area = 0;
  for (std::size_t e = 0; e < elements; ++e) {
    Rgb mean;
    for (std::size_t k = 0; k < per; ++k) {
      const Rgb& d = direct[std::size_t(h.element_unknowns[e * per + k])];
      mean += d * (1.0 / double(per));
      for (int c = 0; c < 3; ++c) peak[e][c] = std::max(peak[e][c], d[c]);
    }
    const Rgb& rho = s.material_of(mesh.elements[e].face).reflectance;
    reflected += rho * mean * h.element_area[e];
    reflectance += rho * h.element_area[e];
    area += h.element_area[e];
  }
  Rgb ambient;
  for (int c = 0; c < 3; ++c)
    ambient[c] = area > 0 ? reflected[c] / area / std::max(1e-3, 1 - reflectance[c] / area) : 0.0;
  std::vector<double> bright(elements);
  double ref = 0;
  for (std::size_t e = 0; e < elements; ++e) {
    const Rgb& rho = s.material_of(mesh.elements[e].face).reflectance;
    bright[e] = (rho * (peak[e] + ambient)).max_component();
    ref += bright[e] * h.element_area[e];
  }
  ref = area > 0 ? ref / area : 0.0;
  ContributionScale out;
  out.element_weight.resize(elements, 1.0f);
  out.node_weight.resize(h.nodes.size(), 1.0f);
  out.reach.resize(h.nodes.size(), 1.0f);
  if (!(ref > 0)) return out;  // no light reflected anywhere: nothing to weigh
  std::vector<double> node_bright(h.nodes.size(), 0.0);
  for (std::size_t b = h.nodes.size(); b-- > 0;) {
    const Hierarchy::Node& node = h.nodes[b];
    node_bright[b] = node.child[0] < 0 ? bright[std::size_t(h.order[std::size_t(node.begin)])]
                                       : std::max(node_bright[std::size_t(node.child[0])],
                                                  node_bright[std::size_t(node.child[1])]);
    const double ratio = node_bright[b] / ref;
    out.node_weight[b] = float(std::min(1.0, ratio));
    out.reach[b] = float(detail::faint_node_reach(ratio));
  }
  for (std::size_t e = 0; e < elements; ++e) out.element_weight[e] = float(std::min(1.0, bright[e] / ref));
  return out;
}

// The strata of a pair of unoccluded factor f whose share of the light is
// weighted by w <= 1: adaptive_strata(f w), and for constant elements one
// ray (a single stratum) where the weighted share would not earn one (1024
// rays per unit of weighted factor, adaptive_strata's rate). Linear and
// quadratic elements keep at least 2 x 2: their 3 or 6 node moments from
// one ray measured 0.209% from dense on the Cornell box (P2, max-edge
// 0.07) against 0.124% before the weighting.
int weighted_strata(double f, double w, int per_element) {
  if (per_element == 1 && 1024 * f * w <= 1) return 1;
  return adaptive_strata(f * w);
}

// Up to this many faces the near field skips rays between face pairs that
// nothing can occlude (face_pairs_maybe_occluded, cubic in the faces).
constexpr std::size_t kOcclusionTableFaces = 512;

}  // namespace

namespace {
// The hierarchy over the mesh's elements (its tree only if `with_tree`):
// what the operator and the gathers at other points walk.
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

// Builds the links and near entries of one receiver point: a row of the
// operator, or the gather at any other point (PointGather). Returns the
// rays it traced and the nodes it found hidden. A function of the point
// and `i` alone (its seeds are the row's and the pairs'), so a row built
// twice comes out the same.
class RowBuilder {
 public:
  RowBuilder(const scene::Scene& s, const mesh::Mesh& mesh, const Hierarchy& h,
             const raytrace::RayScene& rays, const TransportOptions& o)
      : s(s),
        mesh(mesh),
        h(h),
        rays(rays),
        o(o),
        fixed_strata(detail::fixed_strata(o)),
        // Scenes of few faces: the dense transport's table of face pairs
        // that nothing can come between (no rays for those), so that both
        // integrate the near field identically; it costs faces^3, so larger
        // scenes trace.
        maybe_occluded(s.faces.size() <= kOcclusionTableFaces ? face_pairs_maybe_occluded(s)
                                                              : std::vector<std::uint8_t>{}) {}

  Walker::Counts build(int i, const Receiver& r, const Walker& walker, const ContributionScale* scale,
                       std::vector<Hierarchy::Link>& row_links,
                       std::vector<Hierarchy::Entry>& row_entries) const {
    raytrace::set_ray_thread_flags();
    Rng rng(detail::matrix_row_seed(o.seed, i));
    std::vector<std::pair<std::uint32_t, double>> near;
    std::uint64_t rays_used = 0;
    const Walker::Counts counts = walker.walk(
        r,
        [&](int b) {
          const Hierarchy::Node& node = h.nodes[std::size_t(b)];
          Vec3 d = node.centroid - r.x;
          const double dist2 = length_squared(d);
          d = d / std::sqrt(dist2);
          // The node's unoccluded factor: exact (the contour sum over its
          // boundary, which lies wholly in front of the receiver's plane)
          // for a planar node, to first order otherwise.
          double f_est = 0;
          for (std::uint32_t k = node.edge_begin; k < node.edge_end; ++k)
            f_est += lambert_edge_term(r.x, r.n, mesh.vertices[std::size_t(h.edges[k][0])].position,
                                       mesh.vertices[std::size_t(h.edges[k][1])].position);
          f_est = std::max(0.0, f_est);
          double weight = 0, visible = 0;
          const double base = h.area_prefix[std::size_t(node.begin)];
          // m stratified samples by area over the node's elements.
          auto sample = [&](int m) {
            for (int q = 0; q < m; ++q) {
              const double target = base + (q + rng.uniform()) / m * node.area;
              auto it = std::upper_bound(h.area_prefix.begin() + node.begin + 1,
                                         h.area_prefix.begin() + node.end + 1, target);
              const std::size_t k = std::min<std::size_t>(
                  std::size_t(it - h.area_prefix.begin()) - 1, std::size_t(node.end - 1));
              const int e = h.order[k];
              const mesh::Element& el = mesh.elements[std::size_t(e)];
              const Vec3 y = square_to_triangle(rng.uniform(), rng.uniform(),
                                                mesh.vertices[std::size_t(el.v[0])].position,
                                                mesh.vertices[std::size_t(el.v[1])].position,
                                                mesh.vertices[std::size_t(el.v[2])].position);
              const double w =
                  detail::kernel_weight(r.x, r.n, y, h.element_normal[std::size_t(e)]);
              ++rays_used;
              if (w == 0) continue;
              weight += w;
              if (!rays.occluded(r.x, y, r.face, el.face)) visible += w;
            }
          };
          const int strata =
              fixed_strata ? fixed_strata
                           : adaptive_strata(scale ? f_est * double(scale->node_weight[std::size_t(b)]) : f_est);
          sample(strata * strata);
          double v = weight > 0 ? visible / weight : 0.0;
          // Refused before any more rays are spent on it: its children
          // trace their own.
          if (v > 0 && v < 1 && node.radius > kPartialRatio * walker.ratio(b) * std::sqrt(dist2))
            return false;
          if (v > 0 && v < 1 && !fixed_strata) {
            // Partly hidden: kPartialRays times the rays, so that a link
            // of few rays does not carry a coarse fraction of a whole node.
            sample(kPartialRays * strata * strata);
            v = weight > 0 ? visible / weight : 0.0;
          }
          if (v == 0) return true;
          Hierarchy::Link link{std::uint32_t(b), {0, 0, 0, 0}};
          if (node.face >= 0) {
            // A planar node (normal m): the kernel g(y) = (n . u)(-m . u) /
            // (pi |u|^4), u = y - x, and its gradient at the centroid, so
            // that g S + grad g . M is exact to first order in the node's
            // size whatever the variation of R over it.
            const Vec3 u = node.centroid - r.x;
            const Vec3& m = h.element_normal[std::size_t(h.order[std::size_t(node.begin)])];
            const double a = dot(r.n, u), bb = -dot(m, u), q = length_squared(u);
            const Vec3 grad = (r.n * bb - m * a) / (kPi * q * q) - u * (4 * a * bb / (kPi * q * q * q));
            link.w[0] = float(v * f_est / node.area);
            link.w[1] = float(v * grad.x);
            link.w[2] = float(v * grad.y);
            link.w[3] = float(v * grad.z);
          } else {
            // The exact factor F shared among the node's faces as their
            // projected areas towards x: v F (-d . P) / (-d . A).
            const double projected = -dot(d, node.vector_area);
            if (!(projected > 0)) return false;
            const Vec3 w = d * (-v * f_est / projected);
            link.w[1] = float(w.x);
            link.w[2] = float(w.y);
            link.w[3] = float(w.z);
          }
          row_links.push_back(link);
          return true;
        },
        [&](int e) {
          const mesh::Element& el = mesh.elements[std::size_t(e)];
          const std::array<Vec3, 3> tri{mesh.vertices[std::size_t(el.v[0])].position,
                                        mesh.vertices[std::size_t(el.v[1])].position,
                                        mesh.vertices[std::size_t(el.v[2])].position};
          const double f = point_polygon_form_factor(r.x, r.n, {tri[0], tri[1], tri[2]});
          if (f <= 0) return;
          int strata = 0;
          if (maybe_occluded.empty() || r.face < 0 ||
              maybe_occluded[std::size_t(r.face) * s.faces.size() + std::size_t(el.face)]) {
            strata = fixed_strata ? fixed_strata
                     : scale        ? weighted_strata(f, double(scale->element_weight[std::size_t(e)]), h.per_element)
                                    : adaptive_strata(f);
            rays_used += std::uint64_t(strata) * std::uint64_t(strata);
          }
          const std::array<double, 6> m = detail::occluded_element_values(
              rays, r.x, r.n, r.face, tri, h.element_normal[std::size_t(e)], el.face, f,
              h.per_element, strata, o.seed, i, std::size_t(e));
          for (int c = 0; c < h.per_element; ++c)
            near.push_back({std::uint32_t(h.element_unknowns[std::size_t(e) * std::size_t(h.per_element) +
                                                               std::size_t(c)]),
                            m[std::size_t(c)]});
        });
    std::sort(near.begin(), near.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t k = 0; k < near.size();) {
      double sum = 0;
      std::size_t j = k;
      for (; j < near.size() && near[j].first == near[k].first; ++j) sum += near[j].second;
      if (sum != 0) row_entries.push_back({near[k].first, float(sum)});
      k = j;
    }
    row_entries.shrink_to_fit();
    row_links.shrink_to_fit();
    return Walker::Counts{counts.hidden, rays_used + counts.rays};
  }

 private:
  const scene::Scene& s;
  const mesh::Mesh& mesh;
  const Hierarchy& h;
  const raytrace::RayScene& rays;
  const TransportOptions& o;
  int fixed_strata;
  std::vector<std::uint8_t> maybe_occluded;
};

}  // namespace

Transport compute_hierarchical_transport(const scene::Scene& s, const mesh::Mesh& mesh,
                                         const basis::Dofs* dofs, const raytrace::RayScene& rays,
                                         const TransportOptions& o) {
  using clock = std::chrono::steady_clock;
  Transport t;
  const std::size_t elements = mesh.elements.size();
  detail::CollocationPoints points;
  if (dofs) {
    points = {dofs->point, dofs->face};
  } else {
    for (const mesh::Element& el : mesh.elements) {
      points.point.push_back(el.centroid);
      points.face.push_back(el.face);
    }
  }
  t.n = int(points.point.size());
  const int n = t.n;
  if (!(o.link_tolerance > 0) || !(o.link_tolerance < 1))
    throw InputError("--link-tolerance", "must lie strictly between 0 and 1");

  auto h = build_hierarchy(s, mesh, dofs, !o.direct_only);

  // Memory of the tree, known before it is built, and per row.
  const double node_bytes = double(2 * elements) * (sizeof(Hierarchy::Node) + 3 * sizeof(Vec3));
  const double per_row_bytes = 2 * sizeof(std::vector<int>) + sizeof(Rgb) * 4;

  const Walker walker(s, *h, rays, o.link_tolerance, nullptr);
  auto receiver = [&](int i) {
    const int face = points.face[std::size_t(i)];
    return Receiver{points.point[std::size_t(i)], s.faces[std::size_t(face)].normal, face};
  };

  if (o.direct_only || elements == 0 || n == 0) {
    detail::compute_direct_term(s, rays, o, points, t);
    return t;
  }

  const RowBuilder rows(s, mesh, *h, rays, o);
  auto build_row = [&](int i, const Walker& walker, const ContributionScale* scale,
                       std::vector<Hierarchy::Link>& row_links, std::vector<Hierarchy::Entry>& row_entries) {
    return rows.build(i, receiver(i), walker, scale, row_links, row_entries);
  };

  // Memory: the tree's is known; that of the links and entries is
  // extrapolated from 256 rows spread over the unknowns, built for real
  // (rays and all: counting candidates without rays overestimated the
  // offices' links sixfold, most of them in other rooms and fully hidden).
  {
    const int samples = std::min(n, 256);
    std::vector<std::size_t> sample_links(static_cast<std::size_t>(samples), 0);
    std::vector<std::size_t> sample_entries(static_cast<std::size_t>(samples), 0);
    tbb::parallel_for(0, samples, [&](int k) {
      std::vector<Hierarchy::Link> l;
      std::vector<Hierarchy::Entry> e;
      build_row(int((long long)(k) * n / samples), walker, nullptr, l, e);
      sample_links[std::size_t(k)] = l.size();
      sample_entries[std::size_t(k)] = e.size();
    });
    double links = 0, entries = 0;
    for (int k = 0; k < samples; ++k) {
      links += double(sample_links[std::size_t(k)]);
      entries += double(sample_entries[std::size_t(k)]);
    }
    const double estimate = node_bytes + double(n) * per_row_bytes +
                            double(n) / samples *
                                (links * sizeof(Hierarchy::Link) + entries * sizeof(Hierarchy::Entry));
    t.hierarchy_stats.estimated_bytes = std::size_t(estimate);
    const double limit = memory_limit(o);
    if (estimate > limit) {
      char msg[512];
      std::snprintf(msg, sizeof msg,
                    "the hierarchical transport of %d unknowns would take about %.2f GB, over the "
                    "limit of %.2f GB; a coarser mesh (--max-edge) or a larger --link-tolerance "
                    "(now %g) would take less",
                    n, estimate / 1e9, limit / 1e9, o.link_tolerance);
      throw InputError("--memory-limit", msg);
    }
  }

  detail::compute_direct_term(s, rays, o, points, t);
  auto t0 = clock::now();
  const ContributionScale scale = o.contribution_weighted
                                      ? contribution_scale(s, mesh, *h, t.direct)
                                      : ContributionScale{};
  const ContributionScale* weights = o.contribution_weighted ? &scale : nullptr;
  const Walker weighted(s, *h, rays, o.link_tolerance, weights ? &weights->reach : nullptr);
  h->links.resize(std::size_t(n));
  h->entries.resize(std::size_t(n));
  std::vector<Walker::Counts> used(static_cast<std::size_t>(n));
  {
    Progress progress("links", std::size_t(n));
    tbb::parallel_for(0, n, [&](int i) {
      used[std::size_t(i)] =
          build_row(i, weighted, weights, h->links[std::size_t(i)], h->entries[std::size_t(i)]);
      progress.advance();
    });
  }
  HierarchyStats& st = t.hierarchy_stats;
  for (const Walker::Counts& u : used) {
    t.matrix_rays += u.rays;
    st.hidden_nodes += u.hidden;
  }
  st.nodes = h->nodes.size();
  for (const auto& node : h->nodes) st.face_nodes += node.face >= 0;
  for (int i = 0; i < n; ++i) {
    st.links += h->links[std::size_t(i)].size();
    st.near_entries += h->entries[std::size_t(i)].size();
  }
  st.bytes = std::size_t(node_bytes + double(n) * per_row_bytes +
                         double(st.links) * sizeof(Hierarchy::Link) +
                         double(st.near_entries) * sizeof(Hierarchy::Entry) +
                         double(elements) * (sizeof(int) * (1 + h->per_element) + sizeof(double) +
                                             sizeof(Vec3) + sizeof(double)));
  st.seconds_links = std::chrono::duration<double>(clock::now() - t0).count();
  t.seconds_matrix = st.seconds_links;
  t.hierarchy = std::move(h);
  return t;
}

struct PointGather::Impl {
  Impl(const scene::Scene& s, const mesh::Mesh& mesh, const basis::Dofs* dofs,
       const raytrace::RayScene& rays, const TransportOptions& o, const std::vector<Rgb>& reflected)
      : options(o),
        hierarchy(build_hierarchy(s, mesh, dofs, !mesh.elements.empty())),
        walker(s, *hierarchy, rays, o.link_tolerance, nullptr),
        rows(s, mesh, *hierarchy, rays, options),
        reflected(reflected),
        sums(hierarchy->node_sums(reflected)) {}
  TransportOptions options;  // the rows keep a reference
  std::shared_ptr<Hierarchy> hierarchy;
  Walker walker;
  RowBuilder rows;
  const std::vector<Rgb>& reflected;
  std::vector<Hierarchy::Sums> sums;
};

PointGather::PointGather(const scene::Scene& scene, const mesh::Mesh& mesh, const basis::Dofs* dofs,
                         const raytrace::RayScene& rays, const TransportOptions& options,
                         const std::vector<Rgb>& reflected) {
  if (!(options.link_tolerance > 0) || !(options.link_tolerance < 1))
    throw InputError("--link-tolerance", "must lie strictly between 0 and 1");
  impl = std::make_unique<Impl>(scene, mesh, dofs, rays, options, reflected);
}
PointGather::~PointGather() = default;

Rgb PointGather::gather(const Vec3& x, const Vec3& n, int face, std::uint64_t row) const {
  if (impl->hierarchy->nodes.empty()) return {};
  std::vector<Hierarchy::Link> links;
  std::vector<Hierarchy::Entry> entries;
  impl->rows.build(int(row), Receiver{x, n, face}, impl->walker, nullptr, links, entries);
  return impl->hierarchy->row_value(links, entries, impl->reflected, impl->sums);
}

namespace detail {
double faint_node_reach(double ratio) {
  return ratio > 0 ? std::clamp(std::pow(ratio, -0.25), 1.0, kMaxReach) : kMaxReach;
}
}  // namespace detail

}  // namespace penumbra::transport
