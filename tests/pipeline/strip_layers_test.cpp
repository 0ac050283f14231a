// The layers across penumbra strips (mesh/cdt.h, kStripLayerExponent) under
// the exact direct light: a strip whose layer count the rule demands, from
// the exact back-projection (ExactDirect::irradiance, CGAL's exact boolean)
// at the rule's five points, gets that count from ThinParts::layer_columns,
// which asks the mesher's light (irradiance_in_doubles, the subtraction in
// doubles and its shortcuts). The oracle is the rule applied to the exact
// light, not the mesher's code: a shortcut that skipped a strip needing
// layers (fewer points asked, a bound that skips a strip, every strip
// skipped) leaves columns missing here.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "mesh/cdt.h"
#include "mesh/thin_parts.h"
#include "scene/scene.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"

namespace penumbra {
namespace {

// A 0.2 m square lamp (half-diagonal 0.1) at z = 1 over the unit floor at
// z = 0, turned 30 degrees about its centre (0.5, 0.5); between them, at
// z = 0.5, a wide occluder over y < 0.5. The lamp's corner at height 1 and
// the edge at 0.5 put the EV line of each corner L on the floor at
// y = 2 * 0.5 - L.y: four lines parallel to x, at 0.5 - 0.1 sin(30 + 90 k).
// Between the first two a corner of the lamp comes into view, so the light
// across grows as a parabola; between the middle two the visible part grows
// linearly; between the last two it saturates as a parabola. The strips are
// 0.037, 0.1 and 0.037 wide.
struct Penumbra {
  scene::Scene s;
  int floor = -1;
  std::array<double, 4> lines{};  // the EV lines' y, ascending
  Penumbra() {
    s.materials.push_back({"lamp", Rgb::all(0), Rgb::all(1)});
    s.materials.push_back({"grey", Rgb::all(0.5), Rgb::all(0)});
    const double r = 0.1, turn = 30 * kPi / 180;
    std::vector<Vec3> lamp;
    // Clockwise seen from above: facing down.
    for (int k = 3; k >= 0; --k) {
      const double a = turn + k * kPi / 2;
      lamp.push_back({0.5 + r * std::cos(a), 0.5 + r * std::sin(a), 1});
      lines[std::size_t(k)] = 1.0 - (0.5 + r * std::sin(a));
    }
    std::sort(lines.begin(), lines.end());
    add(lamp, 0);
    add({{-5, -5, 0.5}, {6, -5, 0.5}, {6, 0.5, 0.5}, {-5, 0.5, 0.5}}, 1);
    floor = add({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, 1);
  }
  int add(std::vector<Vec3> vertices, int material) {
    return test::add_face(s, std::move(vertices), material, int(s.faces.size()));
  }
  // The floor, its coordinates the world's x and y; the four lines are
  // constraints from the left edge to the right one.
  mesh::CdtInput input(double max_edge) const {
    mesh::CdtInput in;
    in.outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    in.edge_points = {{}, {}, {}, {}};
    for (const double y : lines) in.edge_points[1].push_back({1, y});
    for (int k = 3; k >= 0; --k) in.edge_points[3].push_back({0, lines[std::size_t(k)]});
    for (int k = 0; k < 4; ++k) in.segments.push_back({4 + k, 4 + 7 - k});
    in.max_edge = max_edge;
    return in;
  }
};

// The rule (cdt.h; ThinParts::layer_columns) at one place: the largest
// departure from the chord of the light at the five points across, and the
// layers (w / D)^(1/4) sqrt(bend / M), rounded up. Returns the unrounded
// count in *wanted.
template <class Light>
int layers_demanded(const Light& light, const Vec2& q, const Vec2& across, double diameter,
                    double miss, double* wanted) {
  constexpr double kAt[5] = {1e-3, 0.25, 0.5, 0.75, 1 - 1e-3};
  double value[5];
  for (int k = 0; k < 5; ++k) value[k] = light(q + across * kAt[k]);
  double bend = 0;
  for (int k = 1; k < 4; ++k) {
    const double t = (kAt[k] - kAt[0]) / (kAt[4] - kAt[0]);
    bend = std::max(bend, std::abs(value[k] - (value[0] + (value[4] - value[0]) * t)));
  }
  const double w = length(across);
  *wanted = std::pow(w / diameter, 1 - mesh::kStripLayerExponent) * std::sqrt(bend / miss);
  return int(std::min(double(mesh::kMaxLayers), std::ceil(*wanted)));
}

TEST(StripLayers, EveryStripTheExactLightGivesLayersGetsThemUnderTheMeshersLight) {
  const Penumbra p;
  const transport::ExactDirect exact(p.s);
  const Vec3 up{0, 0, 1};
  const auto exact_light = [&](const Vec2& x) {
    const Rgb h = exact.irradiance(Vec3{x.x, x.y, 0}, up, p.floor);
    return h[0] + h[1] + h[2];
  };
  const auto mesher_light = [&](const Vec2& x) {
    const Rgb h = exact.irradiance_in_doubles(Vec3{x.x, x.y, 0}, up, p.floor);
    return h[0] + h[1] + h[2];
  };
  const double max_edge = 0.25, diameter = std::sqrt(2.0);
  const mesh::CdtInput in = p.input(max_edge);
  const mesh::ThinParts strips(in, max_edge * mesh::kStripFraction);

  // The background's miss M, given as Refiner would measure it: chosen so
  // that the first strip wants 1.5 layers at its middle (x = 0.5) from the
  // exact light: 2 layers, its bend 2.25 times what earns one (so a skip
  // that errs by more than that factor shows).
  const Vec2 first_across{0, p.lines[1] - p.lines[0]};
  double wanted = 0;
  layers_demanded(exact_light, Vec2{0.5, p.lines[0]}, first_across, diameter, 1.0, &wanted);
  const double miss = wanted * wanted / (1.5 * 1.5);
  ASSERT_GT(miss, 0);

  double scale = 0;
  const std::vector<mesh::ThinParts::Column> columns =
      strips.layer_columns(max_edge, diameter, mesher_light, &scale, miss);

  // Each strip: the exact light's demand at x = 0.5, and the columns across
  // it (feet on its two lines), each checked against the exact light at its
  // own place.
  int strips_with_layers = 0;
  for (int s = 0; s < 3; ++s) {
    const double y0 = p.lines[std::size_t(s)], y1 = p.lines[std::size_t(s) + 1];
    double middle = 0;
    const int demanded =
        layers_demanded(exact_light, Vec2{0.5, y0}, Vec2{0, y1 - y0}, diameter, miss, &middle);
    int across = 0;
    for (const mesh::ThinParts::Column& c : columns) {
      const double lo = std::min(c.feet[0].y, c.feet[1].y), hi = std::max(c.feet[0].y, c.feet[1].y);
      // Feet on the lines to rounding (1e-12: the normal's end is a
      // parameter times the reach).
      if (std::abs(lo - y0) > 1e-12 || std::abs(hi - y1) > 1e-12) continue;
      ++across;
      double w = 0;
      const int at_place = layers_demanded(exact_light, c.feet[0], c.feet[1] - c.feet[0],
                                           diameter, miss, &w);
      // The mesher's light differs from the exact boolean's by rounding
      // (1e-12 of the unoccluded light, tests/transport): the count agrees
      // unless the wanted count is that close to a whole number.
      if (std::abs(w - std::round(w)) > 1e-6) {
        EXPECT_EQ(int(c.inner.size()) + 1, at_place) << "strip " << s << " at x " << c.feet[0].x;
      }
    }
    std::printf("strip %d: %.4f wide, exact light wants %.3f layers at x 0.5 (%d); %d columns\n",
                s, y1 - y0, middle, demanded, across);
    if (demanded >= 2) {
      ++strips_with_layers;
      // Columns at the centres of 8 equal pieces of the 1 m line (spacing
      // kLayerColumnSpacing max_edge), at least; more graded towards its
      // ends. The light varies little along x (the occluder's edge runs on
      // far past the floor), so every centre place wants layers too.
      EXPECT_GE(across, 8) << "strip " << s;
    } else {
      EXPECT_EQ(across, 0) << "strip " << s;
    }
  }
  // The parabolas' strips (first and last) want layers, the linear middle
  // one not: the scene does what its comment says.
  EXPECT_EQ(strips_with_layers, 2);
}

}  // namespace
}  // namespace penumbra
