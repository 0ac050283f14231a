#include "pipeline/secondary_sources.h"

#include <tbb/parallel_for.h>

#include <algorithm>

#include "transport/exact_direct.h"

namespace penumbra::pipeline {
namespace {

// Points a face's first-bounce power is estimated from, at least.
constexpr std::size_t kSamplesPerFace = 64;

}  // namespace

std::vector<SecondarySource> strongest_reflectors(const scene::Scene& scene, int count) {
  std::vector<SecondarySource> all;
  if (count <= 0) return all;
  const transport::ExactDirect exact(scene);
  const std::size_t m = scene.faces.size();
  std::vector<Rgb> reflected(m);
  tbb::parallel_for(std::size_t(0), m, [&](std::size_t f) {
    const scene::Face& face = scene.faces[f];
    const scene::Material& mat = scene.material_of(int(f));
    if (mat.emits() || mat.reflectance.max_component() <= 0) return;
    // The centroids of each triangle cut into 4^level similar pieces, with
    // at least kSamplesPerFace pieces over the face: the lamps' shadows fall
    // across a face, and a few points miss them (the Cornell box's floor at
    // three points a triangle: a mean red radiosity of 0.127 W/m^2, where
    // these pieces give 0.216).
    int level = 0;
    while ((std::size_t(1) << (2 * level)) * face.triangles.size() < kSamplesPerFace) ++level;
    const int cuts = 1 << level;
    Rgb sum;
    for (const auto& t : face.triangles) {
      const Vec3 &a = face.vertices[std::size_t(t[0])], &b = face.vertices[std::size_t(t[1])],
                 &c = face.vertices[std::size_t(t[2])];
      const double piece = 0.5 * length(cross(b - a, c - a)) / (double(cuts) * cuts);
      const Vec3 u = (b - a) * (1.0 / cuts), v = (c - a) * (1.0 / cuts);
      // Pieces (i, j) pointing up, centroid at a + (i + 1/3) u + (j + 1/3) v,
      // and pointing down, at a + (i + 2/3) u + (j + 2/3) v.
      for (int i = 0; i < cuts; ++i)
        for (int j = 0; i + j < cuts; ++j) {
          sum += exact.irradiance_in_doubles(a + u * (i + 1.0 / 3) + v * (j + 1.0 / 3), face.normal, int(f)) * piece;
          if (i + j + 1 < cuts)
            sum += exact.irradiance_in_doubles(a + u * (i + 2.0 / 3) + v * (j + 2.0 / 3), face.normal, int(f)) * piece;
        }
    }
    reflected[f] = mat.reflectance * sum;
  });
  for (std::size_t f = 0; f < m; ++f) {
    const double power = reflected[f][0] + reflected[f][1] + reflected[f][2];
    if (power > 0 && scene.faces[f].area > 0)
      all.push_back({int(f), reflected[f] * (1.0 / scene.faces[f].area), power});
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const SecondarySource& a, const SecondarySource& b) { return a.power > b.power; });
  if (all.size() > std::size_t(count)) all.resize(std::size_t(count));
  return all;
}

std::vector<discontinuity::CriticalSegment> secondary_segments(
    const scene::Scene& scene, const std::vector<SecondarySource>& sources,
    const discontinuity::CriticalOptions& options, discontinuity::CriticalStats* stats) {
  if (sources.empty()) return {};
  // The lights off, each source a material of its own that emits its mean
  // first-bounce radiosity.
  scene::Scene copy = scene;
  copy.point_lights.clear();
  for (auto& mat : copy.materials) mat.exitance = Rgb{};
  for (const SecondarySource& s : sources) {
    scene::Material mat = scene.material_of(s.face);
    mat.name += " (reflecting)";
    mat.exitance = s.radiosity;
    copy.materials.push_back(mat);
    copy.faces[std::size_t(s.face)].material = int(copy.materials.size()) - 1;
  }
  discontinuity::CriticalOptions o = options;
  o.eee = false;
  o.contact = false;
  discontinuity::CriticalStats pass;
  std::vector<discontinuity::CriticalSegment> out = discontinuity::critical_segments(copy, o, &pass);
  if (stats) {
    stats->wedges += pass.wedges;
    stats->candidate_pairs += pass.candidate_pairs;
    stats->culled_pairs += pass.culled_pairs;
    stats->power_culled_pairs += pass.power_culled_pairs;
    stats->out_of_reach_pairs += pass.out_of_reach_pairs;
    stats->outline_pairs += pass.outline_pairs;
    stats->hidden_pairs += pass.hidden_pairs;
    stats->face_visits += pass.face_visits;
    stats->seconds += pass.seconds;
  }
  return out;
}

std::vector<discontinuity::CriticalSegment> critical_segments_with_reflectors(
    const scene::Scene& scene, const discontinuity::CriticalOptions& options, int count,
    discontinuity::CriticalStats* stats, std::vector<SecondarySource>* sources) {
  std::vector<discontinuity::CriticalSegment> out =
      discontinuity::critical_segments(scene, options, stats);
  if (count <= 0) return out;
  const std::vector<SecondarySource> found = strongest_reflectors(scene, count);
  const std::vector<discontinuity::CriticalSegment> extra =
      secondary_segments(scene, found, options, stats);
  out.insert(out.end(), extra.begin(), extra.end());
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.face < b.face; });
  if (sources) *sources = found;
  return out;
}

}  // namespace penumbra::pipeline
