#include "transport/hierarchical.h"

#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "basis/mean_correction.h"
#include "transport/hierarchical_internal.h"
#include "transport/kernel_internal.h"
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

using detail::build_hierarchy;
using detail::contribution_scale;
using detail::ContributionScale;
using detail::Receiver;
using detail::RowBuilder;
using detail::Walker;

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
    throw OptionError("link_tolerance", "must lie strictly between 0 and 1");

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
  std::vector<Receiver> receivers(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) receivers[std::size_t(i)] = receiver(i);

  // Receiver groups (receiver_groups.cpp), of two levels: each row's
  // element, then the groups.
  detail::ReceiverGroups groups;
  groups.group_of_row.assign(std::size_t(n), -1);
  if (o.receiver_groups) {
    std::vector<int> row_element(static_cast<std::size_t>(n), -1);
    if (dofs) {
      for (std::size_t e = 0; e < elements; ++e)
        for (int k = 0; k < h->per_element; ++k) {
          const int i = dofs->dof_of(e, k);
          if (row_element[std::size_t(i)] < 0 && mesh.elements[e].face == points.face[std::size_t(i)])
            row_element[std::size_t(i)] = int(e);
        }
    } else {
      for (int i = 0; i < n; ++i) row_element[std::size_t(i)] = i;
    }
    groups = detail::receiver_groups(s, *h, points.point, points.face, row_element);
  }

  // Memory: the tree's is known; that of the links and entries is
  // extrapolated from 256 rows spread over the unknowns, built for real
  // (rays and all: counting candidates without rays overestimated the
  // offices' links sixfold, most of them in other rooms and fully hidden),
  // each after its group's walk.
  {
    const int samples = std::min(n, 256);
    std::vector<std::size_t> sample_links(static_cast<std::size_t>(samples), 0);
    std::vector<std::size_t> sample_entries(static_cast<std::size_t>(samples), 0);
    tbb::parallel_for(0, samples, [&](int k) {
      std::vector<Hierarchy::Link> l;
      std::vector<Hierarchy::Entry> e;
      const int i = int((long long)(k) * n / samples);
      const int g = groups.group_of_row[std::size_t(i)];
      if (g >= 0) {
        const detail::GroupWalk gw = rows.walk_in_outer(groups, g, receivers, walker, nullptr);
        rows.build(i, receivers[std::size_t(i)], walker, nullptr, l, e, &gw);
      } else {
        rows.build(i, receivers[std::size_t(i)], walker, nullptr, l, e);
      }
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
                    "limit of %.2f GB; a coarser mesh (",
                    n, estimate / 1e9, limit / 1e9);
      char now[64];
      std::snprintf(now, sizeof now, " (now %g) would take less", o.link_tolerance);
      throw OptionError("memory_limit",
                        msg + option("max_edge") + ") or a larger " + option("link_tolerance") + now);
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
  HierarchyStats& st = t.hierarchy_stats;
  {
    Progress progress("links", std::size_t(n));
    // The groups' rows, an outer group's groups after its walk.
    std::vector<std::uint64_t> group_links(groups.inner.size(), 0);
    std::vector<std::uint64_t> group_hidden(groups.outer.size(), 0), group_rays(groups.outer.size(), 0);
    tbb::parallel_for(0, int(groups.outer.size()), [&](int q) {
      const std::optional<detail::GroupWalk> outer = rows.walk_outer(groups, q, receivers, weighted, weights);
      if (outer) {
        group_rays[std::size_t(q)] += outer->rays;
        group_hidden[std::size_t(q)] += outer->hidden;
      }
      for (int g : groups.inner_of[std::size_t(q)]) {
        const detail::ReceiverGroup& group = groups.inner[std::size_t(g)];
        const detail::GroupWalk gw =
            rows.walk_group(group, g, receivers, weighted, weights, outer ? &*outer : nullptr);
        group_rays[std::size_t(q)] += gw.rays;
        group_hidden[std::size_t(q)] += gw.hidden;
        group_links[std::size_t(g)] = gw.links.size();
        for (int i : group.rows) {
          used[std::size_t(i)] = rows.build(i, receivers[std::size_t(i)], weighted, weights,
                                            h->links[std::size_t(i)], h->entries[std::size_t(i)], &gw);
          progress.advance();
        }
      }
    });
    st.receiver_groups = groups.inner.size();
    for (std::uint64_t k : group_links) st.group_links += k;
    for (std::size_t q = 0; q < groups.outer.size(); ++q) {
      t.matrix_rays += group_rays[q];
      st.group_hidden += group_hidden[q];
    }
    // The rows in no group (all of them without groups) walk alone.
    std::vector<int> alone;
    for (int i = 0; i < n; ++i)
      if (groups.group_of_row[std::size_t(i)] < 0) alone.push_back(i);
    tbb::parallel_for(0, int(alone.size()), [&](int k) {
      const int i = alone[std::size_t(k)];
      used[std::size_t(i)] = rows.build(i, receivers[std::size_t(i)], weighted, weights,
                                        h->links[std::size_t(i)], h->entries[std::size_t(i)]);
      progress.advance();
    });
  }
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
       const raytrace::RayScene& rays, const TransportOptions& o, const std::vector<Rgb>& reflected,
       const std::vector<Rgb>* direct)
      : options(o),
        hierarchy(build_hierarchy(s, mesh, dofs, !mesh.elements.empty())),
        scale(direct && !mesh.elements.empty() ? contribution_scale(s, mesh, *hierarchy, *direct)
                                               : ContributionScale{}),
        weighted(direct != nullptr && !mesh.elements.empty()),
        walker(s, *hierarchy, rays, o.link_tolerance, weighted ? &scale.reach : nullptr),
        rows(s, mesh, *hierarchy, rays, options),
        reflected(reflected),
        sums(hierarchy->node_sums(reflected)),
        plane_tolerance(raytrace::RayScene::epsilon_for(s)) {}
  TransportOptions options;  // the rows keep a reference
  std::shared_ptr<Hierarchy> hierarchy;
  ContributionScale scale;
  bool weighted;
  Walker walker;
  RowBuilder rows;
  const std::vector<Rgb>& reflected;
  std::vector<Hierarchy::Sums> sums;
  double plane_tolerance;
};

PointGather::PointGather(const scene::Scene& scene, const mesh::Mesh& mesh, const basis::Dofs* dofs,
                         const raytrace::RayScene& rays, const TransportOptions& options,
                         const std::vector<Rgb>& reflected, const std::vector<Rgb>* direct) {
  if (!(options.link_tolerance > 0) || !(options.link_tolerance < 1))
    throw OptionError("link_tolerance", "must lie strictly between 0 and 1");
  impl = std::make_unique<Impl>(scene, mesh, dofs, rays, options, reflected, direct);
}
PointGather::~PointGather() = default;

Rgb PointGather::gather(const Vec3& x, const Vec3& n, int face, std::uint64_t row,
                        double* distance) const {
  const Hierarchy& h = *impl->hierarchy;
  if (distance) {
    if (h.per_element != 1)
      throw std::logic_error("PointGather: the distance needs constant elements");
    *distance = std::numeric_limits<double>::infinity();
  }
  if (h.nodes.empty()) return {};
  std::vector<Hierarchy::Link> links;
  std::vector<Hierarchy::Entry> entries;
  impl->rows.build(int(row), Receiver{x, n, face}, impl->walker,
                   impl->weighted ? &impl->scale : nullptr, links, entries);
  if (distance) {
    double f_sum = 0, f_over_d = 0;
    auto add = [&](double f, const Vec3& c) {
      const double d = length(c - x);
      if (!(f > 0) || !(d > 0)) return;
      f_sum += f;
      f_over_d += f / d;
    };
    for (const Hierarchy::Entry& en : entries)
      add(double(en.k), h.element_centroid[en.column]);
    for (const Hierarchy::Link& l : links) {
      const Hierarchy::Node& node = h.nodes[l.node];
      // The link's visible factor: v F of its node (hierarchical.h, Link).
      const double f = node.face >= 0
                           ? double(l.w[0]) * node.area
                           : dot(Vec3{l.w[1], l.w[2], l.w[3]}, node.vector_area);
      add(f, node.centroid);
    }
    if (f_over_d > 0) *distance = f_sum / f_over_d;
  }
  return h.row_value(links, entries, impl->reflected, impl->sums);
}

double PointGather::clearance(const Vec3& x, const Vec3& n, int face) const {
  const Hierarchy& h = *impl->hierarchy;
  double best = std::numeric_limits<double>::infinity();
  if (h.nodes.empty()) return best;
  // A box lies in front of x's plane when one of its corners does, by more
  // than the rounding of a point on a plane (so coplanar faces do not count).
  const double eps = impl->plane_tolerance;
  auto box_distance = [&](const Bounds3& b) { return std::sqrt(distance_squared(b, x)); };
  auto in_front = [&](const Bounds3& b) {
    for (int k = 0; k < 8; ++k)
      if (dot(b.corner(k) - x, n) > eps) return true;
    return false;
  };
  std::vector<std::pair<double, int>> stack{{box_distance(h.nodes[0].box), 0}};
  while (!stack.empty()) {
    const auto [d, b] = stack.back();
    stack.pop_back();
    if (d >= best) continue;
    const Hierarchy::Node& node = h.nodes[std::size_t(b)];
    if (!in_front(node.box)) continue;
    if (node.child[0] < 0) {
      if (node.face != face) best = d;
      continue;
    }
    const double d0 = box_distance(h.nodes[std::size_t(node.child[0])].box);
    const double d1 = box_distance(h.nodes[std::size_t(node.child[1])].box);
    // The nearer child on top, so it is opened first.
    if (d0 <= d1) {
      stack.push_back({d1, node.child[1]});
      stack.push_back({d0, node.child[0]});
    } else {
      stack.push_back({d0, node.child[0]});
      stack.push_back({d1, node.child[1]});
    }
  }
  return best;
}

}  // namespace penumbra::transport
