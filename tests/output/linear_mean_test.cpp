// Linear elements carry the light their surfaces reflect: with the mean
// correction (basis/mean_correction.h) the irradiance gathered from a P1
// solution of the Cornell box is unbiased to within the other errors of the
// method, where the plain chord loses light bounce after bounce. Checked
// against the path-traced reference the code did not produce
// (bench/scale/cornell_reference.csv: exact direct light plus 262,144
// paths a point, about 0.3% standard error a point, so under 0.01% in the
// mean over the 679 points' 2,037 channels).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "output/probe.h"
#include "pipeline/pipeline.h"
#include "scene/scene.h"
#include "support/csv.h"

namespace penumbra {
namespace {

const std::string kSource = PENUMBRA_SOURCE_DIR;

// Mean over points and channels of (H - H_ref) / H_ref, channels above
// 1e-3 W/m^2 (the reference's relative noise is large below).
double mean_signed_error_of_h(bool mean_correction) {
  const scene::Scene s = scene::load_scene(kSource + "/scenes/cornell_box.json");
  pipeline::RunOptions o;
  o.mesh = "discontinuity";
  o.basis = basis::Kind::kLinear;
  o.transport.mean_correction = mean_correction;
  const pipeline::Solution solution = pipeline::run(s, o);
  EXPECT_EQ(solution.mean_corrected, mean_correction);
  const test::Table ref = test::read_csv(kSource + "/bench/scale/cornell_reference.csv");
  const std::vector<output::ProbePoint> points =
      output::read_probe_points(kSource + "/bench/scale/cornell_points.csv");
  EXPECT_EQ(points.size(), ref.rows.size());
  const auto probed = output::probe(s, solution, points);
  const int h[3] = {ref.column("H_r"), ref.column("H_g"), ref.column("H_b")};
  double sum = 0;
  int count = 0;
  for (std::size_t k = 0; k < points.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const double r = ref.rows[k][std::size_t(h[c])];
      if (r <= 1e-3) continue;
      sum += (probed[k].irradiance[c] - r) / r;
      ++count;
    }
  EXPECT_GT(count, 1900);
  return sum / count;
}

// Measured (discontinuity mesh, linear elements, default size and link
// tolerance): -0.29% with the correction, -0.71% without; with the dense
// transport -0.18% and -0.60%, so the 0.1% between them is the
// hierarchy's and the 0.4% removed is the chord's. Pinned: within 0.45% of
// the reference with it (the hierarchy's share and the curvature a 2-ring
// fit does not see near the blocks' shadows, with a 0.15% margin), and at
// least 0.3% better than without it.
TEST(LinearElements, CarryTheLightTheirSurfacesReflect) {
  const double corrected = mean_signed_error_of_h(true);
  const double chord = mean_signed_error_of_h(false);
  std::printf("mean signed error of H: %.3f%% corrected, %.3f%% plain P1\n", 100 * corrected,
              100 * chord);
  EXPECT_LT(std::abs(corrected), 0.0045);
  EXPECT_GT(corrected - chord, 0.003);
}

}  // namespace
}  // namespace penumbra
