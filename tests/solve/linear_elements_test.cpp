// Linear (P1) elements end to end: the patch test (K = 0 reproduces
// piecewise-linear emission exactly, jumps included across degree-0 curves)
// and the furnace on uniform and discontinuity meshes.
#include <gtest/gtest.h>

#include <cmath>

#include "basis/basis.h"
#include "basis/dofs.h"
#include "solve/pipeline.h"
#include "support/scenes.h"
#include "util/rng.h"

namespace penumbra::solve {
namespace {

using discontinuity::CriticalSegment;

// A patch of emission that is linear on each side of the line x = 0.55 and
// jumps across it: f(x, y) = 1 + 2x - 3y left, 4 - x + y right.
double patch(const Vec3& p) { return p.x < 0.55 ? 1 + 2 * p.x - 3 * p.y : 4 - p.x + p.y; }

mesh::Mesh patch_mesh(const scene::Scene& s, int variant) {
  auto local = [&](Vec3 p) { return s.faces[0].frame.to_local(p); };
  std::vector<CriticalSegment> segs;
  CriticalSegment jump;
  jump.face = 0;
  jump.a = local({0.55, 0, 0});
  jump.b = local({0.55, 1, 0});
  jump.degree = 0;
  segs.push_back(jump);
  // Further curves of degree 1 and 2 in general position: P1 must not care.
  Rng rng(7 + variant);
  for (int k = 0; k < 6; ++k) {
    CriticalSegment c;
    c.face = 0;
    c.a = local({rng.uniform(), rng.uniform(), 0});
    c.b = local({rng.uniform(), rng.uniform(), 0});
    c.degree = 1 + k % 2;
    segs.push_back(c);
  }
  return mesh::discontinuity_mesh(s, segs, 0.1 + 0.05 * variant);
}

TEST(LinearElements, PatchTestReproducesPiecewiseLinearEmissionExactly) {
  scene::Scene s;
  int m = test::add_material(s, "grey", Rgb::all(0.5));
  test::add_rect_z(s, 0, 1, 0, 1, 0, true, m);
  for (int variant = 0; variant < 4; ++variant) {
    mesh::Mesh mesh = patch_mesh(s, variant);
    basis::Dofs dofs = basis::linear_dofs(mesh);
    // K = 0: the system is the identity, so the solve must hand back e.
    transport::Transport t;
    t.n = dofs.count();
    t.form_factors.assign(std::size_t(t.n) * t.n, 0.0f);
    t.direct.assign(t.n, Rgb());
    std::vector<Rgb> rho(t.n, Rgb::all(0.5)), e(t.n);
    for (int j = 0; j < t.n; ++j) e[j] = Rgb::all(patch(dofs.point[j]));
    SolveResult r = solve(t, rho, e, SolveOptions{});
    ASSERT_TRUE(r.converged);
    basis::Locator locate(mesh, 1);
    Rng rng(99);
    double worst = 0;
    for (int k = 0; k < 2000; ++k) {
      Vec3 p{rng.uniform(), rng.uniform(), 0};
      if (std::abs(p.x - 0.55) < 1e-9) continue;  // on the jump itself: either side is right
      auto at = locate.locate(0, s.faces[0].frame.to_local(p));
      Rgb b = basis::evaluate(basis::Kind::kLinear, dofs, {}, r.reflected, at);
      worst = std::max(worst, std::abs(b[0] - patch(p)));
    }
    // Exact up to the collocation inset: a DOF's value is read at a point
    // kInset x (an edge <= 0.25) from its vertex, where f differs by at most
    // |grad f| (< 3.7) times that, i.e. below 1e-6.
    EXPECT_LT(worst, 1e-6) << "variant " << variant << ", " << t.n << " DOFs";
  }
}

scene::Scene furnace_cube(bool inner_block) {
  scene::Scene s;
  int m = test::add_material(s, "furnace", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, m, 0);
  if (inner_block) test::add_box(s, {0.3, 0.3, 0.1}, {0.6, 0.7, 0.4}, false, m, 1);
  return s;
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
  scene::Scene s = furnace_cube(false);
  RunOptions o;
  o.basis = basis::Kind::kLinear;
  o.max_edge = 1.0 / 4;
  expect_furnace(run(s, o), s);
}

TEST(LinearElements, FurnaceOnDiscontinuityMeshWithBlock) {
  scene::Scene s = furnace_cube(true);
  RunOptions o;
  o.basis = basis::Kind::kLinear;
  o.mesh = "discontinuity";
  o.max_edge = 1.0 / 3;
  Solution sol = run(s, o);
  EXPECT_GT(sol.critical.size(), 0u);  // every face emits: the block casts curves
  expect_furnace(sol, s);
}

}  // namespace
}  // namespace penumbra::solve
