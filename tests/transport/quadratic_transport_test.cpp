// Transport for quadratic (P2) elements against oracles it did not produce:
// polar integration of the six kernel moments (the oracle of
// linear_transport_test.cpp, integrating the P2 shape functions written out
// here), Lambert's closed form for their sum, closure of a cube, the
// reproduction of quadratics by P2 against Monte Carlo, and Monte Carlo
// occluded moments past a blocker.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

#include "basis/dofs.h"
#include "geometry/lambert.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "support/scenes.h"
#include "transport/linear_transport.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

using Moments6 = std::array<double, 6>;

// The P2 shape functions at barycentrics (l0, l1, l2) in the node order of
// basis::Dofs::node, written out from their definition: l (2 l - 1) at the
// corners, 4 l_k l_(k+1) at the midpoints of edges 01, 12, 20.
Moments6 shapes(double l0, double l1, double l2) {
  return {l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1),
          4 * l0 * l1,       4 * l1 * l2,       4 * l2 * l0};
}

// Gauss-Legendre nodes and weights on [0, 1] (Newton on the Legendre
// recurrence).
struct GaussLegendre {
  std::vector<double> x, w;
  explicit GaussLegendre(int n) : x(n), w(n) {
    for (int i = 0; i < n; ++i) {
      double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = 0;
        for (int k = 1; k <= n; ++k) {
          double p2 = p1;
          p1 = p0;
          p0 = ((2 * k - 1) * z * p1 - (k - 1) * p2) / k;
        }
        dp = n * (z * p0 - p1) / (z * z - 1);
        double dz = p0 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = 0.5 * (1 - z);
      w[i] = 1 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
    }
  }
};

double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

// The six moments by polar integration in the triangle's plane around the
// foot p0 of x on it, as linear_transport_test.cpp does for P1: angles split
// at the corners' directions and along x's horizon and graded geometrically
// towards every break, radii split at the tangent-plane crossing and
// geometrically at h 2^m (h: x's height over the plane). Shares nothing with
// the subdivision under test.
Moments6 polar_moments(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& c,
                       int angular, int radial) {
  Moments6 out{};
  const Vec3 tn = normalize(cross(b - a, c - a));
  const double h = dot(x - a, tn);
  if (h <= 0) return out;
  const Vec3 p0 = x - tn * h;
  const Vec3 e1 = normalize(b - a), e2 = cross(tn, e1);
  const Vec3 corners[3] = {a, b, c};
  Vec2 P[3];
  for (int k = 0; k < 3; ++k) P[k] = {dot(corners[k] - p0, e1), dot(corners[k] - p0, e2)};
  const double area2 = cross2(P[1] - P[0], P[2] - P[0]);
  std::vector<double> breaks{0, 2 * kPi};
  for (const Vec2& p : P)
    if (length(p) > 0) breaks.push_back(std::fmod(std::atan2(p.y, p.x) + 2 * kPi, 2 * kPi));
  double ne1 = dot(n, e1), ne2 = dot(n, e2);
  if (ne1 != 0 || ne2 != 0) {
    double horizon = std::fmod(std::atan2(-ne1, ne2) + 2 * kPi, 2 * kPi);
    breaks.push_back(horizon);
    breaks.push_back(std::fmod(horizon + kPi, 2 * kPi));
  }
  std::sort(breaks.begin(), breaks.end());
  std::vector<double> panel_cuts;
  for (std::size_t bi = 0; bi + 1 < breaks.size(); ++bi) {
    double lo = breaks[bi], hi = breaks[bi + 1], half = (hi - lo) / 2;
    if (!(half > 0)) continue;
    panel_cuts.push_back(lo);
    for (int k = 40; k >= 1; --k) panel_cuts.push_back(lo + half * std::ldexp(1.0, -k));
    for (int k = 1; k <= 40; ++k) panel_cuts.push_back(hi - half * std::ldexp(1.0, -k));
    panel_cuts.push_back(hi);
  }
  GaussLegendre ga(angular), gr(radial);
  for (std::size_t pi = 0; pi + 1 < panel_cuts.size(); ++pi) {
    double width = panel_cuts[pi + 1] - panel_cuts[pi];
    if (!(width > 0)) continue;
    for (int ia = 0; ia < angular; ++ia) {
      double phi = panel_cuts[pi] + width * ga.x[ia];
      Vec2 e{std::cos(phi), std::sin(phi)};
      Vec3 dir = e1 * e.x + e2 * e.y;
      double lo = 0, hi = INFINITY;
      bool empty = false;
      for (int k = 0; k < 3; ++k) {
        Vec2 edge = P[(k + 1) % 3] - P[k];
        double al = cross2(edge, e), be = cross2(edge, P[k]);
        if (al > 0)
          lo = std::max(lo, be / al);
        else if (al < 0)
          hi = std::min(hi, be / al);
        else if (be > 0)
          empty = true;
      }
      if (empty || !(hi > lo)) continue;
      std::vector<double> cuts{lo, hi};
      double nd = dot(n, dir), n0 = dot(n, p0 - x);
      if (nd != 0 && -n0 / nd > lo && -n0 / nd < hi) cuts.push_back(-n0 / nd);
      for (double r = h / 256; r < hi; r *= 2)
        if (r > lo) cuts.push_back(r);
      std::sort(cuts.begin(), cuts.end());
      Moments6 inner{};
      for (std::size_t ci = 0; ci + 1 < cuts.size(); ++ci) {
        double len = cuts[ci + 1] - cuts[ci];
        for (int ir = 0; ir < radial; ++ir) {
          double rho = cuts[ci] + len * gr.x[ir];
          double r2 = h * h + rho * rho;
          double cx = std::max(0.0, n0 + rho * nd);  // r cos(theta_x)
          double kernel = cx * h / (kPi * r2 * r2);  // cos cos / (pi r^2)
          Vec2 q = e * rho;
          double l0 = cross2(P[1] - q, P[2] - q) / area2;
          double l1 = cross2(P[2] - q, P[0] - q) / area2;
          double g = gr.w[ir] * len * kernel * rho;
          Moments6 s = shapes(l0, l1, 1 - l0 - l1);
          for (int k = 0; k < 6; ++k) inner[k] += g * s[k];
        }
      }
      for (int k = 0; k < 6; ++k) out[k] += ga.w[ia] * width * inner[k];
    }
  }
  return out;
}

double sum_of(const Moments6& m) {
  double s = 0;
  for (double v : m) s += v;
  return s;
}

// The polar oracle at two resolutions; the finer one is returned after
// checking that it has converged (they agree to 1e-9 of the total).
Moments6 converged_polar_moments(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b,
                                 const Vec3& c) {
  Moments6 coarse = polar_moments(x, n, a, b, c, 8, 8);
  Moments6 fine = polar_moments(x, n, a, b, c, 16, 16);
  double total = sum_of(fine);
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(coarse[k], fine[k], 1e-9 * total) << "polar oracle not converged, node " << k;
  return fine;
}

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
  EXPECT_NEAR(sum_of(m), lambert, 1e-12 * lambert);
  Moments6 o = converged_polar_moments(x, n, a, b, c);
  EXPECT_NEAR(sum_of(o), lambert, 1e-8 * lambert);  // the oracle's own 1e-9 convergence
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
  Moments6 o = converged_polar_moments(x, n, a, b, c);
  double lambert = point_polygon_form_factor(x, n, {a, b, c});
  EXPECT_NEAR(sum_of(m), lambert, 1e-12 * lambert);  // rounding only
  // The point rule's splitting error relative to the factor (measured
  // 6.3e-6), with a margin.
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(m[k], o[k], 3e-5 * lambert) << "node " << k;
}

// A floor and a wall meeting at a right angle along x = 0, one object (so
// their meshes conform along the shared edge).
scene::Scene floor_and_wall() {
  scene::Scene s;
  int grey = test::add_material(s, "grey", Rgb::all(0.5));
  test::add_rect_z(s, 0, 1, 0, 1, 0, true, grey, 0);
  test::add_face(s, {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, grey, 0);  // faces +x
  return s;
}

TEST(QuadraticMoments, WallElementsTouchingFloorCollocationPoints) {
  // The singular case: floor DOFs on the shared edge (at vertices and at
  // edge midpoints), collocated kInset of an edge inside the floor, and the
  // wall elements that touch their node. The kernel there is a spike of the
  // inset's width holding most of the factor.
  scene::Scene s = floor_and_wall();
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
      Moments6 o = converged_polar_moments(x, floor_n, p[0], p[1], p[2]);
      const double total = sum_of(o);
      const double lambert = point_polygon_form_factor(x, floor_n, {p[0], p[1], p[2]});
      EXPECT_NEAR(sum_of(mo), lambert, 1e-12 * lambert);  // scaled to it: rounding only
      EXPECT_NEAR(total, lambert, 1e-8 * lambert);        // the oracle's 1e-9 convergence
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

scene::Scene unit_cube() {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, white, 0);
  return s;
}

// How many of the cube's faces a point lies on (1: inside a face, 2: on a
// cube edge, 3: at a cube corner).
int cube_faces_at(const Vec3& v) {
  int k = 0;
  for (int a = 0; a < 3; ++a) k += v[a] == 0 || v[a] == 1;
  return k;
}

TEST(QuadraticTransport, ClosedCubeRowsSumToOne) {
  QuadraticSolved r = quadratic_transport_of(unit_cube(), 0.25);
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
    ++at[cube_faces_at(r.dofs.position[i])];
  }
  EXPECT_EQ(at[3], 24) << "three corner DOFs (one per face) at each of the 8 cube corners";
  EXPECT_GT(at[2], 24);  // vertex and midpoint DOFs along cube edges
}

// A cosine-distributed direction about n (Malley's method).
Vec3 cosine_direction(const Vec3& n, Rng& rng) {
  Vec3 t =
      std::abs(n.x) < 0.9 ? normalize(cross(n, Vec3{1, 0, 0})) : normalize(cross(n, Vec3{0, 1, 0}));
  Vec3 b = cross(n, t);
  double r = std::sqrt(rng.uniform()), phi = 2 * kPi * rng.uniform();
  return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
         n * std::sqrt(std::max(0.0, 1 - r * r));
}

// Where a ray from inside the unit cube leaves it.
Vec3 cube_exit(const Vec3& x, const Vec3& d) {
  double t = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) t = std::min(t, (1 - x[a]) / d[a]);
    if (d[a] < 0) t = std::min(t, -x[a] / d[a]);
  }
  return x + d * t;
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
  QuadraticSolved r = quadratic_transport_of(unit_cube(), 0.25);
  Rng pick(11), rng(12);
  int rows[3] = {0, 0, 0};  // rows checked per kind of point (face, edge, corner)
  for (int i = 0; i < r.t.n; ++i) {
    int kind = cube_faces_at(r.dofs.position[i]) - 1;
    if (rows[kind] >= 2 || pick.uniform() > 0.1) continue;
    ++rows[kind];
    std::array<double, 6> moment{};
    for (int j = 0; j < r.t.n; ++j) {
      auto q = quadratics(r.dofs.position[j]);
      for (int a = 0; a < 6; ++a) moment[a] += q[a] * double(r.t.factor(i, j));
    }
    const Vec3& x = r.dofs.point[i];
    const Vec3& n = unit_cube().faces[r.dofs.face[i]].normal;
    const int samples = 200000;
    std::array<double, 6> sum{}, sum2{};
    for (int k = 0; k < samples; ++k) {
      auto q = quadratics(cube_exit(x, cosine_direction(n, rng)));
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

// A point on the floor, a blocker at z = 0.5, and a triangle at z = 1 facing
// down, partly in the blocker's shadow (linear_transport_test.cpp's case).
struct ShadowCase {
  scene::Scene s;
  int floor, blocker, tri;
  Vec3 x{0.05, 0.02, 0}, n{0, 0, 1};
  Vec3 a{-0.5, -0.4, 1}, b{0, 0.6, 1}, c{0.5, -0.3, 1};
  double bx0 = -0.6, bx1 = 0.1, by0 = -0.7, by1 = 0.05;  // the blocker
  ShadowCase() {
    int grey = test::add_material(s, "grey", Rgb::all(0.5));
    floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey);
    blocker = test::add_rect_z(s, bx0, bx1, by0, by1, 0.5, false, grey);
    tri = test::add_face(s, {a, b, c}, grey);
  }
  // True if the segment x -> y crosses the blocker (analytic, no ray tracer).
  bool blocked(const Vec3& y) const {
    double t = (0.5 - x.z) / (y.z - x.z);
    Vec3 p = x + (y - x) * t;
    return p.x > bx0 && p.x < bx1 && p.y > by0 && p.y < by1;
  }
};

TEST(OccludedQuadraticMoments, MatchMonteCarloPastABlocker) {
  ShadowCase sc;
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  ASSERT_GT(dot(sc.x - sc.a, tn), 0);
  raytrace::RayScene rays(sc.s);
  // Oracle: the occluded moments by plain Monte Carlo over the triangle's
  // area with the analytic shadow test.
  const double area = 0.5 * length(cross(sc.b - sc.a, sc.c - sc.a));
  Rng rng(5);
  const int samples = 2000000;
  Moments6 sum{}, sum2{};
  for (int k = 0; k < samples; ++k) {
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    Vec3 y = sc.a + (sc.b - sc.a) * u + (sc.c - sc.a) * v;
    if (sc.blocked(y)) continue;
    Vec3 d = y - sc.x;
    double r2 = length_squared(d);
    double kernel = dot(sc.n, d) * -dot(tn, d) / (kPi * r2 * r2);
    Moments6 phi = shapes(1 - u - v, u, v);
    for (int c = 0; c < 6; ++c) {
      double g = area * kernel * phi[c];
      sum[c] += g;
      sum2[c] += g * g;
    }
  }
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
  ShadowCase sc;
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
  // The whole assembly past a blocker: for floor DOFs, sum over the
  // triangle's DOFs of K_ij q(node_j) is the integral of the occluded kernel
  // times q for every quadratic q (P2 reproduces them), the mean of q at the
  // point a cosine ray hits on the triangle, counting misses as 0. The
  // oracle traces cosine rays against the analytic blocker and triangle; the
  // transport's own noise is measured over 24 seeds.
  ShadowCase sc;
  mesh::Mesh m = mesh::uniform_mesh(sc.s, 0.5);
  basis::Dofs dofs = basis::quadratic_dofs(m);
  raytrace::RayScene rays(sc.s);
  std::vector<int> rows;
  for (int i = 0; i < dofs.count() && rows.size() < 4; ++i)
    if (dofs.face[i] == sc.floor && length(dofs.point[i] - sc.x) < 0.8) rows.push_back(i);
  ASSERT_EQ(rows.size(), 4u);
  // Per row: the factor and the first and second moments in x and y (the
  // triangle lies in z = 1).
  auto q_of = [](const Vec3& p) {
    return std::array<double, 6>{1, p.x, p.y, p.x * p.x, p.x * p.y, p.y * p.y};
  };
  const int seeds = 24;
  std::vector<std::array<double, 6>> sum(rows.size()), sum2(rows.size());
  for (int seed = 1; seed <= seeds; ++seed) {
    TransportOptions o;
    o.seed = std::uint64_t(seed);
    Transport t = compute_quadratic_transport(sc.s, m, dofs, rays, o);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      std::array<double, 6> q{};
      for (int j = 0; j < t.n; ++j) {
        if (dofs.face[j] != sc.tri) continue;
        double k = t.factor(rows[r], j);
        auto qj = q_of(dofs.position[j]);
        for (int c = 0; c < 6; ++c) q[c] += k * qj[c];
      }
      for (int c = 0; c < 6; ++c) {
        sum[r][c] += q[c];
        sum2[r][c] += q[c] * q[c];
      }
    }
  }
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  Rng rng(21);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Vec3 x = dofs.point[rows[r]];
    ShadowCase from = sc;
    from.x = x;
    const int samples = 400000;
    std::array<double, 6> mc{}, mc2{};
    for (int k = 0; k < samples; ++k) {
      Vec3 d = cosine_direction(sc.n, rng);
      Vec3 y = x + d * ((1 - x.z) / d.z);  // on the triangle's plane z = 1
      double l1 = dot(cross(sc.c - y, sc.a - y), tn), l2 = dot(cross(sc.a - y, sc.b - y), tn),
             l0 = dot(cross(sc.b - y, sc.c - y), tn);
      if (l0 < 0 || l1 < 0 || l2 < 0 || from.blocked(y)) continue;
      auto q = q_of(y);
      for (int c = 0; c < 6; ++c) {
        mc[c] += q[c];
        mc2[c] += q[c] * q[c];
      }
    }
    for (int c = 0; c < 6; ++c) {
      double lib = sum[r][c] / seeds;
      double lib_se = std::sqrt(std::max(0.0, sum2[r][c] / seeds - lib * lib) / (seeds - 1));
      double oracle = mc[c] / samples;
      double oracle_se = std::sqrt(std::max(0.0, mc2[c] / samples - oracle * oracle) / samples);
      // Four standard errors of the difference (24 comparisons). The float
      // storage of K and the moments' splitting error (1e-5 of a factor of
      // about 0.2) are far below the 1e-3 noise.
      EXPECT_NEAR(lib, oracle, 4 * std::sqrt(lib_se * lib_se + oracle_se * oracle_se))
          << "row " << rows[r] << " quantity " << c << " se " << lib_se << " / " << oracle_se;
      if (c == 0) {
        EXPECT_GT(oracle, 0.02) << "the row should see part of the triangle";
      }
    }
  }
}

TEST(QuadraticTransport, IdenticalForAnyThreadCount) {
  // Rows are seeded by their index, not by the thread that runs them.
  ShadowCase sc;
  int light = test::add_material(sc.s, "light", Rgb::all(0), Rgb::all(5));
  sc.s.faces[sc.tri].material = light;
  mesh::Mesh m = mesh::uniform_mesh(sc.s, 0.5);
  basis::Dofs dofs = basis::quadratic_dofs(m);
  raytrace::RayScene rays(sc.s);
  TransportOptions o;
  o.direct = DirectMode::kSampled;
  Transport a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = compute_quadratic_transport(sc.s, m, dofs, rays, o);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = compute_quadratic_transport(sc.s, m, dofs, rays, o);
  }
  EXPECT_EQ(a.form_factors, b.form_factors);
  EXPECT_EQ(a.matrix_rays, b.matrix_rays);
  EXPECT_GT(a.matrix_rays, 0u);
  for (int i = 0; i < a.n; ++i) EXPECT_EQ(a.direct[i], b.direct[i]);
}

}  // namespace
}  // namespace penumbra::transport
