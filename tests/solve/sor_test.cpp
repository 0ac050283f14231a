// The relaxation factor of the solvers (solve::SolveOptions::relaxation),
// against sweeps computed by hand. A solver that ignored it would still
// converge to the same solution (omega changes the path, not the fixed
// point), so the converged-solution tests cannot see it; the first sweep
// and the number of sweeps can.
#include <gtest/gtest.h>

#include <vector>

#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "solve/solve.h"
#include "support/scenes.h"
#include "transport/hierarchical.h"

namespace penumbra::solve {
namespace {

// Two unknowns, F_01 = 3/8, F_10 = 1/4, rho = 1/2, e = (1, 2): every value
// below is a dyadic rational, exact in float and double, so the hand sweep
// and the solver's agree to the last bit.
transport::Transport two_unknowns() {
  transport::Transport t;
  t.n = 2;
  t.dense_matrix = {0.0f, 0.375f, 0.25f, 0.0f};
  return t;
}

TEST(Sor, OneSweepIsTheHandComputedRelaxedGaussSeidelStep) {
  const transport::Transport t = two_unknowns();
  const std::vector<Rgb> rho(2, Rgb::all(0.5)), e = {Rgb::all(1), Rgb::all(2)};
  for (double omega : {0.5, 1.0, 1.5}) {
    SCOPED_TRACE(omega);
    SolveOptions o;
    o.relaxation = omega;
    o.max_iterations = 1;
    const SolveResult r = solve(t, rho, e, o);
    ASSERT_EQ(r.iterations, 1);
    // Start at R = e. Row 0: Gauss-Seidel value 1 + 1/2 * 3/8 * 2 = 1.375,
    // relaxed: (1 - omega) 1 + omega 1.375. Row 1 uses the new R_0:
    // 2 + 1/2 * 1/4 * R_0, relaxed against the old R_1 = 2.
    const double r0 = (1 - omega) * 1 + omega * 1.375;
    const double r1 = (1 - omega) * 2 + omega * (2 + 0.125 * r0);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(r.reflected[0][c], r0);
      EXPECT_EQ(r.reflected[1][c], r1);
    }
  }
}

TEST(Sor, UnderRelaxationTakesMoreSweepsToTheSameSolution) {
  // The exact solution of (I - rho F) R = e: R_0 = 1 + 3/16 R_1,
  // R_1 = 2 + 1/8 R_0, so R_0 = (1 + 3/8) / (1 - 3/128) = 176/125 and
  // R_1 = 2 + 22/125 = 272/125. Every omega in (0, 2) reaches it; the
  // spectral radius of the SOR iteration matrix for this system is
  // 1 - omega near omega = 1/2 (the off-diagonal coupling 3/128 is small),
  // so omega = 1/2 needs several times the sweeps of omega = 1 to reach the
  // same residual.
  const transport::Transport t = two_unknowns();
  const std::vector<Rgb> rho(2, Rgb::all(0.5)), e = {Rgb::all(1), Rgb::all(2)};
  int sweeps[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    SolveOptions o;
    o.relaxation = k == 0 ? 0.5 : 1.0;
    o.tolerance = 1e-12;
    const SolveResult r = solve(t, rho, e, o);
    ASSERT_TRUE(r.converged);
    // 1e-12 relative residual: within 1e-11 of the solution.
    EXPECT_NEAR(r.reflected[0][0], 176.0 / 125, 1e-11);
    EXPECT_NEAR(r.reflected[1][0], 272.0 / 125, 1e-11);
    sweeps[k] = r.iterations;
  }
  // omega = 1 contracts by about 3/128 a sweep (6 to 9 sweeps to 1e-12),
  // omega = 1/2 by about 1/2 (about 40).
  EXPECT_LE(sweeps[1], 10);
  EXPECT_GE(sweeps[0], 3 * sweeps[1]);
}

TEST(Sor, HierarchicalSweepIsRelaxedJacobi) {
  // The hierarchical operator is swept as Jacobi's iteration with
  // relaxation, R <- (1 - omega) R + omega (e + rho K R), from R = e: after
  // one sweep R = e + omega rho K e, with K e from the operator's own gather
  // (the identity under test is the relaxation, not the operator).
  const scene::Scene s = test::furnace_cube(true);
  const mesh::Mesh m = mesh::uniform_mesh(s, 0.5);
  raytrace::RayScene rays(s);
  transport::TransportOptions to;
  const transport::Transport t = transport::compute_hierarchical_transport(s, m, nullptr, rays, to);
  ASSERT_TRUE(t.hierarchy);
  const std::vector<Rgb> rho(std::size_t(t.n), Rgb::all(0.5));
  std::vector<Rgb> e(std::size_t(t.n));
  for (int i = 0; i < t.n; ++i) e[i] = Rgb(1 + 0.01 * i, 2, 0.5);  // not uniform
  std::vector<Rgb> ke;
  transport::gather(t, e, ke);
  for (double omega : {0.5, 1.5}) {
    SCOPED_TRACE(omega);
    SolveOptions o;
    o.relaxation = omega;
    o.max_iterations = 1;
    const SolveResult r = solve(t, rho, e, o);
    ASSERT_EQ(r.iterations, 1);
    for (int i = 0; i < t.n; ++i)
      for (int c = 0; c < 3; ++c) {
        // (1 - omega) e + omega (e + rho K e) rounds differently from
        // e + omega rho K e: a few units in the last place of values near 1.
        EXPECT_NEAR(r.reflected[i][c], e[i][c] + omega * 0.5 * ke[i][c], 1e-14) << i;
      }
  }
}

}  // namespace
}  // namespace penumbra::solve
