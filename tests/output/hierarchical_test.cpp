// The hierarchical transport (transport/hierarchical.h) against the dense
// matrix it replaces, on the same mesh and basis: the L2 difference of
// B - E (penumbra error's measure), its fall as the link tolerance shrinks,
// independence of the thread count, and the memory refusal.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "output/error.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"
#include "support/cli.h"

namespace penumbra {
namespace {

scene::Scene cornell() {
  return scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json");
}

pipeline::Solution solve_with(const scene::Scene& s, basis::Kind basis, transport::TransportKind kind,
                           double tolerance = 0.15, double max_edge = 0, bool receiver_groups = true) {
  pipeline::RunOptions o;
  o.transport.receiver_groups = receiver_groups;
  o.mesh = "uniform";
  o.basis = basis;
  o.max_edge = max_edge;
  o.transport.kind = kind;
  o.transport.link_tolerance = tolerance;
  return pipeline::run(s, o);
}

double difference(const scene::Scene& s, const pipeline::Solution& a, const pipeline::Solution& b) {
  return output::error_between(s, a, b).summary_relative;
}

// The bound is 0.2% for every basis. Measured at the default link
// tolerance 0.15 on the default Cornell mesh (quadratic at max-edge 0.07),
// with contribution weighting and receiver groups: constant 0.092%, linear
// 0.096%, quadratic 0.112% (without groups 0.105%, 0.108%, 0.128%; groups
// deciding links whatever their size seen from the node: 0.103%, 0.107%,
// 0.126%; 0.084%, 0.101%, 0.124% by geometry alone; one ray per faint
// near-field pair for P2 as well measured 0.209%); two dense solutions with
// different seeds differ by 0.056% (ray noise), the floor under any
// comparison.
TEST(HierarchicalTransport, AgreesWithDenseOnTheCornellBoxWithinTwoTenthsOfAPercent) {
  const scene::Scene s = cornell();
  for (basis::Kind basis : {basis::Kind::kConstant, basis::Kind::kLinear, basis::Kind::kQuadratic}) {
    SCOPED_TRACE(basis::kind_name(basis));
    // Quadratic on a coarser mesh: its dense matrix at the default size takes
    // 7 s, more than the suite should spend here.
    const double max_edge = basis == basis::Kind::kQuadratic ? 0.07 : 0;
    pipeline::Solution h = solve_with(s, basis, transport::TransportKind::kHierarchical, 0.15, max_edge);
    pipeline::Solution d = solve_with(s, basis, transport::TransportKind::kDense, 0.15, max_edge);
    ASSERT_TRUE(h.converged);
    EXPECT_GT(h.hierarchy.links, 0u);
    EXPECT_GT(h.hierarchy.near_entries, 0u);
    const double e = difference(s, h, d);
    std::printf("%s: %.4f%% from dense\n", basis::kind_name(basis).c_str(), 100 * e);
    EXPECT_LT(e, 0.002);
  }
}

// The accuracy knob: halving the tolerance lowers the difference from the
// dense solution. Measured (constant elements): 0.440%, 0.147%, 0.043% at
// 0.4, 0.2, 0.1. Pinned with a margin of about 1.6x: below 0.6%, 0.2% and
// 0.1% (the finest is then near the 0.056% ray-noise floor). The coarsest
// must also be off by more than 0.2% (so the test notices a knob that does
// nothing). Deliberate bugs these bounds catch (tried): links without the
// kernel gradient term (1.40%, 0.32%, 0.047%), links without visibility
// (2.7%, 0.62%), partly visible links never refined (0.95%, 0.45%, 0.12%).
TEST(HierarchicalTransport, LinkToleranceHalvedLowersTheError) {
  const scene::Scene s = cornell();
  const pipeline::Solution d = solve_with(s, basis::Kind::kConstant, transport::TransportKind::kDense);
  double previous = 1;
  std::size_t previous_links = 0;
  for (double tolerance : {0.4, 0.2, 0.1}) {
    pipeline::Solution h =
        solve_with(s, basis::Kind::kConstant, transport::TransportKind::kHierarchical, tolerance);
    const double e = difference(s, h, d);
    std::printf("link tolerance %.2f: %.4f%% from dense, %zu links, %zu near entries\n", tolerance,
                100 * e, h.hierarchy.links, h.hierarchy.near_entries);
    EXPECT_LT(e, 0.8 * previous) << "tolerance " << tolerance;
    if (tolerance == 0.4) {
      EXPECT_GT(e, 0.002);
      EXPECT_LT(e, 0.006);
    }
    if (tolerance == 0.2) {
      EXPECT_LT(e, 0.002);
    }
    if (tolerance == 0.1) {
      EXPECT_LT(e, 0.001);
    }
    EXPECT_NE(h.hierarchy.links + h.hierarchy.near_entries, previous_links);
    previous = e;
    previous_links = h.hierarchy.links + h.hierarchy.near_entries;
  }
}

// Two rooms side by side with a door between them (tests/data/scenes/
// two_rooms.json: each wall with the door is one U-shaped face; the lamp in
// one room, a block in the other, which the door lets light into). Most of
// the second room is hidden from the first by one wall, and the walk drops
// those nodes without rays (box_hidden_by_polygon; with receiver groups,
// polygon_hidden_by_polygon from the group's rectangle); what it drops must
// be what every ray would have found blocked, so the solution stays the
// dense one's. Measured at max-edge 0.3 (2,766 elements): 0.137% from
// dense without groups, 26,855 nodes dropped by the points' walks; with
// groups 0.120%, 2,582 nodes dropped by 203 groups and 115,821 by the
// points' own walks (which start from the faces that hid their group's
// nodes); two dense solutions of different seeds differ by 0.049%. A
// drop that ignores the door (no edge crossing test in
// box_hidden_by_polygon) measured 1.46%.
TEST(HierarchicalTransport, NodesHiddenBehindAWallAreDroppedWithoutChangingTheSolution) {
  const scene::Scene s =
      scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/two_rooms.json");
  pipeline::Solution d = solve_with(s, basis::Kind::kConstant, transport::TransportKind::kDense, 0.15, 0.3);
  for (bool groups : {false, true}) {
    SCOPED_TRACE(groups ? "receiver groups" : "every point alone");
    pipeline::Solution h =
        solve_with(s, basis::Kind::kConstant, transport::TransportKind::kHierarchical, 0.15, 0.3, groups);
    ASSERT_TRUE(h.converged);
    std::printf("%s: %.4f%% from dense, %zu nodes dropped by points, %zu by %zu groups\n",
                groups ? "groups" : "points", 100 * difference(s, h, d), h.hierarchy.hidden_nodes,
                h.hierarchy.group_hidden, h.hierarchy.receiver_groups);
    EXPECT_GT(h.hierarchy.hidden_nodes + h.hierarchy.group_hidden, groups ? 1'000u : 10'000u);
    EXPECT_LT(difference(s, h, d), 0.002);
  }
}

// Relative RMS difference of B - E between two solutions of one mesh,
// over the constant elements whose centroid satisfies `keep`.
template <class Keep>
double element_difference(const pipeline::Solution& a, const pipeline::Solution& b, Keep keep) {
  double num = 0, den = 0;
  for (std::size_t e = 0; e < a.mesh.elements.size(); ++e) {
    if (!keep(a.mesh.elements[e].centroid)) continue;
    for (int c = 0; c < 3; ++c) {
      const double x = a.reflected[e][c], y = b.reflected[e][c];
      num += (x - y) * (x - y) * a.mesh.elements[e].area;
      den += y * y * a.mesh.elements[e].area;
    }
  }
  return std::sqrt(num / den);
}

// Contribution weighting (TransportOptions::contribution_weighted): nodes
// whose light is faint are linked earlier and traced with fewer rays. On
// the two rooms the second room gets only what comes through the door, so
// it is where rays are saved and where an error would show: each room is
// compared with the dense solution separately. Measured at max-edge 0.3
// (2,766 elements): 7.36 M rays weighted against 9.34 M by geometry alone
// (0.79); from dense, the lit room 0.091% weighted and 0.077% by geometry,
// the dark room 1.18% and 1.06% (1.23% and 1.14% with seed 7), the whole
// 0.137% and 0.120%; two dense solutions of different seeds differ by
// 0.38% in the dark room and 0.036% in the lit one. The bounds: at most
// 0.85 of the rays (a weighting that does nothing fails), the whole within
// the transport's 0.2%, the dark room within 1.6% (1.3 times the measured).
// Deliberate bugs tried are listed in docs/testing.md.
TEST(HierarchicalTransport, FaintLightIsTracedWithFewerRaysAndTheSolutionStaysDense) {
  const scene::Scene s =
      scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/two_rooms.json");
  auto solve = [&](transport::TransportKind kind, bool weighted) {
    pipeline::RunOptions o;
    o.mesh = "uniform";
    o.basis = basis::Kind::kConstant;
    o.max_edge = 0.3;
    o.transport.kind = kind;
    o.transport.contribution_weighted = weighted;
    return pipeline::run(s, o);
  };
  const pipeline::Solution w = solve(transport::TransportKind::kHierarchical, true);
  const pipeline::Solution g = solve(transport::TransportKind::kHierarchical, false);
  const pipeline::Solution d = solve(transport::TransportKind::kDense, true);
  auto lit = [](const Vec3& c) { return c.x < 2.05; };
  auto dark = [](const Vec3& c) { return c.x > 2.05; };
  const double w_lit = element_difference(w, d, lit), w_dark = element_difference(w, d, dark);
  const double g_lit = element_difference(g, d, lit), g_dark = element_difference(g, d, dark);
  std::printf("rays %llu weighted, %llu by geometry; from dense: lit %.3f%% / %.3f%%, dark %.3f%% / %.3f%%, "
              "whole %.3f%% / %.3f%%\n",
              (unsigned long long)w.matrix_rays, (unsigned long long)g.matrix_rays, 100 * w_lit, 100 * g_lit,
              100 * w_dark, 100 * g_dark, 100 * difference(s, w, d), 100 * difference(s, g, d));
  EXPECT_LT(double(w.matrix_rays), 0.85 * double(g.matrix_rays));
  EXPECT_LT(difference(s, w, d), 0.002);
  EXPECT_LT(w_dark, 0.016);
}

TEST(HierarchicalTransport, IdenticalForAnyThreadCount) {
  const scene::Scene s = cornell();
  pipeline::Solution many = solve_with(s, basis::Kind::kLinear, transport::TransportKind::kHierarchical,
                                    0.15, 0.1);
  pipeline::Solution one;
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    one = solve_with(s, basis::Kind::kLinear, transport::TransportKind::kHierarchical, 0.15, 0.1);
  }
  ASSERT_EQ(many.radiosity.size(), one.radiosity.size());
  for (std::size_t i = 0; i < one.radiosity.size(); ++i) EXPECT_EQ(many.radiosity[i], one.radiosity[i]);
  EXPECT_EQ(many.hierarchy.links, one.hierarchy.links);
}

// A transport estimated over --memory-limit is refused before anything is
// built: exit 2, the estimate and a way out in the message, no output folder.
TEST(HierarchicalTransport, RefusesAJobOverTheMemoryLimitAndWritesNothing) {
  const std::filesystem::path dir = test::scratch("penumbra_hier_", "memory");
  const std::string scene_path = std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json";
  for (std::string kind : {"hierarchical", "dense"}) {
    SCOPED_TRACE(kind);
    const std::filesystem::path out = dir / ("out_" + kind);
    test::RunResult r = test::run_cli(
        PENUMBRA_BINARY,
        "solve " + scene_path + " -o " + out.string() + " --mesh uniform --basis constant --transport " + kind +
            " --memory-limit 0.001",
        dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--memory-limit"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("GB"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // The same job under a limit it fits in runs.
  test::RunResult ok = test::run_cli(
      PENUMBRA_BINARY,
      "solve " + scene_path + " -o " + (dir / "fits").string() + " --memory-limit 1 --no-image",
      dir);
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "fits" / "solution.json"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace penumbra
