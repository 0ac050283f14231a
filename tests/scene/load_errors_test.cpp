// Every bad input gives an InputError naming the file, the line (OBJ, MTL) or
// the value's path (JSON), and the rule broken. The cases are data: one small
// file each in tests/data/scenes/ and one line in bad_cases.txt.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "scene/scene.h"
#include "util/error.h"

namespace penumbra::scene {
namespace {

// A file of tests/data/scenes/ (found from the source tree, as CMake defines it).
std::string data_file(const std::string& name) {
  return std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/" + name;
}

struct BadCase {
  std::string file, where, rule;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<BadCase> read_bad_cases() {
  std::ifstream in(data_file("bad_cases.txt"));
  std::vector<BadCase> cases;
  for (std::string line; std::getline(in, line);) {
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    std::vector<std::string> columns;
    std::size_t start = 0;
    for (std::size_t bar; (bar = line.find(" | ", start)) != std::string::npos; start = bar + 3)
      columns.push_back(trim(line.substr(start, bar - start)));
    columns.push_back(trim(line.substr(start)));
    EXPECT_EQ(columns.size(), 3u) << "bad_cases.txt line: " << line;
    if (columns.size() == 3) cases.push_back({columns[0], columns[1], columns[2]});
  }
  return cases;
}

// The message of the InputError that loading `path` throws, or "" if none.
std::string load_error(const std::string& path) {
  try {
    load_scene(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneLoadErrors, EachBadCaseNamesFileLocationAndRule) {
  const std::vector<BadCase> cases = read_bad_cases();
  ASSERT_GE(cases.size(), 30u);
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string message = load_error(data_file(c.file));
    ASSERT_FALSE(message.empty()) << c.file << " loaded without an error";
    // The location is the full path of the file it names (the scene, or the
    // MTL or OBJ it refers to), then ":line" or ": key.path", then ": ".
    const std::string where = std::string(PENUMBRA_SOURCE_DIR) + "/tests/data/scenes/" + c.where;
    EXPECT_NE(message.find(where + ": "), std::string::npos)
        << "message: " << message << "\nexpected location: " << where;
    EXPECT_NE(message.find(c.rule), std::string::npos)
        << "message: " << message << "\nexpected rule: " << c.rule;
  }
}

TEST(SceneLoadErrors, EveryBadFileHasACase) {
  std::set<std::string> listed;
  for (const BadCase& c : read_bad_cases()) listed.insert(c.file);
  for (const auto& entry : std::filesystem::directory_iterator(data_file(""))) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    if (name.rfind("bad_", 0) == 0 && ext != ".mtl" && name != "bad_cases.txt") {
      EXPECT_TRUE(listed.count(name)) << name << " is missing from bad_cases.txt";
    }
  }
}

// Nested 200,000 deep (an object in an earlier key) and 1,000,000 deep (an
// array): the parsed value's copy and destruction recurse once per level, so
// these overflowed the stack (SIGSEGV). Refused before parsing, naming the
// file and the line where the limit is passed.
TEST(SceneLoadErrors, DeeplyNestedJsonIsRefusedNotACrash) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) /
                                    ("penumbra_deep_json_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto nested = [](const std::string& open, const std::string& inner, const std::string& close, int d) {
    std::string t;
    for (int i = 0; i < d; ++i) t += open;
    t += inner;
    for (int i = 0; i < d; ++i) t += close;
    return t;
  };
  const std::pair<std::string, std::string> files[] = {
      {"deep_object.json", "{\"x\": " + nested("{\"a\":", "1", "}", 200000) + ", \"polygons\": []}"},
      {"deep_array.json", "{\"materials\":\n " + nested("[", "", "]", 1000000) + ", \"polygons\": []}"}};
  for (const auto& [name, text] : files) {
    const std::string path = (dir / name).string();
    std::ofstream(path) << text;
    const std::string message = load_error(path);
    EXPECT_NE(message.find("nested deeper than 64 levels"), std::string::npos) << message.substr(0, 200);
    // Both open their 65th level on the first or second line.
    EXPECT_TRUE(message.rfind(path + ":1: ", 0) == 0 || message.rfind(path + ":2: ", 0) == 0)
        << message.substr(0, 200);
  }
  // A bracket inside a string is not nesting: 100 of them load (and fail
  // later, on the missing polygons, not on depth).
  const std::string path = (dir / "brackets_in_string.json").string();
  std::ofstream(path) << "{\"x\": \"" << std::string(100, '[') << "\\\"\"}";
  EXPECT_EQ(load_error(path).find("nested deeper"), std::string::npos) << load_error(path);
  std::filesystem::remove_all(dir);
}

TEST(SceneLoadErrors, MissingSceneFileNamesTheFile) {
  for (const char* name : {"does_not_exist.obj", "does_not_exist.json"}) {
    const std::string path = data_file(name);
    const std::string message = load_error(path);
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    EXPECT_NE(message.find("cannot open file"), std::string::npos) << message;
  }
}

TEST(SceneLoadErrors, DirectoryIsNotAScene) {
  // A folder named like a scene file.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("penumbra_scene_test_dir-" + std::to_string(::getpid()) + ".obj");
  std::filesystem::create_directories(dir);
  const std::string message = load_error(dir.string());
  std::filesystem::remove(dir);
  EXPECT_NE(message.find("cannot open file"), std::string::npos) << message;
}

TEST(SceneLoadErrors, MessageNamesTheMaterialAndValue) {
  const std::string message = load_error(data_file("bad_reflectance.obj"));
  EXPECT_NE(message.find("'white'"), std::string::npos) << message;
  EXPECT_NE(message.find("(1.2, 0.5, 0.5)"), std::string::npos) << message;
}

TEST(SceneLoadErrors, NonFiniteObjVertexNamesTheValue) {
  EXPECT_NE(load_error(data_file("bad_nan.obj")).find("'nan'"), std::string::npos);
  EXPECT_NE(load_error(data_file("bad_overflow.obj")).find("'1e999'"), std::string::npos);
}

}  // namespace
}  // namespace penumbra::scene
