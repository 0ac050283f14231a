#include "app/scene_input.h"

#include <cstdio>

namespace penumbra::app {

scene::Scene with_warnings(scene::Scene s) {
  for (const auto& w : s.warnings) std::fprintf(stderr, "penumbra: warning: %s\n", w.c_str());
  return s;
}

scene::Scene load(const std::string& path) { return with_warnings(scene::load_scene(path)); }

}  // namespace penumbra::app
