// `penumbra error` end to end: a report written for good input, and exit 2
// with the file and the rule named and no report written for a missing
// folder, for the exact reference against a solution with interreflection,
// and for solutions of different scenes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/cli.h"

namespace fs = std::filesystem;
using namespace penumbra;

namespace {

const std::string kBinary = PENUMBRA_BINARY;

using test::RunResult;
using test::slurp;

fs::path scratch(const std::string& name) { return test::scratch("penumbra_error_cli_", name); }

RunResult run_cli(const std::string& args, const fs::path& dir) {
  return test::run_cli(kBinary, args, dir);
}

// A floor of half-width `half` under a 0.5 m square lamp 1 m above it.
fs::path write_scene(const fs::path& dir, const std::string& name, double half) {
  fs::path p = dir / name;
  std::ofstream f(p);
  const std::string h = std::to_string(half);
  f << R"({"materials": {"white": {"reflectance": [0.6, 0.5, 0.4]},
               "lamp": {"reflectance": [0, 0, 0], "exitance": [10, 10, 10]}},
 "polygons": [
  {"vertices": [[-)" << h << ",-" << h << ",0],[" << h << ",-" << h << ",0],[" << h << ","
    << h << ",0],[-" << h << "," << h << R"(,0]], "material": "white", "object": "floor"},
  {"vertices": [[-0.25,-0.25,1],[-0.25,0.25,1],[0.25,0.25,1],[0.25,-0.25,1]],
   "material": "lamp", "object": "lamp"}]})";
  return p;
}

void solve(const fs::path& scene, const fs::path& out, const std::string& extra,
           const fs::path& dir) {
  RunResult r = run_cli("solve " + scene.string() + " -o " + out.string() +
                            " --mesh uniform --basis constant --max-edge 0.5 --no-image " + extra,
                        dir);
  ASSERT_EQ(r.code, 0) << r.err;
}

TEST(ErrorCli, WritesTheReportAndASolutionAgainstItselfIsZero) {
  fs::path dir = scratch("good");
  fs::path scene = write_scene(dir, "floor.json", 1.0);
  solve(scene, dir / "out", "--direct-only", dir);
  RunResult r = run_cli("error " + (dir / "out").string() + " --reference exact --level 1", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("error.json"), std::string::npos) << r.err;
  auto j = nlohmann::json::parse(slurp(dir / "out" / "error.json"));
  EXPECT_EQ(j["reference"], "exact");
  EXPECT_EQ(j["quadrature"]["level"], 1);
  EXPECT_EQ(j["quadrature"]["rule"], "dunavant-7");
  EXPECT_EQ(j["quadrature"]["points"].get<std::size_t>(),
            j["elements"].get<std::size_t>() * 7 * 4);
  EXPECT_EQ(j["dofs"], j["elements"]);  // constant elements: one unknown each
  // The floor (4 m^2) and the lamp (0.25 m^2); 1e-9 allows the rounding of
  // the element areas and of the JSON's 17 digits.
  EXPECT_NEAR(j["area"].get<double>(), 4.25, 1e-9);
  // Constant elements of 0.5 m under a lamp 1 m away are a few percent off,
  // far from both 0 and 100%.
  double rel = j["summary"]["relative"].get<double>();
  EXPECT_GT(rel, 1e-3);
  EXPECT_LT(rel, 0.5);
  for (int k = 0; k < 3; ++k) EXPECT_GT(j["reference_norm"][k].get<double>(), 0.0);

  r = run_cli("error " + (dir / "out").string() + " --reference " + (dir / "out").string() +
                  " -o " + (dir / "self.json").string(),
              dir);
  ASSERT_EQ(r.code, 0) << r.err;
  auto self = nlohmann::json::parse(slurp(dir / "self.json"));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(self["absolute"][k].get<double>(), 0.0);
  for (const auto& e : fs::directory_iterator(dir))  // no temporary left behind
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(ErrorCli, MissingFolderExitsTwoAndWritesNothing) {
  fs::path dir = scratch("missing");
  fs::path report = dir / "report.json";
  RunResult r = run_cli(
      "error " + (dir / "nope").string() + " --reference exact -o " + report.string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find((dir / "nope").string() + ": no such folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(report));
  // A folder without a solution in it.
  fs::create_directories(dir / "empty");
  r = run_cli("error " + (dir / "empty").string() + " --reference exact", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("solution.json: cannot open solution"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "empty" / "error.json"));
}

TEST(ErrorCli, ExactReferenceRefusesASolutionWithInterreflection) {
  fs::path dir = scratch("bounces");
  fs::path scene = write_scene(dir, "floor.json", 1.0);
  solve(scene, dir / "out", "", dir);
  RunResult r = run_cli("error " + (dir / "out").string() + " --reference exact", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find((dir / "out" / "solution.json").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--direct-only"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "error.json"));
}

TEST(ErrorCli, SolutionsOfDifferentScenesAreRefused) {
  fs::path dir = scratch("scenes");
  solve(write_scene(dir, "small.json", 1.0), dir / "a", "--direct-only", dir);
  solve(write_scene(dir, "large.json", 1.5), dir / "b", "--direct-only", dir);
  RunResult r = run_cli("error " + (dir / "a").string() + " --reference " + (dir / "b").string(),
                        dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("different scenes"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find((dir / "a" / "solution.json").string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "a" / "error.json"));
  EXPECT_FALSE(fs::exists(dir / "b" / "error.json"));
  // A reference folder that does not exist.
  r = run_cli("error " + (dir / "a").string() + " --reference " + (dir / "c").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no such folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "a" / "error.json"));
}

}  // namespace
