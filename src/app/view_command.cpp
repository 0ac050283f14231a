// penumbra view OUT -o PAGE.html: one self-contained page that shows a
// solution in a browser.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/camera_args.h"
#include "app/commands.h"
#include "app/scene_input.h"
#include "output/solution_io.h"
#include "output/solve_folder.h"
#include "output/viewer.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct ViewCommand {
  std::string out_dir, viewer_path;
  output::ViewerOptions vo;
  CameraArgs view_cam;
};

void run(ViewCommand& c) {
  pipeline::Solution s = output::read_solution(fs::path(c.out_dir) / "solution.json");
  scene::Scene scene = with_warnings(output::load_solution_scene(s));
  c.vo.camera = c.view_cam.camera(scene);
  output::write_viewer(c.viewer_path, scene, s, c.vo);
  std::fprintf(stderr, "penumbra: %zu elements, %zu critical segments; wrote %s\n",
               s.mesh.elements.size(), s.critical.size(), c.viewer_path.c_str());
}

}  // namespace

Command add_view_command(CLI::App& app) {
  auto c = std::make_shared<ViewCommand>();
  auto* view_cmd = app.add_subcommand("view", "one self-contained HTML page that shows a solution in a browser");
  view_cmd->add_option("out", c->out_dir, "solved output folder")->required();
  view_cmd->add_option("-o,--output", c->viewer_path, "HTML file to write")->required();
  view_cmd->add_option("--exposure", c->vo.exposure, "multiplier on W/m^2 at 0 EV (default: automatic, as image.png)")->check(CLI::PositiveNumber);
  c->view_cam.add(view_cmd);
  return {view_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
