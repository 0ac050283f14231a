// The path-traced reference of total light at probe points; the estimator,
// its unbiasedness, the stratified batches and the bound on what the depth
// cap leaves out are in path_reference.h.
#include "output/path_reference.h"

#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "geometry/polygon.h"
#include "geometry/sampling.h"
#include "raytrace/ray_scene.h"
#include "transport/exact_direct.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/rng.h"

namespace penumbra::output {
namespace {

// A direction from the cosine-weighted hemisphere above a face (density
// cos(theta) / pi) for a point (u1, u2) of the unit square: Shirley and
// Chiu's concentric map onto the unit disc (area-preserving, so a uniform
// point stays uniform, and the strata of a grid stay compact cells), then
// lifted onto the hemisphere (Malley's method), in the face's frame.
Vec3 cosine_direction(const Frame& frame, double u1, double u2) {
  const double a = 2 * u1 - 1, b = 2 * u2 - 1;
  double dx = 0, dy = 0;
  if (a * a > b * b) {
    const double phi = (kPi / 4) * (b / a);
    dx = a * std::cos(phi);
    dy = a * std::sin(phi);
  } else if (b != 0) {
    const double phi = kPi / 2 - (kPi / 4) * (a / b);
    dx = b * std::cos(phi);
    dy = b * std::sin(phi);
  }
  const double z = std::sqrt(std::max(0.0, 1 - dx * dx - dy * dy));
  return frame.u * dx + frame.v * dy + frame.n * z;
}

// The closest hit of the ray from `origin` (on face `own`, unit normal n)
// along d. The ray starts the ray tracer's epsilon (1e-6 of the scene) in
// front of the plane, more than Embree's rounding of the origin to float, so
// that it cannot meet its own plane; a hit on the own face all the same (a
// rounding at a grazing angle) is stepped over.
raytrace::Hit closest_hit(const raytrace::RayScene& rays, const Vec3& origin, const Vec3& n,
                          int own, const Vec3& d) {
  Vec3 o = origin + n * rays.epsilon();
  raytrace::Hit h = rays.intersect(o, d);
  for (int retry = 0; retry < 4 && h.found && h.face == own; ++retry) {
    o = h.point + d * rays.epsilon();
    h = rays.intersect(o, d);
  }
  if (h.found && h.face == own) h.found = false;
  return h;
}

// An emitting face prepared for sampling points uniformly by area (no
// triangles: a degenerate face, whose exact form factor is used instead).
struct EmitterSampler {
  int face = -1;
  Rgb exitance;
  double area = 0;
  std::vector<std::array<Vec3, 3>> triangles;
  std::vector<double> cdf;  // cumulative area fraction of the triangles
};

std::vector<EmitterSampler> emitter_samplers(const scene::Scene& scene) {
  std::vector<EmitterSampler> out;
  for (int f = 0; f < int(scene.faces.size()); ++f) {
    const scene::Material& m = scene.material_of(f);
    const scene::Face& face = scene.faces[f];
    if (!m.emits()) continue;
    EmitterSampler e;
    e.face = f;
    e.exitance = m.exitance;
    for (const auto& t : face.triangles) {
      std::array<Vec3, 3> w{face.vertices[t[0]], face.vertices[t[1]], face.vertices[t[2]]};
      e.area += 0.5 * length(cross(w[1] - w[0], w[2] - w[0]));
      e.triangles.push_back(w);
      e.cdf.push_back(e.area);
    }
    if (e.area > 0) {
      for (double& c : e.cdf) c /= e.area;
      e.cdf.back() = 1;
    } else {  // nothing to sample on: always integrated exactly
      e.triangles.clear();
      e.cdf.clear();
    }
    out.push_back(std::move(e));
  }
  return out;
}

// A point uniform on the emitter: a triangle by its share of the area, u
// rescaled within the triangle's share, then Shirley's warp.
Vec3 sample_emitter(const EmitterSampler& e, double u, double v) {
  std::size_t t = 0;
  while (t + 1 < e.cdf.size() && u >= e.cdf[t]) ++t;
  const double lo = t ? e.cdf[t - 1] : 0;
  const double s = std::clamp((u - lo) / (e.cdf[t] - lo), 0.0, 1.0);
  return square_to_triangle(s, v, e.triangles[t][0], e.triangles[t][1], e.triangles[t][2]);
}

// The squared distance from y to the polygon of face f.
double distance2_to_face(const scene::Face& f, const Vec3& y) {
  const double h = f.frame.height(y);
  const Vec2 q = f.frame.to_local(y);
  const double in_plane = point_in_polygon(f.local, q) ? 0 : distance_to_boundary(f.local, q);
  return h * h + in_plane * in_plane;
}

struct Tracer {
  const scene::Scene& scene;
  const raytrace::RayScene& rays;
  const transport::ExactDirect& exact;
  const std::vector<EmitterSampler>& emitters;
  VertexDirect vertex_direct;

  // The unbiased estimate of H_direct at path vertex y (on face fy, normal n)
  // of path_reference.h: exact for near emitters, one shadow ray to a far
  // one, a shadow ray to every point light.
  Rgb sampled_direct(const Vec3& y, const Vec3& n, int fy, Rng& rng) const {
    Rgb h;
    for (const EmitterSampler& e : emitters) {
      if (e.face == fy) continue;  // a planar face does not light itself
      const scene::Face& ef = scene.faces[e.face];
      if (!(ef.frame.height(y) > 0)) continue;  // behind a one-sided emitter
      bool any_front = false;
      for (const Vec3& p : ef.vertices) any_front = any_front || dot(p - y, n) > 0;
      if (!any_front) continue;  // wholly behind y's tangent plane
      if (e.triangles.empty() || distance2_to_face(ef, y) < e.area) {
        h += e.exitance * exact.visible_form_factor(y, n, fy, e.face);
        continue;
      }
      const double u = rng.uniform(), v = rng.uniform();
      const Vec3 p = sample_emitter(e, u, v);
      const Vec3 d = p - y;
      const double r2 = length_squared(d), r = std::sqrt(r2);
      const double cos_y = dot(n, d) / r, cos_p = -dot(ef.normal, d) / r;
      if (!(cos_y > 0) || !(cos_p > 0) || rays.occluded(y, p, fy, e.face)) continue;
      h += e.exitance * (e.area * cos_y * cos_p / (kPi * r2));
    }
    for (const scene::PointLight& light : scene.point_lights) {
      const Vec3 d = light.position - y;
      const double r2 = length_squared(d);
      if (!(r2 > 0)) continue;
      const double cos_y = dot(n, d) / std::sqrt(r2);
      if (!(cos_y > 0) || rays.occluded(y, light.position, fy, -1)) continue;
      h += light.intensity * (cos_y / r2);
    }
    return h;
  }

  // One path's estimate of H_indirect at x (on face `face`) whose first
  // direction is (u1, u2) of the unit square: the sum over its vertices y_k
  // of T_k H^_direct(y_k) (path_reference.h). Counts the vertices into `hits`.
  Rgb trace(Vec3 x, int face, double u1, double u2, Rng& rng, std::uint64_t& hits) const {
    Rgb estimate, throughput = Rgb::all(1);
    for (int k = 0; k < kMaxPathHits; ++k) {
      const scene::Face& from = scene.faces[face];
      if (k > 0) {
        u1 = rng.uniform();
        u2 = rng.uniform();
      }
      const Vec3 d = cosine_direction(from.frame, u1, u2);
      const raytrace::Hit h = closest_hit(rays, x, from.normal, face, d);
      if (!h.found) break;  // left the scene
      const scene::Face& to = scene.faces[h.face];
      // The back of a one-sided face reflects nothing (and a grazing hit, at
      // cosine 0, carries nothing either).
      if (dot(d, to.normal) >= 0) break;
      const Rgb& rho = scene.material_of(h.face).reflectance;
      throughput = throughput * rho;
      if (throughput.is_zero()) break;  // a black face: nothing further counts
      // The hit moved onto its face's plane (Embree works in float).
      const Vec3 y = h.point - to.normal * to.frame.height(h.point);
      // Only the reflected part rho H of the hit's radiosity: its exitance E,
      // if it emits, reached x through H_direct(x) already.
      estimate += throughput * (vertex_direct == VertexDirect::kExact
                                    ? exact.irradiance(y, to.normal, h.face)
                                    : sampled_direct(y, to.normal, h.face, rng));
      ++hits;
      // Russian roulette from the second vertex on: go on with probability
      // q, dividing by it. Past the first vertex always (path_reference.h).
      if (k > 0) {
        const double q = rho.max_component();
        if (!(rng.uniform() < q)) break;
        throughput = throughput * (1 / q);
      }
      x = y;
      face = h.face;
    }
    return estimate;
  }
};

// The a x b grid of a batch of m stratified paths: a the largest divisor of
// m at most sqrt(m).
int grid_columns(int m) {
  int a = int(std::sqrt(double(m)));
  while (a * a > m) --a;  // sqrt rounded up at a perfect square
  while (m % a != 0) --a;
  return a;
}

}  // namespace

double depth_cap_bias_factor(const scene::Scene& scene) {
  Rgb top;
  for (const auto& f : scene.faces) {
    const Rgb& rho = scene.materials[f.material].reflectance;
    for (int c = 0; c < 3; ++c) top[c] = std::max(top[c], rho[c]);
  }
  double factor = 0;
  for (int c = 0; c < 3; ++c)
    factor = std::max(factor, std::pow(top[c], kMaxPathHits + 1) / (1 - top[c]));
  return factor;
}

std::vector<PathReferenceRow> path_reference(const scene::Scene& scene,
                                             const std::vector<ProbePoint>& points,
                                             const PathReferenceOptions& options) {
  if (options.paths < kBatches || options.paths % kBatches != 0)
    throw OptionError("paths", "the paths per point must be a positive multiple of " +
                                   std::to_string(kBatches) +
                                   " (independent batches, whose spread gives the standard "
                                   "error), not " +
                                   std::to_string(options.paths));
  raytrace::RayScene rays(scene);
  transport::ExactDirect exact(scene);
  const std::vector<EmitterSampler> emitters = emitter_samplers(scene);
  const Tracer tracer{scene, rays, exact, emitters, options.vertex_direct};
  const int per_batch = options.paths / kBatches;
  const int columns = grid_columns(per_batch), rows_of_grid = per_batch / columns;
  std::vector<PathReferenceRow> out(points.size());
  std::vector<Vec3> origin(points.size());
  // The probe points' faces and exact direct light, then the batches.
  tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t k) {
    PathReferenceRow& row = out[k];
    ProbeResult& r = row.total;
    r.point = points[k];
    r.face = find_face(scene, points[k].position, points[k].normal);
    if (r.face < 0) return;
    const scene::Face& face = scene.faces[r.face];
    // The point moved onto its face's plane (it may be up to 1e-6 m off it).
    origin[k] = points[k].position - face.normal * face.frame.height(points[k].position);
    row.direct = exact.irradiance(origin[k], face.normal, r.face);
  });
  std::vector<Rgb> batch_mean(points.size() * kBatches);
  std::vector<std::uint64_t> batch_hits(points.size() * kBatches, 0);
  Progress progress("path reference", points.size() * kBatches);
  const std::uint64_t base = Rng::mix(options.seed);
  tbb::parallel_for(std::size_t(0), points.size() * kBatches, [&](std::size_t task) {
    raytrace::set_ray_thread_flags();
    const std::size_t k = task / kBatches;
    const std::uint64_t batch = task % kBatches;
    const ProbeResult& r = out[k].total;
    if (r.face >= 0) {
      // The batch's own stream: from the seed, the point's index and the
      // batch, nothing else.
      Rng rng(base ^ Rng::mix(Rng::mix(std::uint64_t(k) + 0x632BE59BD9B4E019ULL) + batch));
      Rgb sum;
      for (int i = 0; i < per_batch; ++i) {
        double u1 = rng.uniform(), u2 = rng.uniform();
        if (options.stratified) {  // path i in stratum i of the batch's grid
          u1 = (i % columns + u1) / columns;
          u2 = (i / columns + u2) / rows_of_grid;
        }
        sum += tracer.trace(origin[k], r.face, u1, u2, rng, batch_hits[task]);
      }
      batch_mean[task] = sum * (1.0 / per_batch);
    }
    progress.advance();
  });
  progress.finish();
  for (std::size_t k = 0; k < points.size(); ++k) {
    PathReferenceRow& row = out[k];
    ProbeResult& r = row.total;
    if (r.face < 0) continue;
    Rgb mean, m2;
    for (int b = 0; b < kBatches; ++b) mean += batch_mean[k * kBatches + b] * (1.0 / kBatches);
    for (int b = 0; b < kBatches; ++b) {
      const Rgb d = batch_mean[k * kBatches + b] - mean;
      m2 += d * d;
      row.hits += batch_hits[k * kBatches + b];
    }
    const auto& mat = scene.material_of(r.face);
    r.irradiance = row.direct + mean;
    r.radiosity = mat.exitance + mat.reflectance * r.irradiance;
    for (int c = 0; c < 3; ++c)
      row.irradiance_se[c] = std::sqrt(m2[c] / (double(kBatches) * (kBatches - 1)));
    row.radiosity_se = mat.reflectance * row.irradiance_se;
    row.paths = options.paths;
  }
  return out;
}

double rms_relative_se(const std::vector<PathReferenceRow>& rows) {
  double sum = 0;
  std::size_t count = 0;
  for (const auto& row : rows) {
    if (row.total.face < 0) continue;
    for (int c = 0; c < 3; ++c) {
      if (!(row.total.irradiance[c] > 0)) continue;
      double rel = row.irradiance_se[c] / row.total.irradiance[c];
      sum += rel * rel;
      ++count;
    }
  }
  return count ? std::sqrt(sum / double(count)) : 0;
}

std::string path_reference_csv(const std::vector<PathReferenceRow>& rows) {
  std::ostringstream out;
  out << "x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b,H_se_r,H_se_g,H_se_b,B_se_r,B_se_g,B_se_b,paths\n";
  char buf[1024];
  for (const auto& row : rows) {
    const ProbeResult& r = row.total;
    const Vec3& p = r.point.position;
    if (r.face < 0) {
      std::snprintf(buf, sizeof buf,
                    "%.17g,%.17g,%.17g,-1,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,0\n", p.x,
                    p.y, p.z);
    } else {
      const Rgb &b = r.radiosity, &h = r.irradiance, &hs = row.irradiance_se,
                &bs = row.radiosity_se;
      std::snprintf(buf, sizeof buf,
                    "%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                    "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n",
                    p.x, p.y, p.z, r.face, b[0], b[1], b[2], h[0], h[1], h[2], hs[0], hs[1], hs[2],
                    bs[0], bs[1], bs[2], row.paths);
    }
    out << buf;
  }
  return out.str();
}

void write_path_reference_csv(const std::filesystem::path& path,
                              const std::vector<PathReferenceRow>& rows) {
  write_bytes_atomically(path, path_reference_csv(rows));
}

}  // namespace penumbra::output
