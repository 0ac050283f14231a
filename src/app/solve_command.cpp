// penumbra solve SCENE -o OUT: mesh, solve and write the solve folder.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/scene_input.h"
#include "output/solve_folder.h"
#include "pipeline/arguments.h"
#include "pipeline/pipeline.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct SolveCommand {
  std::string scene_path, out_dir;
  // The defaults are SolveArguments' (pipeline/arguments.h), which the Python
  // module shares.
  pipeline::SolveArguments sa;
  bool no_image = false;
  bool no_contact = false;
  bool no_eee = false;
  bool no_layers = false;
  bool no_mean_correction = false;
  bool no_receiver_groups = false;
};

void run(SolveCommand& c, int threads) {
  auto& sa = c.sa;
  scene::Scene scene = load(c.scene_path);
  sa.contact = !c.no_contact;
  sa.eee = !c.no_eee;
  sa.layers = !c.no_layers;
  sa.mean_correction = !c.no_mean_correction;
  sa.receiver_groups = !c.no_receiver_groups;
  sa.threads = threads;
  pipeline::Solution s = pipeline::run(scene, pipeline::run_options(sa));
  // Everything is computed before the first file is written.
  fs::path out(c.out_dir);
  output::write_solve_folder(out, scene, s, !c.no_image);
  std::fprintf(stderr,
               "penumbra: %zu faces, %zu elements, %d %s iterations (residual %.2g), "
               "%.2f s; wrote %s\n",
               scene.faces.size(), s.mesh.elements.size(), s.iterations,
               sa.solver.c_str(), s.residual, s.seconds.total, out.string().c_str());
  if (!s.converged) {
    std::fprintf(stderr, "penumbra: warning: the solver did not reach the tolerance\n");
  }
}

}  // namespace

Command add_solve_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<SolveCommand>();
  auto& sa = c->sa;
  auto* solve_cmd = app.add_subcommand("solve", "mesh, solve and write OUT/");
  solve_cmd->add_option("scene", c->scene_path, "scene file (.obj, .json, .gltf or .glb)")->required();
  solve_cmd->add_option("-o,--out", c->out_dir, "output folder")->required();
  solve_cmd->add_option("--mesh", sa.mesh, "discontinuity (default) or uniform")->check(CLI::IsMember({"uniform", "discontinuity"}));
  solve_cmd->add_option("--significance", sa.significance, "drop (emitter, occluder) pairs whose largest effect is below this fraction (docs/significance.md)")->check(CLI::Range(pipeline::kMinSignificance, pipeline::kMaxSignificance));
  solve_cmd->add_flag("--no-contact", c->no_contact, "no contact curves where faces touch or cross (docs/contact-curves.md)");
  solve_cmd->add_flag("--no-eee", c->no_eee, "no EEE curves (an emitter edge and two skew occluder edges): faster on cluttered scenes");
  solve_cmd->add_flag("--no-layers", c->no_layers, "no layers across penumbra strips (docs/architecture.md, the discontinuity mesh)");
  solve_cmd->add_option("--basis", sa.basis, "quadratic (default), linear, constant or gouraud")->check(CLI::IsMember({"constant", "gouraud", "linear", "quadratic"}));
  solve_cmd->add_option("--secondary-sources", sa.secondary_sources, "also the VE and EV events of the K faces reflecting the most first-bounce light (docs/architecture.md, secondary sources)")->check(CLI::Range(0, pipeline::kMaxSecondarySources));
  solve_cmd->add_flag("--no-mean-correction", c->no_mean_correction, "linear elements: gather the plain P1 chord, without the curvature it misses (docs/architecture.md, linear elements)");
  solve_cmd->add_option("--max-edge", sa.max_edge, "largest element edge, metres (default: scene diagonal / 16)")->check(CLI::PositiveNumber);
  solve_cmd->add_flag("--direct-only", sa.direct_only, "first bounce only: B = E + rho H_direct");
  solve_cmd->add_option("--direct", sa.direct, "direct light: sampled|exact")->check(CLI::IsMember({"sampled", "exact"}));
  solve_cmd->add_option("--direct-samples", sa.direct_samples, "shadow rays per emitter triangle (sampled direct)")->check(CLI::PositiveNumber);
  solve_cmd->add_option("--visibility-samples", sa.visibility_samples, "shadow rays per element pair (0: adaptive)")->check(CLI::NonNegativeNumber);
  solve_cmd->add_option("--transport", sa.transport, "interreflection: hierarchical (default) or dense (the n x n matrix)")->check(CLI::IsMember({"hierarchical", "dense"}));
  solve_cmd->add_option("--indirect-mesh", sa.indirect_mesh, "metres: solve the interreflection on a mesh of constant elements at most this size (down to a quarter of it next to the surfaces a face looks at), then gather it once at this mesh's points with their exact direct light (two passes; docs/architecture.md)")->check(CLI::NonNegativeNumber);
  solve_cmd->add_flag("--no-receiver-groups", c->no_receiver_groups, "hierarchical: every collocation point walks the hierarchy alone (the baseline of receiver groups; docs/architecture.md)");
  solve_cmd->add_option("--gather-accuracy", sa.gather_accuracy, "two passes: gather at fewer points and interpolate, each gather trusted within this fraction of the mean distance of what it sees (0: a gather at every point)")->check(CLI::Range(pipeline::kMinGatherAccuracy, pipeline::kMaxGatherAccuracy));
  solve_cmd->add_option("--link-tolerance", sa.link_tolerance, "hierarchical: largest node radius / distance for a link (smaller: more accurate, ~1/t^2 more links)")->check(CLI::Range(pipeline::kMinLinkTolerance, pipeline::kMaxLinkTolerance));
  solve_cmd->add_option("--memory-limit", sa.memory_limit, "refuse a transport estimated above this many GB (default: 3/4 of physical memory)")->check(CLI::PositiveNumber);
  solve_cmd->add_option("--solver", sa.solver, "sor|progressive")->check(CLI::IsMember({"sor", "progressive"}));
  solve_cmd->add_option("--relaxation", sa.relaxation, "SOR relaxation factor")->check(CLI::Range(pipeline::kMinRelaxation, pipeline::kMaxRelaxation));
  solve_cmd->add_option("--tolerance", sa.tolerance, "relative residual to stop at")->check(CLI::PositiveNumber);
  solve_cmd->add_option("--seed", sa.seed, "random seed for visibility sampling");
  solve_cmd->add_flag("--no-image", c->no_image, "do not render OUT/image.png and OUT/image.exr");
  solve_cmd->add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);

  return {solve_cmd, [c, &threads] { run(*c, threads); }};
}

}  // namespace penumbra::app
