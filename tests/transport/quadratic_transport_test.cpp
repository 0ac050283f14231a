// Transport for quadratic (P2) elements against oracles it did not produce:
// polar integration of the six kernel moments (the oracle of
// support/kernel_oracle.h that linear_transport_test.cpp uses for P1,
// integrating the P2 shape functions written out there), Lambert's closed
// form for their sum, closure of a cube, the reproduction of quadratics by
// P2 against Monte Carlo, and Monte Carlo occluded moments past a blocker.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "basis/dofs.h"
#include "geometry/lambert.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "support/kernel_oracle.h"
#include "support/scenes.h"
#include "support/transport_checks.h"
#include "transport/higher_order_transport.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

using Moments6 = std::array<double, 6>;

TEST(QuadraticMoments, FarTriangleSumsToLambertAndMatchesPolarIntegration) {
  // As linear_transport_test.cpp's far case: a triangle about one unit above
  // a point looking up, about as large as its distance.
  Vec3 x{0.1, 0.2, 0}, n{0, 0, 1};
  Vec3 a{-0.3, 0.1, 1.0}, b{0.2, 0.5, 0.9}, c{0.4, -0.2, 1.2};
  Vec3 tn = normalize(cross(b - a, c - a));
  ASSERT_GT(dot(x - a, tn), 0);
  MomentStats stats;
  Moments6 m = triangle_quadratic_kernel_moments(x, n, a, b, c, tn, &stats);
  double lambert = point_polygon_form_factor(x, n, {a, b, c});
  // Scaled to sum to the closed form: rounding of a six-term sum only.
  EXPECT_NEAR(test::sum_of(m), lambert, 1e-12 * lambert);
  Moments6 o = test::polar_p2_moments(x, n, a, b, c);
  EXPECT_NEAR(test::sum_of(o), lambert, 1e-8 * lambert);  // the oracle's own 1e-9 convergence
  // Seen from afar the corner functions nearly cancel (they integrate to
  // zero): their moments are a few percent of the factor, of either sign.
  // The error is therefore stated relative to the factor: the 7-point rule
  // splits it among the nodes to a few 1e-6 (measured 2.7e-6 here); 3e-5
  // leaves a margin of ten, as for P1.
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(m[k], o[k], 3e-5 * lambert) << "node " << k;
  EXPECT_FALSE(stats.bounded);
}

TEST(QuadraticMoments, TriangleCrossingTheTangentPlane) {
  // A vertical triangle half below the horizon of a point on z = 0.
  Vec3 x{0, 0, 0}, n{0, 0, 1};
  Vec3 a{-0.4, 0.5, -0.3}, b{0.5, 0.5, -0.2}, c{0.1, 0.5, 0.6};
  Vec3 tn = normalize(cross(b - a, c - a));
  ASSERT_GT(dot(x - a, tn), 0);
  Moments6 m = triangle_quadratic_kernel_moments(x, n, a, b, c, tn);
  Moments6 o = test::polar_p2_moments(x, n, a, b, c);
  double lambert = point_polygon_form_factor(x, n, {a, b, c});
  EXPECT_NEAR(test::sum_of(m), lambert, 1e-12 * lambert);  // rounding only
  // The point rule's splitting error relative to the factor (measured
  // 6.3e-6), with a margin.
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(m[k], o[k], 3e-5 * lambert) << "node " << k;
}

TEST(QuadraticMoments, WallElementsTouchingFloorCollocationPoints) {
  // The singular case: floor DOFs on the shared edge (at vertices and at
  // edge midpoints), collocated kInset of an edge inside the floor, and the
  // wall elements that touch their node. The kernel there is a spike of the
  // inset's width holding most of the factor.
  scene::Scene s = test::floor_and_wall();
  mesh::Mesh m = mesh::uniform_mesh(s, 0.25);
  basis::Dofs dofs = basis::quadratic_dofs(m);
  const Vec3 floor_n = s.faces[0].normal, wall_n = s.faces[1].normal;
  int checked_vertices = 0, checked_midpoints = 0;
  double worst = 0;
  for (int i = 0; i < dofs.count(); ++i) {
    const Vec3 node = dofs.position[i];
    if (dofs.face[i] != 0 || node.x != 0) continue;  // floor DOFs on the shared edge
    const Vec3 x = dofs.point[i];
    ASSERT_GT(x.x, 0);
    ASSERT_LT(x.x, basis::kInset * 0.25);
    for (const mesh::Element& el : m.elements) {
      if (el.face != 1) continue;
      Vec3 p[3];
      bool touches = false;
      for (int k = 0; k < 3; ++k) {
        p[k] = m.vertices[el.v[k]].position;
        touches = touches || p[k] == node;
      }
      for (int k = 0; k < 3; ++k) touches = touches || (p[k] + p[(k + 1) % 3]) * 0.5 == node;
      if (!touches) continue;
      MomentStats stats;
      Moments6 mo = triangle_quadratic_kernel_moments(x, floor_n, p[0], p[1], p[2], wall_n, &stats);
      Moments6 o = test::polar_p2_moments(x, floor_n, p[0], p[1], p[2]);
      const double total = test::sum_of(o);
      const double lambert = point_polygon_form_factor(x, floor_n, {p[0], p[1], p[2]});
      EXPECT_NEAR(test::sum_of(mo), lambert, 1e-12 * lambert);  // scaled to it: rounding only
      EXPECT_NEAR(total, lambert, 1e-8 * lambert);              // the oracle's 1e-9 convergence
      // 0.5% of each moment is what quadratic transport asks of touching
      // pairs. The subdivision does far better: measured at most 3.5e-5 of
      // each moment, including the far corners' (negative, 1e-6 to 1e-5 of
      // the factor) and the midpoints' (down to 2e-7 of it), and 6e-10 of
      // the factor; 2e-4 keeps a regression in view long before it matters.
      for (int k = 0; k < 6; ++k) {
        EXPECT_NEAR(mo[k], o[k], 2e-4 * std::abs(o[k])) << "DOF " << i << " node " << k;
        worst = std::max(worst, std::abs(mo[k] - o[k]) / std::abs(o[k]));
      }
      EXPECT_FALSE(stats.bounded) << "DOF " << i;
      (dofs.vertex[i] >= 0 ? checked_vertices : checked_midpoints)++;
    }
  }
  std::printf("touching wall elements: worst node moment error %.2e of the moment\n", worst);
  EXPECT_GE(checked_vertices, 8) << "every floor vertex DOF on the edge touches wall elements";
  EXPECT_GE(checked_midpoints, 4) << "every floor midpoint DOF on the edge touches one";
}

// Quadratic transport of a scene on its uniform mesh.
struct QuadraticSolved {
  mesh::Mesh mesh;
  basis::Dofs dofs;
  Transport t;
};
QuadraticSolved quadratic_transport_of(const scene::Scene& s, double max_edge,
                                       TransportOptions o = {}) {
  QuadraticSolved out;
  out.mesh = mesh::uniform_mesh(s, max_edge);
  out.dofs = basis::quadratic_dofs(out.mesh);
  raytrace::RayScene rays(s);
  out.t = compute_quadratic_transport(s, out.mesh, out.dofs, rays, o);
  return out;
}

TEST(QuadraticTransport, ClosedCubeRowsSumToOne) {
  QuadraticSolved r = quadratic_transport_of(test::furnace_cube(false), 0.25);
  ASSERT_EQ(r.t.n, r.dofs.count());
  int at[4] = {0, 0, 0, 0};
  for (int i = 0; i < r.t.n; ++i) {
    double sum = 0;
    for (int j = 0; j < r.t.n; ++j) sum += r.t.factor(i, j);
    // The six moments of every element sum to its closed-form factor and
    // nothing occludes: a row sums to 1 up to the float storage of its
    // entries (now of either sign, so 1e-7 of their absolute sum, a few
    // times the row's); 1e-5 bounds that with room.
    EXPECT_NEAR(sum, 1.0, 1e-5) << "row " << i << " at " << r.dofs.point[i];
    ++at[test::cube_faces_at(r.dofs.position[i])];
  }
  EXPECT_EQ(at[3], 24) << "three corner DOFs (one per face) at each of the 8 cube corners";
  EXPECT_GT(at[2], 24);  // vertex and midpoint DOFs along cube edges
}

// Second-degree monomials of a point: x^2, y^2, z^2, xy, yz, zx.
std::array<double, 6> quadratics(const Vec3& p) {
  return {p.x * p.x, p.y * p.y, p.z * p.z, p.x * p.y, p.y * p.z, p.z * p.x};
}

TEST(QuadraticTransport, SecondMomentsInCubeMatchMonteCarlo) {
  // P2 reproduces quadratics: sum_k phi_k(y) q(node_k) = q(y) on every
  // element, so sum_j K_ij q(node_j) = integral of kappa(x_i, y) q(y) dy, the
  // mean of q at the point a cosine-distributed ray from x_i hits. Checks
  // how each row is split among the six nodes of every element, negative
  // corner moments included, not only its sum.
  QuadraticSolved r = quadratic_transport_of(test::furnace_cube(false), 0.25);
  Rng pick(11), rng(12);
  int rows[3] = {0, 0, 0};  // rows checked per kind of point (face, edge, corner)
  for (int i = 0; i < r.t.n; ++i) {
    int kind = test::cube_faces_at(r.dofs.position[i]) - 1;
    if (rows[kind] >= 2 || pick.uniform() > 0.1) continue;
    ++rows[kind];
    std::array<double, 6> moment{};
    for (int j = 0; j < r.t.n; ++j) {
      auto q = quadratics(r.dofs.position[j]);
      for (int a = 0; a < 6; ++a) moment[a] += q[a] * double(r.t.factor(i, j));
    }
    const Vec3& x = r.dofs.point[i];
    const Vec3& n = test::furnace_cube(false).faces[r.dofs.face[i]].normal;
    const int samples = 200000;
    std::array<double, 6> sum{}, sum2{};
    for (int k = 0; k < samples; ++k) {
      auto q = quadratics(test::cube_exit(x, test::cosine_direction(n, rng)));
      for (int a = 0; a < 6; ++a) {
        sum[a] += q[a];
        sum2[a] += q[a] * q[a];
      }
    }
    for (int a = 0; a < 6; ++a) {
      double mean = sum[a] / samples;
      double se = std::sqrt(std::max(0.0, sum2[a] / samples - mean * mean) / samples);
      // Five standard errors of the Monte Carlo mean (36 comparisons: a false
      // alarm about once in 10^4 runs); the moments' own error, 1e-5 of a
      // row, and the float storage are far below the 1e-3 standard error.
      EXPECT_NEAR(moment[a], mean, 5 * se + 1e-6) << "row " << i << " monomial " << a;
    }
  }
  for (int kind = 0; kind < 3; ++kind) EXPECT_EQ(rows[kind], 2) << "kind " << kind;
}

TEST(OccludedQuadraticMoments, MatchMonteCarloPastABlocker) {
  test::ShadowCase sc;
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  ASSERT_GT(dot(sc.x - sc.a, tn), 0);
  raytrace::RayScene rays(sc.s);
  // Oracle: the occluded moments by plain Monte Carlo over the triangle's
  // area with the analytic shadow test.
  Rng rng(5);
  const int samples = 2000000;
  const auto [sum, sum2] = test::occluded_moment_sums(sc, tn, test::p2_shapes, samples, rng);
  const double factor = point_polygon_form_factor(sc.x, sc.n, {sc.a, sc.b, sc.c});
  Moments6 oracle, oracle_se;
  for (int c = 0; c < 6; ++c) {
    oracle[c] = sum[c] / samples;
    oracle_se[c] = std::sqrt((sum2[c] / samples - oracle[c] * oracle[c]) / samples);
  }
  // The estimator under test, at the largest adaptive stratification (16 x
  // 16), over many seeds: its mean and the standard error of that mean.
  Moments6 free = triangle_quadratic_kernel_moments(sc.x, sc.n, sc.a, sc.b, sc.c, tn);
  const int runs = 200;
  Moments6 lib{}, lib2{};
  for (int r = 0; r < runs; ++r) {
    Rng seed(1000 + r);
    Moments6 m = occluded_quadratic_moments(rays, sc.x, sc.n, sc.floor, sc.a, sc.b, sc.c, tn,
                                            sc.tri, free, 16, seed);
    for (int c = 0; c < 6; ++c) {
      lib[c] += m[c];
      lib2[c] += m[c] * m[c];
    }
  }
  double occluded_total = 0;
  for (int c = 0; c < 6; ++c) {
    double mean = lib[c] / runs;
    double sd = std::sqrt(std::max(0.0, lib2[c] / runs - mean * mean) * runs / (runs - 1));
    double se = sd / std::sqrt(double(runs));
    occluded_total += oracle[c];
    // Four standard errors of the difference (6 comparisons), plus the
    // estimator's bias: it multiplies two means over the same 256 rays (the
    // visible fraction V and the mean of phi_k), which is biased by their
    // covariance, at most F times the product of their spreads over one
    // run (measured 7.8e-3 and below 4e-3 here): 3e-5 of F, and 1e-4 of F
    // bounds it.
    double tol = 4 * std::sqrt(se * se + oracle_se[c] * oracle_se[c]) + 1e-4 * factor;
    EXPECT_NEAR(mean, oracle[c], tol)
        << "node " << c << " se " << se << " oracle se " << oracle_se[c];
    // Well conditioned: the spread of one estimate is a small fraction of
    // the whole factor, whatever the node's own moment (the corner ones are
    // near zero, of either sign: the ratio estimator of P1 would divide by a
    // sum(w phi_k) near zero here). Measured at most 4e-3 of F over the six
    // nodes; 2e-2 leaves a margin of five.
    EXPECT_LT(sd, 0.02 * factor) << "node " << c;
  }
  // A real shadow, taking a sizeable part of the factor.
  EXPECT_GT(occluded_total, 0.2 * factor);
  EXPECT_LT(occluded_total, 0.9 * factor);
}

TEST(OccludedQuadraticMoments, ExactWhenAllOrNoRaysAreBlocked) {
  // A small triangle at z = 0.9 facing down: seen from below the blocker's
  // middle it is wholly hidden; from far beside the blocker, wholly seen.
  // The estimator then gives 0 and the unoccluded moments, to the bit.
  test::ShadowCase sc;
  Vec3 a{-0.3, -0.35, 0.9}, b{-0.25, -0.25, 0.9}, c{-0.2, -0.35, 0.9};
  int small = test::add_face(sc.s, {a, b, c}, 0);
  const Vec3 tn = sc.s.faces[small].normal;
  ASSERT_LT(tn.z, 0);
  raytrace::RayScene rays(sc.s);
  Rng rng(3);
  Vec3 below{-0.25, -0.3, 0};
  Moments6 free = triangle_quadratic_kernel_moments(below, sc.n, a, b, c, tn);
  Moments6 none =
      occluded_quadratic_moments(rays, below, sc.n, sc.floor, a, b, c, tn, small, free, 8, rng);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(none[k], 0.0) << "node " << k;
  Vec3 beside{1.5, 1.5, 0};
  Moments6 free2 = triangle_quadratic_kernel_moments(beside, sc.n, a, b, c, tn);
  Moments6 all =
      occluded_quadratic_moments(rays, beside, sc.n, sc.floor, a, b, c, tn, small, free2, 8, rng);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(all[k], free2[k]) << "node " << k;
}

TEST(QuadraticTransport, ShadowedRowsMatchMonteCarlo) {
  // P2 reproduces every quadratic q: the factor and the first and second
  // moments in x and y (the triangle lies in z = 1).
  test::expect_shadowed_rows_match_monte_carlo(
      basis::quadratic_dofs, compute_quadratic_transport, +[](const Vec3& p) {
        return std::array<double, 6>{1, p.x, p.y, p.x * p.x, p.x * p.y, p.y * p.y};
      });
}

TEST(QuadraticTransport, IdenticalForAnyThreadCount) {
  test::expect_identical_for_any_thread_count(basis::quadratic_dofs, compute_quadratic_transport);
}

}  // namespace
}  // namespace penumbra::transport
