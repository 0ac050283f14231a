// The command line end to end: exit codes, no partial output, thread-count
// independence, probe rows, and the Cornell box picture against a stored one.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "output/image.h"

#include "support/cli.h"

namespace fs = std::filesystem;
using namespace penumbra;

namespace {

const std::string kBinary = PENUMBRA_BINARY;
const fs::path kSource = PENUMBRA_SOURCE_DIR;

using test::RunResult;
using test::slurp;

fs::path scratch(const std::string& name) { return test::scratch("penumbra_cli_", name); }

RunResult run_cli(const std::string& args, const fs::path& dir) {
  return test::run_cli(kBinary, args, dir);
}

TEST(Cli, EveryBadInputExitsTwoNamesTheRuleAndWritesNothing) {
  fs::path data = kSource / "tests/data/scenes";
  std::ifstream table(data / "bad_cases.txt");
  ASSERT_TRUE(table) << "bad_cases.txt";
  std::string line;
  int cases = 0;
  while (std::getline(table, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::size_t start = 0, bar;
    while ((bar = line.find(" | ", start)) != std::string::npos) {
      cols.push_back(line.substr(start, bar - start));
      start = bar + 3;
    }
    cols.push_back(line.substr(start));
    ASSERT_EQ(cols.size(), 3u) << line;
    fs::path dir = scratch("bad");
    RunResult r = run_cli("solve " + (data / cols[0]).string() + " -o " + (dir / "out").string(), dir);
    EXPECT_EQ(r.code, 2) << cols[0] << ": " << r.err;
    EXPECT_NE(r.err.find(cols[1] + ": "), std::string::npos) << cols[0] << ": " << r.err;
    EXPECT_NE(r.err.find(cols[2]), std::string::npos) << cols[0] << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << cols[0] << " left output behind";
    ++cases;
  }
  EXPECT_GE(cases, 20);
}

TEST(Cli, MissingSceneFileExitsTwo) {
  fs::path dir = scratch("missing");
  RunResult r = run_cli("solve " + (dir / "nope.obj").string() + " -o " + (dir / "out").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nope.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// --no-layers: the discontinuity mesh without layers across its penumbra
// strips (the distant light's 3 mm penumbrae get them by default), recorded
// in solution.json's options; stats.json counts the layer points.
TEST(Cli, NoLayersLeavesThePenumbraStripsUnlayered) {
  fs::path dir = scratch("layers");
  const std::string scene = std::string(PENUMBRA_SOURCE_DIR) + "/scenes/paper_b_distant_light.json";
  std::size_t points[2] = {0, 0};
  for (int with = 0; with < 2; ++with) {
    const fs::path out = dir / (with ? "with" : "without");
    RunResult r = run_cli("solve " + scene + " -o " + out.string() +
                              " --mesh discontinuity --basis linear --direct-only --max-edge 0.25" +
                              (with ? "" : " --no-layers") + " --no-image",
                          dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto stats = nlohmann::json::parse(test::slurp(out / "stats.json"));
    const auto solution = nlohmann::json::parse(test::slurp(out / "solution.json"));
    points[with] = stats["discontinuity"]["layer_points"].get<std::size_t>();
    EXPECT_EQ(solution["options"]["layers"].get<bool>(), bool(with));
  }
  EXPECT_EQ(points[0], 0u);
  EXPECT_GT(points[1], 0u);
}

// stats.json counts the critical segments by source class. The Cornell
// lamp hangs 1 mm under the ceiling: its 4 edges give the outline and six
// rings (1, 2 and 4 mm out and in), all inside the ceiling, so 28 proximity
// segments; the classes add up to critical_segments.
TEST(Cli, StatsCountTheCriticalSegmentsByKind) {
  fs::path dir = scratch("by_kind");
  const fs::path out = dir / "out";
  RunResult r = run_cli("solve " + (kSource / "scenes/cornell_box.json").string() + " -o " + out.string() +
                            " --basis constant --direct-only --max-edge 0.2 --no-image",
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto stats = nlohmann::json::parse(test::slurp(out / "stats.json"));
  const auto& by_kind = stats["discontinuity"]["segments_by_kind"];
  EXPECT_EQ(by_kind["proximity"].get<std::size_t>(), 28u);
  EXPECT_EQ(by_kind["contact"].get<std::size_t>(), stats["contact_segments"].get<std::size_t>());
  std::size_t total = 0;
  for (const char* kind : {"EV", "VE", "plane", "contact", "proximity", "EEE"})
    total += by_kind[kind].get<std::size_t>();
  EXPECT_EQ(total, stats["critical_segments"].get<std::size_t>());
  EXPECT_EQ(by_kind["EEE"].get<std::size_t>(), stats["eee_segments"].get<std::size_t>());
  EXPECT_GT(by_kind["EV"].get<std::size_t>(), 0u);
  // The Cornell floor has one EEE curve behind the short block; --no-eee
  // leaves it out, and the other classes as they were.
  EXPECT_GT(by_kind["EEE"].get<std::size_t>(), 0u);
  const fs::path without = dir / "without";
  r = run_cli("solve " + (kSource / "scenes/cornell_box.json").string() + " -o " + without.string() +
                  " --basis constant --direct-only --max-edge 0.2 --no-image --no-eee",
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto stats2 = nlohmann::json::parse(test::slurp(without / "stats.json"));
  EXPECT_EQ(stats2["discontinuity"]["segments_by_kind"]["EEE"].get<std::size_t>(), 0u);
  EXPECT_EQ(stats2["eee_segments"].get<std::size_t>(), 0u);
  for (const char* kind : {"EV", "VE", "plane", "contact", "proximity"})
    EXPECT_EQ(stats2["discontinuity"]["segments_by_kind"][kind], by_kind[kind]) << kind;
  EXPECT_FALSE(stats2["options"]["eee"].get<bool>());
}

TEST(Cli, ProbeIsIdenticalForOneAndTwoThreads) {
  fs::path dir = scratch("threads");
  std::string scene = (kSource / "scenes/cornell_box.json").string();
  for (int t : {1, 2}) {
    RunResult r = run_cli("solve " + scene + " -o " + (dir / ("out" + std::to_string(t))).string() +
                    " --mesh uniform --basis constant --max-edge 0.12 --no-image --threads " + std::to_string(t),
                dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  {
    std::ofstream pts(dir / "points.csv");
    pts << "x,y,z,nx,ny,nz\n"
        << "0.2,0,0.3,0,1,0\n"      // floor, lit
        << "0.2,0.0,0.2,0,1,0\n"    // floor, beside the short block
        << "0.0,0.3,0.3,1,0,0\n"    // green wall
        << "0.3,0.2,5.0,0,1,0\n";   // on no face: error row
  }
  std::string csv[2];
  for (int t : {1, 2}) {
    RunResult r = run_cli("probe " + (dir / ("out" + std::to_string(t))).string() + " " +
                    (dir / "points.csv").string() + " --threads " + std::to_string(t),
                dir);
    ASSERT_EQ(r.code, 0) << r.err;
    csv[t - 1] = r.out;
  }
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_NE(csv[0].find("\n0.29999999999999999,0.20000000000000001,5,-1,nan"), std::string::npos)
      << csv[0];
  // The solutions themselves, value for value (the files differ only in the
  // recorded thread count).
  auto a = nlohmann::json::parse(slurp(dir / "out1" / "solution.json"));
  auto b = nlohmann::json::parse(slurp(dir / "out2" / "solution.json"));
  for (const char* key : {"mesh", "reflected", "radiosity", "irradiance"})
    EXPECT_TRUE(a[key] == b[key]) << key << " differs between 1 and 2 threads";
}

// The stored picture was looked at (shadows of both blocks on the floor, red
// bleeding on the left of the short block, the light a bright rectangle).
// Rule: a pixel differs if any channel differs by more than 12 of 255 (a
// little more than the visibility noise of a different ray-tracing ISA path);
// at most 0.5% of the pixels may differ (mesh edges and shadow boundaries that
// move by one element under rounding).
TEST(Cli, CornellBoxPictureMatchesStoredImage) {
  fs::path dir = scratch("cornell");
  std::string scene = (kSource / "scenes/cornell_box.json").string();
  RunResult r = run_cli("solve " + scene + " -o " + (dir / "out").string() + " --mesh uniform --basis gouraud", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"image.png", "image.exr", "stats.json", "radiosity.ply", "radiosity.glb", "solution.json"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  r = run_cli("render " + (dir / "out").string() + " -o " + (dir / "actual.png").string() +
              " --width 256 --height 256",
          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  auto actual = penumbra::output::read_png(dir / "actual.png");
  fs::path expected_path = kSource / "tests/data/images/cornell_box_gouraud.png";
  ASSERT_TRUE(fs::exists(expected_path)) << "missing stored image; actual is " << dir / "actual.png";
  auto expected = penumbra::output::read_png(expected_path);
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  penumbra::output::Image diff = actual;
  int over = 0;
  for (std::size_t p = 0; p < actual.rgb.size() / 3; ++p) {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(int(actual.rgb[3 * p + c]) - int(expected.rgb[3 * p + c])));
    if (worst > 12) ++over;
    for (int c = 0; c < 3; ++c) diff.rgb[3 * p + c] = (unsigned char)std::min(255, worst * 8);
  }
  double fraction = double(over) / (actual.width * actual.height);
  if (fraction > 0.005) {
    fs::path keep = fs::current_path() / "cornell_box_image_check";
    fs::create_directories(keep);
    fs::copy_file(dir / "actual.png", keep / "actual.png", fs::copy_options::overwrite_existing);
    fs::copy_file(expected_path, keep / "expected.png", fs::copy_options::overwrite_existing);
    penumbra::output::write_png(keep / "diff.png", diff);
    ADD_FAILURE() << fraction * 100 << "% of pixels differ by more than 12/255; see " << keep;
  }
}

}  // namespace
