// The camera options of `penumbra render` and `penumbra view`: --eye,
// --look-at, --up and --fov over the scene's default camera.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <vector>

#include "scene/scene.h"

namespace penumbra::app {

struct CameraArgs {
  std::vector<double> eye, look_at, up;
  double fov = 0;
  void add(CLI::App* cmd);
  // None given: nullopt (the caller's default camera). Otherwise
  // output::default_camera(s) with the given ones replaced; throws InputError
  // naming the option for a non-finite coordinate or a degenerate view.
  std::optional<scene::Camera> camera(const scene::Scene& s) const;
};

}  // namespace penumbra::app
