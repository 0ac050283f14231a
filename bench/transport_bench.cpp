// Transport-stage throughput on the Cornell box, against Embree's raw
// occlusion throughput on the very same segments (the ceiling), in one run.
//
//   build/release/bench/transport_bench --benchmark_repetitions=3
//       --benchmark_report_aggregates_only=true   (one command line)
//
// Everything runs on one thread (tbb::global_control) so that the ratio of
// transport rays/s to ceiling rays/s is a ratio of like with like; the
// transport/threads:2 case shows the parallel scaling. BM_DefaultMesh compares
// constant (linear:0) and linear (linear:1) elements on the same mesh, the
// Cornell box at the default element size: rows are elements or DOFs.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <map>

#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "transport/linear_transport.h"
#include "transport/transport.h"

using namespace penumbra;

namespace {

const scene::Scene& cornell() {
  static scene::Scene s = scene::load_scene(PENUMBRA_SOURCE_DIR "/scenes/cornell_box.json");
  return s;
}

// The uniform mesh of the Cornell box with about `target` elements.
const mesh::Mesh& mesh_with(int target) {
  static std::map<int, mesh::Mesh> cache;
  auto it = cache.find(target);
  if (it != cache.end()) return it->second;
  double lo = 0.005, hi = 0.5;
  mesh::Mesh best;
  for (int k = 0; k < 30; ++k) {
    double mid = std::sqrt(lo * hi);
    mesh::Mesh m = mesh::uniform_mesh(cornell(), mid);
    best = std::move(m);
    if (int(best.elements.size()) > target) lo = mid;
    else hi = mid;
    if (std::abs(int(best.elements.size()) - target) < target / 50) break;
  }
  return cache.emplace(target, std::move(best)).first->second;
}

const raytrace::RayScene& rays() {
  static raytrace::RayScene r(cornell());
  return r;
}

void BM_Transport(benchmark::State& state) {
  const int target = int(state.range(0));
  const int threads = int(state.range(1));
  const mesh::Mesh& m = mesh_with(target);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  transport::TransportOptions o;
  std::uint64_t ray_count = 0;
  double checksum = 0;
  for (auto _ : state) {
    transport::Transport t = transport::compute_transport(cornell(), m, rays(), o);
    ray_count = t.matrix_rays + t.direct_rays;
    checksum = 0;
    for (float f : t.form_factors) checksum += f;
    benchmark::DoNotOptimize(checksum);
  }
  state.counters["elements"] = double(m.elements.size());
  state.counters["rows/s"] = benchmark::Counter(double(m.elements.size()) * state.iterations(),
                                                benchmark::Counter::kIsRate);
  state.counters["rays/s"] =
      benchmark::Counter(double(ray_count) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["rays"] = double(ray_count);
  state.counters["checksum"] = checksum;
}

// The same segments as one single-threaded transport run, traced by bare
// rtcOccluded1 calls in a loop: what Embree alone can do on these rays.
void BM_EmbreeCeiling(benchmark::State& state) {
  const int target = int(state.range(0));
  const mesh::Mesh& m = mesh_with(target);
  static std::map<int, raytrace::SegmentLog> logs;
  if (!logs.count(target)) {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    raytrace::SegmentLog log;
    raytrace::set_thread_segment_log(&log);
    transport::compute_transport(cornell(), m, rays(), {});
    raytrace::set_thread_segment_log(nullptr);
    logs.emplace(target, std::move(log));
  }
  const raytrace::SegmentLog& log = logs.at(target);
  std::vector<std::uint8_t> hit;
  raytrace::set_ray_thread_flags();
  std::size_t blocked = 0;
  for (auto _ : state) {
    rays().occluded(log, hit);
    blocked = 0;
    for (auto h : hit) blocked += h;
    benchmark::DoNotOptimize(blocked);
  }
  state.counters["rays/s"] =
      benchmark::Counter(double(log.a.size()) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["rays"] = double(log.a.size());
  state.counters["blocked"] = double(blocked);
}

const mesh::Mesh& default_mesh() {
  static mesh::Mesh m = mesh::uniform_mesh(cornell(), mesh::default_max_edge(cornell()));
  return m;
}

void BM_DefaultMesh(benchmark::State& state) {
  const bool linear = state.range(0) != 0;
  const int threads = int(state.range(1));
  const mesh::Mesh& m = default_mesh();
  static const basis::Dofs dofs = basis::linear_dofs(default_mesh());
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  transport::TransportOptions o;
  std::uint64_t matrix_rays = 0, direct_rays = 0;
  int rows = 0;
  double checksum = 0, seconds_matrix = 0;
  for (auto _ : state) {
    transport::Transport t =
        linear ? transport::compute_linear_transport(cornell(), m, dofs, rays(), o)
               : transport::compute_transport(cornell(), m, rays(), o);
    rows = t.n;
    matrix_rays = t.matrix_rays;
    direct_rays = t.direct_rays;
    seconds_matrix = t.seconds_matrix;
    checksum = 0;
    for (float f : t.form_factors) checksum += f;
    benchmark::DoNotOptimize(checksum);
  }
  state.counters["elements"] = double(m.elements.size());
  state.counters["rows"] = rows;
  state.counters["rows/s"] =
      benchmark::Counter(double(rows) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["matrix_rays"] = double(matrix_rays);
  state.counters["direct_rays"] = double(direct_rays);
  state.counters["matrix_s"] = seconds_matrix;  // of the last iteration
  state.counters["checksum"] = checksum;
}

}  // namespace

BENCHMARK(BM_DefaultMesh)
    ->ArgNames({"linear", "threads"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 2})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Transport)
    ->ArgNames({"elements", "threads"})
    ->Args({1000, 1})
    ->Args({4000, 1})
    ->Args({4000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_EmbreeCeiling)->ArgName("elements")->Arg(1000)->Arg(4000)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
