// The L2 error measure (output/error.h): the quadrature rule against the
// closed-form moments of a triangle, L2 distances of polynomials and of a
// function with a jump against their integrals by hand, a solution against
// itself, refusals, thread independence, and the exact-reference error of
// constant elements on an unoccluded floor against Lambert's closed form.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <cmath>

#include "geometry/lambert.h"
#include "output/error.h"
#include "output/field.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "util/error.h"

namespace penumbra::output {
namespace {

double factorial(int n) { return n <= 1 ? 1.0 : n * factorial(n - 1); }

// The integral of u^a v^b over the triangle (0,0), (1,0), (0,1) is
// a! b! / (a + b + 2)! (the Dirichlet integral).
TEST(Quadrature, DunavantRuleIsExactForEveryMonomialUpToDegreeFive) {
  const TriangleRule& rule = dunavant7();
  ASSERT_EQ(rule.points.size(), 7u);
  ASSERT_EQ(rule.degree, 5);
  double weight_sum = 0;
  for (std::size_t q = 0; q < rule.points.size(); ++q) {
    weight_sum += rule.weights[q];
    EXPECT_GT(rule.weights[q], 0);  // positive weights: no cancellation
    const auto& l = rule.points[q];
    // Barycentric coordinates from closed forms: rounding of three terms.
    EXPECT_NEAR(l[0] + l[1] + l[2], 1.0, 1e-15);
    for (double c : l) EXPECT_GT(c, 0);  // interior points: never on an element edge
  }
  // Rounding of a sum of seven weights below 1.
  EXPECT_NEAR(weight_sum, 1.0, 1e-15);
  for (int a = 0; a <= 5; ++a)
    for (int b = 0; a + b <= 5; ++b) {
      double sum = 0;
      for (std::size_t q = 0; q < rule.points.size(); ++q)
        sum += rule.weights[q] * std::pow(rule.points[q][1], a) * std::pow(rule.points[q][2], b);
      double exact = factorial(a) * factorial(b) / factorial(a + b + 2);
      // The rule integrates over the triangle as area (1/2) times the sum;
      // 1e-14 relative is rounding of the seven terms.
      EXPECT_NEAR(0.5 * sum, exact, 1e-14 * exact) << "u^" << a << " v^" << b;
    }
}

// A unit square in a tilted plane: corner o, axes e1 = (1, 0, 0) and
// e2 = (0, 0.6, 0.8), so that (u, v) in [0, 1]^2 are its own coordinates and
// the 3-D area is the area in (u, v).
struct TiltedSquare {
  scene::Scene scene;
  mesh::Mesh mesh;
  Vec3 o{0.2, -0.1, 0.3}, e1{1, 0, 0}, e2{0, 0.6, 0.8};
  double u(const Vec3& x) const { return dot(x - o, e1); }
  double v(const Vec3& x) const { return dot(x - o, e2); }
  explicit TiltedSquare(double max_edge) {
    scene.materials.push_back({"grey", Rgb::all(0.5), Rgb::all(0)});
    test::add_face(scene, {o, o + e1, o + e1 + e2, o + e2}, 0);
    mesh = mesh::uniform_mesh(scene, max_edge);
  }
};

TEST(L2Difference, PolynomialsWithinTheRulesDegreeAreExactAtEveryLevel) {
  TiltedSquare sq(0.3);
  ASSERT_GT(sq.mesh.elements.size(), 10u);
  // reference = (1 + u + v^2, 2, u v); b = reference + (k + 1)(2u - v + 1/2)
  // in channel k. Squares are of degree 4 at most.
  SurfaceFunction reference = [&](int, const Vec3& x) {
    double u = sq.u(x), v = sq.v(x);
    return Rgb(1 + u + v * v, 2, u * v);
  };
  SurfaceFunction b = [&](int face, const Vec3& x) {
    double d = 2 * sq.u(x) - sq.v(x) + 0.5;
    return reference(face, x) + Rgb(d, 2 * d, 3 * d);
  };
  // By hand over [0, 1]^2: int (2u - v + 1/2)^2 = 4/3 + 1/3 + 1/4 - 1 + 1 - 1/2
  // = 17/12; int (1 + u + v^2)^2 = 53/15, int 2^2 = 4, int (u v)^2 = 1/9.
  const double d = std::sqrt(17.0 / 12);
  const Rgb abs_expected(d, 2 * d, 3 * d);
  const Rgb ref_expected(std::sqrt(53.0 / 15), 2, 1.0 / 3);
  for (int level : {0, 1, 3}) {
    L2Options o;
    o.level = level;
    o.show_progress = false;
    L2Difference r = l2_difference(sq.mesh, b, reference, o);
    // Rounding only: the rule is exact for these integrands, so what is left
    // is the summation of up to 7 * 4^3 * elements terms and the rounding of
    // the quadrature points (1e-16 each), far below 1e-12 relative.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(r.absolute[k], abs_expected[k], 1e-12 * abs_expected[k]) << level;
      EXPECT_NEAR(r.reference_norm[k], ref_expected[k], 1e-12 * ref_expected[k]) << level;
      EXPECT_NEAR(r.relative[k], abs_expected[k] / ref_expected[k],
                  1e-12 * abs_expected[k] / ref_expected[k]);
    }
    double abs_all = d * std::sqrt(14.0);
    double ref_all = std::sqrt(53.0 / 15 + 4 + 1.0 / 9);
    EXPECT_NEAR(r.summary_absolute, abs_all, 1e-12 * abs_all);
    EXPECT_NEAR(r.summary_relative, abs_all / ref_all, 1e-12 * abs_all / ref_all);
    // The square's area summed over the elements: rounding of the element
    // areas and of their sum.
    EXPECT_NEAR(r.area, 1.0, 1e-12);
    EXPECT_EQ(r.elements, sq.mesh.elements.size());
    EXPECT_EQ(r.points, sq.mesh.elements.size() * 7u << (2 * level));
  }
}

TEST(L2Difference, JumpAcrossElementsConvergesWithinTheStripBound) {
  const double max_edge = 0.3;
  TiltedSquare sq(max_edge);
  // 1 on the side u + 0.3 v < 0.6 of a line that cuts through elements, 0
  // on the other: the squared difference integrates to the area of that
  // side, int_0^1 (0.6 - 0.3 v) dv = 0.45.
  SurfaceFunction step = [&](int, const Vec3& x) {
    return Rgb::all(sq.u(x) + 0.3 * sq.v(x) < 0.6 ? 1.0 : 0.0);
  };
  SurfaceFunction zero = [](int, const Vec3&) { return Rgb{}; };
  const double exact = 0.45, line_length = std::sqrt(1 + 0.3 * 0.3);
  double first_error = 0, last_error = 0;
  for (int level = 0; level <= 5; ++level) {
    L2Options o;
    o.level = level;
    o.show_progress = false;
    L2Difference r = l2_difference(sq.mesh, step, zero, o);
    double integral = r.absolute[0] * r.absolute[0];
    // Only sub-triangles the line crosses are integrated wrongly, each by at
    // most its area (the integrand is 0 or 1 and the weights are positive).
    // They lie within one sub-triangle diameter s = max_edge / 2^level of
    // the line, so their union is inside a strip of area 2 s l + pi s^2.
    double s = max_edge / double(1 << level);
    double bound = 2 * s * line_length + kPi * s * s;
    double error = std::abs(integral - exact);
    EXPECT_LE(error, bound) << "level " << level;
    EXPECT_EQ(r.reference_norm[0], 0.0);
    EXPECT_TRUE(std::isinf(r.relative[0]));
    if (level == 0) first_error = error;
    last_error = error;
  }
  // Five halvings shrink the strip 32 times; ask for a tenth (the error of a
  // cut sub-triangle has either sign, so it does not shrink monotonically).
  EXPECT_LT(last_error, 0.1 * first_error + 1e-12);
  // The cut sub-triangles' errors mostly cancel: at level 5 the strip bound
  // is 0.02 and the error seen 8e-6; 1e-3 leaves room for another mesher.
  EXPECT_LT(last_error, 1e-3);
}

TEST(L2Difference, RejectsLevelsOutOfRange) {
  TiltedSquare sq(0.5);
  SurfaceFunction zero = [](int, const Vec3&) { return Rgb{}; };
  L2Options o;
  o.show_progress = false;
  o.level = -1;
  EXPECT_THROW(l2_difference(sq.mesh, zero, zero, o), InputError);
  o.level = kMaxErrorLevel + 1;
  EXPECT_THROW(l2_difference(sq.mesh, zero, zero, o), InputError);
}

// A 2 x 2 floor under a 0.5 x 0.5 square lamp 1 m above it; `blocker` adds a
// small occluder between them.
scene::Scene lit_floor(bool blocker) {
  scene::Scene s;
  s.path = "lit_floor";
  int light = test::add_material(s, "light", Rgb::all(0), Rgb(12, 10, 8));
  int white = test::add_material(s, "white", Rgb(0.6, 0.5, 0.4));
  test::add_rect_z(s, -0.25, 0.25, -0.25, 0.25, 1.0, false, light);
  test::add_rect_z(s, -1, 1, -1, 1, 0.0, true, white);
  if (blocker) test::add_rect_z(s, 0.2, 0.4, -0.1, 0.1, 0.5, true, white);
  return s;
}

pipeline::Solution solve_floor(const scene::Scene& s, double max_edge, basis::Kind basis,
                            bool direct_only) {
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.max_edge = max_edge;
  o.basis = basis;
  o.transport.direct_only = direct_only;
  return pipeline::run(s, o);
}

TEST(ErrorBetween, ASolutionAgainstItselfIsExactlyZero) {
  scene::Scene s = lit_floor(true);
  for (auto kind : {basis::Kind::kConstant, basis::Kind::kGouraud}) {
    pipeline::Solution sol = solve_floor(s, 0.4, kind, false);
    L2Options o;
    o.level = 1;
    o.show_progress = false;
    L2Difference r = error_between(s, sol, sol, o);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(r.absolute[k], 0.0);
      EXPECT_EQ(r.relative[k], 0.0);
      EXPECT_GT(r.reference_norm[k], 0.0);
    }
    EXPECT_EQ(r.summary_relative, 0.0);
  }
}

TEST(ErrorBetween, QuadratureRunsOnTheFinerMeshAndRefusesOtherScenes) {
  scene::Scene s = lit_floor(true);
  pipeline::Solution coarse = solve_floor(s, 0.5, basis::Kind::kConstant, true);
  pipeline::Solution fine = solve_floor(s, 0.25, basis::Kind::kConstant, true);
  ASSERT_GT(fine.mesh.elements.size(), coarse.mesh.elements.size());
  L2Options o;
  o.level = 0;
  o.show_progress = false;
  bool on_reference = false;
  L2Difference r = error_between(s, coarse, fine, o, "coarse", "fine", &on_reference);
  EXPECT_TRUE(on_reference);
  EXPECT_EQ(r.elements, fine.mesh.elements.size());
  r = error_between(s, fine, coarse, o, "fine", "coarse", &on_reference);
  EXPECT_FALSE(on_reference);
  EXPECT_EQ(r.elements, fine.mesh.elements.size());

  pipeline::Solution other = coarse;
  other.scene_path = "another_scene.json";
  try {
    error_between(s, coarse, other, o, "a/solution.json", "b/solution.json");
    ADD_FAILURE() << "different scenes were compared";
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("a/solution.json"), std::string::npos) << m;
    EXPECT_NE(m.find("different scenes"), std::string::npos) << m;
  }
  scene::Scene unblocked = lit_floor(false);
  pipeline::Solution fewer = solve_floor(unblocked, 0.5, basis::Kind::kConstant, true);
  EXPECT_THROW(error_between(s, coarse, fewer, o), InputError);
}

TEST(ErrorAgainstExact, RefusesASolutionWithInterreflection) {
  scene::Scene s = lit_floor(true);
  pipeline::Solution sol = solve_floor(s, 0.5, basis::Kind::kConstant, false);
  try {
    error_against_exact(s, sol, {}, "out/solution.json");
    ADD_FAILURE() << "a solution with interreflection was compared with direct light";
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("out/solution.json"), std::string::npos) << m;
    // The option that makes a solution the reference fits, by its field.
    EXPECT_NE(m.find("solve with direct_only,"), std::string::npos) << m;
  }
}

TEST(ErrorAgainstExact, IsTheSameForOneAndTwoThreads) {
  scene::Scene s = lit_floor(true);
  pipeline::Solution sol = solve_floor(s, 0.4, basis::Kind::kGouraud, true);
  L2Options o;
  o.level = 1;
  o.show_progress = false;
  L2Difference one, two;
  tbb::task_arena(1).execute([&] { one = error_against_exact(s, sol, o); });
  tbb::task_arena(2).execute([&] { two = error_against_exact(s, sol, o); });
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(one.absolute[k], two.absolute[k]);
    EXPECT_EQ(one.reference_norm[k], two.reference_norm[k]);
  }
  EXPECT_GT(one.summary_relative, 0.0);
}

// Unoccluded, the exact direct light is Lambert's closed form rho E F(x,
// lamp). Constant elements interpolate a smooth function with error O(h) in
// L2, so halving the largest edge roughly halves the error.
TEST(ErrorAgainstExact, ConstantElementsHalveTheErrorWhenTheEdgeHalves) {
  scene::Scene s = lit_floor(false);
  const std::vector<Vec3>& lamp = s.faces[0].vertices;
  SurfaceFunction closed_form = [&](int face, const Vec3& x) {
    const auto& m = s.material_of(face);
    return m.reflectance * s.material_of(0).exitance *
           point_polygon_form_factor(x, s.faces[face].normal, lamp);
  };
  L2Options o;
  o.level = 1;
  o.show_progress = false;
  std::vector<double> errors;
  for (double h : {0.5, 0.25, 0.125}) {
    pipeline::Solution sol = solve_floor(s, h, basis::Kind::kConstant, true);
    L2Difference exact = error_against_exact(s, sol, o);
    RadiosityField field(s, sol);
    L2Difference lambert = l2_difference(sol.mesh, reflected_radiosity(s, field), closed_form, o);
    // The back-projection equals Lambert's formula to 1e-12 where nothing
    // occludes (docs/accuracy.md); integrated, the two agree as closely.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(exact.absolute[k], lambert.absolute[k], 1e-9 * lambert.absolute[k]);
      EXPECT_NEAR(exact.reference_norm[k], lambert.reference_norm[k],
                  1e-9 * lambert.reference_norm[k]);
    }
    errors.push_back(exact.summary_relative);
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    double ratio = errors[i - 1] / errors[i];
    // First order: the ratio is 2 on similar meshes; the Delaunay meshes at
    // two sizes are not similar (their boundary splits and interior points
    // differ), which moves the constant by some tens of percent.
    EXPECT_GT(ratio, 1.6) << "h = " << 0.5 / double(1 << (i - 1)) << " to half of it";
    EXPECT_LT(ratio, 2.5) << "h = " << 0.5 / double(1 << (i - 1)) << " to half of it";
  }
}

}  // namespace
}  // namespace penumbra::output
