// Oracles for the transport of linear (P1) and quadratic (P2) elements that
// share nothing with the code under test: polar integration of the kernel
// moments of a triangle's shape functions around the foot of the point on
// its plane, cosine-distributed directions for Monte Carlo estimates, the
// exit point of a ray from the unit cube, and a triangle partly hidden by a
// blocker whose shadow test is analytic.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"
#include "support/scenes.h"
#include "util/rng.h"

namespace penumbra::test {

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

inline double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

// The P1 shape functions at barycentrics (l0, l1, l2): the barycentrics
// themselves, one per corner.
inline std::array<double, 3> p1_shapes(double l0, double l1, double l2) { return {l0, l1, l2}; }

// The P2 shape functions at barycentrics (l0, l1, l2) in the node order of
// basis::Dofs::node, written out from their definition: l (2 l - 1) at the
// corners, 4 l_k l_(k+1) at the midpoints of edges 01, 12, 20.
inline std::array<double, 6> p2_shapes(double l0, double l1, double l2) {
  return {l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1),
          4 * l0 * l1,       4 * l1 * l2,       4 * l2 * l0};
}

template <std::size_t N>
double sum_of(const std::array<double, N>& m) {
  double s = 0;
  for (double v : m) s += v;
  return s;
}

// The moments of the shape functions `shapes` by polar integration in the
// triangle's plane around the foot p0 of x on it, with the kernel written
// out (cos cos / (pi r^2), clamped at 0 below x's tangent plane). Angles are
// split at the corners' directions (between them the ray leaves through one
// edge) and along x's horizon, radii at the tangent-plane crossing and
// geometrically at h 2^m (h: x's height over the plane, the kernel's own
// length scale near p0), so that a point next to the triangle, where the
// kernel is a spike of width h, is integrated as accurately as a far one.
// Shares nothing with the subdivision under test.
template <std::size_t N>
std::array<double, N> polar_moments(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b,
                                    const Vec3& c, int angular, int radial,
                                    std::array<double, N> (*shapes)(double, double, double)) {
  std::array<double, N> out{};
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
      std::array<double, N> inner{};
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
          std::array<double, N> s = shapes(l0, l1, 1 - l0 - l1);
          for (std::size_t k = 0; k < N; ++k) inner[k] += g * s[k];
        }
      }
      for (std::size_t k = 0; k < N; ++k) out[k] += ga.w[ia] * width * inner[k];
    }
  }
  return out;
}

// The polar oracle at two resolutions; the finer one is returned after
// checking that it has converged (they agree to 1e-9 of the total). `label`
// names a shape function in the failure message.
template <std::size_t N>
std::array<double, N> converged_polar_moments(
    const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& c,
    std::array<double, N> (*shapes)(double, double, double), const char* label) {
  std::array<double, N> coarse = polar_moments(x, n, a, b, c, 8, 8, shapes);
  std::array<double, N> fine = polar_moments(x, n, a, b, c, 16, 16, shapes);
  double total = sum_of(fine);
  for (std::size_t k = 0; k < N; ++k)
    EXPECT_NEAR(coarse[k], fine[k], 1e-9 * total)
        << "polar oracle not converged, " << label << " " << k;
  return fine;
}

// The converged polar moments of the three P1 and the six P2 shape functions.
inline std::array<double, 3> polar_p1_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                              const Vec3& b, const Vec3& c) {
  return converged_polar_moments(x, n, a, b, c, p1_shapes, "corner");
}
inline std::array<double, 6> polar_p2_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                              const Vec3& b, const Vec3& c) {
  return converged_polar_moments(x, n, a, b, c, p2_shapes, "node");
}

// A cosine-distributed direction about n (Malley's method).
inline Vec3 cosine_direction(const Vec3& n, Rng& rng) {
  Vec3 t =
      std::abs(n.x) < 0.9 ? normalize(cross(n, Vec3{1, 0, 0})) : normalize(cross(n, Vec3{0, 1, 0}));
  Vec3 b = cross(n, t);
  double r = std::sqrt(rng.uniform()), phi = 2 * kPi * rng.uniform();
  return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
         n * std::sqrt(std::max(0.0, 1 - r * r));
}

// Where a ray from inside the unit cube leaves it.
inline Vec3 cube_exit(const Vec3& x, const Vec3& d) {
  double t = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) t = std::min(t, (1 - x[a]) / d[a]);
    if (d[a] < 0) t = std::min(t, -x[a] / d[a]);
  }
  return x + d * t;
}

// How many of the unit cube's faces a point lies on (1: inside a face, 2: on
// a cube edge, 3: at a cube corner).
inline int cube_faces_at(const Vec3& v) {
  int k = 0;
  for (int a = 0; a < 3; ++a) k += v[a] == 0 || v[a] == 1;
  return k;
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
    int grey = add_material(s, "grey", Rgb::all(0.5));
    floor = add_rect_z(s, -2, 2, -2, 2, 0, true, grey);
    blocker = add_rect_z(s, bx0, bx1, by0, by1, 0.5, false, grey);
    tri = add_face(s, {a, b, c}, grey);
  }
  // True if the segment x -> y crosses the blocker (analytic, no ray tracer).
  bool blocked(const Vec3& y) const {
    double t = (0.5 - x.z) / (y.z - x.z);
    Vec3 p = x + (y - x) * t;
    return p.x > bx0 && p.x < bx1 && p.y > by0 && p.y < by1;
  }
};

// Sums of a plain Monte Carlo estimate of the occluded moments from the
// shadow case's point x to its triangle: `samples` uniform points y of the
// triangle, each term its area times the kernel at y times each shape
// function, 0 where the analytic shadow test blocks y. Per shape function,
// the sum of the terms and of their squares.
template <std::size_t N>
struct MonteCarloSums {
  std::array<double, N> sum{}, sum2{};
};
template <std::size_t N>
MonteCarloSums<N> occluded_moment_sums(const ShadowCase& sc, const Vec3& tn,
                                       std::array<double, N> (*shapes)(double, double, double),
                                       int samples, Rng& rng) {
  const double area = 0.5 * length(cross(sc.b - sc.a, sc.c - sc.a));
  MonteCarloSums<N> out;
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
    std::array<double, N> phi = shapes(1 - u - v, u, v);
    for (std::size_t c = 0; c < N; ++c) {
      double g = area * kernel * phi[c];
      out.sum[c] += g;
      out.sum2[c] += g * g;
    }
  }
  return out;
}

}  // namespace penumbra::test
