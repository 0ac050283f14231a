#include "pipeline/closure.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/sampling.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::pipeline {

namespace {
// What the rays from one face found, for one channel.
struct FaceRays {
  bool drains = false;       // a ray escaped, met a back side or a lower reflectance
  std::vector<int> targets;  // faces of reflectance 1 met on their front
};

FaceRays trace_face(const scene::Scene& scene, const raytrace::RayScene& rays, int f, int channel) {
  FaceRays out;
  const scene::Face& face = scene.faces[std::size_t(f)];
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& t : face.triangles) {
    const Vec3 &a = face.vertices[t[0]], &b = face.vertices[t[1]], &c = face.vertices[t[2]];
    total += 0.5 * length(cross(b - a, c - a));
    cumulative.push_back(total);
  }
  if (total <= 0) return out;
  // Off the face by a millionth of the scene, so that no ray meets the face
  // it leaves (the ray tracer works in floats).
  const double offset = 1e-6 * scene.diameter();
  Rng rng(Rng::mix(0x636C6F73ULL + std::uint64_t(f)));
  for (int k = 0; k < kClosureRaysPerFace && !out.drains; ++k) {
    // Triangles by area, stratified over the rays.
    const double pick = (k + rng.uniform()) / kClosureRaysPerFace * total;
    const std::size_t ti = std::size_t(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    const auto& t = face.triangles[std::min(ti, face.triangles.size() - 1)];
    const Vec3 x = square_to_triangle(rng.uniform(), rng.uniform(), face.vertices[t[0]],
                                      face.vertices[t[1]], face.vertices[t[2]]);
    // Cosine-distributed direction about the normal (Malley's method).
    const double u = rng.uniform(), phi = 2 * kPi * rng.uniform();
    const double r = std::sqrt(u);
    const Vec3 d = face.frame.u * (r * std::cos(phi)) + face.frame.v * (r * std::sin(phi)) +
                   face.normal * std::sqrt(std::max(0.0, 1 - u));
    const raytrace::Hit h = rays.intersect(x + face.normal * offset, d);
    if (!h.found || h.face == f) {
      out.drains = out.drains || !h.found;
      continue;
    }
    const scene::Face& g = scene.faces[std::size_t(h.face)];
    if (dot(g.normal, d) >= 0 || scene.material_of(h.face).reflectance[channel] < 1) {
      out.drains = true;
    } else {
      out.targets.push_back(h.face);
    }
  }
  std::sort(out.targets.begin(), out.targets.end());
  out.targets.erase(std::unique(out.targets.begin(), out.targets.end()), out.targets.end());
  return out;
}
}  // namespace

std::optional<ClosedReflectors> closed_reflectors(const scene::Scene& scene,
                                                  const raytrace::RayScene& rays) {
  const int n = int(scene.faces.size());
  for (int c = 0; c < 3; ++c) {
    std::vector<int> candidates;
    for (int f = 0; f < n; ++f)
      if (scene.material_of(f).reflectance[c] >= 1) candidates.push_back(f);
    if (candidates.empty()) continue;
    std::vector<FaceRays> found(static_cast<std::size_t>(n));
    tbb::parallel_for(std::size_t(0), candidates.size(), [&](std::size_t k) {
      raytrace::set_ray_thread_flags();
      found[std::size_t(candidates[k])] = trace_face(scene, rays, candidates[k], c);
    });
    // A face drains if it reaches a draining face: propagate to a fixed point.
    std::vector<char> drains(static_cast<std::size_t>(n), 0);
    for (int f : candidates) drains[std::size_t(f)] = found[std::size_t(f)].drains;
    for (bool changed = true; changed;) {
      changed = false;
      for (int f : candidates) {
        if (drains[std::size_t(f)]) continue;
        for (int g : found[std::size_t(f)].targets)
          if (drains[std::size_t(g)]) {
            drains[std::size_t(f)] = 1;
            changed = true;
            break;
          }
      }
    }
    ClosedReflectors closed;
    closed.channel = c;
    for (int f : candidates)
      if (!drains[std::size_t(f)]) closed.faces.push_back(f);
    if (!closed.faces.empty()) return closed;
  }
  return std::nullopt;
}

void refuse_closed_reflectors(const scene::Scene& scene, const raytrace::RayScene& rays) {
  const auto closed = closed_reflectors(scene, rays);
  if (!closed) return;
  static const char* kChannel[3] = {"red", "green", "blue"};
  const int first = closed->faces.front();
  // Appended piece by piece (GCC 12 misreads a long chain of + as an
  // overlapping copy).
  std::string rule = "face ";
  rule += std::to_string(first);
  rule += " and ";
  rule += std::to_string(closed->faces.size() - 1);
  rule += " other face(s) of reflectance 1 in ";
  rule += kChannel[closed->channel];
  rule +=
      " only see each other: the light they reflect can never leave them, so the "
      "interreflection has no finite solution (rule: a face of reflectance 1 must see, "
      "directly or through others, a face of lower reflectance or the outside); lower the "
      "reflectance, or solve with ";
  throw InputError(scene.faces[std::size_t(first)].source, rule + option("direct_only"));
}

}  // namespace penumbra::pipeline
