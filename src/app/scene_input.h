// The scene a command reads, with the loader's warnings printed to stderr.
#pragma once

#include <string>

#include "scene/scene.h"

namespace penumbra::app {

// Prints each of s.warnings as "penumbra: warning: ..." and returns s.
scene::Scene with_warnings(scene::Scene s);

// scene::load_scene(path) with its warnings printed.
scene::Scene load(const std::string& path);

}  // namespace penumbra::app
