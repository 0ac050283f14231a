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
//
// BM_ExactDirect: exact direct light (transport::ExactDirect::irradiance) at
// random points on random faces of generated offices of about 1k, 3k, 10k and
// 30k faces (`penumbra generate`, seed 1), on one thread (cpu_ms/pt: its CPU
// time per point), by path (ExactDirectOptions): 0 plain (every face tested,
// the boolean always run), 1 the BVH cull, 2 and the one-piece umbra test,
// 3 and the union umbra test, 4 and the hider cache and the receiver's hidden
// emitters (the default). The same points for every path
// of a size; each path's answers must be the same bits as those of the first
// path run on that office (the benchmark fails otherwise), and the checksum
// is their sum. docs/PERFORMANCE.md, "Exact direct light at scale".
//
//   build/release/bench/transport_bench --benchmark_filter=BM_ExactDirect
//       --benchmark_out=exact_direct.csv --benchmark_out_format=csv
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <bit>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <map>

#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/generate.h"
#include "scene/scene.h"
#include "support/surface_points.h"
#include "transport/exact_direct.h"
#include "transport/higher_order_transport.h"
#include "transport/transport.h"
#include "util/rng.h"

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
    for (float f : t.dense_matrix) checksum += f;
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
    for (float f : t.dense_matrix) checksum += f;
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

// A generated office of about `faces` faces (written once under the system's
// temporary folder, then loaded).
const scene::Scene& office(int faces) {
  static std::map<int, scene::Scene> cache;
  auto it = cache.find(faces);
  if (it != cache.end()) return it->second;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("penumbra_bench_office_" + std::to_string(faces));
  scene::GenerateOptions o;
  o.faces = std::size_t(faces);
  scene::write_generated_interior(dir / "office.json", o);
  return cache.emplace(faces, scene::load_scene((dir / "office.json").string())).first->second;
}

using Receiver = test::SurfacePoint;

// `count` points uniform on random triangles of random faces, fixed seed.
std::vector<Receiver> office_points(const scene::Scene& s, int count) {
  Rng rng(2024);
  return test::random_surface_points(s, std::size_t(count), rng);
}

// CPU time of this thread: the machine the figures come from is shared, and
// this is what other load disturbs least.
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Points per size: the plain path takes about 0.4 s a point at 30k faces,
// so that each size's plain run takes 2 to 20 s.
int office_point_count(int faces) {
  return faces <= 1000 ? 400 : faces <= 3000 ? 200 : faces <= 10000 ? 100 : 50;
}

void BM_ExactDirect(benchmark::State& state) {
  const int faces = int(state.range(0));
  const int path = int(state.range(1));
  const scene::Scene& s = office(faces);
  static std::map<int, std::vector<Receiver>> point_cache;
  if (!point_cache.count(faces)) point_cache[faces] = office_points(s, office_point_count(faces));
  const std::vector<Receiver>& pts = point_cache.at(faces);
  transport::ExactDirectOptions o;
  o.bvh_cull = path >= 1;
  o.umbra_test = path >= 2;
  o.union_umbra_test = path >= 3;
  o.hider_cache = path >= 4;
  o.receiver_cull = path >= 4;
  const transport::ExactDirect exact(s, o);
  int emitters = 0;
  for (int f = 0; f < int(s.faces.size()); ++f) emitters += s.material_of(f).emits() ? 1 : 0;
  transport::ExactDirectCounters counters;
  double checksum = 0, seconds = 0;
  std::vector<Rgb> answers(pts.size());
  for (auto _ : state) {
    counters = {};
    const double start = thread_seconds();
    for (std::size_t i = 0; i < pts.size(); ++i)
      answers[i] = exact.irradiance(pts[i].x, pts[i].n, pts[i].face, &counters);
    seconds += thread_seconds() - start;
    benchmark::DoNotOptimize(answers.data());
  }
  // Every path's answers against the first path run on this office: the
  // same bits, or the benchmark fails.
  static std::map<int, std::vector<Rgb>> first_answers;
  const std::vector<Rgb>& first = first_answers.emplace(faces, answers).first->second;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      checksum += answers[i][c];
      if (std::bit_cast<std::uint64_t>(answers[i][c]) != std::bit_cast<std::uint64_t>(first[i][c]))
        state.SkipWithError("the answers differ from the first path's");
    }
  const double n = double(pts.size());
  state.counters["faces"] = double(s.faces.size());
  state.counters["emitters"] = emitters;
  state.counters["points"] = n;
  state.counters["cpu_ms/pt"] = 1e3 * seconds / (n * double(state.iterations()));
  // Per point, of the last iteration: (point, emitter) pairs that searched,
  // faces given the whole-face tests, faces passing them (occluders in the
  // shaft; with the umbra tests, only those met before one ended the
  // search), pairs ended by the umbra test and by the union umbra test,
  // pairs that ran the boolean.
  state.counters["pairs/pt"] = double(counters.pairs) / n;
  state.counters["tested/pt"] = double(counters.faces_tested) / n;
  state.counters["shaft/pt"] = double(counters.faces_in_shaft) / n;
  state.counters["umbrae/pt"] = double(counters.umbrae) / n;
  state.counters["unions/pt"] = double(counters.union_umbrae) / n;
  state.counters["cached/pt"] = double(counters.cached_umbrae) / n;
  state.counters["booleans/pt"] = double(counters.booleans) / n;
  state.counters["checksum"] = checksum;  // sum of H over points and channels
}

}  // namespace

BENCHMARK(BM_ExactDirect)
    ->ArgNames({"faces", "path"})
    ->ArgsProduct({{1000, 3000, 10000, 30000}, {0, 1, 2, 3, 4}})
    ->Unit(benchmark::kMillisecond);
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
