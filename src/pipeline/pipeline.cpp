#include "pipeline/pipeline.h"

#include "pipeline/closure.h"
#include "pipeline/gather_cache.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include <tbb/parallel_for.h>

#include "basis/basis.h"
#include "basis/mean_correction.h"
#include "discontinuity/contact.h"
#include "discontinuity/face_bvh.h"
#include "pipeline/secondary_sources.h"
#include "raytrace/ray_scene.h"
#include "transport/exact_direct.h"
#include "transport/hierarchical.h"
#include "transport/higher_order_transport.h"
#include "util/error.h"
#include "util/progress.h"

namespace penumbra::pipeline {

double collocation_inset_for(const scene::Scene& scene) {
  return 10 * raytrace::RayScene::epsilon_for(scene);
}

namespace {

// B, H and the DOF values from R, the direct light and the gathered
// interreflection at each unknown.
void finish_from(const scene::Scene& scene, const std::vector<Rgb>& direct,
                 const std::vector<Rgb>& gathered, Solution& s) {
  const int n = unknown_count(s);
  s.radiosity.resize(n);
  s.irradiance.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& mat = scene.material_of(unknown_face(s, i));
    s.radiosity[i] = mat.exitance + s.reflected[i];
    s.irradiance[i] = direct[std::size_t(i)] + gathered[std::size_t(i)];
  }
  s.nodal_radiosity = basis::solves_on_dofs(s.options.basis)
                          ? s.radiosity
                          : basis::dof_averages(s.mesh, s.dofs, s.radiosity);
}

// The dense matrix of n unknowns, refused up front if over the memory limit.
void refuse_dense_over_limit(int n, const transport::TransportOptions& o) {
  const double bytes = transport::dense_transport_bytes(n);
  const double limit = transport::memory_limit(o);
  if (bytes > limit) {
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  "the dense transport of %d unknowns would take %.2f GB, over the limit of "
                  "%.2f GB; ",
                  n, bytes / 1e9, limit / 1e9);
    throw OptionError("memory_limit",
                      msg + option("transport", "hierarchical") + " stores O(n log n)");
  }
}

// Calls f with the centroids of the k^2 congruent parts of triangle p, k
// to an edge: (i + 1/3, j + 1/3) and, for the inverted ones, (i + 2/3,
// j + 2/3), in units of 1/k of the two edges from p[0].
template <class F>
void for_each_part_centroid(const Vec2 (&p)[3], int k, F&& f) {
  for (int i = 0; i < k; ++i)
    for (int j = 0; i + j < k; ++j)
      for (int up = 0; up < (i + j + 1 < k ? 2 : 1); ++up) {
        const double u = (i + (up ? 2.0 : 1.0) / 3) / k;
        const double v = (j + (up ? 2.0 : 1.0) / 3) / k;
        f(p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * v);
      }
}

// Per element of `global`: the mean over it of the direct light as the
// fine mesh holds it. Each fine element's integral of H (its basis' mean
// of the unknowns' values times its area) goes to the global element of
// its face that contains it; one that straddles global elements (its
// corners in different ones) is split into k^2 congruent parts, each given
// by its centroid, k at least 4 and enough for parts half as long as the
// global elements at its corners (at most 32: with 16 parts always, 396 of
// the 2,494 graded global elements of TwoPass.ASharpPatch* held no part's
// centroid, kept their centroid's light, and the ceiling was 14% too
// bright). A sharp sun patch smaller than a global element thus lights it
// with the patch's power, where the element's centroid would see all of
// the patch or none of it. An element no part falls in keeps its
// centroid's value (marked -1 here).
std::vector<Rgb> direct_means(const Solution& fine, const std::vector<Rgb>& direct,
                              const mesh::Mesh& global) {
  constexpr int kSplit = 4;       // parts to an edge of a straddling element, at least
  constexpr int kMostSplit = 32;  // and at most
  std::vector<Rgb> sum(global.elements.size());
  std::vector<double> area(global.elements.size(), 0.0);
  const bool on_dofs = basis::solves_on_dofs(fine.options.basis);
  const bool p2 = on_dofs && fine.dofs.nodes_per_element() == 6;
  // A fine element's mean of H: its value, or its basis' mean of its DOFs'
  // (the vertices' for linear elements, the edge midpoints' for quadratic).
  auto fine_mean = [&](std::size_t e) {
    if (!on_dofs) return direct[e];
    Rgb mean;
    for (int k = 0; k < 3; ++k) mean += direct[std::size_t(fine.dofs.dof_of(e, p2 ? 3 + k : k))];
    return mean * (1.0 / 3);
  };
  const basis::Locator locator(global, global.face_elements.size());
  auto containing = [&](int face, const Vec2& c) { return locator.locate(face, c).element; };
  auto add = [&](int g, const Rgb& mean, double a) {
    sum[std::size_t(g)] += mean * a;
    area[std::size_t(g)] += a;
  };
  for (std::size_t e = 0; e < fine.mesh.elements.size(); ++e) {
    const mesh::Element& el = fine.mesh.elements[e];
    const Rgb mean = fine_mean(e);
    const Vec2 p[3] = {fine.mesh.vertices[std::size_t(el.v[0])].local,
                       fine.mesh.vertices[std::size_t(el.v[1])].local,
                       fine.mesh.vertices[std::size_t(el.v[2])].local};
    const int corner[3] = {containing(el.face, p[0]), containing(el.face, p[1]),
                           containing(el.face, p[2])};
    if (corner[0] >= 0 && corner[0] == corner[1] && corner[0] == corner[2]) {
      add(corner[0], mean, el.area);
      continue;
    }
    // Parts at most half as long as the global elements at its corners.
    double global_size = std::numeric_limits<double>::infinity(), longest = 0;
    for (int k = 0; k < 3; ++k) {
      if (corner[k] >= 0)
        global_size = std::min(global_size, std::sqrt(2 * global.elements[std::size_t(corner[k])].area));
      longest = std::max(longest, length(p[(k + 1) % 3] - p[k]));
    }
    const int split = std::clamp(int(std::ceil(2 * longest / global_size)), kSplit, kMostSplit);
    const double part = el.area / (split * split);
    for_each_part_centroid(p, split, [&](const Vec2& c) {
      const int g = containing(el.face, c);
      if (g >= 0) add(g, mean, part);
    });
  }
  std::vector<Rgb> out(global.elements.size());
  for (std::size_t g = 0; g < out.size(); ++g)
    out[g] = area[g] > 0 ? sum[g] * (1.0 / area[g]) : Rgb::all(-1);
  return out;
}

// The global mesh of two passes: elements at most kGlobalProximityRatio
// times their distance to the nearest surface in front of them, between
// kGlobalSmallestFraction of the indirect mesh's size and that size. The
// final gather takes each global element's radiosity as constant over it,
// so next to a surface a large element carries light that belongs to
// another part of it (a floor's sun patch to the foot of a wall, a ceiling
// to the top of a lamp 6 cm below it). On the 300-face office, stored B at
// 247 points on every kind of surface against the path-traced reference
// (docs/PERFORMANCE.md, "The global mesh near surfaces"): uniform 1 m
// elements 1.77% median, 9.7% at the 90th percentile, 34.5 CPU s; uniform
// 0.5 m 2.05%, 6.5%, 51 s; graded (2, 1/4) 1.38%, 5.9%, 57 s; uniform
// 0.25 m 1.41%, 6.1%, 83 s. Tried in a first build, not kept: ratio 1 and
// ratio 0.5 down to 5 cm (56,112 and 83,392 global elements for 162 and
// 234 CPU s; the 90th percentile no better than ratio 2 down to 25 cm).
constexpr double kGlobalProximityRatio = 2;
constexpr double kGlobalSmallestFraction = 0.25;

// The two-pass interreflection (RunOptions::indirect_mesh). The global
// pass: the scene on a mesh of constant elements of at most that size,
// graded near surfaces (kGlobalProximityRatio), every bounce, by the
// transport the options ask for, each element's direct light the mean over
// it of the fine mesh's (direct_means). The
// local pass: its reflected radiosity gathered once at each of this run's
// collocation points, through a hierarchy over the global mesh as `probe`
// gathers a solution (transport::PointGather, at the run's link tolerance:
// a row of the global operator at that point; at half of it, as `probe`
// gathers, the Cornell box's stored B was as close to the reference and
// the 300-face office's solve took more CPU: docs/tolerances.md,
// kFinalGatherToleranceScale). Each
// unknown's R is then rho (H_direct + H_gathered), its own
// exact direct light and one bounce of the global solution: the final
// gather of Lischinski, Tampieri and Greenberg (1993). No operator is
// built on this run's mesh, so its unknowns cost a walk each and no links.
constexpr double kFinalGatherToleranceScale = 1.0;
// The smallest reach of a record of the gather cache, in global elements:
// near a contact the distance of what a point sees goes to zero, and so
// would the records' spacing, though the light there changes over the
// size of what touches, not the distance to it.
constexpr double kSmallestReach = 0.003;

std::vector<Rgb> indirect_by_final_gather(const scene::Scene& scene, const RunOptions& o,
                                          const raytrace::RayScene& rays,
                                          const std::vector<Rgb>& direct, Solution& s) {
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  // The contact segments constrain the global mesh: an element straddling
  // where a solid stands on a face would average the part it buries, which
  // no light reaches, with the part in view, and carry too little light to
  // what stands next to it (docs/PERFORMANCE.md, "The furnace at a contact":
  // 8.8% low at the foot of a kerb without them).
  // A discontinuity mesh found them already (its critical curves hold
  // them); a uniform fine mesh did not.
  std::vector<discontinuity::CriticalSegment> contacts;
  if (o.critical.contact && o.mesh == "discontinuity") {
    for (const discontinuity::CriticalSegment& c : s.critical)
      if (c.kind == discontinuity::CurveKind::kContact) contacts.push_back(c);
  } else if (o.critical.contact) {
    const discontinuity::FaceBvh bvh(scene);
    contacts = discontinuity::contact_segments(scene, bvh, discontinuity::contact_tolerance(scene));
  }
  const mesh::Mesh global = mesh::uniform_mesh(
      scene, o.indirect_mesh, nullptr,
      mesh::proximity_size(scene, o.indirect_mesh, kGlobalProximityRatio,
                           kGlobalSmallestFraction * o.indirect_mesh),
      contacts);
  const int m = int(global.elements.size());
  transport::Transport g;
  if (o.transport.kind == transport::TransportKind::kHierarchical) {
    g = transport::compute_hierarchical_transport(scene, global, nullptr, rays, o.transport);
  } else {
    refuse_dense_over_limit(m, o.transport);
    g = transport::compute_transport(scene, global, rays, o.transport);
  }
  const std::vector<Rgb> means = direct_means(s, direct, global);
  std::vector<Rgb> rho(static_cast<std::size_t>(m)), e(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    if (means[std::size_t(i)][0] >= 0) g.direct[std::size_t(i)] = means[std::size_t(i)];
    rho[std::size_t(i)] = scene.material_of(global.elements[std::size_t(i)].face).reflectance;
    e[std::size_t(i)] = rho[std::size_t(i)] * g.direct[std::size_t(i)];
  }
  const solve::SolveResult r = solve::solve(g, rho, e, o.solver);
  s.indirect.unknowns = m;
  s.indirect.iterations = r.iterations;
  s.indirect.matrix_rays = g.matrix_rays;
  s.indirect.hierarchy = g.hierarchy_stats;
  s.indirect.seconds_solve = std::chrono::duration<double>(clock::now() - t0).count();

  t0 = clock::now();
  const int n = unknown_count(s);
  std::vector<Rgb> gathered(static_cast<std::size_t>(n));
  const bool on_dofs = basis::solves_on_dofs(o.basis);
  // Through a hierarchy over the global mesh whichever transport solved it
  // (PointGather builds its own).
  transport::TransportOptions at = o.transport;
  at.link_tolerance *= kFinalGatherToleranceScale;
  const transport::PointGather gather(scene, global, nullptr, rays, at, r.reflected,
                                      o.transport.contribution_weighted ? &g.direct : nullptr);
  std::vector<Vec3> x(static_cast<std::size_t>(n));
  std::vector<int> face(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    face[std::size_t(i)] = unknown_face(s, i);
    x[std::size_t(i)] =
        on_dofs ? s.dofs.point[std::size_t(i)] : s.mesh.elements[std::size_t(i)].centroid;
  }
  {
    Progress progress("final gather", std::size_t(n));
    if (o.gather_accuracy > 0) {
      std::vector<int> region(static_cast<std::size_t>(n));
      const std::vector<int> parts = smooth_regions(s.mesh);
      for (int i = 0; i < n; ++i)
        region[std::size_t(i)] = parts[std::size_t(on_dofs ? s.dofs.element[std::size_t(i)] : i)];
      const auto gather_at = [&](int i) {
        GatheredPoint p;
        const int f = face[std::size_t(i)];
        const Vec3& n = scene.faces[std::size_t(f)].normal;
        p.value = gather.gather(x[std::size_t(i)], n, f, std::uint64_t(i), &p.distance);
        // What x sees changes within the distance to the nearest surface in
        // front of it, seen or hidden (the harmonic mean counts only what x
        // sees: a point under a lamp that hides everything else sees nothing).
        p.distance = std::min(p.distance, gather.clearance(x[std::size_t(i)], n, f));
        return p;
      };
      GatherCacheStats cache;
      GatherCacheOptions co;
      co.accuracy = o.gather_accuracy;
      co.spacing = o.indirect_mesh;
      co.smallest_reach = kSmallestReach * o.indirect_mesh;
      gathered = cached_gather(scene, x, face, region, co, gather_at, cache, &progress);
      s.indirect.gathers = cache.gathers;
      s.indirect.gather_levels = cache.levels;
    } else {
      tbb::parallel_for(0, n, [&](int i) {
        const int f = face[std::size_t(i)];
        gathered[std::size_t(i)] = gather.gather(x[std::size_t(i)], scene.faces[std::size_t(f)].normal,
                                                 f, std::uint64_t(i));
        progress.advance();
      });
      s.indirect.gathers = std::size_t(n);
    }
  }
  s.indirect.seconds_gather = std::chrono::duration<double>(clock::now() - t0).count();
  return gathered;
}

}  // namespace

void finish_solution(const scene::Scene& scene, const transport::Transport& t, Solution& s) {
  std::vector<Rgb> gathered;
  transport::gather(t, s.reflected, gathered);
  finish_from(scene, t.direct, gathered, s);
}

mesh::Mesh lit_discontinuity_mesh(const scene::Scene& scene,
                                  const std::vector<discontinuity::CriticalSegment>& segments,
                                  double max_edge, mesh::DiscontinuityMeshStats* stats,
                                  bool layers) {
  if (!layers) return mesh::discontinuity_mesh(scene, segments, max_edge, stats);
  // The back-projection with its subtraction in doubles: the layers need the
  // light's shape, and this is most of the meshing time of a scene full of
  // penumbrae (docs/PERFORMANCE.md, "The lit mesher's light"). Walls with
  // door notches hide other rooms' lights as a whole (wall_cull: the same
  // meshes, docs/PERFORMANCE.md, "Other rooms' lights").
  transport::ExactDirectOptions light_options;
  light_options.wall_cull = true;
  const transport::ExactDirect exact(scene, light_options);
  std::atomic<std::size_t> queries{0};
  std::atomic<std::int64_t> nanoseconds{0};
  const mesh::LightFunction light = [&](int face, const Vec3& x) {
    const auto t0 = std::chrono::steady_clock::now();
    const Rgb h = exact.irradiance_in_doubles(x, scene.faces[std::size_t(face)].normal, face);
    queries.fetch_add(1, std::memory_order_relaxed);
    nanoseconds.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now() - t0)
                              .count(),
                          std::memory_order_relaxed);
    return h[0] + h[1] + h[2];
  };
  // The five points across a column place at once: one walk of the
  // occluders' BVH per emitter for all of them (ExactDirect's batch; the
  // same bits as asking them one by one).
  const mesh::LightSamples light_samples = [&](int face, const Vec3* x, std::size_t count,
                                               double* out) {
    const auto t0 = std::chrono::steady_clock::now();
    thread_local std::vector<Rgb> h;
    h.resize(count);
    exact.irradiance_in_doubles(x, count, scene.faces[std::size_t(face)].normal, face, h.data());
    for (std::size_t i = 0; i < count; ++i) out[i] = h[i][0] + h[i][1] + h[i][2];
    queries.fetch_add(count, std::memory_order_relaxed);
    nanoseconds.fetch_add(std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now() - t0)
                              .count(),
                          std::memory_order_relaxed);
  };
  mesh::Mesh m = mesh::discontinuity_mesh(scene, segments, max_edge, stats, light, light_samples);
  if (stats) {
    stats->light_queries = queries.load();
    stats->seconds_light = 1e-9 * double(nanoseconds.load());
  }
  return m;
}

Solution run(const scene::Scene& scene, const RunOptions& o) {
  using clock = std::chrono::steady_clock;
  auto start = clock::now();
  Solution s;
  s.scene_path = scene.path;
  s.scene_hash = scene::content_hash(scene);
  s.options = o;
  s.max_edge = o.max_edge > 0 ? o.max_edge : mesh::default_max_edge(scene);
  auto t0 = clock::now();
  if (o.mesh == "uniform") {
    s.mesh = mesh::uniform_mesh(scene, s.max_edge);
  } else if (o.mesh == "discontinuity") {
    discontinuity::CriticalOptions critical = o.critical;
    critical.element_size = s.max_edge;  // the significance's power bound is per element
    s.critical = critical_segments_with_reflectors(scene, critical, o.secondary_sources,
                                                   &s.discontinuity.curves, &s.discontinuity.secondary);
    s.seconds.critical = std::chrono::duration<double>(clock::now() - t0).count();
    t0 = clock::now();
    // Layers are sized for linear elements (mesh/cdt.h, kStripLayerExponent):
    // constant and Gouraud elements would keep their error across a strip
    // where the light is linear, and quadratic ones follow a penumbra's
    // parabola without them.
    s.mesh = lit_discontinuity_mesh(scene, s.critical, s.max_edge, &s.discontinuity.mesh,
                                    o.layers && o.basis == basis::Kind::kLinear);
  } else {
    throw OptionError("mesh", "unknown mesh kind '" + o.mesh + "' (uniform or discontinuity)");
  }
  s.collocation_inset = collocation_inset_for(scene);
  s.dofs = basis::dofs_for(o.basis, s.mesh, s.collocation_inset);
  s.seconds.mesh = std::chrono::duration<double>(clock::now() - t0).count();

  t0 = clock::now();
  raytrace::RayScene rays(scene);
  // Reflectance 1 is accepted by the loaders; a closed set of such faces
  // would make (I - K) singular (pipeline/closure.h).
  if (!o.transport.direct_only) refuse_closed_reflectors(scene, rays);
  // Two passes (RunOptions::indirect_mesh): this mesh gets its exact
  // direct light only, the interreflection comes from the global pass,
  // which checks its own options and memory.
  const bool two_pass = o.indirect_mesh > 0 && !o.transport.direct_only;
  transport::TransportOptions to = o.transport;
  to.direct_only = to.direct_only || two_pass;
  transport::Transport t;
  const bool hierarchical = to.kind == transport::TransportKind::kHierarchical;
  if (!to.direct_only && hierarchical && o.solver.method == solve::Method::kProgressive)
    throw OptionError("solver", "progressive refinement needs " + option("transport", "dense") +
                                    " (the hierarchical operator gathers whole sweeps)");
  if (!to.direct_only && !hierarchical) refuse_dense_over_limit(unknown_count(s), to);
  if (hierarchical && !to.direct_only)
    t = transport::compute_hierarchical_transport(
        scene, s.mesh, basis::solves_on_dofs(o.basis) ? &s.dofs : nullptr, rays, to);
  else if (o.basis == basis::Kind::kQuadratic)
    t = transport::compute_quadratic_transport(scene, s.mesh, s.dofs, rays, to);
  else if (basis::solves_on_dofs(o.basis))
    t = transport::compute_linear_transport(scene, s.mesh, s.dofs, rays, to);
  else
    t = transport::compute_transport(scene, s.mesh, rays, to);
  if (o.basis == basis::Kind::kLinear && o.transport.mean_correction && t.has_interreflection())
    transport::apply_mean_correction(t, std::make_shared<basis::MeanCorrection>(s.mesh, s.dofs));
  s.mean_corrected = t.mean_corrected;
  s.seconds.transport = std::chrono::duration<double>(clock::now() - t0).count();
  s.matrix_rays = t.matrix_rays;
  s.direct_rays = t.direct_rays;
  s.hierarchy = t.hierarchy_stats;
  s.seconds.direct = t.seconds_direct;
  s.seconds.interreflection = t.seconds_matrix;

  if (two_pass) {
    std::vector<Rgb> gathered = indirect_by_final_gather(scene, o, rays, t.direct, s);
    t0 = clock::now();
    const int n = t.n;
    s.reflected.resize(std::size_t(n));
    for (int i = 0; i < n; ++i)
      s.reflected[std::size_t(i)] = scene.material_of(unknown_face(s, i)).reflectance *
                                    (t.direct[std::size_t(i)] + gathered[std::size_t(i)]);
    finish_from(scene, t.direct, gathered, s);
    s.seconds.interreflection = s.indirect.seconds_solve + s.indirect.seconds_gather;
    s.seconds.solve = std::chrono::duration<double>(clock::now() - t0).count();
    s.seconds.total = std::chrono::duration<double>(clock::now() - start).count();
    return s;
  }

  t0 = clock::now();
  const int n = t.n;
  std::vector<Rgb> rho(n), e(n);
  for (int i = 0; i < n; ++i) {
    rho[i] = scene.material_of(unknown_face(s, i)).reflectance;
    e[i] = rho[i] * t.direct[i];
  }
  solve::SolveResult r = solve::solve(t, rho, e, o.solver);
  s.reflected = std::move(r.reflected);
  s.iterations = r.iterations;
  s.residual = r.residual;
  s.converged = r.converged;
  s.residual_history = std::move(r.residual_history);
  finish_solution(scene, t, s);
  s.seconds.solve = std::chrono::duration<double>(clock::now() - t0).count();
  s.seconds.total = std::chrono::duration<double>(clock::now() - start).count();
  return s;
}

}  // namespace penumbra::pipeline
