// The Cornell box's lamp hangs 1 mm under the ceiling: light reflected by
// the room reaches the ceiling above it only at grazing angles, so the
// ceiling's radiosity drops from its level to nearly nothing across a strip
// a few millimetres wide along the lamp's outline. The proximity curves
// (discontinuity/contact.h, proximity_segments) put the outline and rings 4
// mm out and in into the mesh. Checked here against the path-traced
// reference the code did not produce (bench/scale/cornell_reference.csv:
// exact direct light plus 262,144 paths per point, standard error about
// 0.3% of B at these points), at the probe points on the ceiling within 1 cm
// outside the outline.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "output/probe.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"

namespace penumbra {
namespace {

const std::string kSource = PENUMBRA_SOURCE_DIR;

// Rows of a CSV file with a header, as numbers by column name.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return int(k);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Table read_csv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  Table t;
  std::string line;
  std::getline(in, line);
  std::stringstream head(line);
  for (std::string cell; std::getline(head, cell, ',');) t.header.push_back(cell);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<double> row;
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    t.rows.push_back(row);
  }
  return t;
}

// Measured with linear elements at the default size: the worst of the 12
// points (within 2 cm outside the outline) 2.07% from the reference;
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
  EXPECT_EQ(proximity, 12u);  // the outline and two rings, four sides each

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

}  // namespace
}  // namespace penumbra
