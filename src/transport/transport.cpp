#include "transport/transport.h"

#include <tbb/parallel_for.h>

#include <chrono>

#include "basis/mean_correction.h"
#include "geometry/lambert.h"
#include "geometry/polygon.h"
#include "geometry/sampling.h"
#include "geometry/shaft.h"
#include "transport/exact_direct.h"
#include "transport/kernel_internal.h"
#include "util/check.h"
#include "util/progress.h"

namespace penumbra::transport {

int adaptive_strata(double f) {
  // About 1024 rays per unit of form factor, so a pair's share of the row's
  // visibility noise is proportional to its share of the light it carries;
  // never fewer than 2 x 2 rays, never more than 16 x 16. (The rate holds
  // the furnace with a block inside to the exact B = 2 within the bound of
  // tests/pipeline/furnace_test.cpp: docs/tolerances.md, "Unknowns and
  // transport".)
  constexpr double kRaysPerUnitFactor = 1024;
  int k = int(std::ceil(std::sqrt(kRaysPerUnitFactor * f)));
  return std::clamp(k, 2, 16);
}

double visible_fraction(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n, int face_x,
                        const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& tn, int face_t,
                        int strata, Rng& rng) {
  detail::ShadowSamples& samples = detail::ShadowSamples::for_this_thread();
  double weight_sum = 0;
  detail::for_each_stratified_sample(strata, a, b, c, rng, [&](double, double, const Vec3& y) {
    const double w = detail::kernel_weight(x, n, y, tn);
    if (w == 0) return;
    weight_sum += w;
    samples.add(y, w, face_t);
  });
  double visible_sum = 0;
  samples.add_visible(rays, x, face_x, visible_sum);
  Vec3 y;
  if (weight_sum == 0 && detail::point_in_front(x, n, a, b, c, tn, y) > 0)
    return rays.occluded(x, y, face_x, face_t) ? 0.0 : 1.0;
  return weight_sum > 0 ? visible_sum / weight_sum : 0.0;
}

double adaptive_visible_fraction(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n,
                                 int face_x, const Vec3& a, const Vec3& b, const Vec3& c,
                                 const Vec3& tn, int face_t, int strata, int refine, Rng& rng,
                                 std::uint64_t* rays_used) {
  // Kernel weight of a sample point (cos cos / r^2 up to constants).
  auto weight = [&](const Vec3& y) { return detail::kernel_weight(x, n, y, tn); };
  const int k = strata;
  std::vector<std::uint8_t> visible(std::size_t(k) * k);
  std::vector<double> w(std::size_t(k) * k);
  std::uint64_t used = 0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      Vec3 y = square_to_triangle((i + rng.uniform()) / k, (j + rng.uniform()) / k, a, b, c);
      w[i * k + j] = weight(y);
      visible[i * k + j] = w[i * k + j] > 0 && !rays.occluded(x, y, face_x, face_t);
      ++used;
    }
  double weight_sum = 0, visible_sum = 0;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const std::uint8_t v = visible[i * k + j];
      // A 5 x 5 neighbourhood: near the warp's apex, strata that touch in
      // the triangle are not always next to each other in (u, v).
      bool boundary = false;
      for (int di = -2; di <= 2 && !boundary; ++di)
        for (int dj = -2; dj <= 2 && !boundary; ++dj) {
          int ii = i + di, jj = j + dj;
          if (ii < 0 || jj < 0 || ii >= k || jj >= k) continue;
          if (visible[ii * k + jj] != v) boundary = true;
        }
      if (!boundary) {
        weight_sum += w[i * k + j];
        if (v) visible_sum += w[i * k + j];
        continue;
      }
      for (int si = 0; si < refine; ++si)
        for (int sj = 0; sj < refine; ++sj) {
          double u = (i + (si + rng.uniform()) / refine) / k;
          double t = (j + (sj + rng.uniform()) / refine) / k;
          Vec3 y = square_to_triangle(u, t, a, b, c);
          double ws = weight(y) / (refine * refine);
          if (ws == 0) continue;
          weight_sum += ws;
          ++used;
          if (!rays.occluded(x, y, face_x, face_t)) visible_sum += ws;
        }
    }
  Vec3 y;
  if (weight_sum == 0 && detail::point_in_front(x, n, a, b, c, tn, y) > 0) {
    ++used;
    weight_sum = 1;
    visible_sum = rays.occluded(x, y, face_x, face_t) ? 0 : 1;
  }
  if (rays_used) *rays_used += used;
  return weight_sum > 0 ? visible_sum / weight_sum : 0.0;
}

std::vector<std::uint8_t> face_pairs_facing(const scene::Scene& s) {
  const std::size_t m = s.faces.size();
  std::vector<std::uint8_t> out(m * m, 0);
  // Some part of j strictly in front of i and some part of i strictly in
  // front of j; otherwise every element pair between them has F = 0.
  auto some_in_front = [&](const scene::Face& f, const scene::Face& plane) {
    for (const Vec3& p : f.vertices)
      if (dot(p - plane.vertices[0], plane.normal) > 0) return true;
    return false;
  };
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t j = 0; j < m; ++j)
      out[i * m + j] = i != j && some_in_front(s.faces[j], s.faces[i]) &&
                       some_in_front(s.faces[i], s.faces[j]);
  return out;
}

std::vector<std::uint8_t> face_pairs_maybe_occluded(const scene::Scene& s) {
  const std::size_t m = s.faces.size();
  std::vector<std::uint8_t> out(m * m, 0);
  double tol = 1e-9 * s.diameter();
  std::vector<Bounds3> bounds(m);
  for (std::size_t f = 0; f < m; ++f) bounds[f] = polygon_bounds(s.faces[f].vertices);
  auto all_behind = [&](const std::vector<Vec3>& poly, const scene::Face& plane) {
    for (const Vec3& p : poly)
      if (dot(p - plane.vertices[0], plane.normal) > tol) return false;
    return true;
  };
  tbb::parallel_for(std::size_t(0), m, [&](std::size_t i) {
    for (std::size_t j = 0; j < m; ++j) {
      if (i == j) continue;
      Bounds3 pair = bounds[i];
      pair.extend(bounds[j]);
      bool maybe = false;
      for (std::size_t k = 0; k < m && !maybe; ++k) {
        if (k == i || k == j) continue;
        if (!pair.overlaps(bounds[k])) continue;
        // Segments between the front sides of i and j lie in front of both
        // planes; a face entirely behind either plane cannot cut them.
        if (all_behind(s.faces[k].vertices, s.faces[i]) ||
            all_behind(s.faces[k].vertices, s.faces[j]))
          continue;
        maybe = true;
      }
      out[i * m + j] = maybe;
    }
  });
  return out;
}

// Refinement of direct-light strata next to a shadow boundary (per side).
constexpr int kDirectRefine = 8;

struct DirectLight::Impl {
  const scene::Scene& scene;
  const raytrace::RayScene& rays;
  TransportOptions options;
  std::vector<int> emitters;
  std::unique_ptr<ExactDirect> exact;
};

DirectLight::DirectLight(const scene::Scene& s, const raytrace::RayScene& r,
                         const TransportOptions& o)
    : impl(std::make_unique<Impl>(Impl{s, r, o, {}, nullptr})) {
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.material_of(int(f)).emits()) impl->emitters.push_back(int(f));
  if (o.direct == DirectMode::kExact) impl->exact = std::make_unique<ExactDirect>(s);
}

DirectLight::~DirectLight() = default;

Rgb DirectLight::irradiance(const Vec3& x, const Vec3& n, int receiver, std::uint64_t seed,
                            std::uint64_t* rays_used) const {
  const scene::Scene& s = impl->scene;
  // The subtraction in doubles (far faster among many occluders, equal to
  // rounding: docs/PERFORMANCE.md, "The lit mesher's light in doubles");
  // penumbra reference and error keep the exact boolean.
  if (impl->exact) return impl->exact->irradiance_in_doubles(x, n, receiver);
  Rgb h;
  Rng rng(seed);
  std::uint64_t used = 0;
  int strata = std::max(1, int(std::ceil(std::sqrt(double(impl->options.direct_samples)))));
  double tol = 1e-9 * s.diameter();
  for (int e : impl->emitters) {
    if (e == receiver) continue;
    const scene::Face& ef = s.faces[e];
    double f_total = 0;
    for (const auto& t : ef.triangles) {
      std::vector<Vec3> tri{ef.vertices[t[0]], ef.vertices[t[1]], ef.vertices[t[2]]};
      double f = point_polygon_form_factor(x, n, tri);
      if (f <= 0) continue;
      // Only shoot rays if some face can stand in the shaft to this triangle.
      Shaft shaft = make_point_shaft(x, tri);
      bool maybe = false;
      for (std::size_t k = 0; k < s.faces.size() && !maybe; ++k) {
        if (int(k) == e || int(k) == receiver) continue;
        if (shaft.may_intersect(s.faces[k].vertices, tol)) maybe = true;
      }
      if (maybe)
        f *= adaptive_visible_fraction(impl->rays, x, n, receiver, tri[0], tri[1], tri[2],
                                       ef.normal, e, strata, kDirectRefine, rng, &used);
      f_total += f;
    }
    h += s.materials[ef.material].exitance * f_total;
  }
  for (const auto& light : s.point_lights) {
    Vec3 d = light.position - x;
    double r2 = length_squared(d);
    double c = dot(n, d);
    if (c <= 0 || r2 == 0) continue;
    ++used;
    if (impl->rays.occluded(x, light.position, receiver)) continue;
    h += light.intensity * (c / (r2 * std::sqrt(r2)));
  }
  if (rays_used) *rays_used += used;
  return h;
}

void apply_mean_correction(Transport& t, std::shared_ptr<const basis::MeanCorrection> d) {
  PENUMBRA_CHECK_EQ(d->size(), t.n);
  t.mean_corrected = true;
  if (t.hierarchy) {
    t.mean_correction = std::move(d);
    return;
  }
  if (t.dense_matrix.empty()) return;
  // Row i of K (I + D): row + sum_v row[v] D_v, accumulated in doubles.
  const int n = t.n;
  tbb::parallel_for(0, n, [&](int i) {
    float* row = &t.dense_matrix[std::size_t(i) * n];
    std::vector<double> out(row, row + n);
    for (int v = 0; v < n; ++v) {
      if (row[v] == 0) continue;
      const basis::MeanCorrection::Row dv = d->row(v);
      for (int k = 0; k < dv.count; ++k) out[std::size_t(dv.column[k])] += double(row[v]) * dv.weight[k];
    }
    for (int j = 0; j < n; ++j) row[j] = float(out[std::size_t(j)]);
  });
}

void detail::compute_direct_term(const scene::Scene& s, const raytrace::RayScene& rays,
                                 const TransportOptions& o, const CollocationPoints& points,
                                 Transport& t) {
  using clock = std::chrono::steady_clock;
  const int n = int(points.point.size());
  t.direct.assign(n, Rgb{});
  auto t0 = clock::now();
  {
    DirectLight direct(s, rays, o);
    Progress progress("direct light", std::size_t(n));
    std::vector<std::uint64_t> used(n, 0);
    tbb::parallel_for(0, n, [&](int i) {
      raytrace::set_ray_thread_flags();
      const int face = points.face[i];
      t.direct[i] = direct.irradiance(points.point[i], s.faces[face].normal, face,
                                      direct_row_seed(o.seed, i), &used[i]);
      progress.advance();
    });
    for (auto u : used) t.direct_rays += u;
  }
  t.seconds_direct = std::chrono::duration<double>(clock::now() - t0).count();
}

Transport compute_transport(const scene::Scene& s, const mesh::Mesh& mesh,
                            const raytrace::RayScene& rays, const TransportOptions& o) {
  Transport t;
  t.n = int(mesh.elements.size());
  const int n = t.n;

  // Direct term at every collocation point (the element centroids).
  detail::CollocationPoints points;
  points.point.reserve(n);
  points.face.reserve(n);
  for (const mesh::Element& el : mesh.elements) {
    points.point.push_back(el.centroid);
    points.face.push_back(el.face);
  }
  detail::compute_direct_term(s, rays, o, points, t);
  if (o.direct_only) return t;

  // Form factor matrix: the element's factor from the centroid, times its
  // visible fraction where something may occlude the pair.
  detail::compute_matrix(
      s, o, t,
      [&](int i, float* row, const detail::MatrixCulling& culling, std::uint64_t& used) {
        const mesh::Element& ei = mesh.elements[i];
        const Vec3& x = ei.centroid;
        const Vec3& nx = s.faces[ei.face].normal;
        detail::for_each_seen_element(
            culling, mesh, x, nx, ei.face, used,
            [&](std::size_t j, const std::vector<Vec3>& tri, double f, int strata) {
              const mesh::Element& ej = mesh.elements[j];
              row[j] = float(detail::occluded_element_values(
                  rays, x, nx, ei.face, {tri[0], tri[1], tri[2]}, s.faces[ej.face].normal, ej.face,
                  f, 1, strata, o.seed, i, j)[0]);
            });
      });
  return t;
}

}  // namespace penumbra::transport
