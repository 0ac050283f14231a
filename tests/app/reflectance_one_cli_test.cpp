// Reflectance 1 (Kd 1 1 1, "reflectance": [1, 1, 1]) from the command line:
// every command loads it with a warning naming the material's line; `lines`
// (geometry alone) and a direct-only solve run; a solve with interreflection
// refuses a closed box of it (exit 2, nothing written) and solves an open
// scene.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/cli.h"

namespace fs = std::filesystem;

namespace penumbra {
namespace {

test::RunResult run(const std::string& args, const fs::path& dir) {
  return test::run_cli(PENUMBRA_BINARY, args, dir);
}

// The unit cube, every face facing in, reflectance 1; the ceiling emits.
fs::path closed_box(const fs::path& dir) {
  const fs::path p = dir / "closed.json";
  std::ofstream(p) << R"({
 "materials": {"white": {"reflectance": [1, 1, 1]},
               "lamp": {"reflectance": [1, 1, 1], "exitance": [1, 1, 1]}},
 "polygons": [
  {"vertices": [[0,0,0],[0,0,1],[1,0,1],[1,0,0]], "material": "white", "object": "floor"},
  {"vertices": [[0,1,0],[1,1,0],[1,1,1],[0,1,1]], "material": "lamp", "object": "ceiling"},
  {"vertices": [[0,0,0],[0,1,0],[0,1,1],[0,0,1]], "material": "white", "object": "left"},
  {"vertices": [[1,0,0],[1,0,1],[1,1,1],[1,1,0]], "material": "white", "object": "right"},
  {"vertices": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "material": "white", "object": "back"},
  {"vertices": [[0,0,1],[0,1,1],[1,1,1],[1,0,1]], "material": "white", "object": "front"}]
})";
  return p;
}

TEST(ReflectanceOneCli, ClosedBoxLinesRunsSolveRefuses) {
  const fs::path dir = test::scratch("penumbra_rho1_", "closed");
  const fs::path scene = closed_box(dir);
  test::RunResult r = run("lines " + scene.string() + " -o " + (dir / "lines").string(), dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + scene.string() + ": materials.white.reflectance"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(dir / "lines" / "lines.json"));

  const fs::path out = dir / "out";
  r = run("solve " + scene.string() + " -o " + out.string(), dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("of reflectance 1 in red only see each other"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(scene.string() + ": polygons["), std::string::npos) << r.err;
  // The way out, by the flag (the library names the field direct_only).
  EXPECT_NE(r.err.find("lower the reflectance, or solve with --direct-only"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out));

  r = run("solve " + scene.string() + " -o " + out.string() + " --direct-only --no-image", dir);
  EXPECT_EQ(r.code, 0) << r.err;
}

// Kd 1 1 1 in an MTL, a floor under a point light: the light leaves, so the
// solve runs (with the warning naming the Kd line).
TEST(ReflectanceOneCli, OpenSceneFromMtlIsSolved) {
  const fs::path dir = test::scratch("penumbra_rho1_", "open");
  std::ofstream(dir / "floor.mtl") << "newmtl white\nKd 1 1 1\n";
  std::ofstream(dir / "floor.obj") << "mtllib floor.mtl\nv 0 0 0\nv 0 0 1\nv 1 0 1\nv 1 0 0\n"
                                      "usemtl white\nf 1 2 3 4\n";
  std::ofstream(dir / "open.json")
      << R"({"obj": "floor.obj", "point_lights": [{"position": [0.5, 1, 0.5], "intensity": [1, 1, 1]}]})";
  const fs::path out = dir / "out";
  test::RunResult r = run("solve " + (dir / "open.json").string() + " -o " + out.string() + " --no-image", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find((dir / "floor.mtl").string() + ":2: reflectance (1, 1, 1)"), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(out / "solution.json"));
}

}  // namespace
}  // namespace penumbra
