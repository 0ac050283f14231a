// The path-traced reference of total light at probe points; the estimator,
// its unbiasedness and the bound on what the depth cap leaves out are in
// path_reference.h.
#include "output/path_reference.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "raytrace/ray_scene.h"
#include "transport/exact_direct.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/rng.h"

namespace penumbra::output {
namespace {

// A direction from the cosine-weighted hemisphere above a face (density
// cos(theta) / pi): Malley's method, a uniform point of the unit disc lifted
// onto the hemisphere, in the face's orthonormal frame.
Vec3 cosine_direction(const Frame& frame, Rng& rng) {
  double u1 = rng.uniform(), u2 = rng.uniform();
  double r = std::sqrt(u1), phi = 2 * kPi * u2;
  double z = std::sqrt(std::max(0.0, 1 - u1));
  return frame.u * (r * std::cos(phi)) + frame.v * (r * std::sin(phi)) + frame.n * z;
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

// One path's estimate of H_indirect at x (on face `face`): the sum over its
// vertices y_k of T_k H_direct(y_k) (path_reference.h). Counts the vertices
// into `hits`.
Rgb trace_path(const scene::Scene& scene, const raytrace::RayScene& rays,
               const transport::ExactDirect& exact, Vec3 x, int face, Rng& rng,
               std::uint64_t& hits) {
  Rgb estimate, throughput = Rgb::all(1);
  for (int k = 0; k < kMaxPathHits; ++k) {
    const scene::Face& from = scene.faces[face];
    Vec3 d = cosine_direction(from.frame, rng);
    raytrace::Hit h = closest_hit(rays, x, from.normal, face, d);
    if (!h.found) break;  // left the scene
    const scene::Face& to = scene.faces[h.face];
    // The back of a one-sided face reflects nothing (and a grazing hit, at
    // cosine 0, carries nothing either).
    if (dot(d, to.normal) >= 0) break;
    const Rgb& rho = scene.material_of(h.face).reflectance;
    throughput = throughput * rho;
    if (throughput.is_zero()) break;  // a black face: nothing further counts
    // The hit moved onto its face's plane (Embree works in float).
    Vec3 y = h.point - to.normal * to.frame.height(h.point);
    // Only the reflected part rho H of the hit's radiosity: its exitance E,
    // if it emits, reached x through H_direct(x) already.
    estimate += throughput * exact.irradiance(y, to.normal, h.face);
    ++hits;
    // Russian roulette: go on with probability q, dividing by it.
    double q = rho.max_component();
    if (!(rng.uniform() < q)) break;
    throughput = throughput * (1 / q);
    x = y;
    face = h.face;
  }
  return estimate;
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
  if (options.paths < 2)
    throw InputError("--paths", "at least 2 paths per point are needed for a standard error");
  raytrace::RayScene rays(scene);
  transport::ExactDirect exact(scene);
  std::vector<PathReferenceRow> out(points.size());
  Progress progress("path reference", points.size());
  const std::uint64_t base = Rng::mix(options.seed);
  tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t k) {
    raytrace::set_ray_thread_flags();
    PathReferenceRow& row = out[k];
    ProbeResult& r = row.total;
    r.point = points[k];
    r.face = find_face(scene, points[k].position, points[k].normal);
    if (r.face < 0) {
      progress.advance();
      return;
    }
    const scene::Face& face = scene.faces[r.face];
    // The point moved onto its face's plane (it may be up to 1e-6 m off it).
    Vec3 x = points[k].position - face.normal * face.frame.height(points[k].position);
    row.direct = exact.irradiance(x, face.normal, r.face);
    // The point's own stream: from the seed and its index, nothing else.
    Rng rng(base ^ Rng::mix(std::uint64_t(k) + 0x632BE59BD9B4E019ULL));
    // Welford's running mean and sum of squared deviations per channel.
    Rgb mean, m2;
    for (int i = 0; i < options.paths; ++i) {
      Rgb e = trace_path(scene, rays, exact, x, r.face, rng, row.hits);
      for (int c = 0; c < 3; ++c) {
        double delta = e[c] - mean[c];
        mean[c] += delta / (i + 1);
        m2[c] += delta * (e[c] - mean[c]);
      }
    }
    const double n = options.paths;
    const auto& mat = scene.material_of(r.face);
    r.irradiance = row.direct + mean;
    r.radiosity = mat.exitance + mat.reflectance * r.irradiance;
    for (int c = 0; c < 3; ++c) row.irradiance_se[c] = std::sqrt(m2[c] / (n - 1) / n);
    row.radiosity_se = mat.reflectance * row.irradiance_se;
    row.paths = options.paths;
    progress.advance();
  });
  progress.finish();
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
