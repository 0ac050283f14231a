// penumbra error OUT --reference exact|REF: the L2 error of a solution's
// reflected radiosity against the exact direct light or another solution.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/scene_input.h"
#include "output/error.h"
#include "output/solution_io.h"
#include "output/solve_folder.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct ErrorCommand {
  std::string out_dir, reference_arg, error_json;
  int error_level = output::kDefaultErrorLevel;
};

void run(const ErrorCommand& c) {
  const auto& out_dir = c.out_dir;
  const auto& reference_arg = c.reference_arg;
  auto start = std::chrono::steady_clock::now();
  fs::path out(out_dir);
  if (!fs::is_directory(out))
    throw InputError(out_dir, "no such folder (expected a solved output folder, see `penumbra solve`)");
  fs::path solution_file = out / "solution.json";
  pipeline::Solution s = output::read_solution(solution_file);
  scene::Scene scene = with_warnings(output::load_solution_scene(s));
  output::L2Options lo;
  lo.level = c.error_level;
  output::ErrorReport report;
  report.solution = fs::absolute(out).string();
  report.scene = s.scene_path;
  report.elements = s.mesh.elements.size();
  report.dofs = output::read_stats_dofs(out);
  if (reference_arg == "exact") {
    report.reference = "exact";
    report.l2 = output::error_against_exact(scene, s, lo, solution_file.string());
  } else {
    fs::path ref_dir(reference_arg);
    if (!fs::is_directory(ref_dir))
      throw InputError(reference_arg, "no such folder (--reference is exact or a solved output folder)");
    fs::path ref_file = ref_dir / "solution.json";
    pipeline::Solution ref = output::read_solution(ref_file);
    report.reference = fs::absolute(ref_dir).string();
    report.reference_elements = ref.mesh.elements.size();
    report.reference_dofs = output::read_stats_dofs(ref_dir);
    bool on_reference_mesh = false;
    report.l2 = output::error_between(scene, s, ref, lo, solution_file.string(),
                                      ref_file.string(), &on_reference_mesh);
    report.quadrature_mesh = on_reference_mesh ? "reference" : "solution";
  }
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fs::path json_path = c.error_json.empty() ? out / "error.json" : fs::path(c.error_json);
  output::write_error_json(json_path, report);
  const auto& l2 = report.l2;
  std::fprintf(stderr,
               "penumbra: L2 error of B - E against %s: %.4g%% (r %.4g%%, g %.4g%%, b %.4g%%), "
               "absolute %.4g W/m^2, over %.4g m^2, level %d, %llu points, %.2f s; wrote %s\n",
               reference_arg == "exact" ? "exact direct light" : report.reference.c_str(),
               100 * l2.summary_relative, 100 * l2.relative[0], 100 * l2.relative[1],
               100 * l2.relative[2], l2.summary_absolute, l2.area, l2.level,
               (unsigned long long)l2.points, report.seconds, json_path.string().c_str());
}

}  // namespace

Command add_error_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<ErrorCommand>();
  auto* error_cmd = app.add_subcommand(
      "error", "L2 error of a solution's reflected radiosity B - E against a reference");
  error_cmd->add_option("out", c->out_dir, "solved output folder")->required();
  error_cmd->add_option("--reference", c->reference_arg,
                        "exact (back-projection, direct-only solutions) or another solved "
                        "folder of the same scene")->required();
  error_cmd->add_option("--level", c->error_level, "quadrature: each element split into 4^L sub-triangles")
      ->check(CLI::Range(0, output::kMaxErrorLevel));
  error_cmd->add_option("-o,--output", c->error_json, "JSON to write (default: OUT/error.json)");
  error_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  return {error_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
