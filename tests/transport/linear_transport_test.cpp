// Transport for linear elements against oracles it did not produce: polar
// integration of the kernel moments around the foot of the point on the
// triangle's plane, Lambert's closed form for their sum, closure of a cube,
// the first-moment identity of P1 hat functions against Monte Carlo, and
// Monte Carlo per-corner visible fractions past a blocker.
#include "transport/higher_order_transport.h"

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
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

using Moments = std::array<double, 3>;

// A point on z = 0 looking up, a triangle about one unit above it, facing
// down, about as large as its distance.
struct FarCase {
  Vec3 x{0.1, 0.2, 0}, n{0, 0, 1};
  Vec3 a{-0.3, 0.1, 1.0}, b{0.2, 0.5, 0.9}, c{0.4, -0.2, 1.2};
  Vec3 tn() const { return normalize(cross(b - a, c - a)); }
};

TEST(LinearMoments, FarTriangleSumsToLambertAndMatchesPolarIntegration) {
  FarCase f;
  ASSERT_GT(dot(f.x - f.a, f.tn()), 0) << "the triangle should face the point";
  MomentStats stats;
  Moments m = triangle_kernel_moments(f.x, f.n, f.a, f.b, f.c, f.tn(), &stats);
  double lambert = point_polygon_form_factor(f.x, f.n, {f.a, f.b, f.c});
  // The moments are scaled to sum to the closed form: only the rounding of
  // a three-term sum and one division is left.
  EXPECT_NEAR(m[0] + m[1] + m[2], lambert, 1e-12 * lambert);
  Moments o = test::polar_p1_moments(f.x, f.n, f.a, f.b, f.c);
  // The oracle's own total is Lambert's to its 1e-9 convergence.
  EXPECT_NEAR(o[0] + o[1] + o[2], lambert, 1e-8 * lambert);
  // The 7-point rule on sub-triangles at most half their distance across
  // splits the factor among corners to a few 1e-6 relative (measured 6e-6
  // on this triangle); 3e-5 leaves a margin of five.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[k], o[k], 3e-5 * o[k]) << "corner " << k;
  EXPECT_FALSE(stats.bounded);
}

TEST(LinearMoments, FarTriangleMatchesUniformSubdivision) {
  // A second, cruder oracle: 4^7 congruent sub-triangles, each taken at its
  // centroid (error O(h^2): about 1e-5 relative at h = 1/128 of the triangle).
  FarCase f;
  const Vec3 tn = f.tn();
  const int levels = 128;
  Moments sum{0, 0, 0};
  double area = 0.5 * length(cross(f.b - f.a, f.c - f.a)) / (levels * levels);
  for (int i = 0; i < levels; ++i)
    for (int j = 0; j + i < levels; ++j)
      for (int up = 0; up < 2; ++up) {
        if (up && i + j + 1 >= levels) continue;
        // Centroid in barycentric steps of 1/levels.
        double u = (i + (up ? 2.0 : 1.0) / 3) / levels, v = (j + (up ? 2.0 : 1.0) / 3) / levels;
        Vec3 y = f.a + (f.b - f.a) * u + (f.c - f.a) * v;
        Vec3 d = y - f.x;
        double r2 = length_squared(d);
        double kernel = std::max(0.0, dot(f.n, d)) * std::max(0.0, -dot(tn, d)) / (kPi * r2 * r2);
        sum[0] += area * kernel * (1 - u - v);
        sum[1] += area * kernel * u;
        sum[2] += area * kernel * v;
      }
  Moments m = triangle_kernel_moments(f.x, f.n, f.a, f.b, f.c, tn);
  // The centroid rule's O(h^2) error (measured 5e-6 here), with a margin.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[k], sum[k], 1e-4 * sum[k]) << "corner " << k;
}

TEST(LinearMoments, TriangleCrossingTheTangentPlane) {
  // A vertical triangle half below the horizon of a point on z = 0: only
  // the part above counts, and the kernel's clamp must not blur the split.
  Vec3 x{0, 0, 0}, n{0, 0, 1};
  Vec3 a{-0.4, 0.5, -0.3}, b{0.5, 0.5, -0.2}, c{0.1, 0.5, 0.6};
  Vec3 tn = normalize(cross(b - a, c - a));
  ASSERT_GT(dot(x - a, tn), 0);
  Moments m = triangle_kernel_moments(x, n, a, b, c, tn);
  Moments o = test::polar_p1_moments(x, n, a, b, c);
  double lambert = point_polygon_form_factor(x, n, {a, b, c});
  EXPECT_NEAR(m[0] + m[1] + m[2], lambert, 1e-12 * lambert);  // rounding only
  // As for the far triangle: the point rule's splitting error (measured
  // below 1e-5 relative), with a margin.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[k], o[k], 3e-5 * o[k]) << "corner " << k;
}

TEST(LinearMoments, WallElementTouchingFloorCollocationPoint) {
  // The singular case of linear transport: a DOF of the floor at a vertex on
  // the shared edge, its collocation point inset by kInset of an edge, and
  // the wall elements that touch that vertex. The kernel there is a spike
  // of the inset's width holding most of the factor; the moments of the far
  // corners come from every scale between the inset and the element.
  scene::Scene s = test::floor_and_wall();
  mesh::Mesh m = mesh::uniform_mesh(s, 0.25);
  basis::Dofs dofs = basis::linear_dofs(m);
  const Vec3 floor_n = s.faces[0].normal, wall_n = s.faces[1].normal;
  int checked = 0;
  for (int i = 0; i < dofs.count(); ++i) {
    const Vec3 v = m.vertices[dofs.vertex[i]].position;
    if (dofs.face[i] != 0 || v.x != 0) continue;  // floor DOFs on the shared edge
    const Vec3 x = dofs.point[i];
    // Inset as basis/dofs.h says: off the wall's plane, by less than kInset
    // of the longest possible edge.
    ASSERT_GT(x.x, 0);
    ASSERT_LT(x.x, basis::kInset * 0.25);
    for (const mesh::Element& el : m.elements) {
      if (el.face != 1) continue;
      Vec3 p[3];
      bool touches = false;
      for (int k = 0; k < 3; ++k) {
        p[k] = m.vertices[el.v[k]].position;
        touches = touches || p[k] == v;
      }
      if (!touches) continue;
      MomentStats stats;
      Moments mo = triangle_kernel_moments(x, floor_n, p[0], p[1], p[2], wall_n, &stats);
      Moments o = test::polar_p1_moments(x, floor_n, p[0], p[1], p[2]);
      // 0.5% is what linear transport asks of touching pairs; the
      // subdivision does far better (measured at most 1.3e-5 relative on every
      // corner, including the far ones whose moments are 1e-6 of the
      // factor), and 1e-4 keeps a regression in view long before it matters.
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(mo[k], o[k], 1e-4 * o[k]) << "DOF " << i << " corner " << k << " at " << p[k];
      EXPECT_FALSE(stats.bounded) << "DOF " << i;
      ++checked;
    }
  }
  EXPECT_GE(checked, 8) << "every floor DOF on the edge has one or two touching wall elements";
}

TEST(LinearMoments, BoundedForPointsAlmostInThePlane) {
  // x 1e-15 above the plane of a triangle it sits next to: the subdivision
  // stops at its bounds and the sum is still exact.
  Vec3 x{1e-15, 0.1, 0}, n{0, 0, 1};
  Vec3 a{0, 0, 0}, b{0, 0.25, 0}, c{0, 0.1, 0.25};
  Vec3 tn = normalize(cross(b - a, c - a));
  MomentStats stats;
  Moments m = triangle_kernel_moments(x, n, a, b, c, tn, &stats);
  double lambert = point_polygon_form_factor(x, n, {a, b, c});
  EXPECT_NEAR(m[0] + m[1] + m[2], lambert, 1e-12 * lambert);  // rounding only
  // Resolving a height of 1e-15 would take 48 levels: the depth bound
  // (2^-40 of the triangle, 2e-13) is what stops it.
  EXPECT_TRUE(stats.bounded);
  EXPECT_LE(stats.nodes, kMomentMaxNodes);
  EXPECT_LE(stats.max_depth, kMomentMaxDepth);
  for (double v : m) EXPECT_GE(v, 0);
}

// Linear transport of a scene on its uniform mesh.
struct LinearSolved {
  mesh::Mesh mesh;
  basis::Dofs dofs;
  Transport t;
};
LinearSolved linear_transport_of(const scene::Scene& s, double max_edge, TransportOptions o = {}) {
  LinearSolved out;
  out.mesh = mesh::uniform_mesh(s, max_edge);
  out.dofs = basis::linear_dofs(out.mesh);
  raytrace::RayScene rays(s);
  out.t = compute_linear_transport(s, out.mesh, out.dofs, rays, o);
  return out;
}

TEST(LinearTransport, ClosedCubeRowsSumToOne) {
  LinearSolved r = linear_transport_of(test::furnace_cube(false), 0.25);
  ASSERT_EQ(r.t.n, r.dofs.count());
  ASSERT_EQ(r.t.dense_matrix.size(), std::size_t(r.t.n) * r.t.n);
  int at[4] = {0, 0, 0, 0};
  for (int i = 0; i < r.t.n; ++i) {
    double sum = 0;
    for (int j = 0; j < r.t.n; ++j) sum += r.t.factor(i, j);
    // Every element's moments sum to its closed-form factor and nothing
    // occludes inside a box, so a row sums to 1 up to the float storage of
    // its entries (7 digits); 1e-5 bounds that with room, far inside the
    // 0.2% the furnace needs.
    EXPECT_NEAR(sum, 1.0, 1e-5) << "row " << i << " at " << r.dofs.point[i];
    // Every face emits 1 and fills part of the hemisphere: the exact direct
    // term is the same closure, Lambert's formula per emitter, up to rounding.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.t.direct[i][c], 1.0, 1e-9) << "row " << i;
    ++at[test::cube_faces_at(r.mesh.vertices[r.dofs.vertex[i]].position)];
  }
  // The rows that matter most: collocation points inset next to a cube edge
  // or in a corner, a millionth of an edge from the neighbouring faces.
  EXPECT_EQ(at[3], 24) << "three DOFs (one per face) at each of the 8 corners";
  EXPECT_GT(at[2], 24);
  EXPECT_GT(at[1], 24);
}

TEST(LinearTransport, FirstMomentsInCubeMatchMonteCarlo) {
  // Hat functions reproduce linear functions: sum_k lambda_k(y) p_k = y on
  // every element, so sum_j K_ij p_j = integral of kappa(x_i, y) y dy, the
  // mean of the point a cosine-distributed ray from x_i hits. That checks
  // how each row is split among its DOFs, not only its sum.
  LinearSolved r = linear_transport_of(test::furnace_cube(false), 0.25);
  Rng pick(11), rng(12);
  int rows[3] = {0, 0, 0};  // rows checked per kind of point (face, edge, corner)
  for (int i = 0; i < r.t.n; ++i) {
    int kind = test::cube_faces_at(r.mesh.vertices[r.dofs.vertex[i]].position) - 1;
    if (rows[kind] >= 3 || pick.uniform() > 0.2) continue;
    ++rows[kind];
    Vec3 moment{0, 0, 0};
    for (int j = 0; j < r.t.n; ++j)
      moment += r.mesh.vertices[r.dofs.vertex[j]].position * double(r.t.factor(i, j));
    const Vec3& x = r.dofs.point[i];
    const Vec3& n = test::furnace_cube(false).faces[r.dofs.face[i]].normal;
    const int samples = 200000;
    Vec3 sum{0, 0, 0}, sum2{0, 0, 0};
    for (int k = 0; k < samples; ++k) {
      Vec3 y = test::cube_exit(x, test::cosine_direction(n, rng));
      sum += y;
      sum2 += Vec3{y.x * y.x, y.y * y.y, y.z * y.z};
    }
    for (int a = 0; a < 3; ++a) {
      double mean = sum[a] / samples;
      double se = std::sqrt(std::max(0.0, sum2[a] / samples - mean * mean) / samples);
      // Five standard errors of the Monte Carlo mean (27 comparisons: a
      // false alarm about once in 10^5 runs); the moments' own error, 1e-5
      // of a row, is far below the 1e-3 standard error.
      EXPECT_NEAR(moment[a], mean, 5 * se + 1e-6) << "row " << i << " axis " << a;
    }
  }
  for (int kind = 0; kind < 3; ++kind) EXPECT_EQ(rows[kind], 3) << "kind " << kind;
}

TEST(CornerVisibleFractions, MatchMonteCarloPastABlocker) {
  test::ShadowCase sc;
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  ASSERT_GT(dot(sc.x - sc.a, tn), 0);
  raytrace::RayScene rays(sc.s);
  // Oracle: the occluded moments by plain Monte Carlo over the triangle's
  // area with the analytic shadow test, over the unoccluded moments from
  // polar integration.
  Moments free = test::polar_p1_moments(sc.x, sc.n, sc.a, sc.b, sc.c);
  Rng rng(5);
  const int samples = 2000000;
  const auto [sum, sum2] = test::occluded_moment_sums(sc, tn, test::p1_shapes, samples, rng);
  Moments oracle, oracle_se;
  for (int c = 0; c < 3; ++c) {
    double mean = sum[c] / samples;
    oracle[c] = mean / free[c];
    oracle_se[c] = std::sqrt((sum2[c] / samples - mean * mean) / samples) / free[c];
  }
  // The estimator under test, at the largest adaptive stratification (16 x
  // 16), over many seeds: its mean and the standard error of that mean.
  const int runs = 200;
  Moments lib{0, 0, 0}, lib2{0, 0, 0};
  for (int r = 0; r < runs; ++r) {
    Rng seed(1000 + r);
    Moments f = corner_visible_fractions(rays, sc.x, sc.n, sc.floor, sc.a, sc.b, sc.c, tn, sc.tri,
                                         16, seed);
    for (int c = 0; c < 3; ++c) {
      lib[c] += f[c];
      lib2[c] += f[c] * f[c];
    }
  }
  for (int c = 0; c < 3; ++c) {
    double mean = lib[c] / runs;
    double se = std::sqrt(std::max(0.0, lib2[c] / runs - mean * mean) / (runs - 1));
    // A real shadow with different depths per corner.
    EXPECT_GT(oracle[c], 0.05) << c;
    EXPECT_LT(oracle[c], 0.95) << c;
    // Four standard errors of the difference, plus the ratio estimator's
    // bias (of order its variance over 256 samples: below 1e-4 here).
    double tol = 4 * std::sqrt(se * se + oracle_se[c] * oracle_se[c]) + 1e-4;
    EXPECT_NEAR(mean, oracle[c], tol)
        << "corner " << c << " se " << se << " oracle se " << oracle_se[c];
  }
}

TEST(LinearTransport, IdenticalForAnyThreadCount) {
  test::expect_identical_for_any_thread_count(basis::linear_dofs, compute_linear_transport);
}

TEST(LinearTransport, DirectOnlyAtCollocationPoints) {
  // Two parallel squares, the upper one emitting: direct_only skips the
  // matrix, and H_direct at each DOF's point is the exitance times Lambert's
  // factor from that very point (nothing occludes).
  scene::Scene s;
  int grey = test::add_material(s, "grey", Rgb::all(0.5));
  int light = test::add_material(s, "light", Rgb::all(0), Rgb(2, 3, 4));
  test::add_rect_z(s, 0, 1, 0, 1, 0, true, grey);
  test::add_rect_z(s, 0, 1, 0, 1, 1, false, light);
  TransportOptions o;
  o.direct_only = true;
  LinearSolved r = linear_transport_of(s, 0.25, o);
  EXPECT_TRUE(r.t.dense_matrix.empty());
  ASSERT_EQ(int(r.t.direct.size()), r.dofs.count());
  for (int i = 0; i < r.dofs.count(); ++i) {
    if (r.dofs.face[i] != 0) continue;
    double f = point_polygon_form_factor(r.dofs.point[i], s.faces[0].normal, s.faces[1].vertices);
    // The exact back-projection is Lambert's formula on the unoccluded
    // emitter: equal up to rounding.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.t.direct[i][c], (c + 2) * f, 1e-12) << i;
  }
}

TEST(LinearTransport, ShadowedRowsMatchMonteCarlo) {
  // The row's total over the triangle's DOFs is the occluded factor to it,
  // and its first moment (as in the cube) the mean of the point a cosine ray
  // hits on it: the factor and the x and y of the first moment (its z is the
  // factor: the triangle lies in z = 1).
  test::expect_shadowed_rows_match_monte_carlo(
      basis::linear_dofs, compute_linear_transport, +[](const Vec3& p) {
        return std::array<double, 3>{1, p.x, p.y};
      });
}

}  // namespace
}  // namespace penumbra::transport
