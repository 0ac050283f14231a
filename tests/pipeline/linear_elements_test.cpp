// Linear (P1) elements end to end: the patch test (K = 0 reproduces
// piecewise-linear emission exactly, jumps included across degree-0 curves)
// and the furnace on uniform and discontinuity meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "basis/basis.h"
#include "basis/dofs.h"
#include "pipeline/pipeline.h"
#include "support/patch_test.h"
#include "support/scenes.h"

namespace penumbra::pipeline {
namespace {

// A patch of emission that is linear on each side of the line x = 0.55 and
// jumps across it: f(x, y) = 1 + 2x - 3y left, 4 - x + y right.
double patch(const Vec3& p) { return p.x < 0.55 ? 1 + 2 * p.x - 3 * p.y : 4 - p.x + p.y; }

TEST(LinearElements, PatchTestReproducesPiecewiseLinearEmissionExactly) {
  scene::Scene s = test::unit_square();
  for (int variant = 0; variant < 4; ++variant) {
    mesh::Mesh mesh = test::patch_mesh(s, variant);
    basis::Dofs dofs = basis::linear_dofs(mesh);
    // K = 0: the system is the identity, so the solve must hand back e.
    test::PatchResult r = test::patch_test(s, mesh, dofs, basis::Kind::kLinear, patch);
    ASSERT_TRUE(r.converged);
    // Exact up to the collocation inset: a DOF's value is read at a point
    // kInset x (an edge <= 0.25) from its vertex, where f differs by at most
    // |grad f| (< 3.7) times that, i.e. below 1e-6.
    EXPECT_LT(r.worst, 1e-6) << "variant " << variant << ", " << dofs.count() << " DOFs";
  }
}

// B = E / (1 - rho) = 2 at every DOF and everywhere in between. The 0.2%
// bound is the furnace requirement; what is left is the quadrature of the
// kernel moments next to cube edges (row sums of K) and, with the block, the
// ray-sampled visibility.
void expect_furnace(const Solution& sol, const scene::Scene& s) {
  ASSERT_TRUE(sol.converged);
  ASSERT_EQ(int(sol.radiosity.size()), sol.dofs.count());
  double worst = 0;
  for (const Rgb& b : sol.radiosity) worst = std::max(worst, std::abs(b[0] - 2.0) / 2.0);
  EXPECT_LT(worst, 0.002) << "largest relative deviation from B = 2 over " << sol.dofs.count()
                          << " DOFs";
  (void)s;
}

TEST(LinearElements, FurnaceOnUniformMesh) {
  scene::Scene s = test::furnace_cube(false);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kLinear;
  o.max_edge = 1.0 / 4;
  expect_furnace(run(s, o), s);
}

TEST(LinearElements, FurnaceOnDiscontinuityMeshWithBlock) {
  scene::Scene s = test::furnace_cube(true);
  RunOptions o;
  o.basis = basis::Kind::kLinear;
  o.mesh = "discontinuity";
  o.max_edge = 1.0 / 3;
  Solution sol = run(s, o);
  EXPECT_GT(sol.critical.size(), 0u);  // every face emits: the block casts curves
  expect_furnace(sol, s);
}

}  // namespace
}  // namespace penumbra::pipeline
