// Critical curves (Heckbert 1992, sections 2.1-2.2) and discontinuity meshing
// (section 2.3) against scene size: the Cornell box room with a grid of small
// boxes on its floor, at about 100, 1,000 and 10,000 faces.
//
// The command of docs/PERFORMANCE.md (on one line), about 2.5 minutes:
//   build/release/bench/discontinuity_bench --benchmark_repetitions=3
//       --benchmark_report_aggregates_only=true
//       --benchmark_out=discontinuity.csv --benchmark_out_format=csv
//
// The room is the geometry of scenes/cornell_box.json without its two blocks
// (floor, ceiling, the light 1 mm under it, three walls: 7 faces). On the
// floor stand rows x cols boxes of 5 faces each (no bottom), one per grid
// cell, 1 mm above the floor so that their bottom edges cast real (short)
// shadows instead of contact curves, which are not generated. Box heights are
// random, from a fixed seed. Two families of the same grids:
//   turned:1  each box turned about the vertical by a random angle in
//             [0, 90) degrees: the general case;
//   turned:0  the same boxes unturned, their edges parallel to the light's:
//             a shadow edge of a box edge then never meets one of a light
//             edge at a small angle (they are parallel or perpendicular).
// The general case is the one that matters. The aligned one is there
// because small angles between critical curves (box edges nearly parallel to
// light edges) are what made Delaunay refinement run away in the general
// case (docs/PERFORMANCE.md): the aligned family shows what meshing costs
// without them.
//
// Both stages run on one thread (tbb::global_control): the growth in faces is
// the quantity of interest, and the mesher's parallelism is per face, which
// the floor (one face receiving nearly every shadow) defeats anyway. The
// meshing benchmark meshes the segments of one (untimed) critical-curve run
// with a max_edge of 0.05 m, about a tenth of the room's side, whatever the
// scene, so that its cost reflects the segments and not a changing element
// size. Checksums (segment count and total length; element count and total
// area) make sure two timings are of the same computation.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "../tests/support/scenes.h"
#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"
#include "util/check.h"
#include "util/rng.h"

using namespace penumbra;

namespace {

constexpr double kMaxEdge = 0.05;  // metres; the room is 0.55 m on a side
constexpr double kGap = 0.001;     // boxes float 1 mm above the floor
constexpr std::uint64_t kSeed = 20261212;

// Box grids and the face counts they give (7 + 5 rows cols).
struct Grid {
  int rows, cols;
};
const std::map<int, Grid> kGrids = {
    {107, {4, 5}},     // 20 boxes
    {987, {14, 14}},   // 196 boxes
    {9907, {44, 45}},  // 1,980 boxes
};

// A box of `height` on the square footprint of side `side` centred at
// (cx, cz), turned by `angle` about the vertical (y), its bottom at y0: four
// sides and a top, counter-clockwise seen from outside, all one object.
void add_turned_box(scene::Scene& s, double cx, double cz, double side, double angle, double y0,
                    double height, int material, int object) {
  const double c = std::cos(angle) * side / 2, sn = std::sin(angle) * side / 2;
  // Footprint corners, turned: (-,-) (+,-) (+,+) (-,+) in (x, z), an order
  // that is clockwise seen from above (+y).
  const double ux[4] = {-1, 1, 1, -1}, uz[4] = {-1, -1, 1, 1};
  Vec3 bottom[4], top[4];
  for (int i = 0; i < 4; ++i) {
    const double x = cx + c * ux[i] - sn * uz[i], z = cz + sn * ux[i] + c * uz[i];
    bottom[i] = {x, y0, z};
    top[i] = {x, y0 + height, z};
  }
  test::add_face(s, {top[3], top[2], top[1], top[0]}, material, object);
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    test::add_face(s, {bottom[j], bottom[i], top[i], top[j]}, material, object);
  }
}

// The room of cornell_box.json with a rows x cols grid of boxes on the floor,
// turned at random or not. Both families draw the same numbers, so box k has
// the same height in both.
scene::Scene room_with_boxes(Grid grid, bool turned) {
  scene::Scene s = scene::load_scene(PENUMBRA_SOURCE_DIR "/scenes/cornell_box.json");
  std::vector<scene::Face> room;
  for (scene::Face& f : s.faces)
    if (s.object_names[std::size_t(f.object)].find("block") == std::string::npos)
      room.push_back(std::move(f));
  s.faces = std::move(room);
  int white = -1;
  for (std::size_t m = 0; m < s.materials.size(); ++m)
    if (s.materials[m].name == "white") white = int(m);
  PENUMBRA_CHECK(white >= 0);
  // The floor spans x in [0, 0.5496] (its back edge is the shorter) and z in
  // [0, 0.5592]; keep 2 cm from the walls.
  const double x0 = 0.02, x1 = 0.5296, z0 = 0.02, z1 = 0.5392;
  const double cell_x = (x1 - x0) / grid.cols, cell_z = (z1 - z0) / grid.rows;
  const double cell = std::min(cell_x, cell_z);
  // A turned square of side a needs a sqrt(2) a wide cell: leave 30% of it free.
  const double side = 0.7 * cell / std::numbers::sqrt2;
  Rng rng(kSeed);
  for (int r = 0; r < grid.rows; ++r)
    for (int c = 0; c < grid.cols; ++c) {
      const double angle = rng.uniform() * std::numbers::pi / 2;
      const double height = side * (0.5 + rng.uniform());
      const int object = int(s.object_names.size());
      s.object_names.push_back("box " + std::to_string(r) + "," + std::to_string(c));
      add_turned_box(s, x0 + (c + 0.5) * cell_x, z0 + (r + 0.5) * cell_z, side,
                     turned ? angle : 0.0, kGap, height, white, object);
    }
  return s;
}

using SceneKey = std::pair<int, bool>;  // (faces, turned)

const scene::Scene& scene_with(SceneKey key) {
  static std::map<SceneKey, scene::Scene> cache;
  auto it = cache.find(key);
  if (it == cache.end()) {
    it = cache.emplace(key, room_with_boxes(kGrids.at(key.first), key.second)).first;
    PENUMBRA_CHECK_EQ(int(it->second.faces.size()), key.first);
  }
  return it->second;
}

struct Curves {
  std::vector<discontinuity::CriticalSegment> segments;
  discontinuity::CriticalStats stats;
};

// One untimed critical-curve run per scene, the input of the meshing cases.
const Curves& curves_of(SceneKey key) {
  static std::map<SceneKey, Curves> cache;
  auto it = cache.find(key);
  if (it == cache.end()) {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    Curves c;
    c.segments = discontinuity::critical_segments(scene_with(key), {}, &c.stats);
    it = cache.emplace(key, std::move(c)).first;
  }
  return it->second;
}

double total_length(const std::vector<discontinuity::CriticalSegment>& segments) {
  double sum = 0;
  for (const auto& s : segments) sum += length(s.b - s.a);
  return sum;
}

// One set of counters for both stages: the CSV reporter wants the same
// columns in every row. The curve columns of a meshing row describe its
// input (the untimed run); the mesh columns of a curve row are 0.
struct Counters {
  std::size_t faces = 0, segments = 0, elements = 0;
  std::uint64_t wedges = 0, face_visits = 0;
  double length_sum = 0, area_sum = 0;  // the checksums
  std::size_t arrangement_edges = 0, unsnapped_faces = 0, unsplit_faces = 0;
  std::size_t steiner_points = 0, thin_elements = 0, skinny_elsewhere = 0;
  bool wedge_rate = false;  // wedges/s is the curves' rate; 0 on meshing rows

  void set(benchmark::State& state) const {
    auto& c = state.counters;
    c["faces"] = double(faces);
    c["wedges"] = double(wedges);
    c["visits/wedge"] = double(face_visits) / double(std::max<std::uint64_t>(wedges, 1));
    c["segments"] = double(segments);
    c["length_sum"] = length_sum;
    c["wedges/s"] = benchmark::Counter(wedge_rate ? double(wedges) * double(state.iterations()) : 0,
                                       benchmark::Counter::kIsRate);
    c["elements"] = double(elements);
    c["area_sum"] = area_sum;
    c["arr_edges"] = double(arrangement_edges);
    c["unsnapped"] = double(unsnapped_faces);
    c["unsplit_faces"] = double(unsplit_faces);
    c["steiner"] = double(steiner_points);
    c["thin_elements"] = double(thin_elements);
    c["skinny_elsewhere"] = double(skinny_elsewhere);
  }
};

SceneKey key_of(const benchmark::State& state) {
  return {int(state.range(0)), state.range(1) != 0};
}

void BM_CriticalCurves(benchmark::State& state) {
  const scene::Scene& s = scene_with(key_of(state));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  discontinuity::CriticalStats stats;
  std::vector<discontinuity::CriticalSegment> segments;
  for (auto _ : state) {
    segments = discontinuity::critical_segments(s, {}, &stats);
    benchmark::DoNotOptimize(segments.data());
  }
  Counters counters;
  counters.faces = s.faces.size();
  counters.wedges = stats.wedges;
  counters.face_visits = stats.face_visits;
  counters.segments = segments.size();
  counters.length_sum = total_length(segments);
  counters.wedge_rate = true;
  counters.set(state);
}

void BM_DiscontinuityMesh(benchmark::State& state) {
  const scene::Scene& s = scene_with(key_of(state));
  const Curves& c = curves_of(key_of(state));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  mesh::DiscontinuityMeshStats stats;
  std::size_t elements = 0;
  double area = 0;
  for (auto _ : state) {
    mesh::Mesh m = mesh::discontinuity_mesh(s, c.segments, kMaxEdge, &stats);
    benchmark::DoNotOptimize(m.elements.data());
    state.PauseTiming();
    elements = m.elements.size();
    area = 0;
    for (const mesh::Element& e : m.elements) area += e.area;
    m = {};  // freeing millions of elements is not the mesher's time
    state.ResumeTiming();
  }
  Counters counters;
  counters.faces = s.faces.size();
  counters.wedges = c.stats.wedges;
  counters.face_visits = c.stats.face_visits;
  counters.segments = c.segments.size();
  counters.length_sum = total_length(c.segments);
  counters.elements = elements;
  counters.area_sum = area;
  counters.arrangement_edges = stats.arrangement_edges;
  counters.unsnapped_faces = stats.unsnapped_faces;
  counters.unsplit_faces = stats.faces_without_constraint_splitting;
  counters.steiner_points = stats.steiner_points;
  counters.thin_elements = stats.thin_elements;
  // Elements under 20 degrees outside thin parts and flat ones (refused
  // refinements): 0 expected.
  counters.skinny_elsewhere = stats.skinny_elements_elsewhere;
  counters.set(state);
}

// The mesh as `penumbra solve` makes it (pipeline::lit_discontinuity_mesh):
// layers across penumbra strips, sized by the exact direct light, against
// the same mesher without them in the same run (layers:0; the same as
// BM_DiscontinuityMesh). The extra time is mostly the exact back-projections
// of the light at the layer columns and where strips end.
void BM_LitDiscontinuityMesh(benchmark::State& state) {
  const scene::Scene& s = scene_with(key_of(state));
  const Curves& c = curves_of(key_of(state));
  const bool layers = state.range(2) != 0;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  mesh::DiscontinuityMeshStats stats;
  std::size_t elements = 0;
  for (auto _ : state) {
    mesh::Mesh m = pipeline::lit_discontinuity_mesh(s, c.segments, kMaxEdge, &stats, layers);
    benchmark::DoNotOptimize(m.elements.data());
    state.PauseTiming();
    elements = m.elements.size();
    m = {};
    state.ResumeTiming();
  }
  state.counters["elements"] = double(elements);
  state.counters["layer_points"] = double(stats.layer_points);
  state.counters["steiner"] = double(stats.steiner_points);
}

}  // namespace

// The curves are cheap at every size: a short warm-up (at least one
// iteration) and Google Benchmark's own iteration count. The meshing cases
// run for up to 20 seconds: no warm-up beyond the untimed curve run, and one
// iteration per repetition.
BENCHMARK(BM_CriticalCurves)
    ->ArgNames({"faces", "turned"})
    ->ArgsProduct({{107, 987, 9907}, {0, 1}})
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_DiscontinuityMesh)
    ->ArgNames({"faces", "turned"})
    ->ArgsProduct({{107, 987, 9907}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK(BM_LitDiscontinuityMesh)
    ->ArgNames({"faces", "turned", "layers"})
    ->ArgsProduct({{107, 987}, {0, 1}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK_MAIN();
