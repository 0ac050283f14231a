// The critical-curve pass of one scene without and with EEE events
// (docs/PERFORMANCE.md, "EEE events"):
//   build/release/bench/eee_bench SCENE THREADS [REPETITIONS] [no-hidden-culls]
// prints, for EEE off and on, the least seconds of critical_segments over
// the repetitions, the segment count, the EEE pass's counts and a hash of
// the segments (FNV-1a over each one's ends, face and curve), so that two
// builds' timings can be checked to be of the same output. It uses only
// what the critical-curve pass had before its shaft culls, so that the
// same file builds against the older sources as the baseline; except
// `no-hidden-culls`, which turns off CriticalOptions::hidden_culls (the
// occluders one face hides from the whole light), for a baseline in one
// build.
#include <tbb/global_control.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "discontinuity/critical.h"
#include "scene/scene.h"

using namespace penumbra;

namespace {

std::uint64_t hash_of(const std::vector<discontinuity::CriticalSegment>& segments) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&](const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  for (const auto& c : segments) {
    const double v[4] = {c.a.x, c.a.y, c.b.x, c.b.y};
    add(v, sizeof v);
    h = (h ^ unsigned(c.face)) * 1099511628211ull;
    h = (h ^ unsigned(c.curve)) * 1099511628211ull;
  }
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: eee_bench SCENE THREADS [REPETITIONS]\n");
    return 2;
  }
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              std::size_t(std::max(1, std::atoi(argv[2]))));
  const scene::Scene scene = scene::load_scene(argv[1]);
  const int repetitions = argc > 3 ? std::max(1, std::atoi(argv[3])) : 1;
  const bool hidden_culls = !(argc > 4 && std::strcmp(argv[4], "no-hidden-culls") == 0);
  for (int eee = 0; eee < 2; ++eee) {
    double best = INFINITY;
    std::vector<discontinuity::CriticalSegment> segments;
    discontinuity::CriticalStats stats;
    for (int r = 0; r < repetitions; ++r) {
      discontinuity::CriticalOptions options;
      options.eee = eee == 1;
      options.hidden_culls = hidden_culls;
      stats = {};
      const auto t0 = std::chrono::steady_clock::now();
      segments = discontinuity::critical_segments(scene, options, &stats);
      best = std::min(
          best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf(
        "eee=%d seconds=%.4f segments=%zu in_front=%llu wedges=%llu hidden=%llu pairs=%llu triples=%llu "
        "curves=%llu pieces=%llu hash=%016llx\n",
        eee, best, segments.size(), (unsigned long long)stats.candidate_pairs,
        (unsigned long long)stats.wedges,
        (unsigned long long)stats.hidden_pairs, (unsigned long long)stats.eee_pairs,
        (unsigned long long)stats.eee_triples, (unsigned long long)stats.eee_curves,
        (unsigned long long)stats.eee_segments, (unsigned long long)hash_of(segments));
  }
}
