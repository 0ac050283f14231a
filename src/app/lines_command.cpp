// penumbra lines SCENE -o OUT: the critical curves as lines.json and one SVG
// per face, over the discontinuity mesh they make.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.h"
#include "app/scene_input.h"
#include "discontinuity/critical.h"
#include "output/lines.h"
#include "pipeline/arguments.h"
#include "pipeline/pipeline.h"
#include "pipeline/secondary_sources.h"
#include "util/output_folder.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct LinesCommand {
  std::string scene_path, out_dir;
  pipeline::SolveArguments sa;  // max_edge and significance, with solve's defaults
  bool no_contact = false;
  bool no_eee = false;
  bool no_layers = false;
};

void run(const LinesCommand& c) {
  const auto& sa = c.sa;
  const auto& out_dir = c.out_dir;
  scene::Scene scene = load(c.scene_path);
  const double max_edge = sa.max_edge > 0 ? sa.max_edge : mesh::default_max_edge(scene);
  discontinuity::CriticalOptions co;
  co.significance = sa.significance;
  co.element_size = max_edge;
  co.contact = !c.no_contact;
  co.eee = !c.no_eee;
  discontinuity::CriticalStats cs;
  auto segments = pipeline::critical_segments_with_reflectors(scene, co, sa.secondary_sources, &cs, nullptr);
  mesh::Mesh m = pipeline::lit_discontinuity_mesh(scene, segments, max_edge, nullptr, !c.no_layers);
  {
    OutputFolder folder{fs::path(out_dir), "lines.json"};
    output::write_lines(folder.path(), scene, segments, m);
    folder.commit();
  }
  std::fprintf(stderr, "penumbra: %zu critical segments from %llu wedges; wrote %s\n",
               segments.size(), (unsigned long long)cs.wedges, out_dir.c_str());
}

}  // namespace

Command add_lines_command(CLI::App& app, int& threads) {
  auto c = std::make_shared<LinesCommand>();
  auto& sa = c->sa;
  auto* lines_cmd = app.add_subcommand("lines", "critical curves: lines.json and one SVG per face");
  lines_cmd->add_option("scene", c->scene_path, "scene file")->required();
  lines_cmd->add_option("-o,--out", c->out_dir, "output folder")->required();
  lines_cmd->add_option("--max-edge", sa.max_edge, "element size of the pictured mesh")->check(CLI::PositiveNumber);
  lines_cmd->add_option("--significance", sa.significance, "significance threshold")->check(CLI::Range(pipeline::kMinSignificance, pipeline::kMaxSignificance));
  lines_cmd->add_flag("--no-contact", c->no_contact, "no contact curves");
  lines_cmd->add_flag("--no-eee", c->no_eee, "no EEE curves");
  lines_cmd->add_flag("--no-layers", c->no_layers, "no layers across penumbra strips");
  lines_cmd->add_option("--secondary-sources", sa.secondary_sources, "also the VE and EV events of the K strongest reflectors (as solve)")->check(CLI::Range(0, pipeline::kMaxSecondarySources));
  lines_cmd->add_option("--threads", threads, "worker threads (0: all cores)");
  return {lines_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
