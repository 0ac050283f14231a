// The path-traced reference of total light (output/path_reference.h): the
// furnace's closed form (with the exact per-path variance where the paths
// are independent), the stratified batches against independent paths, the
// sampled direct light at path vertices against the exact one, the back of
// a one-sided face, agreement with a quadratic solve, thread-count
// independence and seed dependence, the CSV and the command line.
#include "output/path_reference.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "output/probe.h"
#include "pipeline/pipeline.h"
#include "support/cli.h"
#include "support/scenes.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra::output {
namespace {

ProbePoint point(Vec3 p, Vec3 n, int line = 0) {
  ProbePoint q;
  q.position = p;
  q.normal = n;
  q.line = line;
  return q;
}

// The six inward faces of the box [lo, hi] with one material each, in
// add_box's order: z = lo, z = hi, y = lo, y = hi, x = lo, x = hi.
void add_box_faces(scene::Scene& s, Vec3 lo, Vec3 hi, const int (&material)[6], int object) {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = {i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z};
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f)  // reversed: counter-clockwise seen from inside
    test::add_face(s, {c[q[f][3]], c[q[f][2]], c[q[f][1]], c[q[f][0]]}, material[f], object);
}

// A coloured furnace: the unit cube seen from inside, optionally with a
// floating block seen from outside, every face with exitance E and
// reflectance rho, the channels different (so the roulette's q = max rho =
// 0.7 differs from rho in two of them).
const Rgb kFurnaceRho(0.5, 0.3, 0.7), kFurnaceE(1.0, 2.0, 0.5);
scene::Scene coloured_furnace(bool block) {
  scene::Scene s;
  int m = test::add_material(s, "furnace", kFurnaceRho, kFurnaceE);
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, m, 0);
  if (block) test::add_box(s, {0.3, 0.3, 0.1}, {0.6, 0.7, 0.4}, false, m, 1);
  return s;
}

// The mean, variance and kurtosis of one path's estimate of H_indirect in
// the furnace with the exact direct light at the vertices. Every vertex sees
// H_direct = E (the whole sphere of directions is emitting surface), so a
// path of L vertices is worth E sum_{k=1..L} T_k, T_1 = rho and
// T_k = rho^k / q^(k-2) past it (the first vertex always goes on, the
// roulette starts at the second), and L - 1 is geometric:
// P(L = l) = q^(l-2) (1 - q) for l >= 2. The direction of a path does not
// change its value, so the paths of a batch are independent even when
// stratified.
struct PathMoments {
  double mean = 0, variance = 0, kurtosis = 0;
};
PathMoments furnace_path_moments(double rho, double q, double e) {
  double m[5] = {0, 0, 0, 0, 0}, value = e * rho, p_reach = 1, term = e * rho * rho;
  for (int l = 2; l < 5000; ++l) {
    value += term;
    term *= rho / q;
    double p = p_reach * (1 - q), power = 1;
    for (double& mk : m) {
      mk += p * power;
      power *= value;
    }
    p_reach *= q;
  }
  PathMoments out;
  out.mean = m[1];
  out.variance = m[2] - m[1] * m[1];
  double mu = m[1];
  double central4 = m[4] - 4 * mu * m[3] + 6 * mu * mu * m[2] - 3 * mu * mu * mu * mu;
  out.kurtosis = central4 / (out.variance * out.variance);
  return out;
}

// Every check the furnace allows, at every point: H = E / (1 - rho), B and
// its standard error, the mean over the points; with the exact direct light
// at the vertices also the standard error against its exact value.
void check_furnace(const scene::Scene& s, const std::vector<ProbePoint>& pts, int paths,
                   std::uint64_t seed, VertexDirect vertex_direct) {
  PathReferenceOptions o;
  o.paths = paths;
  o.seed = seed;
  o.vertex_direct = vertex_direct;
  const bool exact_vertices = vertex_direct == VertexDirect::kExact;
  SCOPED_TRACE(exact_vertices ? "exact direct light at the vertices"
                              : "sampled direct light at the vertices");
  auto rows = path_reference(s, pts, o);
  const double q = kFurnaceRho.max_component();
  const double count = double(rows.size());
  Rgb mean, mean_se2, pooled_var;
  double z2 = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    ASSERT_GE(r.total.face, 0) << "point " << k;
    EXPECT_EQ(r.paths, paths);
    for (int c = 0; c < 3; ++c) {
      const double exact = kFurnaceE[c] / (1 - kFurnaceRho[c]);
      const PathMoments path = furnace_path_moments(kFurnaceRho[c], q, kFurnaceE[c]);
      // The oracle's own sum: the mean path value is H_indirect = rho H.
      EXPECT_NEAR(path.mean, kFurnaceRho[c] * exact, 1e-12);
      // The direct part is exact: E times a closure of 1 (back-projection is
      // exact up to rounding; 1e-9 is far above it and far below any bug).
      EXPECT_NEAR(r.direct[c], kFurnaceE[c], 1e-9 * kFurnaceE[c]) << "point " << k;
      // 4 standard errors of 16 batches: a correct estimator is outside with
      // probability 0.1% (Student's t, 15 degrees of freedom), so about one
      // in 20 of these runs of 3 x 16 comparisons would fail somewhere; the
      // seed is fixed and passes.
      EXPECT_GT(r.irradiance_se[c], 0.0) << "point " << k;
      EXPECT_NEAR(r.total.irradiance[c], exact, 4 * r.irradiance_se[c])
          << "point " << k << " channel " << c;
      z2 += std::pow((r.total.irradiance[c] - exact) / r.irradiance_se[c], 2) / (3 * count);
      if (exact_vertices) {
        // The standard error against its exact value sqrt(Var / N). The
        // batch estimate's relative scatter is that of a sample standard
        // deviation of B = 16 batch means, sqrt((kurtosis_b - 1) / (4 B))
        // (the delta method), with kurtosis_b = 3 + (kurtosis - 3) / M of a
        // mean of M paths (the path value's kurtosis is 1.7, 1.6 and 9.1 by
        // channel): 17% to 20%; the bound is 4.5 of those, which still
        // catches a standard error without the 1/sqrt(B) or with the batch
        // means' spread taken for the paths' (a factor 4 or sqrt(M)).
        const double se = std::sqrt(path.variance / paths);
        const double m = double(paths) / kBatches;
        const double scatter = std::sqrt((2 + (path.kurtosis - 3) / m) / (4.0 * kBatches));
        EXPECT_NEAR(r.irradiance_se[c], se, 4.5 * scatter * se)
            << "point " << k << " channel " << c;
      }
      EXPECT_DOUBLE_EQ(r.radiosity_se[c], kFurnaceRho[c] * r.irradiance_se[c]);
      EXPECT_NEAR(r.total.radiosity[c], kFurnaceE[c] + kFurnaceRho[c] * r.total.irradiance[c],
                  1e-12 * exact);
      mean[c] += r.total.irradiance[c] / count;
      mean_se2[c] += r.irradiance_se[c] * r.irradiance_se[c] / (count * count);
      pooled_var[c] += r.irradiance_se[c] * r.irradiance_se[c] / count;
    }
  }
  // The standard errors are calibrated: the squared error in units of the
  // standard error averages 15/13 for Student's t with 15 degrees of
  // freedom, and over 16 points (the 3 channels of a point are correlated)
  // that average scatters by about 0.5. Outside [1/3, 3] means a standard
  // error wrong by a factor sqrt(3) or more.
  EXPECT_GT(z2, 1.0 / 3);
  EXPECT_LT(z2, 3.0);
  for (int c = 0; c < 3; ++c) {
    const double exact = kFurnaceE[c] / (1 - kFurnaceRho[c]);
    const PathMoments path = furnace_path_moments(kFurnaceRho[c], q, kFurnaceE[c]);
    // The mean over the points (all with the same expectation) has 1/sqrt(P)
    // of a point's standard error, and 4 of those is the bound: at 16 points
    // of 1,024 paths 0.32%, 0.06% and 1.3% of H by channel with the exact
    // vertices. The deliberate bugs tried move it much further in some
    // channel (docs/architecture.md, path-traced reference).
    EXPECT_NEAR(mean[c], exact, 4 * std::sqrt(mean_se2[c])) << "channel " << c;
    if (exact_vertices) {
      // The standard error pooled over the points against the exact one: it
      // scatters by the scatter above over sqrt(P); 4.5 of those.
      const double se = std::sqrt(path.variance / paths);
      const double m = double(paths) / kBatches;
      const double scatter = std::sqrt((2 + (path.kurtosis - 3) / m) / (4.0 * kBatches * count));
      EXPECT_NEAR(std::sqrt(pooled_var[c]), se, 4.5 * scatter * se) << "channel " << c;
    }
  }
}

TEST(PathReference, FurnaceGivesEOverOneMinusRho) {
  // Centres, near edges and corners (2 cm and 1 mm in) of every face.
  std::vector<ProbePoint> pts{
      point({0.5, 0.5, 0}, {0, 0, 1}),    point({0.02, 0.98, 0}, {0, 0, 1}),
      point({0.5, 0.5, 1}, {0, 0, -1}),   point({0.98, 0.02, 1}, {0, 0, -1}),
      point({0.999, 0.5, 1}, {0, 0, -1}), point({0.5, 0, 0.5}, {0, 1, 0}),
      point({0.1, 0, 0.98}, {0, 1, 0}),   point({0.5, 1, 0.2}, {0, -1, 0}),
      point({0.7, 1, 0.001}, {0, -1, 0}), point({0, 0.5, 0.5}, {1, 0, 0}),
      point({0, 0.02, 0.02}, {1, 0, 0}),  point({0, 0.001, 0.999}, {1, 0, 0}),
      point({1, 0.5, 0.3}, {-1, 0, 0}),   point({1, 0.9, 0.9}, {-1, 0, 0}),
      point({0.3, 0.7, 0}, {0, 0, 1}),    point({0.8, 0.3, 1}, {0, 0, -1})};
  check_furnace(coloured_furnace(false), pts, 1024, 7, VertexDirect::kSampled);
  check_furnace(coloured_furnace(false), pts, 1024, 7, VertexDirect::kExact);
}

TEST(PathReference, FurnaceWithFloatingBlock) {
  // The block hides part of every face from every other: visibility matters
  // for the paths and for the direct light (whose exact form is 60 times
  // dearer here than in the empty cube, hence fewer points and paths with
  // it). Points on the block and next to it.
  std::vector<ProbePoint> pts{
      point({0.45, 0.5, 0}, {0, 0, 1}),     // floor under the block
      point({0.45, 0.5, 0.4}, {0, 0, 1}),   // block top
      point({0.45, 0.5, 0.1}, {0, 0, -1}),  // block bottom, 0.1 above the floor
      point({0.6, 0.35, 0.25}, {1, 0, 0}), point({0.31, 0.3, 0.39}, {0, -1, 0}),
      point({0.5, 0.7, 0.2}, {0, 1, 0}),   point({0.3, 0.5, 0.2}, {-1, 0, 0}),
      point({0.5, 0.5, 1}, {0, 0, -1})};
  SCOPED_TRACE("cube with a block");
  check_furnace(coloured_furnace(true), pts, 160, 7, VertexDirect::kSampled);
  check_furnace(coloured_furnace(true), pts, 160, 7, VertexDirect::kExact);
}

// A floor under a plate whose back faces it, lit from above the plate: the
// floor's centre sees nothing but the plate's back and the open sky, so its
// light is exactly 0, direct and interreflected. A path that took the back
// of the plate for its front would bring back rho times the plate's light.
TEST(PathReference, BackOfOneSidedFaceReflectsNothing) {
  scene::Scene s;
  int grey = test::add_material(s, "grey", Rgb::all(0.5));
  int white = test::add_material(s, "white", Rgb::all(0.8));
  int lamp = test::add_material(s, "lamp", Rgb::all(0.6), Rgb(10, 8, 6));
  test::add_rect_z(s, -1, 1, -1, 1, 0, true, grey);           // floor, facing up
  test::add_rect_z(s, -1, 1, -1, 1, 1, true, white);          // plate, facing up
  test::add_rect_z(s, -0.5, 0.5, -0.5, 0.5, 2, false, lamp);  // lamp, facing down
  // Within 0.5 of the axis the lamp is behind the plate, and a ray that
  // misses the plate passes z = 2 more than 2 from the axis, past the lamp.
  std::vector<ProbePoint> pts{point({0, 0, 0}, {0, 0, 1}), point({0.4, -0.3, 0}, {0, 0, 1}),
                              point({0.8, 0.8, 1}, {0, 0, 1})};
  PathReferenceOptions o;
  o.paths = 256;
  auto rows = path_reference(s, pts, o);
  for (int k = 0; k < 2; ++k)
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(rows[k].total.irradiance[c], 0.0) << "point " << k;
      EXPECT_EQ(rows[k].irradiance_se[c], 0.0) << "point " << k;
    }
  // The plate's top: lit directly, and a little (2%) by the lamp's
  // reflection of the plate's own light (a lamp reflects as any face does).
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(rows[2].direct[c], 0.0);
    EXPECT_GT(rows[2].total.irradiance[c], rows[2].direct[c]);
  }
}

// A closed room with coloured walls, a lamp hanging 1 cm under the ceiling
// (its back towards the ceiling, its own reflectance 0.6), a point light
// and a floating white block.
scene::Scene lit_room() {
  scene::Scene s;
  s.path = "lit_room";
  int white = test::add_material(s, "white", Rgb::all(0.7));
  int red = test::add_material(s, "red", Rgb(0.7, 0.2, 0.1));
  int green = test::add_material(s, "green", Rgb(0.15, 0.6, 0.2));
  int grey = test::add_material(s, "grey", Rgb::all(0.4));
  int lamp = test::add_material(s, "lamp", Rgb::all(0.6), Rgb(20, 15, 10));
  const int walls[6] = {white, white, grey, white, red, green};
  add_box_faces(s, {0, 0, 0}, {1, 1, 1}, walls, 0);
  test::add_rect_z(s, 0.3, 0.7, 0.3, 0.7, 0.99, false, lamp, 1);
  test::add_box(s, {0.55, 0.15, 0.25}, {0.8, 0.4, 0.45}, false, white, 2);
  s.point_lights.push_back({{0.5, 0.5, 0.4}, Rgb(0.3, 0.3, 0.3), "test point light"});
  return s;
}

// Points away from shadow boundaries (the lamp's on the ceiling, the
// block's), one or two on every face of the room, and one on the lamp itself
// (its reflected light counts).
std::vector<ProbePoint> room_points() {
  return {point({0.5, 0.5, 0}, {0, 0, 1}),  point({0.2, 0.8, 0}, {0, 0, 1}),
          point({0.1, 0.1, 1}, {0, 0, -1}), point({0.5, 0, 0.5}, {0, 1, 0}),
          point({0.5, 1, 0.7}, {0, -1, 0}), point({0, 0.4, 0.3}, {1, 0, 0}),
          point({1, 0.6, 0.6}, {-1, 0, 0}), point({0.45, 0.55, 0.99}, {0, 0, -1})};
}

TEST(PathReference, AgreesWithQuadraticSolve) {
  scene::Scene s = lit_room();
  auto pts = room_points();
  pipeline::RunOptions ro;
  ro.mesh = "uniform";
  ro.basis = basis::Kind::kQuadratic;
  ro.max_edge = 0.25;
  pipeline::Solution sol = pipeline::run(s, ro);
  auto dense = probe(s, sol, pts);  // exact direct plus the gathered R
  PathReferenceOptions o;
  o.paths = 65536;
  auto rows = path_reference(s, pts, o);
  // The discretisation margin, measured: this solve (1,297 DOFs) is within
  // 0.69% of a 262,144-path reference (standard errors 0.07% to 0.17%) at
  // every point and channel and within 0.63% of the solve at max-edge
  // 0.0625 (17,165 DOFs), below both everywhere: it converges from below
  // (0.125: within 0.29% of the reference). 1% of H covers that with room
  // for the solve's own sampled visibility. Here (stratified, sampled
  // vertex light) the solve is 0.16% to 0.75% below, and the paths' 4
  // standard errors (0.06% to 0.20% each at 65,536 paths) add 0.23% to 0.81%.
  const double margin = 0.01;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    ASSERT_GE(rows[k].total.face, 0) << "point " << k;
    ASSERT_EQ(rows[k].total.face, dense[k].face);
    for (int c = 0; c < 3; ++c) {
      const double ref = rows[k].total.irradiance[c], d = dense[k].irradiance[c];
      EXPECT_GT(rows[k].irradiance_se[c], 0.0);
      EXPECT_NEAR(ref, d, 4 * rows[k].irradiance_se[c] + margin * d)
          << "point " << k << " channel " << c;
      const double rho = s.material_of(rows[k].total.face).reflectance[c];
      const double e = s.material_of(rows[k].total.face).exitance[c];
      EXPECT_NEAR(rows[k].total.radiosity[c], e + rho * d,
                  4 * rows[k].radiosity_se[c] + margin * rho * d)
          << "point " << k << " channel " << c;
    }
  }
}

// A black floor patch under a wide grey plate that faces it, lit by a point
// light between them. A path's value is rho times the plate's direct light
// at its first hit, I cos / r^2, which varies smoothly with the first
// direction (the next ray, from the plate, meets the black patch, which
// ends the path, or leaves the scene), so H has a closed form as an
// integral over the plate, and the grid of first directions should take
// out most of the variance.
const double kPlateHalf = 10;
const Vec3 kPlateLight(0.3, 0.2, 0.5);
const Rgb kPlateRho(0.5, 0.4, 0.3), kPlateIntensity(1, 2, 3);
scene::Scene lit_plate() {
  scene::Scene s;
  int black = test::add_material(s, "black", Rgb::all(0));
  int grey = test::add_material(s, "grey", kPlateRho);
  test::add_rect_z(s, -0.1, 0.1, -0.1, 0.1, 0, true, black);  // patch, facing up
  test::add_rect_z(s, -kPlateHalf, kPlateHalf, -kPlateHalf, kPlateHalf, 1, false, grey);
  s.point_lights.push_back({kPlateLight, kPlateIntensity, "test point light"});
  return s;
}

// H at x on the patch (z = 0, facing up), per unit of I and rho: the direct
// light cos / r^2 and the plate's reflected light
//   integral over the plate of (cos_l / r_l^2) cos_x cos_y / (pi r^2) dA
// by composite Simpson's rule in (atan x, atan y), where the integrand is
// smooth: with 1,200 intervals a side it agrees with 2,400 to 1e-12.
struct PlateLight {
  double direct = 0, indirect = 0;
};
PlateLight plate_light(const Vec3& x) {
  PlateLight out;
  const Vec3 dl = kPlateLight - x;
  out.direct = dl.z / std::pow(length_squared(dl), 1.5);
  const int n = 1200;
  const double a = std::atan(kPlateHalf), h = 2 * a / n;
  for (int i = 0; i <= n; ++i) {
    const double ti = std::tan(-a + i * h), wi = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    for (int j = 0; j <= n; ++j) {
      const double tj = std::tan(-a + j * h), wj = (j == 0 || j == n) ? 1 : (j % 2 ? 4 : 2);
      const Vec3 y(ti, tj, 1);
      const Vec3 to_light = kPlateLight - y, to_x = x - y;
      const double rl2 = length_squared(to_light), r2 = length_squared(to_x);
      const double lit = -to_light.z / std::sqrt(rl2) / rl2;          // cos_l / r_l^2
      const double kernel = (1 - x.z) * (1 - x.z) / (kPi * r2 * r2);  // cos_x cos_y / (pi r^2)
      const double jacobian = (1 + ti * ti) * (1 + tj * tj);          // d tan(s) = (1 + tan^2) ds
      out.indirect += wi * wj * lit * kernel * jacobian;
    }
  }
  out.indirect *= h * h / 9;
  return out;
}

TEST(PathReference, StratifiedFirstDirectionsAreUnbiasedAndCutSmoothVariance) {
  scene::Scene s = lit_plate();
  std::vector<ProbePoint> pts{point({0, 0, 0}, {0, 0, 1}), point({0.05, -0.05, 0}, {0, 0, 1}),
                              point({-0.08, 0.02, 0}, {0, 0, 1})};
  PathReferenceOptions o;
  o.paths = 16384;  // 16 batches of a 32 x 32 grid: k = 32
  auto grid = path_reference(s, pts, o);
  o.stratified = false;
  auto plain = path_reference(s, pts, o);
  double grid_se2 = 0, plain_se2 = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const PlateLight oracle = plate_light(pts[k].position);
    for (int c = 0; c < 3; ++c) {
      const double h = kPlateIntensity[c] * (oracle.direct + kPlateRho[c] * oracle.indirect);
      // The point light's direct light is exact (1e-12: rounding only).
      EXPECT_NEAR(grid[k].direct[c], kPlateIntensity[c] * oracle.direct, 1e-12 * h);
      // Both unbiased: within 4 standard errors of the closed form (the
      // grid's is 0.007% to 0.013% of H, the quadrature's error 1e-12; the
      // channels are proportional, so these are 3 tests, not 9).
      EXPECT_NEAR(grid[k].total.irradiance[c], h, 4 * grid[k].irradiance_se[c])
          << "point " << k << " channel " << c;
      EXPECT_NEAR(plain[k].total.irradiance[c], h, 4 * plain[k].irradiance_se[c])
          << "point " << k << " channel " << c;
      // Each point's grid standard error is measured 11 to 14 times smaller
      // than the independent paths' at equal paths: not k = 32 times, since
      // the plate's light, seen from the patch, falls off over a third of
      // the square of first directions. The bound 5 leaves room for the
      // scatter of two standard errors of 16 batches (18% each).
      EXPECT_GT(grid[k].irradiance_se[c], 0.0);
      EXPECT_GT(plain[k].irradiance_se[c], 5 * grid[k].irradiance_se[c])
          << "point " << k << " channel " << c;
      grid_se2 += std::pow(grid[k].irradiance_se[c] / h, 2);
      plain_se2 += std::pow(plain[k].irradiance_se[c] / h, 2);
    }
  }
  // Pooled over the points and channels: measured 12.3 times (3.3 at k = 8,
  // 7.8 at k = 16, 12.3 at k = 32: about k / 2.6, the smooth part of the
  // variance falling as M^-2 on a grid against M^-1 without); the bound is
  // k / 4.
  EXPECT_GT(std::sqrt(plain_se2 / grid_se2), 32 / 4.0);
}

// The sampled direct light at the path vertices (near emitters exact, far
// ones and the point light by shadow rays) has the mean of the exact one:
// in the lit room, whose lamp is near the walls' tops (exact there) and far
// from the floor (sampled), and whose point light and block cast shadows.
TEST(PathReference, SampledVertexDirectLightHasTheExactMean) {
  scene::Scene s = lit_room();
  auto pts = room_points();
  PathReferenceOptions o;
  o.paths = 65536;
  auto sampled = path_reference(s, pts, o);
  o.vertex_direct = VertexDirect::kExact;
  o.paths = 4096;
  auto exact = path_reference(s, pts, o);
  for (std::size_t k = 0; k < pts.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const double a = sampled[k].total.irradiance[c], b = exact[k].total.irradiance[c];
      // Two independent estimates: 4 standard errors of their difference.
      EXPECT_NEAR(a, b, 4 * std::hypot(sampled[k].irradiance_se[c], exact[k].irradiance_se[c]))
          << "point " << k << " channel " << c;
    }
}

TEST(PathReference, DirectPartIsTheExactReference) {
  scene::Scene s = lit_room();
  auto pts = room_points();
  PathReferenceOptions o;
  o.paths = kBatches;
  auto rows = path_reference(s, pts, o);
  auto exact = reference(s, pts);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    EXPECT_EQ(rows[k].total.face, exact[k].face);
    EXPECT_EQ(rows[k].direct, exact[k].irradiance) << "point " << k;  // the same computation
  }
}

TEST(PathReference, SameForAnyThreadCountChangesWithSeed) {
  scene::Scene s = lit_room();
  auto pts = room_points();
  PathReferenceOptions o;
  o.paths = 256;
  std::string one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = path_reference_csv(path_reference(s, pts, o));
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = path_reference_csv(path_reference(s, pts, o));
  }
  EXPECT_EQ(one, two);
  auto a = path_reference(s, pts, o);
  o.seed = 2;
  auto b = path_reference(s, pts, o);
  for (std::size_t k = 0; k < pts.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const double ha = a[k].total.irradiance[c], hb = b[k].total.irradiance[c];
      EXPECT_NE(ha, hb) << "point " << k;
      // Two independent estimates: their difference has standard error
      // sqrt(se_a^2 + se_b^2); 4 of them.
      EXPECT_NEAR(ha, hb, 4 * std::hypot(a[k].irradiance_se[c], b[k].irradiance_se[c]))
          << "point " << k << " channel " << c;
    }
}

TEST(PathReference, CsvColumnsAndErrorRow) {
  scene::Scene s = lit_room();
  std::vector<ProbePoint> pts{point({0.5, 0.5, 0}, {0, 0, 1}, 2),
                              point({0.5, 0.5, 0.5}, {0, 0, 1}, 3)};  // in the air
  PathReferenceOptions o;
  o.paths = 16;
  auto rows = path_reference(s, pts, o);
  EXPECT_EQ(rows[1].total.face, -1);
  EXPECT_EQ(rows[1].paths, 0);
  std::istringstream csv(path_reference_csv(rows));
  std::string header, good, bad;
  std::getline(csv, header);
  std::getline(csv, good);
  std::getline(csv, bad);
  EXPECT_EQ(header,
            "x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b,H_se_r,H_se_g,H_se_b,B_se_r,B_se_g,B_se_b,paths");
  EXPECT_EQ(std::count(good.begin(), good.end(), ','), 16);
  EXPECT_EQ(good.substr(good.rfind(',') + 1), "16");
  EXPECT_EQ(bad, "0.5,0.5,0.5,-1,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,0");
  // One path per batch is the least; the batches must be equal.
  for (int bad : {0, 1, kBatches - 1, kBatches + 8}) {
    o.paths = bad;
    EXPECT_THROW(path_reference(s, pts, o), InputError) << bad;
  }
}

TEST(PathReference, DepthCapBiasFactor) {
  scene::Scene s = test::unit_square();  // rho 0.5
  EXPECT_LT(depth_cap_bias_factor(s), 1e-300);
  test::add_material(s, "bright", Rgb(0.2, 0.99, 0.3));
  test::add_rect_z(s, 2, 3, 0, 1, 0, true, 1);
  // 0.99^1025 / 0.01, from the green channel.
  EXPECT_NEAR(depth_cap_bias_factor(s), std::pow(0.99, kMaxPathHits + 1) / 0.01, 1e-12);
  EXPECT_GT(depth_cap_bias_factor(s), 3e-3);
}

// The command line: without --total the output is the exact reference's,
// byte for byte; with it, the library's CSV.
TEST(PathReferenceCli, TotalAndPlainReference) {
  fs::path dir = test::scratch("penumbra_path_reference_", "cli");
  const std::string scene_file = std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json";
  fs::path points = dir / "points.csv";
  {
    std::ofstream out(points);
    out << "x,y,z,nx,ny,nz\n0.3,0,0.1,0,1,0\n0,0.3,0.3,1,0,0\n0.2,0.2,0.2,0,0,1\n";
  }
  scene::Scene s = scene::load_scene(scene_file);
  auto pts = read_probe_points(points);
  const std::string bin = PENUMBRA_BINARY;
  auto plain = test::run_cli(bin, "reference " + scene_file + " " + points.string(), dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_EQ(plain.out, probe_csv(reference(s, pts)));
  auto total = test::run_cli(bin,
                             "reference " + scene_file + " " + points.string() +
                                 " --total --paths 16 --seed 3 -o " + (dir / "t.csv").string(),
                             dir);
  ASSERT_EQ(total.code, 0) << total.err;
  PathReferenceOptions o;
  o.paths = 16;
  o.seed = 3;
  EXPECT_EQ(test::slurp(dir / "t.csv"), path_reference_csv(path_reference(s, pts, o)));
  EXPECT_NE(total.err.find("point is on no face"), std::string::npos) << total.err;
  EXPECT_EQ(
      test::run_cli(bin, "reference " + scene_file + " " + points.string() + " --paths 8", dir)
          .code,
      2);
  EXPECT_EQ(test::run_cli(
                bin, "reference " + scene_file + " " + points.string() + " --total --paths 1", dir)
                .code,
            2);
  EXPECT_EQ(test::run_cli(
                bin, "reference " + scene_file + " " + points.string() + " --total --paths 40", dir)
                .code,
            2);
}

}  // namespace
}  // namespace penumbra::output
