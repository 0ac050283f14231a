// A point's walk of the hierarchy and the row it builds
// (hierarchical_internal.h: Walker, RowBuilder), and the contribution
// weights that steer the walk by each node's share of the light.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "geometry/lambert.h"
#include "geometry/sampling.h"
#include "transport/hierarchical_internal.h"
#include "transport/higher_order_transport.h"
#include "transport/kernel_internal.h"

namespace penumbra::transport::detail {

namespace {

// A link whose shadow rays are neither all blocked nor all free is refused
// (its node opened) while the node's radius exceeds this fraction of the
// link tolerance times its distance: one visible fraction for a partly
// hidden node ignores how the hidden part's radiosity differs from the rest.
// Measured against the dense transport on the Cornell box, the refusal
// halves the error, and a smaller ratio buys nothing for more rays
// (docs/tolerances.md, "Unknowns and transport").
constexpr double kPartialRatio = 0.5;

// A link found partly visible (and kept) traces this many times its rays
// again: it brings linear elements on the furnace with a block under the
// test's bound on the worst DOF's deviation from B = 2; quadratic ones
// gain nothing there, their deviation being the P2 estimator's ray noise
// (docs/tolerances.md, "Unknowns and transport").
constexpr int kPartialRays = 4;

// The strata of a pair of unoccluded factor f whose share of the light is
// weighted by w <= 1: adaptive_strata(f w), and for constant elements one
// ray (a single stratum) where the weighted share would not earn one (1024
// rays per unit of weighted factor, adaptive_strata's rate). Linear and
// quadratic elements keep at least 2 x 2: their 3 or 6 node moments from
// one ray measured farther from dense on the Cornell box than before the
// weighting (docs/PERFORMANCE.md, "Smaller choices of the walk").
int weighted_strata(double f, double w, int per_element) {
  if (per_element == 1 && 1024 * f * w <= 1) return 1;
  return adaptive_strata(f * w);
}

// Up to this many faces the near field skips rays between face pairs that
// nothing can occlude (face_pairs_maybe_occluded, cubic in the faces).
constexpr std::size_t kOcclusionTableFaces = 512;

}  // namespace

double faint_node_reach(double ratio) {
  return ratio > 0 ? std::clamp(std::pow(ratio, -0.25), 1.0, kMaxReach) : kMaxReach;
}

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

RowBuilder::RowBuilder(const scene::Scene& s, const mesh::Mesh& mesh, const Hierarchy& h,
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

double RowBuilder::node_factor(const Vec3& x, const Vec3& n, const Hierarchy::Node& node) const {
  // Exact for a planar node (the contour sum over its boundary, which lies
  // wholly in front of the receiver's plane), to first order otherwise.
  double f = 0;
  for (std::uint32_t k = node.edge_begin; k < node.edge_end; ++k)
    f += lambert_edge_term(x, n, mesh.vertices[std::size_t(h.edges[k][0])].position,
                           mesh.vertices[std::size_t(h.edges[k][1])].position);
  return std::max(0.0, f);
}

Vec3 RowBuilder::sample_node(const Hierarchy::Node& node, int q, int m, Rng& rng, int& element) const {
  const double target = h.area_prefix[std::size_t(node.begin)] + (q + rng.uniform()) / m * node.area;
  auto it = std::upper_bound(h.area_prefix.begin() + node.begin + 1, h.area_prefix.begin() + node.end + 1,
                             target);
  const std::size_t k =
      std::min<std::size_t>(std::size_t(it - h.area_prefix.begin()) - 1, std::size_t(node.end - 1));
  element = h.order[k];
  const mesh::Element& el = mesh.elements[std::size_t(element)];
  return square_to_triangle(rng.uniform(), rng.uniform(), mesh.vertices[std::size_t(el.v[0])].position,
                            mesh.vertices[std::size_t(el.v[1])].position,
                            mesh.vertices[std::size_t(el.v[2])].position);
}

bool RowBuilder::make_link(const Receiver& r, int b, double v, double f_est, Hierarchy::Link& link) const {
  const Hierarchy::Node& node = h.nodes[std::size_t(b)];
  link = Hierarchy::Link{std::uint32_t(b), {0, 0, 0, 0}};
  if (node.face >= 0) {
    // A planar node (normal m): the kernel g(y) = (n . u)(-m . u) /
    // (pi |u|^4), u = y - x, and its gradient at the centroid, so that
    // g S + grad g . M is exact to first order in the node's size whatever
    // the variation of R over it.
    const Vec3 u = node.centroid - r.x;
    const Vec3& m = h.element_normal[std::size_t(h.order[std::size_t(node.begin)])];
    const double a = dot(r.n, u), bb = -dot(m, u), q = length_squared(u);
    const Vec3 grad = (r.n * bb - m * a) / (kPi * q * q) - u * (4 * a * bb / (kPi * q * q * q));
    link.w[0] = float(v * f_est / node.area);
    link.w[1] = float(v * grad.x);
    link.w[2] = float(v * grad.y);
    link.w[3] = float(v * grad.z);
    return true;
  }
  // The exact factor F shared among the node's faces as their projected
  // areas towards x: v F (-d . P) / (-d . A).
  const Vec3 d = normalize(node.centroid - r.x);
  const double projected = -dot(d, node.vector_area);
  if (!(projected > 0)) return false;
  const Vec3 w = d * (-v * f_est / projected);
  link.w[1] = float(w.x);
  link.w[2] = float(w.y);
  link.w[3] = float(w.z);
  return true;
}

void RowBuilder::add_near(int i, const Receiver& r, int e, const ContributionScale* scale,
                          std::vector<std::pair<std::uint32_t, double>>& near,
                          std::uint64_t& rays_used) const {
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
             : scale      ? weighted_strata(f, double(scale->element_weight[std::size_t(e)]), h.per_element)
                          : adaptive_strata(f);
    rays_used += std::uint64_t(strata) * std::uint64_t(strata);
  }
  const std::array<double, 6> m =
      detail::occluded_element_values(rays, r.x, r.n, r.face, tri, h.element_normal[std::size_t(e)], el.face, f,
                                      h.per_element, strata, o.seed, i, std::size_t(e));
  for (int c = 0; c < h.per_element; ++c)
    near.push_back(
        {std::uint32_t(h.element_unknowns[std::size_t(e) * std::size_t(h.per_element) + std::size_t(c)]),
         m[std::size_t(c)]});
}

Walker::Counts RowBuilder::build(int i, const Receiver& r, const Walker& walker,
                                 const ContributionScale* scale,
                                 std::vector<Hierarchy::Link>& row_links,
                                 std::vector<Hierarchy::Entry>& row_entries,
                                 const GroupWalk* group) const {
  raytrace::set_ray_thread_flags();
  Rng rng(detail::matrix_row_seed(o.seed, i));
  std::vector<std::pair<std::uint32_t, double>> near;
  std::uint64_t rays_used = 0;
  // The links its group found wholly visible from all of its points: the
  // point's own exact factor, no rays.
  if (group) {
    for (int b : group->links) {
      Hierarchy::Link link;
      if (make_link(r, b, 1.0, node_factor(r.x, r.n, h.nodes[std::size_t(b)]), link)) row_links.push_back(link);
    }
  }
  const Walker::Counts counts = walker.walk(
      r, group ? &group->start : nullptr, group ? &group->occluders : nullptr,
      [&](int b) {
        const Hierarchy::Node& node = h.nodes[std::size_t(b)];
        const double dist = length(node.centroid - r.x);
        const double f_est = node_factor(r.x, r.n, node);
        double weight = 0, visible = 0;
        // m stratified samples by area over the node's elements.
        auto sample = [&](int m) {
          detail::ShadowSamples& samples = detail::ShadowSamples::for_this_thread();
          for (int q = 0; q < m; ++q) {
            int e = 0;
            const Vec3 y = sample_node(node, q, m, rng, e);
            const double w = detail::kernel_weight(r.x, r.n, y, h.element_normal[std::size_t(e)]);
            ++rays_used;
            if (w == 0) continue;
            weight += w;
            samples.add(y, w, mesh.elements[std::size_t(e)].face);
          }
          samples.add_visible(rays, r.x, r.face, visible);
        };
        const int strata =
            fixed_strata ? fixed_strata
                         : adaptive_strata(scale ? f_est * double(scale->node_weight[std::size_t(b)]) : f_est);
        sample(strata * strata);
        double v = weight > 0 ? visible / weight : 0.0;
        // Refused before any more rays are spent on it: its children
        // trace their own.
        if (v > 0 && v < 1 && node.radius > kPartialRatio * walker.ratio(b) * dist) return false;
        if (v > 0 && v < 1 && !fixed_strata) {
          // Partly hidden: kPartialRays times the rays, so that a link
          // of few rays does not carry a coarse fraction of a whole node.
          sample(kPartialRays * strata * strata);
          v = weight > 0 ? visible / weight : 0.0;
        }
        if (v == 0) return true;
        Hierarchy::Link link;
        if (!make_link(r, b, v, f_est, link)) return false;
        row_links.push_back(link);
        return true;
      },
      [&](int e) { add_near(i, r, e, scale, near, rays_used); });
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

}  // namespace penumbra::transport::detail
