// What the parsers' entry points share (docs/testing.md, "Parser targets").
//
// Each entry point, LLVMFuzzerTestOneInput, hands the bytes of one input to
// the loader the command line uses, through files in a folder of its own,
// and requires one of two outcomes: a value that keeps the loader's contract
// (checked here with PENUMBRA_CHECK, which aborts), or penumbra::InputError,
// which the command line turns into exit 2. Anything else is a defect: an
// exception of another type aborts below with its type and message; a crash,
// a sanitizer report or a hang is seen by libFuzzer (the clang build) or by
// the replay (replay.cpp, the GCC build, run by CTest).
#pragma once

#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <string_view>
#include <typeinfo>

#include "scene/scene.h"
#include "util/check.h"
#include "util/error.h"

namespace penumbra::parsers {

// One input may hold several files (an OBJ and its MTL, a glTF and its
// buffer), each after a line of its own holding only this.
constexpr std::string_view kFileSeparator = "\n%%\n";

// A folder under $TMPDIR (or /tmp) for the files of one input, removed when
// the process ends normally. PENUMBRA_PARSER_FOLDER names it instead
// (created if missing): the loaders read the path and put it in their
// messages, so that a random name changes the comparisons libFuzzer
// learns from, and with them the inputs; tests/parsers/short_runs.sh sets
// a fixed one, relative to the source tree, so that its runs make the same
// inputs every time and in every clone.
class InputFolder {
 public:
  InputFolder() {
    const char* fixed = std::getenv("PENUMBRA_PARSER_FOLDER");
    if (fixed && *fixed) {
      folder = fixed;
      std::filesystem::create_directories(folder);
      return;
    }
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/penumbra-parser-XXXXXX";
    PENUMBRA_CHECK(mkdtemp(pattern.data()) != nullptr);
    folder = pattern;
  }
  ~InputFolder() {
    std::error_code ec;
    std::filesystem::remove_all(folder, ec);
  }
  InputFolder(const InputFolder&) = delete;
  InputFolder& operator=(const InputFolder&) = delete;

  // Empties the folder and writes the input's parts (split at the first
  // names.size() - 1 separators) to the files `names`, in order; a name
  // without a part is not written. Returns the path of the first file.
  std::filesystem::path write(const std::uint8_t* data, std::size_t size,
                              std::initializer_list<const char*> names) const {
    for (const auto& entry : std::filesystem::directory_iterator(folder))
      std::filesystem::remove_all(entry.path());
    std::string_view rest(reinterpret_cast<const char*>(data), size);
    std::size_t k = 0;
    for (const char* name : names) {
      const bool last = ++k == names.size();
      const std::size_t end = last ? std::string_view::npos : rest.find(kFileSeparator);
      std::ofstream(folder / name, std::ios::binary) << rest.substr(0, end);
      if (end == std::string_view::npos) break;
      rest.remove_prefix(end + kFileSeparator.size());
    }
    return folder / *names.begin();
  }

 private:
  std::filesystem::path folder;
};

// Runs load() and check(its value); an InputError is the other accepted
// outcome. Returns 0, as libFuzzer requires.
template <typename Load, typename Check>
int expect_value_or_input_error(Load load, Check check) {
  try {
    check(load());
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parser threw %s, not penumbra::InputError: %s\n", typeid(e).name(),
                 e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "parser threw something that is not a std::exception\n");
    std::abort();
  }
  return 0;
}

inline bool finite_within_limit(const Vec3& p) {
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(p[c]) || std::abs(p[c]) > scene::kMaxCoordinate) return false;
  return true;
}

// The contract of scene::load_scene (scene.h, docs/scene-format.md,
// "Validation"): some polygon and some light; materials in range; every
// face with at least 3 vertices within the coordinate limit, a unit normal,
// a positive area, its frame coordinates and its exact triangulation (a
// simple polygon of n vertices has n - 2 triangles).
inline void check_scene(const scene::Scene& s) {
  PENUMBRA_CHECK(!s.faces.empty());
  PENUMBRA_CHECK(s.has_light());
  for (const scene::Material& m : s.materials)
    for (int c = 0; c < 3; ++c) {
      PENUMBRA_CHECK(m.reflectance[c] >= 0 && m.reflectance[c] <= 1);
      PENUMBRA_CHECK(std::isfinite(m.exitance[c]) && m.exitance[c] >= 0);
    }
  for (const scene::Face& f : s.faces) {
    PENUMBRA_CHECK(f.material >= 0 && std::size_t(f.material) < s.materials.size());
    PENUMBRA_CHECK(f.object >= 0 && std::size_t(f.object) < s.object_names.size());
    PENUMBRA_CHECK(!f.source.empty());
    PENUMBRA_CHECK_GE(f.vertices.size(), 3u);
    for (const Vec3& v : f.vertices) PENUMBRA_CHECK(finite_within_limit(v));
    // normalize() of a finite non-zero vector: 1 to a few ulps.
    PENUMBRA_CHECK_LE(std::abs(length(f.normal) - 1), 1e-12);
    PENUMBRA_CHECK(std::isfinite(f.area) && f.area > 0);
    PENUMBRA_CHECK_EQ(f.local.size(), f.vertices.size());
    PENUMBRA_CHECK_EQ(f.triangles.size(), f.vertices.size() - 2);
    for (const auto& t : f.triangles)
      for (int i : t) PENUMBRA_CHECK(i >= 0 && std::size_t(i) < f.vertices.size());
  }
  for (const scene::PointLight& l : s.point_lights) {
    PENUMBRA_CHECK(finite_within_limit(l.position));
    for (int c = 0; c < 3; ++c)
      PENUMBRA_CHECK(std::isfinite(l.intensity[c]) && l.intensity[c] >= 0);
  }
  if (s.camera) {
    PENUMBRA_CHECK(finite_within_limit(s.camera->eye));
    PENUMBRA_CHECK(finite_within_limit(s.camera->look_at));
    PENUMBRA_CHECK(s.camera->fov_degrees > 0 && s.camera->fov_degrees < 180);
  }
}

}  // namespace penumbra::parsers
