#include "app/camera_args.h"

#include "output/image.h"
#include "util/error.h"

namespace penumbra::app {

void CameraArgs::add(CLI::App* cmd) {
  cmd->add_option("--eye", eye, "camera position x y z")->expected(3);
  cmd->add_option("--look-at", look_at, "point the camera looks at")->expected(3);
  cmd->add_option("--up", up, "camera up direction")->expected(3);
  cmd->add_option("--fov", fov, "vertical field of view, degrees")->check(CLI::Range(1.0, 179.0));
}

std::optional<scene::Camera> CameraArgs::camera(const scene::Scene& s) const {
  if (eye.empty() && look_at.empty() && up.empty() && fov == 0) return std::nullopt;
  scene::Camera c = output::default_camera(s);
  if (!eye.empty()) c.eye = {eye[0], eye[1], eye[2]};
  if (!look_at.empty()) c.look_at = {look_at[0], look_at[1], look_at[2]};
  if (!up.empty()) c.up = {up[0], up[1], up[2]};
  if (fov > 0) c.fov_degrees = fov;
  scene::check_coordinates(c.eye, "--eye", "camera eye");
  scene::check_coordinates(c.look_at, "--look-at", "camera look-at point");
  scene::check_coordinates(c.up, "--up", "camera up direction");
  if (length(c.look_at - c.eye) == 0) throw InputError("--eye/--look-at", "camera has no direction");
  if (length(cross(c.look_at - c.eye, c.up)) == 0)
    throw InputError("--up", "up direction is parallel to the view direction");
  return c;
}

}  // namespace penumbra::app
