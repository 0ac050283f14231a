// Options and errors (docs/conventions.md): the library names an option by
// its field (util/error.h), the command line prints the flag that sets it
// (app/option_flags.h). Here: the spelling itself; every field the library's
// source names is spelt as a flag some command takes; and each option error
// the command line can reach, run end to end, names the flag the user gave.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "app/option_flags.h"
#include "support/cli.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra {
namespace {

test::RunResult run(const std::string& args, const fs::path& dir) {
  return test::run_cli(PENUMBRA_BINARY, args, dir);
}

TEST(OptionFlags, FieldsAreSpeltAsFlagsAndWhatNamesTheFields) {
  EXPECT_EQ(app::option_flag("max_edge"), "--max-edge");
  EXPECT_EQ(app::option_flag("secondary_sources"), "--secondary-sources");
  EXPECT_EQ(app::command_line_spelling(option("transport", "dense")), "--transport dense");

  const OptionError e("solver", "needs " + option("transport", "dense") + " here");
  EXPECT_EQ(e.option(), "solver");
  EXPECT_STREQ(e.what(), "solver: needs transport = dense here");
  EXPECT_EQ(e.message(app::command_line_spelling), "--solver: needs --transport dense here");

  const OptionError plane(option("plane", "q=1"), "expected AXIS=VALUE");
  EXPECT_STREQ(plane.what(), "plane = q=1: expected AXIS=VALUE");
  EXPECT_EQ(plane.message(app::command_line_spelling), "--plane q=1: expected AXIS=VALUE");

  // An error about a file that names an option: the file stays as it is.
  const InputError f("scene.json: face 3", "solve with " + option("direct_only"));
  EXPECT_STREQ(f.what(), "scene.json: face 3: solve with direct_only");
  EXPECT_EQ(f.message(app::command_line_spelling), "scene.json: face 3: solve with --direct-only");
}

// The fields the library names, read from its source: every first argument
// of OptionError("...") and option("...") under src/, outside src/app/
// (the convention of util/error.h: an option's name is written there and
// nowhere else).
std::set<std::string> fields_named_by_the_library() {
  const std::regex named(R"(\b(?:OptionError|option)\(\s*\"([a-z_]+)\")");
  std::set<std::string> fields;
  const fs::path src = fs::path(PENUMBRA_SOURCE_DIR) / "src";
  for (const auto& entry : fs::recursive_directory_iterator(src)) {
    const fs::path p = entry.path();
    if (p.extension() != ".cpp" && p.extension() != ".h") continue;
    if (fs::relative(p, src).begin()->string() == "app") continue;
    const std::string text = test::slurp(p);
    for (auto m = std::sregex_iterator(text.begin(), text.end(), named);
         m != std::sregex_iterator(); ++m)
      fields.insert((*m)[1].str());
  }
  return fields;
}

// The flags of every command, as CLI11 lists them in --help ("  --plane
// TEXT", "  -o,--output TEXT"): the flags the command line takes.
std::set<std::string> flags_of_every_command(const fs::path& dir) {
  const test::RunResult top = run("--help", dir);
  EXPECT_EQ(top.code, 0) << top.err;
  std::vector<std::string> commands;
  std::istringstream lines(top.out);
  bool in_subcommands = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("Subcommands:", 0) == 0) in_subcommands = true;
    std::smatch m;
    if (in_subcommands && std::regex_search(line, m, std::regex(R"(^  ([a-z]+) )")))
      commands.push_back(m[1]);
  }
  EXPECT_GE(commands.size(), 9u) << top.out;
  std::set<std::string> flags;
  const std::regex flag(R"(^  +(?:-[a-z],)?(--[a-z][a-z-]*)\b)");
  for (const std::string& c : commands) {
    const test::RunResult help = run(c + " --help", dir);
    EXPECT_EQ(help.code, 0) << c << ": " << help.err;
    std::istringstream h(help.out);
    for (std::string line; std::getline(h, line);) {
      std::smatch m;
      if (std::regex_search(line, m, flag)) flags.insert(m[1]);
    }
  }
  return flags;
}

// A field spelt as no flag would send a user of the command line to an
// option that does not exist (as max_edge spelt "--max_edge", or a field
// renamed in the library only).
TEST(OptionFlags, EveryFieldTheLibraryNamesIsAFlagTheCommandLineTakes) {
  const fs::path dir = test::scratch("penumbra_option_flags_", "help");
  const std::set<std::string> fields = fields_named_by_the_library();
  // The scan finds what it should (a pattern that matched nothing would
  // pass the loop below vacuously): fields of the solve, the grid, the
  // generator, the error and the reference.
  for (const char* f : {"max_edge", "memory_limit", "link_tolerance", "transport", "direct_only",
                        "plane", "spacing", "face", "faces", "level", "paths"})
    EXPECT_TRUE(fields.count(f)) << f;
  const std::set<std::string> flags = flags_of_every_command(dir);
  EXPECT_TRUE(flags.count("--max-edge") && flags.count("--plane")) << "the help's format changed";
  for (const std::string& f : fields)
    EXPECT_TRUE(flags.count(app::option_flag(f)))
        << f << " is spelt " << app::option_flag(f) << ", which no command takes";
  fs::remove_all(dir);
}

// A floor and a wall under a point light (a scene of a few elements);
// `flipped` turns the floor's front down, so that every point above it is
// behind a face: outside the scene, for the grid.
fs::path write_scene(const fs::path& dir, bool flipped = false) {
  const fs::path p = dir / (flipped ? "flipped.json" : "floor.json");
  const std::string floor =
      flipped ? "[[-2,0,-2],[2,0,-2],[2,0,2],[-2,0,2]]" : "[[-2,0,-2],[-2,0,2],[2,0,2],[2,0,-2]]";
  std::ofstream(p) << R"({
 "materials": {"grey": {"reflectance": [0.5, 0.5, 0.5]}, "black": {"reflectance": [0, 0, 0]}},
 "polygons": [
  {"vertices": )" << floor
                   << R"(, "material": "grey", "object": "floor"},
  {"vertices": [[2,0,-2],[2,0,2],[2,2,2],[2,2,-2]], "material": "black", "object": "wall"}],
 "point_lights": [{"position": [0.3, 2.0, -0.2], "intensity": [10, 20, 5]}]
})";
  return p;
}

// Each option error of the library that the command line can reach (the
// others are values CLI11 refuses first: --max-edge -1, --faces 10, ...),
// with the bad value given: exit 2, the message with the flags the user
// typed, in the place of the where and in the rule, and nothing written.
// The refusal of closed reflectors and of the exact reference, which name
// --direct-only in a file's error, are tested in reflectance_one_cli_test
// and error_cli_test.
TEST(OptionFlags, EachOptionErrorTheCommandLineReachesNamesTheFlag) {
  const fs::path dir = test::scratch("penumbra_option_flags_", "cli");
  const fs::path scene = write_scene(dir), flipped = write_scene(dir, true);
  const std::string quick = " --mesh uniform --basis constant --max-edge 1 --no-image";
  const fs::path solved = dir / "solved", solved_flipped = dir / "solved_flipped";
  for (const auto& [s, out] : {std::pair{scene, solved}, std::pair{flipped, solved_flipped}}) {
    const test::RunResult r = run("solve " + s.string() + " -o " + out.string() + quick, dir);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const fs::path points = dir / "points.csv";
  std::ofstream(points) << "x,y,z,nx,ny,nz\n0,0,0,0,1,0\n";

  const fs::path out = dir / "out";  // what each bad command would write
  struct Case {
    std::string args;
    std::vector<std::string> message;  // the first after "penumbra: error: ", the rest anywhere
  };
  const std::string solve = "solve " + scene.string() + " -o " + out.string() + quick;
  const std::string grid = "grid " + solved.string() + " -o " + out.string();
  const Case cases[] = {
      {solve + " --solver progressive",
       {"--solver: progressive refinement needs --transport dense (the hierarchical operator"}},
      {solve + " --transport dense --memory-limit 1e-9",
       {"--memory-limit: the dense transport of ",
        " GB; --transport hierarchical stores O(n log n)"}},
      {solve + " --memory-limit 1e-9",
       {"--memory-limit: the hierarchical transport of ",
        " GB; a coarser mesh (--max-edge) or a larger --link-tolerance (now 0.15) would take "
        "less"}},
      {grid + " --plane q=1 --spacing 0.5", {"--plane q=1: expected AXIS=VALUE"}},
      {grid + " --plane y=1m --spacing 0.5", {"--plane y=1m: '1m' is not a number"}},
      {grid + " --plane y=inf --spacing 0.5", {"--plane y=inf: non-finite coordinate"}},
      {grid + " --plane y=5 --spacing 0.5", {"--plane y=5: the plane lies outside the scene"}},
      {grid + " --face 7 --spacing 0.5", {"--face 7: no such face (the scene has faces 0 to 1"}},
      {grid + " --plane y=1 --spacing 1e-5", {"--spacing 1e-05: the grid would have "}},
      {"grid " + solved_flipped.string() + " -o " + out.string() + " --plane y=1 --spacing 0.5",
       {"--plane: no grid point lies inside the scene at spacing 0.5 m"}},
      {"reference " + scene.string() + " " + points.string() + " -o " + (out / "r.csv").string() +
           " --total --paths 17",
       {"--paths: the paths per point must be a positive multiple of 16"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const test::RunResult r = run(c.args, dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("penumbra: error: " + c.message[0], 0), 0u) << r.err;
    for (std::size_t k = 1; k < c.message.size(); ++k)
      EXPECT_NE(r.err.find(c.message[k]), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "left output behind";
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace penumbra
