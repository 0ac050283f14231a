// The Cornell box's lamp hangs 1 mm under the ceiling: light reflected by
// the room reaches the ceiling above it only at grazing angles, so the
// ceiling's radiosity drops from its level to nearly nothing across a strip
// a few millimetres wide along the lamp's outline. The proximity curves
// (discontinuity/contact.h, proximity_segments) put the outline and rings
// 1, 2 and 4 mm out and in into the mesh. Checked here against the
// path-traced reference the code did not produce
// (bench/scale/cornell_reference.csv: exact direct light plus 262,144 paths
// per point, standard error about 0.3% of B at these points), at the probe
// points on the ceiling within 1 cm outside the outline; and at rings of
// points 1 to 3 mm (inside the strips) and 0.5 to 2 cm outside and inside
// the outline (bench/reference/lamp_ring.py; 1,048,576 paths per point,
// standard error 0.06% of B outside and under 0.01% of the ceiling's level
// inside), for the shipped box and for one whose lamp is tilted 0.5 to 1.5
// mm under the ceiling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "output/probe.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"
#include "support/csv.h"

namespace penumbra {
namespace {

const std::string kSource = PENUMBRA_SOURCE_DIR;

using test::read_csv;
using test::Table;

// Measured with linear elements at the default size: the worst of the 12
// points (within 2 cm outside the outline) 1.49% from the reference (2.47%
// before linear elements gathered their mean, basis/mean_correction.h);
// without the proximity curves 66.7% (the elements there spanned the dark
// strip: a halo), with the outline alone but not its rings 63.1% (its DOFs
// sat on the steep part). Pinned at 5%: past the reference's noise and the
// mesh's error elsewhere on the ceiling (up to 4% at the default size), far
// below either.
TEST(ProximityCurves, CeilingNextToTheLampAgreesWithThePathTracedReference) {
  const scene::Scene s = scene::load_scene(kSource + "/scenes/cornell_box.json");
  pipeline::RunOptions o;  // the defaults: discontinuity mesh, linear elements
  o.mesh = "discontinuity";
  o.basis = basis::Kind::kLinear;
  const pipeline::Solution solution = pipeline::run(s, o);
  std::size_t proximity = 0;
  for (const auto& c : solution.critical) proximity += c.kind == discontinuity::CurveKind::kProximity;
  EXPECT_EQ(proximity, 28u);  // the outline and six rings, four sides each

  const Table ref = read_csv(kSource + "/bench/scale/cornell_reference.csv");
  const std::vector<output::ProbePoint> all =
      output::read_probe_points(kSource + "/bench/scale/cornell_points.csv");
  ASSERT_EQ(all.size(), ref.rows.size());
  // The lamp's outline on the ceiling (y = 0.5488): x in [0.213, 0.343], z
  // in [0.227, 0.332].
  std::vector<output::ProbePoint> points;
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Vec3& p = all[k].position;
    const bool ceiling = std::abs(p.y - 0.5488) < 1e-3;
    const bool band = p.x >= 0.193 && p.x <= 0.363 && p.z >= 0.207 && p.z <= 0.352;
    const bool under = p.x > 0.213 && p.x < 0.343 && p.z > 0.227 && p.z < 0.332;
    if (ceiling && band && !under) {
      points.push_back(all[k]);
      rows.push_back(k);
    }
  }
  ASSERT_GE(points.size(), 10u);
  const auto probed = output::probe(s, solution, points);
  const int b[3] = {ref.column("B_r"), ref.column("B_g"), ref.column("B_b")};
  double worst = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    double e2 = 0, n2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double r = ref.rows[rows[k]][std::size_t(b[c])];
      e2 += (probed[k].radiosity[c] - r) * (probed[k].radiosity[c] - r);
      n2 += r * r;
    }
    const double e = std::sqrt(e2 / n2);
    worst = std::max(worst, e);
    EXPECT_LT(e, 0.05) << "at " << points[k].position;
  }
  std::printf("%zu ceiling points next to the lamp: worst relative error %.2f%%\n", points.size(),
              100 * worst);
}

// The lamp's outline on the ceiling of both boxes (from the OBJ files).
constexpr double kLampX0 = 0.213, kLampX1 = 0.343, kLampZ0 = 0.227, kLampZ1 = 0.332;

struct RingErrors {
  double outside = 0;  // worst |B - B_ref| / |B_ref| 0.5 to 2 cm outside
  double inside = 0;   // worst |B - B_ref| / level 0.5 to 4 cm inside
  // Worst in the proximity strip, 1 to 3 mm out (relative to B_ref) and in
  // (relative to the level).
  double strip = 0;
  std::size_t proximity = 0;  // proximity segments of the solution
};

// The solution of `scene` (discontinuity mesh, `basis`) against
// `reference` at bench/reference/lamp_ring_points.csv: rings of 12 points
// at offsets from the lamp's outline. Outside, the error is relative to the
// reference at the point; inside, where B falls to nearly nothing, relative
// to the ceiling's level (the mean |B_ref| of the ring 10 cm out).
RingErrors ring_errors(const std::string& scene, const std::string& reference, basis::Kind basis) {
  const scene::Scene s = scene::load_scene(kSource + "/" + scene);
  pipeline::RunOptions o;
  o.mesh = "discontinuity";
  o.basis = basis;
  const pipeline::Solution solution = pipeline::run(s, o);
  RingErrors out;
  for (const auto& c : solution.critical) out.proximity += c.kind == discontinuity::CurveKind::kProximity;
  const Table ref = read_csv(kSource + "/" + reference);
  const std::vector<output::ProbePoint> points =
      output::read_probe_points(kSource + "/bench/reference/lamp_ring_points.csv");
  EXPECT_EQ(points.size(), ref.rows.size());
  if (points.size() != ref.rows.size()) return out;
  const auto probed = output::probe(s, solution, points);
  const int b[3] = {ref.column("B_r"), ref.column("B_g"), ref.column("B_b")};
  // Signed distance from the outline (the points lie on offset rectangles).
  auto offset = [](const Vec3& p) {
    return std::max({kLampX0 - p.x, p.x - kLampX1, kLampZ0 - p.z, p.z - kLampZ1});
  };
  auto norm = [&](std::size_t k, const Rgb* probe) {
    double n2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double r = ref.rows[k][std::size_t(b[c])];
      const double v = probe ? (*probe)[c] - r : r;
      n2 += v * v;
    }
    return std::sqrt(n2);
  };
  double level = 0;
  int ring10 = 0;
  for (std::size_t k = 0; k < points.size(); ++k)
    if (std::abs(offset(points[k].position) - 0.10) < 1e-6) {
      level += norm(k, nullptr);
      ++ring10;
    }
  EXPECT_EQ(ring10, 12);
  level /= ring10;
  int outside = 0, inside = 0, in_strip = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double d = offset(points[k].position);
    const double e = norm(k, &probed[k].radiosity);
    if (std::abs(d) < 0.004) {
      out.strip = std::max(out.strip, e / (d > 0 ? norm(k, nullptr) : level));
      ++in_strip;
    } else if (d > 0.004 && d < 0.021) {
      out.outside = std::max(out.outside, e / norm(k, nullptr));
      ++outside;
    } else if (d < -0.004 && d > -0.041) {
      out.inside = std::max(out.inside, e / level);
      ++inside;
    }
  }
  EXPECT_EQ(outside, 36);  // 0.5, 1 and 2 cm out
  EXPECT_EQ(inside, 48);   // 0.5, 1, 2 and 4 cm in
  EXPECT_EQ(in_strip, 72);  // 1, 2 and 3 mm out and in
  return out;
}

// Measured 2026-12-24, worst of the rings (without proximity curves; with
// the outline and the rings at 4 gaps only, as before the rings at 1 and 2
// gaps; with all):
//   linear, strip:         120.7%  52.6%  8.24%
//   linear, outside:        73.5%  2.53%  2.50%
//   linear, inside:        110.7%  1.15%  1.15%
//   quadratic, strip:       88.7%  21.6%  0.60%
//   quadratic, outside:     59.9%  1.02%  1.10%
//   quadratic, inside:      63.5%  0.74%  0.72%
// Since linear elements gather their mean (basis/mean_correction.h), the
// last column's linear figures are 8.23% strip, 1.69% outside and 1.22%
// inside. The linear elements' error outside is their error on the whole
// ceiling (1.8% at 10 cm before the correction, where the lamp blocks
// nothing); in the strip it is the
// half-plane profile between the outline and the first ring (contact.h,
// kProximityInnermostRing: up to 4.7% of the level by interpolation alone).
// The margins are about 1.5 times each measured figure: far below the
// halo's tens of per cent, and above what a change of mesh elsewhere moves
// (the reference's own standard error is 0.04% to 0.06% here).
TEST(ProximityCurves, RingsAroundTheLampAgreeWithThePathTracedReference) {
  const std::string ref = "bench/reference/lamp_ring_reference.csv";
  const RingErrors linear = ring_errors("scenes/cornell_box.json", ref, basis::Kind::kLinear);
  EXPECT_EQ(linear.proximity, 28u);
  EXPECT_LT(linear.strip, 0.12);
  EXPECT_LT(linear.outside, 0.026);
  EXPECT_LT(linear.inside, 0.02);
  const RingErrors quadratic = ring_errors("scenes/cornell_box.json", ref, basis::Kind::kQuadratic);
  EXPECT_LT(quadratic.strip, 0.01);
  EXPECT_LT(quadratic.outside, 0.016);
  EXPECT_LT(quadratic.inside, 0.012);
  std::printf("lamp rings, worst: linear %.2f%% strip, %.2f%% out, %.2f%% in; quadratic %.2f%% strip, "
              "%.2f%% out, %.2f%% in\n",
              100 * linear.strip, 100 * linear.outside, 100 * linear.inside, 100 * quadratic.strip,
              100 * quadratic.outside, 100 * quadratic.inside);
}

// The lamp tilted about the z axis, 0.5 mm under the ceiling at x = 0.343
// and 1.5 mm at x = 0.213 (tests/data/discontinuity/cornell_tilted_lamp.obj):
// the rings follow the local gap (contact.h, kProximityTiltSine). Measured
// 2026-12-24 with linear elements, worst of the rings (parallel faces only,
// so no proximity curves; tilted faces with the outline and rings at 4
// gaps; with all):
//   strip:    127.7%  51.8%  13.2%
//   outside:   73.3%  12.3%  2.72%
//   inside:   113.5%  5.64%  1.05%
// (5 mm outside the side where the gap is 1.5 mm lies inside the strip of
// that side, which is why the rings at 4 gaps alone left 12.3% there.)
// With the mean correction: 13.4% strip, 1.83% outside, 1.08% inside.
// Margins as above.
TEST(ProximityCurves, RingsAroundATiltedLampAgreeWithThePathTracedReference) {
  const RingErrors linear = ring_errors("tests/data/discontinuity/cornell_tilted_lamp.json",
                                        "bench/reference/lamp_ring_reference_tilted.csv", basis::Kind::kLinear);
  EXPECT_EQ(linear.proximity, 28u);
  EXPECT_LT(linear.strip, 0.19);
  EXPECT_LT(linear.outside, 0.028);
  EXPECT_LT(linear.inside, 0.02);
  std::printf("tilted lamp rings, worst: linear %.2f%% strip, %.2f%% out, %.2f%% in\n", 100 * linear.strip,
              100 * linear.outside, 100 * linear.inside);
}

}  // namespace
}  // namespace penumbra
