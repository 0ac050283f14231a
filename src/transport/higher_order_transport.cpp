#include "transport/higher_order_transport.h"

#include <cmath>

#include "basis/basis.h"
#include "geometry/lambert.h"
#include "geometry/polygon.h"
#include "geometry/sampling.h"
#include "transport/kernel_internal.h"
#include "util/check.h"

namespace penumbra::transport {

namespace {

using Bary = std::array<double, 3>;
using NodeValues = std::array<double, kMaxNodes>;

// Dunavant's degree-5 rule on the triangle, 7 points (D. A. Dunavant, "High
// degree efficient symmetrical Gaussian quadrature rules for the triangle",
// IJNME 21, 1985): the centroid and two orbits of three, weights summing to 1.
struct RulePoint {
  Bary b;
  double w;
};
std::array<RulePoint, 7> make_dunavant7() {
  const double s = std::sqrt(15.0);
  const double b1 = (6 + s) / 21, a1 = 1 - 2 * b1, w1 = (155 + s) / 1200;
  const double b2 = (6 - s) / 21, a2 = 1 - 2 * b2, w2 = (155 - s) / 1200;
  return {{{{1.0 / 3, 1.0 / 3, 1.0 / 3}, 9.0 / 40},
           {{a1, b1, b1}, w1},
           {{b1, a1, b1}, w1},
           {{b1, b1, a1}, w1},
           {{a2, b2, b2}, w2},
           {{b2, a2, b2}, w2},
           {{b2, b2, a2}, w2}}};
}
const std::array<RulePoint, 7> kDunavant7 = make_dunavant7();

// A sub-triangle is integrated by the point rule once its radius (largest
// distance of a corner from its centroid) is at most this fraction of its
// distance from x (a lower bound: centroid distance minus radius). The
// kernel then varies by a bounded factor over it, and the degree-5 rule
// splits its exact factor among the corners to about 1e-5 of each moment
// (measured against polar integration, tests/transport/linear_transport_test.cpp).
constexpr double kMomentSizeRatio = 0.5;

// Room for a depth-first walk that pushes four children per split: three
// waiting siblings per level plus the four newest, plus the pieces of a
// clipped triangle (reserved once, so the walk never reallocates).
constexpr int kStackSize = 3 * kMomentMaxDepth + 8;

struct MomentNode {
  std::array<Vec3, 3> p;
  std::array<Bary, 3> lambda;  // barycentrics of p[k] in the whole triangle
  int depth;
};

// Barycentric coordinates of p (in the plane of (a, b, c)) in that triangle.
Bary barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 normal = cross(b - a, c - a);
  double inv = 1 / dot(normal, normal);
  double la = dot(cross(b - p, c - p), normal) * inv;
  double lb = dot(cross(c - p, a - p), normal) * inv;
  return {la, lb, 1 - la - lb};
}

// True if the node is small enough, seen from x, for the point rule.
bool small_node(const Vec3& x, const std::array<Vec3, 3>& p) {
  Vec3 centre = (p[0] + p[1] + p[2]) / 3;
  double radius = 0;
  for (const Vec3& q : p) radius = std::max(radius, length(q - centre));
  double distance = length(centre - x) - radius;  // lower bound on |y - x| over the node
  return radius <= kMomentSizeRatio * distance;
}

// Values of the element's shape functions at barycentric coordinates l (in
// the whole triangle): the three lambda_k (P1) or basis::quadratic_shape (P2).
void shape_values(int nodes, const Bary& l, NodeValues& phi) {
  if (nodes == 3) {
    for (int k = 0; k < 3; ++k) phi[k] = l[k];
    return;
  }
  phi = basis::quadratic_shape(l);
}

// Adds the node's factor f split among the element's shape functions by
// their kernel-weighted means over the node (7-point rule). The shares sum
// to 1 (the shape functions do); P2 shares may be negative.
void split_factor(const Vec3& x, const Vec3& n, const Vec3& tn, const std::array<Vec3, 3>& p,
                  const std::array<Bary, 3>& lambda, double f, int nodes, NodeValues& out) {
  double weight_sum = 0;
  NodeValues mean{};
  NodeValues phi{};
  for (const RulePoint& q : kDunavant7) {
    Vec3 y = p[0] * q.b[0] + p[1] * q.b[1] + p[2] * q.b[2];
    double w = q.w * detail::kernel_weight(x, n, y, tn);
    if (w == 0) continue;
    weight_sum += w;
    Bary l;
    for (int k = 0; k < 3; ++k)
      l[k] = q.b[0] * lambda[0][k] + q.b[1] * lambda[1][k] + q.b[2] * lambda[2][k];
    shape_values(nodes, l, phi);
    for (int k = 0; k < nodes; ++k) mean[k] += w * phi[k];
  }
  // No rule point weighs (a sliver along x's tangent plane): its centroid.
  Bary centre;
  for (int k = 0; k < 3; ++k) centre[k] = (lambda[0][k] + lambda[1][k] + lambda[2][k]) / 3;
  NodeValues at_centre{};
  shape_values(nodes, centre, at_centre);
  for (int k = 0; k < nodes; ++k) {
    double share = weight_sum > 0 ? mean[k] / weight_sum : at_centre[k];
    out[k] += f * share;
  }
}

const std::array<Bary, 3> kCorners{Bary{1, 0, 0}, Bary{0, 1, 0}, Bary{0, 0, 1}};

// The moments of the `nodes` shape functions (3: P1, 6: P2) of (a, b, c):
// triangle_kernel_moments and triangle_quadratic_kernel_moments.
NodeValues kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& c,
                          const Vec3& tn, double factor, int nodes, MomentStats* stats) {
  NodeValues out{};
  MomentStats local;
  MomentStats& st = stats ? *stats : local;
  st = MomentStats{};
  if (!(factor > 0)) return out;

  // The hot path (most element pairs of a row): a whole triangle above x's
  // tangent plane, small as seen from x: one rule, no allocation.
  const std::array<Vec3, 3> whole{a, b, c};
  bool above = dot(a - x, n) >= 0 && dot(b - x, n) >= 0 && dot(c - x, n) >= 0;
  if (above && small_node(x, whole)) {
    st.nodes = st.leaves = 1;
    split_factor(x, n, tn, whole, kCorners, factor, nodes, out);
    return out;
  }

  std::vector<MomentNode> stack;
  stack.reserve(kStackSize);
  // The kernel is clamped at 0 below x's tangent plane: integrate only the
  // part of the triangle above it (a triangle or a quadrilateral), on which
  // the kernel is smooth, as Lambert's formula does.
  if (above) {
    stack.push_back({whole, kCorners, 0});
  } else {
    std::vector<Vec3> part = clip_polygon({a, b, c}, x, n);
    for (std::size_t k = 1; k + 1 < part.size(); ++k) {
      const Vec3 &p0 = part[0], &p1 = part[k], &p2 = part[k + 1];
      if (length_squared(cross(p1 - p0, p2 - p0)) == 0) continue;  // degenerate bridge
      stack.push_back(
          {{p0, p1, p2},
           {barycentric(p0, a, b, c), barycentric(p1, a, b, c), barycentric(p2, a, b, c)},
           0});
    }
  }

  std::vector<Vec3> tri(3);
  double total = 0;
  while (!stack.empty()) {
    MomentNode node = stack.back();
    stack.pop_back();
    ++st.nodes;
    bool small = small_node(x, node.p);
    bool bound =
        node.depth >= kMomentMaxDepth || st.nodes + int(stack.size()) + 4 > kMomentMaxNodes;
    if (!small && !bound) {
      // Four children at the edge midpoints (the corner ones and the middle one).
      Vec3 m01 = (node.p[0] + node.p[1]) * 0.5, m12 = (node.p[1] + node.p[2]) * 0.5,
           m20 = (node.p[2] + node.p[0]) * 0.5;
      Bary l01, l12, l20;
      for (int k = 0; k < 3; ++k) {
        l01[k] = (node.lambda[0][k] + node.lambda[1][k]) * 0.5;
        l12[k] = (node.lambda[1][k] + node.lambda[2][k]) * 0.5;
        l20[k] = (node.lambda[2][k] + node.lambda[0][k]) * 0.5;
      }
      const int d = node.depth + 1;
      stack.push_back({{node.p[0], m01, m20}, {node.lambda[0], l01, l20}, d});
      stack.push_back({{m01, node.p[1], m12}, {l01, node.lambda[1], l12}, d});
      stack.push_back({{m20, m12, node.p[2]}, {l20, l12, node.lambda[2]}, d});
      stack.push_back({{m01, m12, m20}, {l01, l12, l20}, d});
      continue;
    }
    if (!small) st.bounded = true;
    ++st.leaves;
    st.max_depth = std::max(st.max_depth, node.depth);
    // Each leaf's own closed form (Lambert's formula), so that the leaves
    // add up to the exact total whatever the rule does.
    for (int k = 0; k < 3; ++k) tri[k] = node.p[k];
    double f = point_polygon_form_factor(x, n, tri);
    if (!(f > 0)) continue;
    split_factor(x, n, tn, node.p, node.lambda, f, nodes, out);
    total += f;
  }
  // The leaves' closed forms add up to the triangle's factor up to rounding;
  // scale so that the moments sum to the very value the caller has.
  if (total > 0) {
    double scale = factor / total;
    for (int k = 0; k < nodes; ++k) out[k] *= scale;
  } else if (nodes == 3) {
    out = {factor / 3, factor / 3, factor / 3};
  } else {
    // The means of the P2 shape functions over a triangle.
    out = {0, 0, 0, factor / 3, factor / 3, factor / 3};
  }
  return out;
}

// Kernel-weighted sums over one set of stratified shadow rays on a triangle:
// per shape function (3: P1, 6: P2), sum(w phi_k) and sum(w phi_k V), and
// in all, sum(w) and sum(w V), w the point-to-point kernel.
struct VisibilitySums {
  NodeValues weight{}, visible{};
  double weight_all = 0, visible_all = 0;
};

VisibilitySums sample_visibility(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n,
                                 int face_x, const Vec3& a, const Vec3& b, const Vec3& c,
                                 const Vec3& tn, int face_t, int strata, int nodes, Rng& rng) {
  VisibilitySums sums;
  NodeValues phi{};
  // One sample y (barycentrics lambda, kernel weight w > 0) and its ray.
  auto add = [&](const Vec3& y, const Bary& lambda, double w) {
    shape_values(nodes, lambda, phi);
    bool seen = !rays.occluded(x, y, face_x, face_t);
    sums.weight_all += w;
    if (seen) sums.visible_all += w;
    for (int k = 0; k < nodes; ++k) {
      sums.weight[k] += w * phi[k];
      if (seen) sums.visible[k] += w * phi[k];
    }
  };
  detail::for_each_stratified_sample(strata, a, b, c, rng, [&](double u, double v, const Vec3& y) {
    const double w = detail::kernel_weight(x, n, y, tn);
    if (w == 0) return;
    // The barycentrics of the warped sample (square_to_triangle).
    const double s = std::sqrt(u);
    add(y, Bary{1 - s, s * (1 - v), s * v}, w);
  });
  Vec3 y;
  if (sums.weight_all == 0) {
    const double w = detail::point_in_front(x, n, a, b, c, tn, y);
    if (w > 0) add(y, barycentric(y, a, b, c), w);
  }
  return sums;
}

// The matrix of linear_dofs or quadratic_dofs DOFs: one row per DOF, each
// element adding its node moments to the columns of its nodes' DOFs.
Transport compute_nodal_transport(const scene::Scene& s, const mesh::Mesh& mesh,
                                  const basis::Dofs& dofs, const raytrace::RayScene& rays,
                                  const TransportOptions& o) {
  PENUMBRA_CHECK_EQ(dofs.corner.size(), mesh.elements.size());
  const int nodes = dofs.nodes_per_element();
  Transport t;
  t.n = dofs.count();
  const int n = t.n;

  detail::CollocationPoints points{dofs.point, dofs.face};
  detail::compute_direct_term(s, rays, o, points, t);
  if (o.direct_only) return t;

  detail::compute_matrix(
      s, o, t,
      [&](int i, float* out, const detail::MatrixCulling& culling, std::uint64_t& used) {
        const int face_i = dofs.face[i];
        const Vec3& x = dofs.point[i];
        const Vec3& nx = s.faces[face_i].normal;
        // A row accumulates several elements per DOF: in double, stored as float.
        std::vector<double> row(n, 0.0);
        detail::for_each_seen_element(
            culling, mesh, x, nx, face_i, used,
            [&](std::size_t j, const std::vector<Vec3>& tri, double f, int strata) {
              const mesh::Element& ej = mesh.elements[j];
              const std::array<double, 6> moment = detail::occluded_element_values(
                  rays, x, nx, face_i, {tri[0], tri[1], tri[2]}, s.faces[ej.face].normal, ej.face,
                  f, nodes, strata, o.seed, i, j);
              for (int c = 0; c < nodes; ++c) row[dofs.dof_of(j, c)] += moment[c];
            });
        for (int j = 0; j < n; ++j) out[j] = float(row[j]);
      });
  return t;
}

}  // namespace

std::array<double, 3> triangle_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                              const Vec3& b, const Vec3& c, const Vec3& tn,
                                              MomentStats* stats) {
  return triangle_kernel_moments(x, n, a, b, c, tn, point_polygon_form_factor(x, n, {a, b, c}),
                                 stats);
}

std::array<double, 3> triangle_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                              const Vec3& b, const Vec3& c, const Vec3& tn,
                                              double factor, MomentStats* stats) {
  NodeValues m = kernel_moments(x, n, a, b, c, tn, factor, 3, stats);
  return {m[0], m[1], m[2]};
}

std::array<double, 6> triangle_quadratic_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                                        const Vec3& b, const Vec3& c,
                                                        const Vec3& tn, MomentStats* stats) {
  return triangle_quadratic_kernel_moments(x, n, a, b, c, tn,
                                           point_polygon_form_factor(x, n, {a, b, c}), stats);
}

std::array<double, 6> triangle_quadratic_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                                        const Vec3& b, const Vec3& c,
                                                        const Vec3& tn, double factor,
                                                        MomentStats* stats) {
  return kernel_moments(x, n, a, b, c, tn, factor, 6, stats);
}

std::array<double, 3> corner_visible_fractions(const raytrace::RayScene& rays, const Vec3& x,
                                               const Vec3& n, int face_x, const Vec3& a,
                                               const Vec3& b, const Vec3& c, const Vec3& tn,
                                               int face_t, int strata, Rng& rng) {
  VisibilitySums sums = sample_visibility(rays, x, n, face_x, a, b, c, tn, face_t, strata, 3, rng);
  const NodeValues &weight = sums.weight, &visible = sums.visible;
  double weight_all = weight[0] + weight[1] + weight[2];
  double visible_all = visible[0] + visible[1] + visible[2];
  double overall = weight_all > 0 ? visible_all / weight_all : 0.0;
  Bary out;
  for (int k = 0; k < 3; ++k) out[k] = weight[k] > 0 ? visible[k] / weight[k] : overall;
  return out;
}

std::array<double, 6> occluded_quadratic_moments(const raytrace::RayScene& rays, const Vec3& x,
                                                 const Vec3& n, int face_x, const Vec3& a,
                                                 const Vec3& b, const Vec3& c, const Vec3& tn,
                                                 int face_t, const std::array<double, 6>& moments,
                                                 int strata, Rng& rng) {
  VisibilitySums sums = sample_visibility(rays, x, n, face_x, a, b, c, tn, face_t, strata, 6, rng);
  std::array<double, 6> out{};
  if (!(sums.weight_all > 0)) return out;
  double factor = 0;
  for (double m : moments) factor += m;
  const double seen = sums.visible_all / sums.weight_all;
  for (int k = 0; k < 6; ++k)
    out[k] =
        seen * moments[k] + factor * (sums.visible[k] - seen * sums.weight[k]) / sums.weight_all;
  return out;
}

std::array<double, 6> node_moments(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n,
                                   int face_x, const std::array<Vec3, 3>& tri, const Vec3& tn,
                                   int face_t, double factor, int nodes, int strata, Rng& rng) {
  PENUMBRA_CHECK(nodes == 3 || nodes == 6);
  std::array<double, 6> moment{};
  if (nodes == 3) {
    std::array<double, 3> m =
        triangle_kernel_moments(x, n, tri[0], tri[1], tri[2], tn, factor, nullptr);
    if (strata > 0) {
      std::array<double, 3> seen = corner_visible_fractions(rays, x, n, face_x, tri[0], tri[1],
                                                            tri[2], tn, face_t, strata, rng);
      for (int c = 0; c < 3; ++c) m[c] *= seen[c];
    }
    for (int c = 0; c < 3; ++c) moment[c] = m[c];
    return moment;
  }
  moment = triangle_quadratic_kernel_moments(x, n, tri[0], tri[1], tri[2], tn, factor, nullptr);
  if (strata > 0)
    moment = occluded_quadratic_moments(rays, x, n, face_x, tri[0], tri[1], tri[2], tn, face_t,
                                        moment, strata, rng);
  return moment;
}

Transport compute_linear_transport(const scene::Scene& s, const mesh::Mesh& mesh,
                                   const basis::Dofs& dofs, const raytrace::RayScene& rays,
                                   const TransportOptions& o) {
  PENUMBRA_CHECK(dofs.node.empty());
  return compute_nodal_transport(s, mesh, dofs, rays, o);
}

Transport compute_quadratic_transport(const scene::Scene& s, const mesh::Mesh& mesh,
                                      const basis::Dofs& dofs, const raytrace::RayScene& rays,
                                      const TransportOptions& o) {
  PENUMBRA_CHECK_EQ(dofs.node.size(), mesh.elements.size());
  return compute_nodal_transport(s, mesh, dofs, rays, o);
}

}  // namespace penumbra::transport
