// Photometric units and the illuminance grid: the conversion against numbers
// worked by hand, the grid's layout and statistics against the closed form
// of a point light over a plane, and the command line's refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "output/grid.h"
#include "output/image.h"
#include "output/photometric.h"
#include "output/solution_io.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"
#include "support/cli.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra::output {
namespace {

// Radiance's convention worked by hand: 179 (0.265 r + 0.670 g + 0.065 b).
// H = (1, 2, 3) W/m^2: 179 (0.265 + 1.340 + 0.195) = 179 x 1.8 = 322.2 lux;
// each primary alone: 179 x 0.265 = 47.435, 179 x 0.670 = 119.93,
// 179 x 0.065 = 11.635. Luminance of B = (1, 2, 3) W/m^2: 322.2 / pi cd/m^2.
// Tolerance 1e-13 relative: a few roundings of doubles.
TEST(Photometric, MatchesHandComputedNumbers) {
  EXPECT_NEAR(illuminance_lux(Rgb(1, 2, 3)), 322.2, 322.2 * 1e-13);
  EXPECT_NEAR(illuminance_lux(Rgb(1, 0, 0)), 47.435, 47.435 * 1e-13);
  EXPECT_NEAR(illuminance_lux(Rgb(0, 1, 0)), 119.93, 119.93 * 1e-13);
  EXPECT_NEAR(illuminance_lux(Rgb(0, 0, 1)), 11.635, 11.635 * 1e-13);
  EXPECT_NEAR(luminance_cd_m2(Rgb(1, 2, 3)), 102.559445328, 1e-8);  // 322.2 / 3.14159265359, to 12 digits
  // A grey of 1 W/m^2 per channel is 179 lux (the weights sum to 1).
  EXPECT_NEAR(illuminance_lux(Rgb::all(1)), 179.0, 179.0 * 1e-13);
}

// A 4 m square floor (y = 0) under a point light, and a black wall at x = 2
// (reflectance 0: it reflects nothing, but gives the scene a height for work
// planes). Nothing reflected reaches a sensor facing up above the floor, nor
// the floor from the black wall, so the illuminance is the point light's
// alone: E = I cos(theta) / r^2 = I h / r^3, h the height above the sensor.
const Vec3 kLight{0.3, 2.0, -0.2};
const Rgb kIntensity{10, 20, 5};  // W/sr

fs::path write_scene(const fs::path& dir) {
  const fs::path p = dir / "point_over_plane.json";
  std::ofstream(p) << R"({
 "materials": {"grey": {"reflectance": [0.5, 0.5, 0.5]}, "black": {"reflectance": [0, 0, 0]}},
 "polygons": [
  {"vertices": [[-2,0,-2],[-2,0,2],[2,0,2],[2,0,-2]], "material": "grey", "object": "floor"},
  {"vertices": [[2,0,-2],[2,0,2],[2,2,2],[2,2,-2]], "material": "black", "object": "wall"}],
 "point_lights": [{"position": [0.3, 2.0, -0.2], "intensity": [10, 20, 5]}]
})";
  return p;
}

double closed_form_lux(const Vec3& x) {
  const Vec3 d = kLight - x;
  const double r = length(d);
  const Rgb h = kIntensity * (d.y / (r * r * r));
  return 179 * (0.265 * h[0] + 0.670 * h[1] + 0.065 * h[2]);  // written out: not the code's
}

pipeline::Solution solve_scene(const scene::Scene& s) {
  pipeline::RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kConstant;
  o.max_edge = 1.0;
  return pipeline::run(s, o);  // all bounces: the gather runs over the floor's R > 0
}

// The statistics from the closed form at the points the documented layout
// puts (cells of the spacing, centred: 8 nodes of 0.5 m across 4 m at
// -1.75, -1.25, ..., 1.75), compared with the grid's own. Tolerance 1e-6
// relative: the direct light of a point light is one shadow ray and the
// inverse-square law, exact to rounding; nothing else reaches the sensors.
void expect_closed_form(const IlluminanceGrid& g, const std::function<Vec3(double, double)>& at) {
  ASSERT_EQ(g.points.size(), 64u);
  std::vector<double> expected;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) expected.push_back(closed_form_lux(at(-1.75 + 0.5 * i, -1.75 + 0.5 * j)));
  // Every grid point is one of the expected nodes, once.
  std::set<std::pair<long, long>> nodes;
  for (const auto& p : g.points) {
    const double a = (p.position.x + 1.75) / 0.5, b = (p.position.z + 1.75) / 0.5;
    EXPECT_NEAR(a, std::round(a), 1e-9) << p.position.x;
    EXPECT_NEAR(b, std::round(b), 1e-9) << p.position.z;
    nodes.insert({std::lround(a), std::lround(b)});
    EXPECT_NEAR(p.lux, closed_form_lux(p.position), 1e-6 * closed_form_lux(p.position));
  }
  EXPECT_EQ(nodes.size(), 64u);
  const GridSummary s = summarize(g);
  const double e_min = *std::min_element(expected.begin(), expected.end());
  const double e_max = *std::max_element(expected.begin(), expected.end());
  double sum = 0;
  for (double e : expected) sum += e;
  const double e_avg = sum / 64;
  EXPECT_NEAR(s.e_min, e_min, 1e-6 * e_min);
  EXPECT_NEAR(s.e_max, e_max, 1e-6 * e_max);
  EXPECT_NEAR(s.e_avg, e_avg, 1e-6 * e_avg);
  EXPECT_NEAR(s.u0, e_min / e_avg, 1e-6 * e_min / e_avg);
  EXPECT_EQ(s.points, 64u);
  EXPECT_NEAR(s.area, 16.0, 1e-12);  // 64 cells of 0.25 m^2: the whole floor
}

TEST(IlluminanceGrid, WorkPlaneMatchesPointLightClosedForm) {
  const fs::path dir = test::scratch("penumbra_grid_", "plane");
  const scene::Scene s = scene::load_scene(write_scene(dir).string());
  const pipeline::Solution sol = solve_scene(s);
  const raytrace::RayScene rays(s);
  GridOptions o = parse_plane("y=1");
  o.spacing = 0.5;
  IlluminanceGrid g = layout_grid(s, rays, o);
  EXPECT_EQ(g.left_out, 0u);
  for (const auto& p : g.points) EXPECT_EQ(p.position.y, 1.0);
  measure_grid(s, sol, g);
  expect_closed_form(g, [](double x, double z) { return Vec3{x, 1.0, z}; });
}

TEST(IlluminanceGrid, FaceMatchesPointLightClosedForm) {
  const fs::path dir = test::scratch("penumbra_grid_", "face");
  const scene::Scene s = scene::load_scene(write_scene(dir).string());
  const pipeline::Solution sol = solve_scene(s);
  const raytrace::RayScene rays(s);
  GridOptions o;
  o.face = 0;  // the floor
  o.spacing = 0.5;
  IlluminanceGrid g = layout_grid(s, rays, o);
  for (const auto& p : g.points) EXPECT_NEAR(p.position.y, 0.0, 1e-12);
  measure_grid(s, sol, g);
  expect_closed_form(g, [](double x, double z) { return Vec3{x, 0.0, z}; });
}

// A plane through a solid leaves out the nodes inside it: a closed box of
// faces facing out, standing in the room, cut at half its height.
TEST(IlluminanceGrid, LeavesOutNodesInsideASolid) {
  const fs::path dir = test::scratch("penumbra_grid_", "solid");
  const fs::path p = dir / "box.json";
  // The box spans x and z in [-0.5, 0.5], y in [0, 1]: faces facing out.
  std::ofstream(p) << R"({
 "materials": {"grey": {"reflectance": [0.5, 0.5, 0.5]}},
 "polygons": [
  {"vertices": [[-2,0,-2],[-2,0,2],[2,0,2],[2,0,-2]], "material": "grey", "object": "floor"},
  {"vertices": [[-0.5,1,-0.5],[-0.5,1,0.5],[0.5,1,0.5],[0.5,1,-0.5]], "material": "grey", "object": "box"},
  {"vertices": [[0.5,0,-0.5],[0.5,1,-0.5],[0.5,1,0.5],[0.5,0,0.5]], "material": "grey", "object": "box"},
  {"vertices": [[-0.5,0,-0.5],[-0.5,0,0.5],[-0.5,1,0.5],[-0.5,1,-0.5]], "material": "grey", "object": "box"},
  {"vertices": [[-0.5,0,0.5],[0.5,0,0.5],[0.5,1,0.5],[-0.5,1,0.5]], "material": "grey", "object": "box"},
  {"vertices": [[-0.5,0,-0.5],[-0.5,1,-0.5],[0.5,1,-0.5],[0.5,0,-0.5]], "material": "grey", "object": "box"}],
 "point_lights": [{"position": [0, 3, 0], "intensity": [1, 1, 1]}]
})";
  const scene::Scene s = scene::load_scene(p.string());
  const raytrace::RayScene rays(s);
  GridOptions o = parse_plane("y=0.5");
  o.spacing = 0.5;
  const IlluminanceGrid g = layout_grid(s, rays, o);
  // Nodes at -1.75 ... 1.75: those at +-0.25 in both x and z are in the box.
  EXPECT_EQ(g.left_out, 4u);
  EXPECT_EQ(g.points.size(), 60u);
  for (const auto& q : g.points)
    EXPECT_FALSE(std::abs(q.position.x) < 0.5 && std::abs(q.position.z) < 0.5) << q.position.x;
  // On the floor, the nodes under the box are left out the same way.
  GridOptions f;
  f.face = 0;
  f.spacing = 0.5;
  EXPECT_EQ(layout_grid(s, rays, f).left_out, 4u);
}

TEST(IlluminanceGrid, ParsesPlanesAndNamesTheRule) {
  const GridOptions a = parse_plane("y=0.75");
  EXPECT_EQ(a.axis, 1);
  EXPECT_EQ(a.value, 0.75);
  EXPECT_EQ(a.sign, 1);
  const GridOptions b = parse_plane("-Z = -2.5");
  EXPECT_EQ(b.axis, 2);
  EXPECT_EQ(b.value, -2.5);
  EXPECT_EQ(b.sign, -1);
  for (const char* bad : {"", "y", "q=1", "y=", "y=abc", "y=1m", "y=nan", "y=inf", "yy=1"}) {
    try {
      parse_plane(bad);
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const OptionError& e) {
      EXPECT_EQ(e.option(), "plane") << e.what();
      // The text given is its value (none for "").
      const std::string where = *bad ? "plane = " + std::string(bad) : "plane";
      EXPECT_EQ(std::string(e.what()).rfind(where + ": ", 0), 0u) << e.what();
    }
  }
}

// The command line: a good run writes the three files and prints the table;
// each bad input exits 2 naming the option and writes nothing.
TEST(GridCli, WritesFilesOrRefusesBadInputWritingNothing) {
  const fs::path dir = test::scratch("penumbra_grid_", "cli");
  const fs::path scene = write_scene(dir);
  const fs::path out = dir / "out";
  test::RunResult r = test::run_cli(
      PENUMBRA_BINARY,
      "solve " + scene.string() + " -o " + out.string() +
          " --mesh uniform --basis constant --max-edge 1 --no-image",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path good = dir / "good";
  r = test::run_cli(PENUMBRA_BINARY,
                    "grid " + out.string() + " --plane y=1 --spacing 0.5 -o " + good.string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"grid.csv", "grid.png", "grid.json"}) EXPECT_TRUE(fs::exists(good / f)) << f;
  EXPECT_NE(r.out.find("U0 = E_min/E_avg"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(test::slurp(good / "grid.json"));
  EXPECT_EQ(j["grid"]["points"].get<int>(), 64);
  EXPECT_NEAR(j["uniformity_u0"].get<double>(),
              j["illuminance_lux"]["min"].get<double>() / j["illuminance_lux"]["average"].get<double>(),
              1e-12);
  const Image legend = read_png(good / "grid.png");
  EXPECT_GT(legend.width, legend.height);  // the legend panel beside the square grid

  struct Case {
    std::string args, names;
  };
  const Case cases[] = {
      {"--plane q=1 --spacing 0.5", "--plane"},
      {"--plane y=abc --spacing 0.5", "--plane"},
      {"--plane y=1 --spacing 0", "--spacing"},
      {"--plane y=1 --spacing -0.5", "--spacing"},
      {"--plane y=5 --spacing 0.5", "outside the scene"},
      {"--plane x=-3 --spacing 0.5", "outside the scene"},
      {"--face 7 --spacing 0.5", "--face 7"},
      {"--plane y=1 --spacing 1e-5", "larger spacing"},
      {"--spacing 0.5", "--plane"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const fs::path bad = dir / "bad";
    r = test::run_cli(PENUMBRA_BINARY, "grid " + out.string() + " " + c.args + " -o " + bad.string(),
                      dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(bad));
  }
  // Not a solved folder.
  r = test::run_cli(PENUMBRA_BINARY, "grid " + (dir / "nope").string() + " --plane y=1 --spacing 0.5",
                    dir);
  EXPECT_EQ(r.code, 2) << r.err;
}

// render --false-colour: the picture and its legend panel; probe
// --photometric: the two columns, the conversion of the row's own H and B.
TEST(GridCli, FalseColourRenderAndPhotometricProbe) {
  const fs::path dir = test::scratch("penumbra_grid_", "render");
  const fs::path scene = write_scene(dir);
  const fs::path out = dir / "out";
  test::RunResult r = test::run_cli(
      PENUMBRA_BINARY,
      "solve " + scene.string() + " -o " + out.string() +
          " --mesh uniform --basis constant --max-edge 1 --no-image",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* q : {"luminance", "illuminance"}) {
    const fs::path png = dir / (std::string(q) + ".png");
    r = test::run_cli(PENUMBRA_BINARY,
                      "render " + out.string() + " -o " + png.string() +
                          " --width 64 --height 64 --false-colour " + q,
                      dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const Image img = read_png(png);
    EXPECT_GT(img.width, 64);  // the legend panel
    EXPECT_EQ(img.height, 200);  // at least 200 pixels tall, the picture centred
  }
  r = test::run_cli(PENUMBRA_BINARY,
                    "render " + out.string() + " -o " + (dir / "x.png").string() + " --scale-max 10",
                    dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.png"));

  std::ofstream(dir / "points.csv") << "x,y,z,nx,ny,nz\n0.5,0,0.5,0,1,0\n";
  r = test::run_cli(PENUMBRA_BINARY, "probe " + out.string() + " " + (dir / "points.csv").string() +
                                         " --photometric",
                    dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream csv(r.out);
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header, "x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b,illuminance_lux,luminance_cd_m2");
  std::vector<double> v;
  std::stringstream cells(row);
  for (std::string c; std::getline(cells, c, ',');) v.push_back(std::stod(c));
  ASSERT_EQ(v.size(), 12u);
  // The floor point's H is the point light's alone (closed form above);
  // tolerance 1e-6 relative as in the grid tests.
  const double lux = closed_form_lux({0.5, 0, 0.5});
  EXPECT_NEAR(v[10], lux, 1e-6 * lux);
  EXPECT_NEAR(v[11], illuminance_lux(Rgb(v[4], v[5], v[6])) / kPi, 1e-12 * v[11]);
}

}  // namespace
}  // namespace penumbra::output
