#include "pipeline/pipeline.h"

#include "pipeline/closure.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>

#include "basis/mean_correction.h"
#include "pipeline/secondary_sources.h"
#include "raytrace/ray_scene.h"
#include "transport/exact_direct.h"
#include "transport/hierarchical.h"
#include "transport/higher_order_transport.h"
#include "util/error.h"

namespace penumbra::pipeline {

double collocation_inset_for(const scene::Scene& scene) {
  return 10 * raytrace::RayScene::epsilon_for(scene);
}

void finish_solution(const scene::Scene& scene, const transport::Transport& t, Solution& s) {
  const int n = unknown_count(s);
  std::vector<Rgb> gathered;
  transport::gather(t, s.reflected, gathered);
  s.radiosity.resize(n);
  s.irradiance.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& mat = scene.material_of(unknown_face(s, i));
    s.radiosity[i] = mat.exitance + s.reflected[i];
    s.irradiance[i] = t.direct[i] + gathered[std::size_t(i)];
  }
  s.nodal_radiosity = basis::solves_on_dofs(s.options.basis)
                          ? s.radiosity
                          : basis::dof_averages(s.mesh, s.dofs, s.radiosity);
}

mesh::Mesh lit_discontinuity_mesh(const scene::Scene& scene,
                                  const std::vector<discontinuity::CriticalSegment>& segments,
                                  double max_edge, mesh::DiscontinuityMeshStats* stats,
                                  bool layers) {
  if (!layers) return mesh::discontinuity_mesh(scene, segments, max_edge, stats);
  const transport::ExactDirect exact(scene);
  // The back-projection with its subtraction in doubles: the layers need the
  // light's shape, and this is most of the meshing time of a scene full of
  // penumbrae (docs/PERFORMANCE.md, "The lit mesher's light").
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
    s.critical = critical_segments_with_reflectors(scene, o.critical, o.secondary_sources,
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
  transport::Transport t;
  const bool hierarchical = o.transport.kind == transport::TransportKind::kHierarchical;
  if (!o.transport.direct_only && hierarchical && o.solver.method == solve::Method::kProgressive)
    throw OptionError("solver", "progressive refinement needs " + option("transport", "dense") +
                                    " (the hierarchical operator gathers whole sweeps)");
  if (!o.transport.direct_only && !hierarchical) {
    const int n = unknown_count(s);
    const double bytes = transport::dense_transport_bytes(n);
    const double limit = transport::memory_limit(o.transport);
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
  if (hierarchical && !o.transport.direct_only)
    t = transport::compute_hierarchical_transport(
        scene, s.mesh, basis::solves_on_dofs(o.basis) ? &s.dofs : nullptr, rays, o.transport);
  else if (o.basis == basis::Kind::kQuadratic)
    t = transport::compute_quadratic_transport(scene, s.mesh, s.dofs, rays, o.transport);
  else if (basis::solves_on_dofs(o.basis))
    t = transport::compute_linear_transport(scene, s.mesh, s.dofs, rays, o.transport);
  else
    t = transport::compute_transport(scene, s.mesh, rays, o.transport);
  if (o.basis == basis::Kind::kLinear && o.transport.mean_correction && t.has_interreflection())
    transport::apply_mean_correction(t, std::make_shared<basis::MeanCorrection>(s.mesh, s.dofs));
  s.mean_corrected = t.mean_corrected;
  s.seconds.transport = std::chrono::duration<double>(clock::now() - t0).count();
  s.matrix_rays = t.matrix_rays;
  s.direct_rays = t.direct_rays;
  s.hierarchy = t.hierarchy_stats;
  s.seconds.direct = t.seconds_direct;
  s.seconds.interreflection = t.seconds_matrix;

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
