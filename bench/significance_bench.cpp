// The significance pass of the critical curves against scene size: the
// generated offices of about 1,000 to 30,000 faces, at T = 0.03 with 1 m
// elements, with the faces the power bound drops left out a BVH node at a
// time (CriticalOptions::reach_culls, the default) and looked at one by one
// (off), in the same run. Both give the same segments (ReachCulls.*); the
// counters say how many pairs each looked at.
//
// The command of docs/PERFORMANCE.md ("Significance out of reach"):
//   build/release/bench/significance_bench --benchmark_repetitions=1
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <map>

#include "discontinuity/critical.h"
#include "support/scenes.h"

using namespace penumbra;

namespace {

const scene::Scene& office(int faces) {
  static std::map<int, scene::Scene> cache;
  auto it = cache.find(faces);
  if (it == cache.end()) it = cache.emplace(faces, test::generated_office(faces)).first;
  return it->second;
}

// Arguments: faces, reach culls (1) or not (0). One thread: the growth is
// the quantity of interest.
void BM_SignificancePass(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const scene::Scene& s = office(int(state.range(0)));
  discontinuity::CriticalOptions o;
  o.significance = 0.03;
  o.element_size = 1.0;
  o.eee = false;
  o.reach_culls = state.range(1) != 0;
  discontinuity::CriticalStats stats;
  std::size_t segments = 0;
  for (auto _ : state) {
    stats = {};
    segments = discontinuity::critical_segments(s, o, &stats).size();
    benchmark::DoNotOptimize(segments);
  }
  state.counters["faces"] = double(s.faces.size());
  state.counters["segments"] = double(segments);
  state.counters["pairs_in_front"] = double(stats.candidate_pairs);
  state.counters["pairs_looked_at"] = double(stats.candidate_pairs - stats.out_of_reach_pairs);
}
BENCHMARK(BM_SignificancePass)
    ->ArgsProduct({{1000, 3000, 10000, 30000}, {0, 1}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
