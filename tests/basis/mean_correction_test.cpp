// The mean correction of linear elements (basis/mean_correction.h) against
// closed forms: it vanishes for a linear radiosity, restores the exact
// integral of a quadratic one over the face (the mean of a quadratic over a
// triangle is the mean of its values at the three edge midpoints), and
// brings each element's mean close to the quadratic's where the P1 chord
// misses it by h^2 |f''| / 12.
#include "basis/mean_correction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "support/scenes.h"

namespace penumbra {
namespace {

// f(x, y) on the face's own frame: a concave bump, as a wall's radiosity
// is under a lamp (its second derivatives -6, 2 and -4 are of the order of
// its values, so the chord's loss is visible at 0.2 m elements).
double quadratic(const Vec2& p) {
  const double x = p.x - 0.4, y = p.y - 0.55;
  return 5 + x - 2 * y - 3 * x * x + 2 * x * y - 2 * y * y;
}
double linear(const Vec2& p) { return 2 + 3 * p.x - 1.5 * p.y; }

std::vector<Rgb> nodal(const mesh::Mesh& m, const basis::Dofs& d, double (*f)(const Vec2&)) {
  std::vector<Rgb> r(std::size_t(d.count()));
  for (int j = 0; j < d.count(); ++j) r[std::size_t(j)] = Rgb::all(f(m.vertices[d.vertex[j]].local));
  return r;
}

// An irregular mesh of the unit square: critical segments of degree 2 at
// odd angles force triangles of many shapes and sizes.
mesh::Mesh irregular_mesh(const scene::Scene& s) {
  return mesh::discontinuity_mesh(s,
                                  {test::segment(s, {0.13, 0, 0}, {0.71, 1, 0}, 2),
                                   test::segment(s, {0, 0.37, 0}, {1, 0.58, 0}, 2),
                                   test::segment(s, {0.9, 0, 0}, {0.2, 0.95, 0}, 2)},
                                  0.15);
}

TEST(MeanCorrection, VanishesForALinearRadiosity) {
  const auto s = test::unit_square();
  for (const mesh::Mesh& m : {mesh::uniform_mesh(s, 0.2), irregular_mesh(s)}) {
    const basis::Dofs d = basis::linear_dofs(m);
    const basis::MeanCorrection c(m, d);
    const std::vector<Rgb> r = nodal(m, d, linear);
    const std::vector<Rgb> out = c.corrected(r);
    // A linear function has no curvature for the fit to find: rounding only
    // (values about 3, a few dozen operations a DOF).
    for (int j = 0; j < d.count(); ++j) EXPECT_NEAR(out[j][0], r[j][0], 1e-11) << "DOF " << j;
  }
}

// Mean over element e of the corrected field (R + D R, linear in e).
double corrected_mean(const basis::Dofs& d, const std::vector<Rgb>& out, std::size_t e) {
  return (out[d.corner[e][0]][0] + out[d.corner[e][1]][0] + out[d.corner[e][2]][0]) / 3;
}

double exact_mean(const mesh::Mesh& m, std::size_t e) {
  const auto& el = m.elements[e];
  const Vec2 a = m.vertices[el.v[0]].local, b = m.vertices[el.v[1]].local,
             c = m.vertices[el.v[2]].local;
  return (quadratic((a + b) * 0.5) + quadratic((b + c) * 0.5) + quadratic((c + a) * 0.5)) / 3;
}

TEST(MeanCorrection, RestoresTheIntegralOfAQuadraticRadiosity) {
  const auto s = test::unit_square();
  for (const mesh::Mesh& m : {mesh::uniform_mesh(s, 0.2), irregular_mesh(s)}) {
    const basis::Dofs d = basis::linear_dofs(m);
    const basis::MeanCorrection c(m, d);
    const std::vector<Rgb> r = nodal(m, d, quadratic);
    const std::vector<Rgb> out = c.corrected(r);
    double exact = 0, chord = 0, corrected = 0, worst_chord = 0, worst_corrected = 0;
    for (std::size_t e = 0; e < m.elements.size(); ++e) {
      const double a = m.elements[e].area, mean = exact_mean(m, e);
      const double p1 = (r[d.corner[e][0]][0] + r[d.corner[e][1]][0] + r[d.corner[e][2]][0]) / 3;
      exact += a * mean;
      chord += a * p1;
      corrected += a * corrected_mean(d, out, e);
      worst_chord = std::max(worst_chord, std::abs(p1 - mean));
      worst_corrected = std::max(worst_corrected, std::abs(corrected_mean(d, out, e) - mean));
    }
    // The fitted gradients are exact for a quadratic, so each element's
    // delta_e is its exact deficit, and spreading the deficits to the DOFs
    // keeps their area-weighted sum: the integral is exact to rounding.
    // The chord misses it by far more.
    EXPECT_NEAR(corrected, exact, 1e-12 * exact);
    EXPECT_GT(exact - chord, 1e-3 * exact);
    // Element by element the spreading smooths the deficits over a ring of
    // neighbours, whose deficits differ where their shapes do; measured:
    // the worst element's error falls to 0.29 of the chord's on both
    // meshes. Pinned at a half.
    EXPECT_LT(worst_corrected, 0.5 * worst_chord);
    std::printf("%zu elements: the chord misses %.3g%% of the integral; worst element mean "
                "error %.3g (chord %.3g)\n",
                m.elements.size(), 100 * (exact - chord) / exact, worst_corrected, worst_chord);
  }
}

}  // namespace
}  // namespace penumbra
