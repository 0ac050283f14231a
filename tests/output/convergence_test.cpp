// Convergence on the paper's triangle under a distant small square light
// (scenes/paper_b_distant_light.json), direct light only, against the exact
// back-projection: the reduced form of bench/accuracy (docs/RESULTS.md).
// Heckbert 1992, figure 2: discontinuity meshing with linear elements is
// over ten times more accurate than uniform meshing with constant elements,
// and converges faster as the mesh is refined. The penumbrae here are 3 mm
// strips; the mesher's layers across them (mesh/cdt.h, kStripLayerExponent)
// are what make discontinuity + linear converge as --max-edge halves
// (measured 2.3x and 3.2x per halving; without layers it stayed at 0.129%).
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "output/error.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"

namespace penumbra::output {
namespace {

struct MethodRun {
  std::size_t elements = 0;
  int dofs = 0;
  double error = 0;
};

MethodRun solve_and_measure(const scene::Scene& scene, const std::string& mesh, basis::Kind basis,
                      double max_edge, bool layers = true) {
  pipeline::RunOptions o;
  o.layers = layers;
  o.mesh = mesh;
  o.basis = basis;
  o.max_edge = max_edge;
  o.transport.direct_only = true;
  pipeline::Solution s = pipeline::run(scene, o);
  L2Options lo;
  lo.show_progress = false;
  lo.level = 1;  // settled to 0.25% on this scene (docs/usage.md, error)
  MethodRun r;
  r.elements = s.mesh.elements.size();
  r.dofs = pipeline::unknown_count(s);
  r.error = error_against_exact(scene, s, lo).summary_relative;
  return r;
}

// log-log interpolation of a method's error at an element count.
double error_at(const std::vector<MethodRun>& runs, double elements) {
  std::size_t k = 0;
  while (k + 2 < runs.size() && double(runs[k + 1].elements) < elements) ++k;
  const MethodRun &a = runs[k], &b = runs[k + 1];
  const double t = (std::log(elements) - std::log(double(a.elements))) /
                   (std::log(double(b.elements)) - std::log(double(a.elements)));
  return std::exp(std::log(a.error) + t * (std::log(b.error) - std::log(a.error)));
}

class Convergence : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene = new scene::Scene(
        scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/paper_b_distant_light.json"));
  }
  static void TearDownTestSuite() { delete scene; }
  static scene::Scene* scene;
};
scene::Scene* Convergence::scene = nullptr;

const std::vector<double> kEdges = {0.5, 0.25, 0.125};

TEST_F(Convergence, DiscontinuityLinearConvergesFasterAndIsTenTimesMoreAccurate) {
  std::map<std::string, std::vector<MethodRun>> runs;
  const std::pair<const char*, basis::Kind> bases[] = {{"constant", basis::Kind::kConstant},
                                                       {"gouraud", basis::Kind::kGouraud},
                                                       {"linear", basis::Kind::kLinear}};
  for (double h : kEdges) {
    for (auto [name, kind] : bases)
      runs[std::string("uniform+") + name].push_back(solve_and_measure(*scene, "uniform", kind, h));
    runs["discontinuity+linear"].push_back(
        solve_and_measure(*scene, "discontinuity", basis::Kind::kLinear, h));
  }
  for (const auto& [name, rs] : runs)
    for (std::size_t k = 0; k < rs.size(); ++k)
      std::printf("%-22s h=%-6g elements=%-6zu dofs=%-6d error=%.4f%%\n", name.c_str(), kEdges[k],
                  rs[k].elements, rs[k].dofs, 100 * rs[k].error);

  const auto& dl = runs["discontinuity+linear"];
  // At the finest element count both methods cover (the second discontinuity
  // mesh; the finest one has a few more elements than the finest uniform
  // mesh), its error is at least 10 times lower than uniform + constant's
  // there (log-log interpolation between the uniform runs that bracket it).
  const auto& uc = runs["uniform+constant"];
  const double n = double(dl[dl.size() - 2].elements);
  ASSERT_GE(double(uc.back().elements), n) << "uniform runs do not reach the element count";
  const double ratio = error_at(uc, n) / dl[dl.size() - 2].error;
  std::printf("error ratio uniform+constant / discontinuity+linear at %.0f elements: %.1f\n", n,
              ratio);
  EXPECT_GE(ratio, 10.0);
  // Faster convergence as --max-edge halves: at each halving its error
  // falls by more than every uniform method's (those fall 1.25x to 1.45x
  // here: the penumbra is a near-jump to them, an O(h^(1/2)) error in L2).
  for (std::size_t k = 1; k < kEdges.size(); ++k) {
    const double own = dl[k - 1].error / dl[k].error;
    std::printf("halving %zu: discontinuity+linear error falls %.2fx\n", k, own);
    for (const auto& [name, rs] : runs) {
      if (name == "discontinuity+linear") continue;
      EXPECT_GT(own, rs[k - 1].error / rs[k].error) << name << ", halving " << k;
    }
  }
  // And the ordering at every size (the reduced study's assertion): lower
  // error than every uniform method at the same element count.
  for (const auto& [name, rs] : runs) {
    if (name == "discontinuity+linear") continue;
    for (const MethodRun& r : dl) {
      if (double(r.elements) < double(rs.front().elements) ||
          double(r.elements) > double(rs.back().elements))
        continue;
      EXPECT_LT(r.error, error_at(rs, double(r.elements))) << name << " at " << r.elements;
    }
  }
}

}  // namespace
}  // namespace penumbra::output

namespace penumbra::output {
namespace {

// The reduced study on the nearby square light (scene a, bench/accuracy):
// two sizes, and at each discontinuity + linear run's element count its
// error is below uniform + constant's (log-log interpolated between the two
// uniform runs, which bracket the counts: 342 and 1,395 elements against 572
// and 1,675; a count outside the bracket is extrapolated along the same
// line, which for a converging method only favours uniform + constant).
TEST(ReducedStudy, DiscontinuityLinearBeatsUniformConstantOnTheNearbyLight) {
  const scene::Scene scene =
      scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/paper_a_square_light.json");
  std::vector<MethodRun> uc, dl;
  for (double h : {0.5, 0.25}) {
    uc.push_back(solve_and_measure(scene, "uniform", basis::Kind::kConstant, h));
    dl.push_back(solve_and_measure(scene, "discontinuity", basis::Kind::kLinear, h));
  }
  for (const MethodRun& r : dl) {
    const double u = error_at(uc, double(r.elements));
    std::printf("discontinuity+linear %zu elements: %.3f%%, uniform+constant there: %.3f%%\n",
                r.elements, 100 * r.error, 100 * u);
    EXPECT_LT(r.error, u);
  }
}

// The error of discontinuity + linear itself, pinned: the ordering and
// convergence checks above hold with half or a quarter of the layers across
// the penumbra strips (mesh/cdt.cpp, ThinParts::layer_columns), since every
// uniform method is over 100 times worse. Oracle: the exact back-projection
// (error_against_exact). Measured 0.01325% at max-edge 0.25 and 0.00416% at
// 0.125 (docs/RESULTS.md, scene b), 0.129% at both without layers. The
// computation is deterministic (fixed seeds, exact direct light), so the
// margin only has to cover rounding that differs between compilers and
// machines, which could move a layer point: 1.3 times the measured error,
// well below the 2 to 4 times that fewer layers cost (k layers miss the
// light's bend by bend / k^2 across a strip).
TEST_F(Convergence, LinearDirectErrorOnTheDistantLightIsPinned) {
  const std::pair<double, double> pinned[] = {{0.25, 0.01325e-2}, {0.125, 0.00416e-2}};
  for (auto [h, measured] : pinned) {
    const MethodRun with = solve_and_measure(*scene, "discontinuity", basis::Kind::kLinear, h);
    const MethodRun without =
        solve_and_measure(*scene, "discontinuity", basis::Kind::kLinear, h, false);
    std::printf("h=%g: error %.5f%% with layers (%zu elements), %.5f%% without (%zu)\n", h,
                100 * with.error, with.elements, 100 * without.error, without.elements);
    EXPECT_LT(with.error, 1.3 * measured) << "max-edge " << h;
    // The layers are what the error comes from: without them it stays at
    // the 0.129% of a strip one element across.
    EXPECT_GT(without.error, 5 * with.error) << "max-edge " << h;
  }
}

}  // namespace
}  // namespace penumbra::output
