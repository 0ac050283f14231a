// `penumbra view` end to end: the page it writes for a solved Cornell box is
// loaded in headless Chromium (software WebGL), its pictures are compared
// with stored ones, and the B and H it reads at picked points with
// `penumbra probe` at the same points.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "output/image.h"
#include "output/solution_io.h"
#include "basis/basis.h"

#include "support/cli.h"

namespace fs = std::filesystem;
using namespace penumbra;

namespace {

const std::string kBinary = PENUMBRA_BINARY;
const std::string kChromium = PENUMBRA_CHROMIUM;
const fs::path kSource = PENUMBRA_SOURCE_DIR;

using test::RunResult;

// One solve and one page shared by the tests of this file.
class ViewerPage : public ::testing::Test {
 public:
  static void SetUpTestSuite() {
    // CTest runs each test of this file as its own process, two at a time:
    // one folder per process.
    dir = test::scratch("penumbra_viewer_", std::to_string(getpid()));
    // Linear elements on the discontinuity mesh: sharp shadows under both
    // blocks, and critical curves for the overlay; 1,061 elements, about a
    // second.
    RunResult r = test::run_cli(
        kBinary,
        "solve " + (kSource / "scenes/cornell_box.json").string() + " -o " + (dir / "out").string() +
            " --mesh discontinuity --basis linear --max-edge 0.15 --no-image",
        dir);
    solve_error = r.code == 0 ? "" : r.err;
    if (!solve_error.empty()) return;
    r = test::run_cli(kBinary, "view " + (dir / "out").string() + " -o " + (dir / "viewer.html").string(),
                      dir);
    view_error = r.code == 0 ? "" : r.err;
  }

  void SetUp() override {
    ASSERT_TRUE(solve_error.empty()) << solve_error;
    ASSERT_TRUE(view_error.empty()) << view_error;
    ASSERT_FALSE(kChromium.empty() || kChromium.find("NOTFOUND") != std::string::npos)
        << "chromium not found: scripts/setup.sh installs Debian's chromium package";
  }

  // Chromium without a GPU: WebGL through SwiftShader, so the pixels do not
  // depend on the machine's graphics; a fresh profile, nothing fetched.
  static RunResult chromium(const fs::path& page, const std::string& mode, const std::string& query) {
    const fs::path profile = dir / "profile";
    fs::remove_all(profile);
    std::string cmd = "timeout 90 " + kChromium +
                      " --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader"
                      " --force-device-scale-factor=1 --hide-scrollbars --window-size=512,512"
                      " --no-first-run --disable-extensions --disable-sync"
                      " --disable-background-networking --disable-component-update"
                      " --user-data-dir=" +
                      profile.string() + " " + mode + " \"file://" + page.string() +
                      "?" + query + "\"";
    return test::run_cli("", cmd, dir);
  }

  static output::Image screenshot(const std::string& query, const std::string& name) {
    const fs::path png = dir / (name + ".png");
    fs::remove(png);
    RunResult r = chromium(dir / "viewer.html", "--screenshot=" + png.string(), query);
    EXPECT_TRUE(fs::exists(png)) << "no screenshot (exit " << r.code << "): " << r.err;
    if (!fs::exists(png)) return {};
    return output::read_png(png);
  }

  static inline fs::path dir;
  static inline std::string solve_error, view_error;
};

// Bad input as for the other commands: exit 2, the rule named, nothing
// written.
TEST(ViewCli, MissingSolutionExitsTwoAndWritesNothing) {
  const fs::path dir = test::scratch("penumbra_viewer_", "missing");
  RunResult r = test::run_cli(kBinary, "view " + (dir / "nope").string() + " -o " + (dir / "v.html").string(), dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("solution.json"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "v.html"));
}

// Rule for the pictures: a pixel differs when a channel differs by more than
// 16 of 255, and at most 1% of the pixels may differ. SwiftShader gives the
// same pixels from run to run; the margin is for a newer Chromium (ANGLE's
// antialiasing of silhouettes, about 2% of the pixels lie on one) and for
// solver changes that move values by a few percent, while a page that shows
// nothing, the wrong camera, the wrong exposure or a missing face differs
// in far more pixels than that. Failures keep actual, expected and
// difference images.
void expect_matches_stored(const output::Image& actual, const std::string& name, const fs::path& dir) {
  const fs::path expected_path = kSource / "tests/data/images" / (name + ".png");
  ASSERT_TRUE(fs::exists(expected_path)) << "missing stored image; actual is " << dir / (name + ".png");
  const output::Image expected = output::read_png(expected_path);
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  output::Image diff = actual;
  int over = 0;
  double sum_actual = 0, sum_expected = 0;
  for (std::size_t p = 0; p < actual.rgb.size() / 3; ++p) {
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      worst = std::max(worst, std::abs(int(actual.rgb[3 * p + c]) - int(expected.rgb[3 * p + c])));
      sum_actual += actual.rgb[3 * p + c];
      sum_expected += expected.rgb[3 * p + c];
    }
    if (worst > 16) ++over;
    for (int c = 0; c < 3; ++c) diff.rgb[3 * p + c] = (unsigned char)std::min(255, worst * 8);
  }
  // A black or nearly black page fails here whatever the stored image.
  EXPECT_GT(sum_actual, 0.5 * sum_expected) << name << ": the page is dark";
  const double fraction = double(over) / (actual.width * actual.height);
  if (fraction > 0.01) {
    const fs::path keep = fs::current_path() / (name + "_check");
    fs::create_directories(keep);
    fs::copy_file(dir / (name + ".png"), keep / "actual.png", fs::copy_options::overwrite_existing);
    fs::copy_file(expected_path, keep / "expected.png", fs::copy_options::overwrite_existing);
    output::write_png(keep / "diff.png", diff);
    ADD_FAILURE() << name << ": " << fraction * 100 << "% of pixels differ by more than 16/255; see "
                  << keep;
  }
}

// The stored picture was looked at: the Cornell box from the scene's camera
// as image.png shows it (penumbra render gives the same pixel values away
// from edges), the light a white rectangle, both blocks' shadows sharp on
// the floor, red and green bleeding onto the blocks.
TEST_F(ViewerPage, PictureMatchesStoredImage) {
  const output::Image shot = screenshot("ui=0", "viewer_cornell_box");
  if (shot.width == 0) return;
  expect_matches_stored(shot, "viewer_cornell_box", dir);
}

// False colour: the luminance of B on the ramp over three decades below the
// exposure's white; the light and its bright spots on the ceiling red, the
// shadows under the blocks blue.
TEST_F(ViewerPage, FalseColourMatchesStoredImage) {
  const output::Image shot = screenshot("ui=0&false=1", "viewer_cornell_box_false_colour");
  if (shot.width == 0) return;
  expect_matches_stored(shot, "viewer_cornell_box_false_colour", dir);
}

// The element edges and critical curves overlay the picture: they change the
// pixels along lines, more than 2% of the picture and less than 40%, against
// the stored picture without them (which the page matches, above).
TEST_F(ViewerPage, OverlaysDrawLines) {
  const output::Image lines = screenshot("ui=0&edges=1&critical=1", "lines");
  const output::Image plain = output::read_png(kSource / "tests/data/images/viewer_cornell_box.png");
  if (lines.width == 0) return;
  ASSERT_EQ(plain.rgb.size(), lines.rgb.size());
  int changed = 0;
  for (std::size_t p = 0; p < plain.rgb.size() / 3; ++p) {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(int(plain.rgb[3 * p + c]) - int(lines.rgb[3 * p + c])));
    if (worst > 16) ++changed;
  }
  const double fraction = double(changed) / (plain.width * plain.height);
  EXPECT_GT(fraction, 0.02);
  EXPECT_LT(fraction, 0.4);
}

// The click's reading against `penumbra probe` at the same points: the
// page's pickScreen through a pixel of the back wall (as a click there) and
// its pickPoint at a point of each of 12 elements spread over the mesh, at
// barycentric coordinates (0.6, 0.3, 0.1) (not the centroid, where a
// permutation of the weights would go unseen).
// B is the basis's value at the point, evaluated by the page from float32
// copies of the DOF values and positions, so it agrees with probe to float
// rounding: within 1e-4 relative (plus 1e-6 W/m^2), where a wrong weight or
// a wrong node is off by percents. H is what the page interpolates from the
// solved H at the DOFs, the same blend of the element's DOF values as B's
// (barycentric for P1, the six P2 shape functions for P2), computed here from
// the solution (within 1e-4 as B). probe instead gathers H at the point
// itself (the direct light exact there, the interreflection from every
// element), so the two differ by the interpolation error of H inside an
// element: up to 11.4% on these 15 cm linear elements and 2.0% on the
// quadratic ones (on a wall element under the light's edge; 16% at a
// centroid there), so that bound is 25%, a check against a grossly wrong H
// only.
void expect_picks_match_probe(const fs::path& dir, const fs::path& out, const fs::path& page) {
  const pipeline::Solution solved = output::read_solution(out / "solution.json");
  const bool quadratic = solved.options.basis == basis::Kind::kQuadratic;
  const std::array<double, 3> at{0.6, 0.3, 0.1};
  std::string query = "ui=0&pick=256,150";
  const std::size_t n = solved.mesh.elements.size();
  std::vector<int> element_of;  // per pick: the element of a point pick, -1 for the click
  element_of.push_back(-1);
  for (std::size_t k = 0; k < 12; ++k) {
    element_of.push_back(int((k * n) / 12 + 5));
    const auto& e = solved.mesh.elements[element_of.back()];
    Vec3 p;
    for (int corner = 0; corner < 3; ++corner) p += solved.mesh.vertices[e.v[corner]].position * at[corner];
    std::ostringstream item;
    item.precision(17);
    item << ";" << p.x << "," << p.y << "," << p.z;
    query += item.str();
  }
  RunResult r = ViewerPage::chromium(page, "--dump-dom", query);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string open = "<script type=\"application/json\" id=\"penumbra-pick\">";
  const std::size_t begin = r.out.find(open);
  ASSERT_NE(begin, std::string::npos) << "no pick results in the page:\n" << r.out.substr(0, 2000);
  const std::size_t end = r.out.find("</script>", begin);
  const auto picks = nlohmann::json::parse(r.out.substr(begin + open.size(), end - begin - open.size()));
  ASSERT_EQ(picks.size(), 13u);
  // The click (pixel 256, 150) sees the back wall whatever height --dump-dom
  // gives the page (it varies from run to run; the pick reads the canvas
  // size, and probe is asked at the point the page reports).
  ASSERT_TRUE(picks[0]["hit"].get<bool>()) << picks[0];
  EXPECT_EQ(picks[0]["face"].get<int>(), 3) << picks[0];

  {
    std::ofstream points(dir / "points.csv");
    points.precision(17);
    points << "x,y,z,nx,ny,nz\n";
    for (const auto& p : picks) {
      ASSERT_TRUE(p["hit"].get<bool>()) << p;
      points << p["point"][0].get<double>() << "," << p["point"][1].get<double>() << ","
             << p["point"][2].get<double>() << "," << p["normal"][0].get<double>() << ","
             << p["normal"][1].get<double>() << "," << p["normal"][2].get<double>() << "\n";
    }
  }
  r = test::run_cli(kBinary, "probe " + out.string() + " " + (dir / "points.csv").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream csv(r.out);
  std::string line;
  std::getline(csv, line);  // header x,y,z,face,B_r,B_g,B_b,H_r,H_g,H_b
  double worst_h = 0;
  // H's mean level over the picks: the comparison with probe's gathered H
  // below allows 10% of it on top of 25% of the point's own value, for
  // points where H is nearly 0. (Measured: on the ceiling just inside the
  // lamp's outline, quadratic elements across the proximity strip
  // overshoot to -0.014 W/m^2 where probe gathers 0.009, 6.6% of the level
  // of 0.34 W/m^2; that is the solution's interpolation error, which the
  // page's H reproduces exactly, as the blend check below shows.)
  double level = 0;
  for (const auto& p : picks)
    for (int c = 0; c < 3; ++c) level += std::abs(p["H"][c].get<double>()) / (3.0 * double(picks.size()));
  for (std::size_t i = 0; i < picks.size(); ++i) {
    const auto& p = picks[i];
    ASSERT_TRUE(std::getline(csv, line));
    std::vector<double> v;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 10u) << line;
    EXPECT_EQ(int(v[3]), p["face"].get<int>()) << p;
    const int e = element_of[i];
    Rgb blend;
    if (e >= 0) {
      EXPECT_EQ(p["element"].get<int>(), e) << p;
      if (quadratic) {
        const auto phi = basis::quadratic_shape(at);
        for (int k = 0; k < 6; ++k) blend += solved.irradiance[solved.dofs.node[e][k]] * phi[k];
      } else {
        for (int k = 0; k < 3; ++k) blend += solved.irradiance[solved.dofs.corner[e][k]] * at[k];
      }
    }
    for (int c = 0; c < 3; ++c) {
      const double b = p["B"][c].get<double>(), h = p["H"][c].get<double>();
      EXPECT_NEAR(b, v[4 + c], 1e-4 * std::abs(v[4 + c]) + 1e-6) << "B channel " << c << " at " << p;
      EXPECT_NEAR(h, v[7 + c], 0.25 * std::abs(v[7 + c]) + 0.1 * level) << "H channel " << c << " at " << p;
      if (e >= 0) {
        EXPECT_NEAR(h, blend[c], 1e-4 * std::abs(blend[c]) + 1e-6) << "H channel " << c << " at " << p;
      }
      worst_h = std::max(worst_h, std::abs(h - v[7 + c]) / std::max(1e-12, std::abs(v[7 + c])));
    }
  }
  std::printf("%s: largest relative difference of H from probe: %.3g%%\n",
              basis::kind_name(solved.options.basis).c_str(), 100 * worst_h);
}

TEST_F(ViewerPage, PickedValuesMatchProbe) {
  expect_picks_match_probe(dir, dir / "out", dir / "viewer.html");
}

// Quadratic elements: the page evaluates the six P2 functions of the element
// at the point (the picture shows the four linear sub-triangles).
TEST_F(ViewerPage, PickedValuesMatchProbeOnQuadraticElements) {
  RunResult r = test::run_cli(
      kBinary,
      "solve " + (kSource / "scenes/cornell_box.json").string() + " -o " + (dir / "quadratic").string() +
          " --mesh discontinuity --basis quadratic --max-edge 0.15 --no-image",
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = test::run_cli(kBinary, "view " + (dir / "quadratic").string() + " -o " + (dir / "quadratic.html").string(),
                    dir);
  ASSERT_EQ(r.code, 0) << r.err;
  expect_picks_match_probe(dir, dir / "quadratic", dir / "quadratic.html");
}

}  // namespace
