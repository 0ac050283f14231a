// The output folder as a whole (util/output_folder.h): a solve replaces it
// in one rename, so a failed write, an interrupt or a second solve into the
// same folder leaves one complete result and no temporary files; a folder
// holding other files is refused; and probe, render, error and grid refuse
// a solution whose scene was edited after the solve.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "support/cli.h"

namespace fs = std::filesystem;
using namespace penumbra;

namespace {

const std::string kBinary = PENUMBRA_BINARY;

fs::path scratch(const std::string& name) { return test::scratch("penumbra_folder_", name); }

// A lit floor: a 1 m square and a lamp over it, as JSON (the reflectance
// and one vertex are parameters, for the edited-scene test).
void write_scene(const fs::path& path, double reflectance = 0.5, double corner = 1, int indent = -1) {
  nlohmann::json j;
  j["materials"] = {{"white", {{"reflectance", {reflectance, reflectance, reflectance}}}},
                    {"lamp", {{"reflectance", {0.5, 0.5, 0.5}}, {"exitance", {50, 50, 50}}}}};
  j["polygons"] = nlohmann::json::array(
      {{{"vertices", {{0, 0, 0}, {corner, 0, 0}, {1, 1, 0}, {0, 1, 0}}}, {"material", "white"}},
       {{"vertices", {{0.4, 0.4, 0.8}, {0.4, 0.6, 0.8}, {0.6, 0.6, 0.8}, {0.6, 0.4, 0.8}}},
        {"material", "lamp"}}});
  std::ofstream(path) << j.dump(indent);
}

const std::set<std::string> kResult = {"image.exr", "image.png", "radiosity.glb",
                                       "radiosity.ply", "solution.json", "stats.json"};

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

// OUT holds one whole result: every file, and solution.json and stats.json
// from the same run (the same element count). Returns that count.
std::size_t whole_result(const fs::path& out) {
  EXPECT_EQ(names_in(out), kResult);
  nlohmann::json solution, stats;
  std::ifstream(out / "solution.json") >> solution;
  std::ifstream(out / "stats.json") >> stats;
  const std::size_t elements = solution["mesh"]["elements"].size();
  EXPECT_EQ(stats["elements"].get<std::size_t>(), elements);
  return elements;
}

// Nothing but `out` itself beside it (no temporary folders).
void nothing_beside(const fs::path& out) {
  for (const auto& e : fs::directory_iterator(out.parent_path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == out.filename().string() || name == "scene.json" || name == "stdout.txt" ||
                name == "stderr.txt")
        << "left beside the output: " << name;
  }
}

std::string solve_args(const fs::path& scene, const fs::path& out, double max_edge) {
  return "solve " + scene.string() + " -o " + out.string() + " --mesh uniform --basis constant --max-edge " +
         std::to_string(max_edge);
}

TEST(OutputFolder, ASecondSolveReplacesTheFirstWhole) {
  const fs::path dir = scratch("replace");
  write_scene(dir / "scene.json");
  const fs::path out = dir / "out";
  ASSERT_EQ(test::run_cli(kBinary, solve_args(dir / "scene.json", out, 0.5), dir).code, 0);
  const std::size_t coarse = whole_result(out);
  // A file another command wrote for the first result does not outlive it.
  std::ofstream(out / "error.json") << "{}";
  ASSERT_EQ(test::run_cli(kBinary, solve_args(dir / "scene.json", out, 0.2), dir).code, 0);
  EXPECT_GT(whole_result(out), coarse);
  nothing_beside(out);
  fs::remove_all(dir);
}

TEST(OutputFolder, AFolderHoldingOtherFilesIsRefusedAndLeftAlone) {
  const fs::path dir = scratch("refuse");
  write_scene(dir / "scene.json");
  const fs::path out = dir / "mine";
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "keep me";
  const test::RunResult r = test::run_cli(kBinary, solve_args(dir / "scene.json", out, 0.5), dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(out.string() + ": exists and holds other files"), std::string::npos) << r.err;
  EXPECT_EQ(names_in(out), std::set<std::string>{"notes.txt"});
  // An empty folder is taken.
  const fs::path empty = dir / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(test::run_cli(kBinary, solve_args(dir / "scene.json", empty, 0.5), dir).code, 0);
  whole_result(empty);
  fs::remove_all(dir);
}

// A write that fails midway (a file-size limit of 100 kB, with SIGXFSZ
// ignored so that the write returns an error): exit 1 naming the file, the
// previous result untouched, no temporary folder left.
TEST(OutputFolder, AFailedWriteLeavesThePreviousResult) {
  const fs::path dir = scratch("failed_write");
  write_scene(dir / "scene.json");
  const fs::path out = dir / "out";
  ASSERT_EQ(test::run_cli(kBinary, solve_args(dir / "scene.json", out, 0.5), dir).code, 0);
  const std::size_t before = whole_result(out);
  const test::RunResult r = test::run_cli("trap '' XFSZ; ulimit -f 100; exec " + kBinary,
                                          solve_args(dir / "scene.json", out, 0.05), dir);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("write failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(out.string()), std::string::npos) << r.err;
  EXPECT_EQ(whole_result(out), before);
  nothing_beside(out);
  fs::remove_all(dir);
}

// SIGTERM at 12 moments spread over a solve's run time (some during the
// computation, some during the writing): each time OUT is the previous
// whole result or the new whole one, and nothing is left beside it.
TEST(OutputFolder, AnInterruptedSolveLeavesOneWholeResult) {
  const fs::path dir = scratch("interrupt");
  write_scene(dir / "scene.json");
  const fs::path out = dir / "out";
  ASSERT_EQ(test::run_cli(kBinary, solve_args(dir / "scene.json", out, 0.5), dir).code, 0);
  const std::size_t old_count = whole_result(out);
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run_cli(kBinary, solve_args(dir / "scene.json", dir / "timing", 0.08), dir).code, 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::size_t new_count = whole_result(dir / "timing");
  fs::remove_all(dir / "timing");
  int replaced = 0;
  for (int k = 1; k <= 12; ++k) {
    const double delay = seconds * k / 10.0;
    const std::string script = "( " + kBinary + " " + solve_args(dir / "scene.json", out, 0.08) +
                               " & pid=$!; sleep " + std::to_string(delay) +
                               "; kill -TERM $pid 2>/dev/null; wait $pid )";
    test::run_cli(script, "", dir);
    const std::size_t now = whole_result(out);
    EXPECT_TRUE(now == old_count || now == new_count) << "after " << delay << " s: " << now;
    replaced += now == new_count;
    nothing_beside(out);
  }
  std::printf("solve %.2f s; the new result was in place after %d of 12 interrupts\n", seconds, replaced);
  fs::remove_all(dir);
}

// Two solves into one folder at once, three times: one whole result.
TEST(OutputFolder, TwoSolvesIntoOneFolderLeaveOneWholeResult) {
  const fs::path dir = scratch("concurrent");
  write_scene(dir / "scene.json");
  const fs::path out = dir / "out";
  for (int round = 0; round < 3; ++round) {
    const std::string script = "( " + kBinary + " " + solve_args(dir / "scene.json", out, 0.1) + " & " +
                               kBinary + " " + solve_args(dir / "scene.json", out, 0.15) + " & wait )";
    test::run_cli(script, "", dir);
    whole_result(out);
    nothing_beside(out);
  }
  fs::remove_all(dir);
}

// The solution records the scene's content hash: an edit that keeps the
// face count (a reflectance, a vertex) is refused by every command that
// reads the solution, naming the scene; a rewrite that changes only the
// formatting is not.
TEST(OutputFolder, ASceneEditedAfterItsSolveIsRefused) {
  const fs::path dir = scratch("edited");
  const fs::path scene = dir / "scene.json";
  write_scene(scene);
  const fs::path out = dir / "out";
  ASSERT_EQ(test::run_cli(kBinary, solve_args(scene, out, 0.5) + " --direct-only", dir).code, 0);
  {
    std::ofstream(dir / "points.csv") << "x,y,z,nx,ny,nz\n0.5,0.5,0,0,0,1\n";
  }
  const std::vector<std::string> readers = {
      "probe " + out.string() + " " + (dir / "points.csv").string(),
      "render " + out.string() + " -o " + (dir / "view.png").string(),
      "error " + out.string() + " --reference exact",
      "grid " + out.string() + " --face 0 --spacing 0.25 -o " + (dir / "grid").string()};
  write_scene(scene, 0.5, 1, 2);  // the same scene, indented
  for (const std::string& args : readers) {
    const test::RunResult r = test::run_cli(kBinary, args, dir);
    EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  }
  fs::remove_all(dir / "grid");
  fs::remove(dir / "view.png");
  for (auto [reflectance, corner] : {std::pair{0.6, 1.0}, std::pair{0.5, 1.001}}) {
    write_scene(scene, reflectance, corner);
    for (const std::string& args : readers) {
      const test::RunResult r = test::run_cli(kBinary, args, dir);
      EXPECT_EQ(r.code, 2) << args << ": " << r.err;
      EXPECT_NE(r.err.find(scene.string() + ": scene changed since it was solved (content hash"),
                std::string::npos)
          << args << ": " << r.err;
    }
    EXPECT_FALSE(fs::exists(dir / "view.png"));
    EXPECT_FALSE(fs::exists(dir / "grid"));
  }
  fs::remove_all(dir);
}

}  // namespace
