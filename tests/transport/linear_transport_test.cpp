// Transport for linear elements against oracles it did not produce: polar
// integration of the kernel moments around the foot of the point on the
// triangle's plane, Lambert's closed form for their sum, closure of a cube,
// the first-moment identity of P1 hat functions against Monte Carlo, and
// Monte Carlo per-corner visible fractions past a blocker.
#include "transport/linear_transport.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

#include "basis/dofs.h"
#include "geometry/lambert.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "support/scenes.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

using Moments = std::array<double, 3>;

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

// The moments by polar integration in the triangle's plane around the foot
// p0 of x on it, with the kernel written out (cos cos / (pi r^2), clamped at
// 0 below x's tangent plane). Angles are split at the corners' directions
// (between them the ray leaves through one edge) and along x's horizon,
// radii at the tangent-plane crossing and geometrically at
// h 2^m (h: x's height over the plane, the kernel's own length scale near p0),
// so that a point next to the triangle, where the kernel is a spike of width
// h, is integrated as accurately as a far one. Shares nothing with the
// subdivision under test.
Moments polar_moments(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& c,
                      int angular, int radial) {
  Moments out{0, 0, 0};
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
  // The directions along x's horizon, where the clamp of cos(theta_x) puts a
  // kink in the inner integral.
  double ne1 = dot(n, e1), ne2 = dot(n, e2);
  if (ne1 != 0 || ne2 != 0) {
    double horizon = std::fmod(std::atan2(-ne1, ne2) + 2 * kPi, 2 * kPi);
    breaks.push_back(horizon);
    breaks.push_back(std::fmod(horizon + kPi, 2 * kPi));
  }
  std::sort(breaks.begin(), breaks.end());
  // Angular panels graded geometrically towards both ends of every interval
  // between breaks: with p0 next to an edge's line, the exit radius varies
  // like 1 / sin(phi - phi_corner) and the inner integral like its logarithm.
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
      // The ray p0 + rho e inside the triangle: rho in [lo, hi].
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
      double inner[3] = {0, 0, 0};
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
          inner[0] += g * l0;
          inner[1] += g * l1;
          inner[2] += g * (1 - l0 - l1);
        }
      }
      for (int k = 0; k < 3; ++k) out[k] += ga.w[ia] * width * inner[k];
    }
  }
  return out;
}

// The polar oracle at two resolutions; the finer one is returned after
// checking that it has converged (they agree to 1e-9 of the total).
Moments converged_polar_moments(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b,
                                const Vec3& c) {
  Moments coarse = polar_moments(x, n, a, b, c, 8, 8);
  Moments fine = polar_moments(x, n, a, b, c, 16, 16);
  double total = fine[0] + fine[1] + fine[2];
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(coarse[k], fine[k], 1e-9 * total) << "polar oracle not converged, corner " << k;
  return fine;
}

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
  Moments o = converged_polar_moments(f.x, f.n, f.a, f.b, f.c);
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
  Moments o = converged_polar_moments(x, n, a, b, c);
  double lambert = point_polygon_form_factor(x, n, {a, b, c});
  EXPECT_NEAR(m[0] + m[1] + m[2], lambert, 1e-12 * lambert);  // rounding only
  // As for the far triangle: the point rule's splitting error (measured
  // below 1e-5 relative), with a margin.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m[k], o[k], 3e-5 * o[k]) << "corner " << k;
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

TEST(LinearMoments, WallElementTouchingFloorCollocationPoint) {
  // The singular case of linear transport: a DOF of the floor at a vertex on
  // the shared edge, its collocation point inset by kInset of an edge, and
  // the wall elements that touch that vertex. The kernel there is a spike
  // of the inset's width holding most of the factor; the moments of the far
  // corners come from every scale between the inset and the element.
  scene::Scene s = floor_and_wall();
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
      Moments o = converged_polar_moments(x, floor_n, p[0], p[1], p[2]);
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

scene::Scene unit_cube() {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, white, 0);
  return s;
}

// How many of the cube's faces a DOF's vertex lies on (1: inside a face, 2:
// on a cube edge, 3: at a cube corner).
int cube_faces_at(const Vec3& v) {
  int k = 0;
  for (int a = 0; a < 3; ++a) k += v[a] == 0 || v[a] == 1;
  return k;
}

TEST(LinearTransport, ClosedCubeRowsSumToOne) {
  LinearSolved r = linear_transport_of(unit_cube(), 0.25);
  ASSERT_EQ(r.t.n, r.dofs.count());
  ASSERT_EQ(r.t.form_factors.size(), std::size_t(r.t.n) * r.t.n);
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
    ++at[cube_faces_at(r.mesh.vertices[r.dofs.vertex[i]].position)];
  }
  // The rows that matter most: collocation points inset next to a cube edge
  // or in a corner, a millionth of an edge from the neighbouring faces.
  EXPECT_EQ(at[3], 24) << "three DOFs (one per face) at each of the 8 corners";
  EXPECT_GT(at[2], 24);
  EXPECT_GT(at[1], 24);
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

TEST(LinearTransport, FirstMomentsInCubeMatchMonteCarlo) {
  // Hat functions reproduce linear functions: sum_k lambda_k(y) p_k = y on
  // every element, so sum_j K_ij p_j = integral of kappa(x_i, y) y dy, the
  // mean of the point a cosine-distributed ray from x_i hits. That checks
  // how each row is split among its DOFs, not only its sum.
  LinearSolved r = linear_transport_of(unit_cube(), 0.25);
  Rng pick(11), rng(12);
  int rows[3] = {0, 0, 0};  // rows checked per kind of point (face, edge, corner)
  for (int i = 0; i < r.t.n; ++i) {
    int kind = cube_faces_at(r.mesh.vertices[r.dofs.vertex[i]].position) - 1;
    if (rows[kind] >= 3 || pick.uniform() > 0.2) continue;
    ++rows[kind];
    Vec3 moment{0, 0, 0};
    for (int j = 0; j < r.t.n; ++j)
      moment += r.mesh.vertices[r.dofs.vertex[j]].position * double(r.t.factor(i, j));
    const Vec3& x = r.dofs.point[i];
    const Vec3& n = unit_cube().faces[r.dofs.face[i]].normal;
    const int samples = 200000;
    Vec3 sum{0, 0, 0}, sum2{0, 0, 0};
    for (int k = 0; k < samples; ++k) {
      Vec3 y = cube_exit(x, cosine_direction(n, rng));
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

// A point on the floor, a blocker at z = 0.5, and a triangle at z = 1 facing
// down, partly in the blocker's shadow.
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

TEST(CornerVisibleFractions, MatchMonteCarloPastABlocker) {
  ShadowCase sc;
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  ASSERT_GT(dot(sc.x - sc.a, tn), 0);
  raytrace::RayScene rays(sc.s);
  // Oracle: the occluded moments by plain Monte Carlo over the triangle's
  // area with the analytic shadow test, over the unoccluded moments from
  // polar integration.
  Moments free = converged_polar_moments(sc.x, sc.n, sc.a, sc.b, sc.c);
  const double area = 0.5 * length(cross(sc.b - sc.a, sc.c - sc.a));
  Rng rng(5);
  const int samples = 2000000;
  Moments sum{0, 0, 0}, sum2{0, 0, 0};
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
    double lambda[3] = {1 - u - v, u, v};
    for (int c = 0; c < 3; ++c) {
      double g = area * kernel * lambda[c];
      sum[c] += g;
      sum2[c] += g * g;
    }
  }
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
  // Rows are seeded by their index, not by the thread that runs them.
  ShadowCase sc;
  int light = test::add_material(sc.s, "light", Rgb::all(0), Rgb::all(5));
  sc.s.faces[sc.tri].material = light;
  mesh::Mesh m = mesh::uniform_mesh(sc.s, 0.5);
  basis::Dofs dofs = basis::linear_dofs(m);
  raytrace::RayScene rays(sc.s);
  TransportOptions o;
  o.direct = DirectMode::kSampled;
  Transport a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = compute_linear_transport(sc.s, m, dofs, rays, o);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = compute_linear_transport(sc.s, m, dofs, rays, o);
  }
  EXPECT_EQ(a.form_factors, b.form_factors);
  EXPECT_EQ(a.matrix_rays, b.matrix_rays);
  EXPECT_GT(a.matrix_rays, 0u);
  for (int i = 0; i < a.n; ++i) EXPECT_EQ(a.direct[i], b.direct[i]);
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
  EXPECT_TRUE(r.t.form_factors.empty());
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
  // The whole assembly past a blocker: for floor DOFs, the row's total over
  // the triangle's DOFs is the occluded factor to it, and its first moment
  // (as in the cube) the mean of the point a cosine ray hits on it, counting
  // misses as 0. The oracle traces cosine rays against the analytic blocker
  // and triangle; the transport's own noise is measured over 24 seeds.
  ShadowCase sc;
  mesh::Mesh m = mesh::uniform_mesh(sc.s, 0.5);
  basis::Dofs dofs = basis::linear_dofs(m);
  raytrace::RayScene rays(sc.s);
  std::vector<int> rows;
  for (int i = 0; i < dofs.count() && rows.size() < 4; ++i)
    if (dofs.face[i] == sc.floor && length(dofs.point[i] - sc.x) < 0.8) rows.push_back(i);
  ASSERT_EQ(rows.size(), 4u);
  const int seeds = 24;
  // Per row: the factor and the x and y of the first moment (its z is the
  // factor: the triangle lies in z = 1), summed and squared over seeds.
  std::vector<std::array<double, 3>> sum(rows.size()), sum2(rows.size());
  for (int seed = 1; seed <= seeds; ++seed) {
    TransportOptions o;
    o.seed = std::uint64_t(seed);
    Transport t = compute_linear_transport(sc.s, m, dofs, rays, o);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      std::array<double, 3> q{0, 0, 0};
      for (int j = 0; j < t.n; ++j) {
        if (dofs.face[j] != sc.tri) continue;
        double k = t.factor(rows[r], j);
        Vec3 p = m.vertices[dofs.vertex[j]].position;
        q[0] += k;
        q[1] += k * p.x;
        q[2] += k * p.y;
      }
      for (int c = 0; c < 3; ++c) {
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
    std::array<double, 3> mc{0, 0, 0}, mc2{0, 0, 0};
    for (int k = 0; k < samples; ++k) {
      Vec3 d = cosine_direction(sc.n, rng);
      Vec3 y = x + d * ((1 - x.z) / d.z);  // on the triangle's plane z = 1
      double l1 = dot(cross(sc.c - y, sc.a - y), tn), l2 = dot(cross(sc.a - y, sc.b - y), tn),
             l0 = dot(cross(sc.b - y, sc.c - y), tn);
      if (l0 < 0 || l1 < 0 || l2 < 0 || from.blocked(y)) continue;
      std::array<double, 3> q{1, y.x, y.y};
      for (int c = 0; c < 3; ++c) {
        mc[c] += q[c];
        mc2[c] += q[c] * q[c];
      }
    }
    for (int c = 0; c < 3; ++c) {
      double lib = sum[r][c] / seeds;
      double lib_se = std::sqrt(std::max(0.0, sum2[r][c] / seeds - lib * lib) / (seeds - 1));
      double oracle = mc[c] / samples;
      double oracle_se = std::sqrt(std::max(0.0, mc2[c] / samples - oracle * oracle) / samples);
      // Four standard errors of the difference (12 comparisons). The float
      // storage of K (1e-7) and the moments' splitting error (1e-5 of a
      // factor of about 0.2) are far below the 1e-3 noise.
      EXPECT_NEAR(lib, oracle, 4 * std::sqrt(lib_se * lib_se + oracle_se * oracle_se))
          << "row " << rows[r] << " quantity " << c << " se " << lib_se << " / " << oracle_se;
      if (c == 0) {
        EXPECT_GT(oracle, 0.02) << "the row should see part of the triangle";
      }
    }
  }
}

}  // namespace
}  // namespace penumbra::transport
