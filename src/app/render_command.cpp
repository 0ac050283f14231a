// penumbra render OUT -o IMAGE: a picture of a solution, PNG or OpenEXR.
#include <cctype>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include "app/camera_args.h"
#include "app/commands.h"
#include "app/scene_input.h"
#include "output/image.h"
#include "output/solution_io.h"
#include "output/solve_folder.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct RenderCommand {
  std::string out_dir, image_path, overlay, false_colour;
  output::RenderOptions ro;
  CameraArgs cam;
};

bool is_exr(const fs::path& path) {
  std::string e = path.extension().string();
  for (char& c : e) c = char(std::tolower((unsigned char)c));
  return e == ".exr";
}

void run(RenderCommand& c) {
  auto& ro = c.ro;
  const auto& image_path = c.image_path;
  pipeline::Solution s = output::read_solution(fs::path(c.out_dir) / "solution.json");
  scene::Scene scene = with_warnings(output::load_solution_scene(s));
  std::stringstream ss(c.overlay);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "mesh") ro.overlay_mesh = true;
    else if (item == "critical") ro.overlay_critical = true;
    else if (!item.empty()) throw InputError("--overlay", "unknown overlay '" + item + "' (mesh, critical)");
  }
  ro.camera = c.cam.camera(scene);
  if (c.false_colour == "luminance") ro.false_colour = output::FalseColour::kLuminance;
  if (c.false_colour == "illuminance") ro.false_colour = output::FalseColour::kIlluminance;
  if (ro.scale_max > 0 && ro.false_colour == output::FalseColour::kNone)
    throw InputError("--scale-max", "needs --false-colour luminance|illuminance");
  if (is_exr(image_path) && ro.false_colour != output::FalseColour::kNone)
    throw InputError("--false-colour", "an OpenEXR image holds the radiosity in W/m^2; "
                                       "false colour is written as PNG only");
  output::Image image = output::render_solution(scene, s, ro);
  if (is_exr(image_path))
    output::write_exr(image_path, image);
  else
    output::write_png(image_path, image);
}

}  // namespace

Command add_render_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<RenderCommand>();
  auto& ro = c->ro;
  auto* render_cmd = app.add_subcommand("render", "picture of a solution");
  render_cmd->add_option("out", c->out_dir, "solved output folder")->required();
  render_cmd->add_option("-o,--output", c->image_path, "image to write: PNG, or OpenEXR (linear W/m^2) if it ends in .exr")->required();
  render_cmd->add_option("--width", ro.width)->check(CLI::Range(1, 16384));
  render_cmd->add_option("--height", ro.height)->check(CLI::Range(1, 16384));
  render_cmd->add_option("--spp-side", ro.samples_per_side, "stratified samples per pixel side")->check(CLI::Range(1, 16));
  render_cmd->add_option("--exposure", ro.exposure, "multiplier on W/m^2 (default: automatic)")->check(CLI::NonNegativeNumber);
  render_cmd->add_option("--overlay", c->overlay, "comma list: mesh,critical");
  render_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  render_cmd->add_option("--false-colour", c->false_colour,
                         "luminance (cd/m^2) or illuminance (lux), with a legend")
      ->check(CLI::IsMember({"luminance", "illuminance"}));
  render_cmd->add_option("--scale-max", ro.scale_max,
                         "top of the false-colour scale (default: 99th percentile, rounded up)")
      ->check(CLI::PositiveNumber);
  c->cam.add(render_cmd);
  return {render_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
