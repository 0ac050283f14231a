// The two-pass interreflection (RunOptions::indirect_mesh): a uniform
// constant solution of the whole scene, gathered once at the run's own
// collocation points with their exact direct light. Checked against the
// furnace's closed form and against the Cornell box's path-traced
// reference, whose distance must shrink as the global mesh is refined.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "output/error.h"
#include "pipeline/pipeline.h"
#include "scene/scene.h"
#include "output/path_reference.h"
#include "output/probe.h"
#include "support/csv.h"
#include "support/scenes.h"
#include "util/rng.h"

namespace penumbra::pipeline {
namespace {

// Closed cube of inward faces and a floating block inside, every face
// rho = 0.5 and E = 1: B = E / (1 - rho) = 2 everywhere. Quadratic
// elements on the discontinuity mesh, the global pass at 1/3 m. The
// deviation is ray noise, of both passes: measured 0.21% with the adaptive
// shadow rays (1 to 64 a pair), 0.052% with 64 a pair, 0.018% with 256
// (the global pass alone 0.17% with the adaptive rays). Pinned with 64 a
// pair at 0.1%, twice the measured: a bias in the gather of 0.1% would
// show, ray noise at this count does not.
TEST(TwoPass, FurnaceWithFloatingBlock) {
  scene::Scene s;
  const int m = test::add_material(s, "furnace", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, m, 0);
  test::add_box(s, {0.3, 0.3, 0.1}, {0.6, 0.7, 0.4}, false, m, 1);
  RunOptions o;
  o.max_edge = 1.0 / 3;
  o.indirect_mesh = 1.0 / 3;
  o.transport.visibility_samples = 64;
  const Solution sol = run(s, o);
  EXPECT_GT(sol.indirect.unknowns, 0);
  EXPECT_EQ(sol.hierarchy.links, 0u);  // no operator on the fine mesh
  double worst = 0;
  for (const Rgb& b : sol.radiosity) worst = std::max(worst, std::abs(b[0] - 2.0) / 2.0);
  std::printf("furnace, two passes: %d DOFs from %d global elements, worst |B - 2| / 2 %.5f\n",
              unknown_count(sol), sol.indirect.unknowns, worst);
  EXPECT_LT(worst, 0.001);
}

const std::string kSource = PENUMBRA_SOURCE_DIR;

// The furnace's stored B at `points` (each on a face), within 0.006 of 2
// (0.3%, the bound of the contact tests below); prints the worst.
void expect_furnace_at(const scene::Scene& s, const Solution& sol,
                       const std::vector<output::ProbePoint>& points, const char* where) {
  const auto probed = output::probe(s, sol, points);
  double worst = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    ASSERT_GE(probed[k].face, 0) << "point " << k << " on no face";
    worst = std::max(worst, std::abs(probed[k].radiosity[0] - 2));
    EXPECT_NEAR(probed[k].radiosity[0], 2, 0.006) << "at " << points[k].position;
  }
  std::printf("furnace %s, two passes: worst |B - 2| %.5f\n", where, worst);
}

// The furnace at a contact: a kerb 1 cm thick and 1.5 cm tall standing on
// the floor of the closed room, every face rho = 0.5 and E = 1, so B = 2 at
// every point. The global mesh follows the contact segments, so no global
// element straddles the kerb's footprint, whose buried part no light
// reaches. At 21 points on the kerb's side, 1 to 14 mm up, and 9 on the
// floor in front, 1 to 6 mm from it: measured at worst 0.00092 from 2 (ray
// noise). Pinned at 0.006 (0.3%). Without the contact segments in the
// global mesh, 0.174 low at the side's foot (8.7%; 8.8% in
// bench/scale/contact_furnace.py, with either global mesh size).
TEST(TwoPass, TheFurnaceHoldsAtTheFootOfASolidStandingOnAFace) {
  scene::Scene s;
  const int glow = test::add_material(s, "glow", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, glow, 0);
  test::add_box(s, {0.3, 0.5, 0}, {0.7, 0.51, 0.015}, false, glow, 1);
  RunOptions o;
  o.max_edge = 0.2;
  o.indirect_mesh = 0.2;
  const Solution sol = run(s, o);
  std::vector<output::ProbePoint> points;
  for (double x : {0.35, 0.5, 0.65}) {
    for (double z : {0.001, 0.0025, 0.005, 0.0075, 0.01, 0.0125, 0.014})
      points.push_back({{x, 0.5, z}, {0, -1, 0}});  // the kerb's side facing -y
    for (double d : {0.001, 0.003, 0.006})
      points.push_back({{x, 0.5 - d, 0}, {0, 0, 1}});  // the floor in front of it
  }
  expect_furnace_at(s, sol, points, "at a kerb");
}

// The same at the feet of four boxes turned by random angles (so their
// footprints' corners come from two sides each, apart by rounding), apart
// from each other, 1 to 5 cm tall: at the middle of each side 1 mm up, and
// on the floor 2 mm in front of it. Measured at worst 0.0013 from 2
// (0.07%); without the contact segments in the global mesh 0.217 (10.9%).
// Pinned at 0.3%, as above.
TEST(TwoPass, TheFurnaceHoldsAtTheFeetOfTurnedBoxes) {
  scene::Scene s;
  const int glow = test::add_material(s, "glow", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, glow, 0);
  Rng rng(3);
  struct Placed { double x, y, r; };
  std::vector<Placed> placed;
  std::vector<output::ProbePoint> points;
  while (placed.size() < 4) {
    const double cx = 0.2 + 0.6 * rng.uniform(), cy = 0.2 + 0.6 * rng.uniform();
    const double hx = 0.03 + 0.05 * rng.uniform(), hy = 0.005 + 0.035 * rng.uniform();
    const double hz = 0.01 + 0.04 * rng.uniform(), a = kPi * rng.uniform();
    const double r = std::hypot(hx, hy);
    bool apart = true;
    for (const Placed& p : placed) apart = apart && std::hypot(cx - p.x, cy - p.y) > r + p.r + 0.01;
    if (!apart) continue;
    placed.push_back({cx, cy, r});
    const double c = std::cos(a), sn = std::sin(a);
    auto at = [&](double x, double y, double z) { return Vec3{cx + c * x - sn * y, cy + sn * x + c * y, z}; };
    const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
    std::vector<Vec3> foot, top;
    for (int k = 0; k < 4; ++k) {
      foot.push_back(at(sx[k] * hx, sy[k] * hy, 0));
      top.push_back(at(sx[k] * hx, sy[k] * hy, hz));
    }
    const int object = int(placed.size());
    test::add_face(s, top, glow, object);
    for (int k = 0; k < 4; ++k) {
      const Vec3 a0 = foot[std::size_t(k)], a1 = foot[std::size_t((k + 1) % 4)];
      test::add_face(s, {a0, a1, top[std::size_t((k + 1) % 4)], top[std::size_t(k)]}, glow, object);
      const Vec3 mid = (a0 + a1) * 0.5;
      const Vec3 out = normalize(Vec3{(a1 - a0).y, -(a1 - a0).x, 0});  // the side faces outward
      points.push_back({mid + Vec3{0, 0, 0.001}, out});
      points.push_back({mid + out * 0.002, {0, 0, 1}});
    }
  }
  RunOptions o;
  o.max_edge = 0.25;
  o.indirect_mesh = 0.25;
  const Solution sol = run(s, o);
  expect_furnace_at(s, sol, points, "at the feet of four turned boxes");
}

// The stored B (as probe interpolates it from the basis) of the default
// method (discontinuity mesh, quadratic elements) in two passes, at the 679
// points of bench/scale/cornell_points.csv against the path-traced
// reference bench/scale/cornell_reference.csv (exact direct light plus
// 262,144 paths a point; its RMS relative standard error 0.146%, so errors
// above about 0.3% are resolved): relative RMS over points and channels,
// sqrt(sum (B - B_ref)^2 / sum B_ref^2). Measured: 0.398% with the global
// mesh at 0.1 m (4,177 elements, graded near surfaces and split along the
// contacts), 0.340% at 0.05 m (10,642); with a uniform global mesh split
// along the contacts 0.579% (956 elements) and 0.300% (3,992), without the
// contacts 0.78% and 0.40%; the one-pass solution of the same mesh is
// 0.26% (with the global elements' direct light taken at their centroids
// instead of their means, 0.62% and 0.27% here, but 6.6% median at desks
// in a sunlit office: docs/PERFORMANCE.md, "Two passes"). Pinned at 0.5%
// and 0.45%, margins of 1.26 and 1.32 (ray noise of both passes moves them
// by a few hundredths of a percent), and the finer must be better.
// Deliberate bugs tried: the global solution's B gathered in place of its
// R (the lamp's light counted twice): 57%; the global mesh left uniform:
// 0.579% at 0.1 m.
TEST(TwoPass, StoredRadiosityAgreesWithThePathTracedReference) {
  const scene::Scene s = scene::load_scene(kSource + "/scenes/cornell_box.json");
  const test::Table ref = test::read_csv(kSource + "/bench/scale/cornell_reference.csv");
  const std::vector<output::ProbePoint> points =
      output::read_probe_points(kSource + "/bench/scale/cornell_points.csv");
  ASSERT_EQ(points.size(), ref.rows.size());
  const int b[3] = {ref.column("B_r"), ref.column("B_g"), ref.column("B_b")};
  double previous = 1;
  for (const auto& [global, bound] : {std::pair{0.1, 0.005}, std::pair{0.05, 0.0045}}) {
    RunOptions o;
    o.indirect_mesh = global;
    const Solution sol = run(s, o);
    const auto probed = output::probe(s, sol, points);
    double e2 = 0, n2 = 0;
    for (std::size_t k = 0; k < points.size(); ++k)
      for (int c = 0; c < 3; ++c) {
        const double r = ref.rows[k][std::size_t(b[c])];
        e2 += (probed[k].radiosity[c] - r) * (probed[k].radiosity[c] - r);
        n2 += r * r;
      }
    const double e = std::sqrt(e2 / n2);
    std::printf("global mesh %.2f m (%d elements), %d DOFs: relative RMS %.3f%%\n", global,
                sol.indirect.unknowns, unknown_count(sol), 100 * e);
    EXPECT_LT(e, bound) << "global mesh " << global;
    EXPECT_LT(e, previous);
    previous = e;
  }
}

// A small lamp 2 cm over the floor of a closed room lights a sharp patch
// a few centimetres wide; the ceiling sees only what the patch and the
// rest reflect. The global mesh (0.25 m) is coarser than the patch: its
// elements must carry the patch's power (the mean of the fine mesh's
// direct light over each), not their centroid's sample of it. At nine
// ceiling points against the path-traced reference (1,048,576 paths a
// point, standard error 1.0% to 1.6%), measured: at worst 9.3% with the
// global mesh graded near the lamp (7.5% with a uniform one: the patch's
// light smeared over the ceiling's 0.25 m fine elements, whose one-pass
// solution is 15% off at worst here); with centroid samples, 82% too dark.
// Pinned at 12%.
TEST(TwoPass, ASharpPatchSmallerThanAGlobalElementLightsTheRoomWithItsPower) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(100));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, grey, 0);
  test::add_rect_z(s, 0.25, 0.29, 0.69, 0.73, 0.02, false, lamp, 1);
  RunOptions o;
  o.max_edge = 0.25;
  o.indirect_mesh = 0.25;
  const Solution sol = run(s, o);
  std::vector<output::ProbePoint> points;
  for (double x : {0.2, 0.5, 0.8})
    for (double y : {0.2, 0.5, 0.8}) points.push_back({{x, y, 1.0}, {0, 0, -1}});
  const auto probed = output::probe(s, sol, points);
  output::PathReferenceOptions po;
  po.paths = 1048576;
  const auto ref = output::path_reference(s, points, po);
  double worst = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double b = probed[k].radiosity[0], r = ref[k].total.radiosity[0];
    const double se = ref[k].radiosity_se[0];
    std::printf("ceiling (%.1f, %.1f): B %.5f, reference %.5f +- %.5f\n", points[k].position.x,
                points[k].position.y, b, r, se);
    worst = std::max(worst, std::abs(b - r) / r);
    EXPECT_LT(std::abs(b - r), 0.12 * r) << "at " << points[k].position << " (standard error " << se << ")";
  }
  std::printf("worst relative difference %.2f%%\n", 100 * worst);
}

// The gather cache (pipeline/gather_cache.h, on by default) against a
// gather at every DOF, on a lit room with a block standing on the floor
// (a contact) and one floating: the L2 difference of B - E over the
// surfaces (output::error_between) and how many DOFs were gathered. The
// gathered DOFs' values are the every-point run's own (the same seeds), so
// the difference is the interpolation's alone. Measured: 5,754 of 7,094
// DOFs gathered, 0.070%. Pinned at 0.15% and nine tenths of the DOFs.
// Deliberate bugs tried: the distance ignored (every record reaching a
// global element, 1,547 gathered) 0.91%; the clearance left out (the
// harmonic mean distance alone, which counts only what a point sees)
// 0.31%. (Records crossing a contact and disagreeing records left in
// reach are caught by GatherCache.*, tests/pipeline.)
TEST(TwoPass, TheGatherCacheAgreesWithAGatherAtEveryPoint) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.6));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(20));
  test::add_box(s, {0, 0, 0}, {2, 2, 1.5}, true, grey, 0);
  test::add_box(s, {0.4, 0.5, 0}, {0.9, 0.9, 0.5}, false, grey, 1);
  test::add_box(s, {1.1, 1.0, 0.3}, {1.5, 1.6, 0.6}, false, grey, 2);
  test::add_rect_z(s, 0.8, 1.2, 0.8, 1.2, 1.49, false, lamp, 3);
  RunOptions o;
  o.max_edge = 0.25;
  o.indirect_mesh = 0.25;
  const Solution cached = run(s, o);
  o.gather_accuracy = 0;
  const Solution every = run(s, o);
  const output::L2Difference d = output::error_between(s, cached, every, {2, false});
  std::printf("gather cache: %zu of %d DOFs gathered in %d lattices, L2 of B - E from every point %.4f%%\n",
              cached.indirect.gathers, unknown_count(cached), cached.indirect.gather_levels,
              100 * d.summary_relative);
  EXPECT_EQ(every.indirect.gathers, std::size_t(unknown_count(every)));
  EXPECT_LT(cached.indirect.gathers, 0.9 * unknown_count(cached));
  EXPECT_LT(d.summary_relative, 0.0015);
}

// Both passes seed their rays by the unknown, not the thread, and the
// global elements' means are summed in element order: the same bits for
// any thread count.
TEST(TwoPass, IdenticalForAnyThreadCount) {
  const scene::Scene s = scene::load_scene(kSource + "/scenes/cornell_box.json");
  RunOptions o;
  o.max_edge = 0.1;
  o.indirect_mesh = 0.1;
  const Solution many = run(s, o);
  Solution one;
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    one = run(s, o);
  }
  ASSERT_EQ(many.radiosity.size(), one.radiosity.size());
  for (std::size_t i = 0; i < one.radiosity.size(); ++i) EXPECT_EQ(many.radiosity[i], one.radiosity[i]);
}

}  // namespace
}  // namespace penumbra::pipeline
