// The furnace: in a closed enclosure where every surface has exitance E and
// reflectance rho, every point sees E + rho E + rho^2 E + ... = E / (1 - rho).
#include <gtest/gtest.h>

#include "pipeline/pipeline.h"
#include "support/scenes.h"

namespace penumbra::pipeline {
namespace {

TEST(Furnace, CubeSorGivesTwoEverywhere) {
  scene::Scene s = test::furnace_cube(false);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 1.0 / 6;
  Solution sol = run(s, o);
  ASSERT_TRUE(sol.converged);
  // Closure is exact here (no occluders, closed-form factors), so B = 2 up
  // to the float storage of F and the 1e-6 solver tolerance: 0.2% is the
  // stated requirement, far above what is left.
  for (const Rgb& b : sol.radiosity)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[c], 2.0, 0.002 * 2.0);
  for (const Rgb& h : sol.irradiance)  // H = B (all of the hemisphere is at B)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(h[c], 2.0, 0.002 * 2.0);
}

TEST(Furnace, CubeProgressiveAgreesWithSor) {
  scene::Scene s = test::furnace_cube(false);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 1.0 / 4;
  o.solver.method = solve::Method::kProgressive;
  o.transport.kind = transport::TransportKind::kDense;  // progressive shoots columns of K
  Solution sol = run(s, o);
  EXPECT_TRUE(sol.converged);
  for (const Rgb& b : sol.radiosity) EXPECT_NEAR(b[0], 2.0, 0.002 * 2.0);
}

TEST(Furnace, CubeWithInnerBlockAndExactDirect) {
  // A block inside the furnace: visibility now matters for every factor
  // that crosses it. The direct term (E = 1 from all faces) is exact by
  // back-projection, so only the ray-sampled interreflection factors carry
  // noise (their row sums are no longer exactly 1). With the default
  // adaptive visibility sampling the worst element measured 0.12% from 2
  // (mean 0.024%); the 0.2% bound is the furnace requirement itself.
  scene::Scene s = test::furnace_cube(true);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 1.0 / 5;
  o.transport.direct = transport::DirectMode::kExact;
  Solution sol = run(s, o);
  ASSERT_TRUE(sol.converged);
  double worst = 0;
  for (const Rgb& b : sol.radiosity) worst = std::max(worst, std::abs(b[0] - 2.0) / 2.0);
  EXPECT_LT(worst, 0.002) << "largest relative deviation from B = 2";
}

TEST(Solve, DirectOnlyIsFirstBounce) {
  scene::Scene s = test::furnace_cube(false);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 1.0 / 4;
  o.transport.direct_only = true;
  Solution sol = run(s, o);
  // H_direct = E * (closure = 1) = 1, B = E + rho H = 1.5.
  for (const Rgb& b : sol.radiosity) EXPECT_NEAR(b[1], 1.5, 1e-5);
}

}  // namespace
}  // namespace penumbra::pipeline
