// penumbra probe OUT POINTS: a solution's radiosity and irradiance at points;
// penumbra reference SCENE POINTS: the exact direct light there, or with
// --total the path-traced total light.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/scene_input.h"
#include "output/path_reference.h"
#include "output/probe.h"
#include "output/solution_io.h"
#include "output/solve_folder.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct ProbeCommand {
  std::string out_dir, points_path, csv_out;
  bool photometric = false;
};

struct ReferenceCommand {
  std::string scene_path, points_path, csv_out;
  bool photometric = false;
  bool total = false;
  output::PathReferenceOptions path_options;
};

void warn_off_faces(const std::vector<output::ProbeResult>& rows, const std::string& points_path) {
  for (const auto& r : rows)
    if (r.face < 0)
      std::fprintf(stderr, "penumbra: warning: %s:%d: point is on no face\n",
                   points_path.c_str(), r.point.line);
}

void write_rows(const std::vector<output::ProbeResult>& rows, const std::string& csv_out,
                bool photometric) {
  if (csv_out.empty())
    std::cout << output::probe_csv(rows, photometric);
  else
    output::write_probe_csv(csv_out, rows, photometric);
}

void run(const ProbeCommand& c) {
  pipeline::Solution s = output::read_solution(fs::path(c.out_dir) / "solution.json");
  scene::Scene scene = with_warnings(output::load_solution_scene(s));
  auto points = output::read_probe_points(c.points_path);
  std::vector<output::ProbeResult> rows = output::probe(scene, s, points);
  warn_off_faces(rows, c.points_path);
  write_rows(rows, c.csv_out, c.photometric);
}

void run_total(const ReferenceCommand& c) {
  const auto& path_options = c.path_options;
  const auto& points_path = c.points_path;
  auto start = std::chrono::steady_clock::now();
  scene::Scene scene = load(c.scene_path);
  auto points = output::read_probe_points(points_path);
  double cap = output::depth_cap_bias_factor(scene);
  if (std::isinf(cap))
    std::fprintf(stderr,
                 "penumbra: warning: reflectance 1: paths end only at the depth cap of %d "
                 "vertices, which may leave out light without bound where such faces "
                 "enclose each other (docs/architecture.md, path-traced reference)\n",
                 output::kMaxPathHits);
  else if (cap > 1e-6)
    std::fprintf(stderr,
                 "penumbra: warning: reflectances near 1: the depth cap of %d vertices may "
                 "leave out up to %.2g times the largest direct irradiance "
                 "(docs/architecture.md, path-traced reference)\n",
                 output::kMaxPathHits, cap);
  auto rows = output::path_reference(scene, points, path_options);
  std::size_t on_faces = 0;
  std::uint64_t hits = 0;
  for (const auto& r : rows) {
    if (r.total.face < 0)
      std::fprintf(stderr, "penumbra: warning: %s:%d: point is on no face\n",
                   points_path.c_str(), r.total.point.line);
    else
      ++on_faces;
    hits += r.hits;
  }
  if (c.csv_out.empty())
    std::cout << output::path_reference_csv(rows);
  else
    output::write_path_reference_csv(c.csv_out, rows);
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double total_paths = double(on_faces) * path_options.paths;
  std::fprintf(stderr,
               "penumbra: total light at %zu points, %d paths each, %.2f vertices per path, "
               "RMS relative standard error of H %.3g%%, %.2f s\n",
               on_faces, path_options.paths, total_paths > 0 ? double(hits) / total_paths : 0.0,
               100 * output::rms_relative_se(rows), seconds);
}

void run(const ReferenceCommand& c) {
  if (c.total) return run_total(c);
  scene::Scene scene = load(c.scene_path);
  auto points = output::read_probe_points(c.points_path);
  std::vector<output::ProbeResult> rows = output::reference(scene, points);
  warn_off_faces(rows, c.points_path);
  write_rows(rows, c.csv_out, c.photometric);
}

}  // namespace

Command add_probe_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<ProbeCommand>();
  auto* probe_cmd = app.add_subcommand("probe", "radiosity and irradiance of a solution at points");
  probe_cmd->add_option("out", c->out_dir, "solved output folder")->required();
  probe_cmd->add_option("points", c->points_path, "CSV with header x,y,z,nx,ny,nz")->required();
  probe_cmd->add_option("-o,--output", c->csv_out, "write the CSV here (default: stdout)");
  probe_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  probe_cmd->add_flag("--photometric", c->photometric,
                      "add the columns illuminance_lux (of H) and luminance_cd_m2 (of B), docs/usage.md");
  return {probe_cmd, [c] { run(*c); }};
}

Command add_reference_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<ReferenceCommand>();
  auto* ref_cmd = app.add_subcommand(
      "reference", "exact direct light at points (back-projection); --total: path-traced total light");
  ref_cmd->add_option("scene", c->scene_path, "scene file")->required();
  ref_cmd->add_option("points", c->points_path, "CSV with header x,y,z,nx,ny,nz")->required();
  ref_cmd->add_option("-o,--output", c->csv_out, "write the CSV here (default: stdout)");
  ref_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  auto* total_flag = ref_cmd->add_flag(
      "--total", c->total, "total light: exact direct plus path-traced interreflection, with standard errors");
  ref_cmd->add_option("--paths", c->path_options.paths, "paths per point (--total; a multiple of 16: 16 stratified batches)")
      ->check(CLI::Range(2, 1 << 30))->needs(total_flag);
  ref_cmd->add_option("--seed", c->path_options.seed, "random seed of the paths (--total)")->needs(total_flag);
  ref_cmd->add_flag("--photometric", c->photometric,
                    "add the columns illuminance_lux and luminance_cd_m2 (not with --total)")
      ->excludes(total_flag);
  return {ref_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
