// penumbra grid OUT: illuminance on a work plane or a face as CSV, a
// false-colour PNG and E_min/E_avg/E_max/U0.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/scene_input.h"
#include "output/grid.h"
#include "output/image.h"
#include "output/solution_io.h"
#include "output/solve_folder.h"
#include "raytrace/ray_scene.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct GridCommand {
  std::string out_dir, grid_plane, grid_dir;
  output::GridOptions grid_options;
};

void run(GridCommand& c) {
  auto& grid_options = c.grid_options;
  const auto& grid_plane = c.grid_plane;
  const auto& out_dir = c.out_dir;
  auto start = std::chrono::steady_clock::now();
  if (grid_plane.empty() && grid_options.face < 0)
    throw InputError("grid", "give the work plane (--plane y=0.75) or a face (--face N)");
  if (!(grid_options.spacing > 0))
    throw InputError("--spacing", "must be a positive number of metres (got " +
                                      std::to_string(grid_options.spacing) + ")");
  if (!grid_plane.empty()) {
    output::GridOptions plane = output::parse_plane(grid_plane);
    grid_options.axis = plane.axis;
    grid_options.value = plane.value;
    grid_options.sign = plane.sign;
  }
  fs::path out(out_dir);
  if (!fs::is_directory(out))
    throw InputError(out_dir, "no such folder (expected a solved output folder, see `penumbra solve`)");
  pipeline::Solution s = output::read_solution(out / "solution.json");
  scene::Scene scene = with_warnings(output::load_solution_scene(s));
  output::IlluminanceGrid grid;
  {
    raytrace::RayScene rays(scene);
    grid = output::layout_grid(scene, rays, grid_options);
  }
  output::measure_grid(scene, s, grid);
  const output::GridSummary summary = output::summarize(grid);
  const output::Image picture = output::grid_image(grid, summary);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string json = output::grid_json(grid, summary, fs::absolute(out).string(),
                                             s.scene_path, seconds);
  // Everything is computed before the first file is written.
  fs::path dir = c.grid_dir.empty() ? out : fs::path(c.grid_dir);
  fs::create_directories(dir);
  write_bytes_atomically(dir / "grid.csv", output::grid_csv(grid));
  output::write_png(dir / "grid.png", picture);
  write_bytes_atomically(dir / "grid.json", json);
  std::cout << output::grid_table(grid, summary);
  std::fprintf(stderr, "penumbra: %zu grid points, %.2f s; wrote %s\n", summary.points, seconds,
               dir.string().c_str());
}

}  // namespace

Command add_grid_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<GridCommand>();
  auto& grid_options = c->grid_options;
  auto* grid_cmd = app.add_subcommand(
      "grid", "illuminance on a work plane or a face: CSV, false-colour PNG, E_min/E_avg/E_max/U0");
  grid_cmd->add_option("out", c->out_dir, "solved output folder")->required();
  auto* plane_opt = grid_cmd->add_option(
      "--plane", c->grid_plane, "work plane AXIS=VALUE facing +AXIS (y=0.75) or -AXIS=VALUE facing -AXIS");
  auto* face_opt = grid_cmd->add_option("--face", grid_options.face,
                                        "a face of the scene (index in the scene's face order)")
                       ->check(CLI::NonNegativeNumber);
  plane_opt->excludes(face_opt);
  grid_cmd->add_option("--spacing", grid_options.spacing, "metres between grid points")->required();
  grid_cmd->add_option("--scale-max", grid_options.scale_max,
                       "top of the picture's scale in lux (default: E_max, rounded up)")
      ->check(CLI::PositiveNumber);
  grid_cmd->add_option("-o,--output", c->grid_dir, "folder to write grid.csv, grid.png, grid.json (default: OUT)");
  grid_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  return {grid_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
