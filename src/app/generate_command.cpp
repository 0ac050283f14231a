// penumbra generate OUT.json --faces N: a furnished office interior of about
// N faces (docs/scene-format.md).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "app/commands.h"
#include "scene/generate.h"
#include "util/error.h"

namespace fs = std::filesystem;

namespace penumbra::app {

namespace {

struct GenerateCommand {
  std::string generate_out, generate_format = "obj";
  std::size_t generate_faces = 0;
  std::uint64_t generate_seed = 1;
};

void run(const GenerateCommand& c) {
  const auto& generate_out = c.generate_out;
  auto start = std::chrono::steady_clock::now();
  if (fs::path(generate_out).extension() != ".json")
    throw InputError(generate_out, "the generated scene is a JSON file: name it OUT.json");
  scene::GenerateOptions go;
  go.faces = c.generate_faces;
  go.seed = c.generate_seed;
  go.format = c.generate_format == "inline" ? scene::GeneratedFormat::kInline
                                            : scene::GeneratedFormat::kObj;
  scene::GenerateStats gs = scene::write_generated_interior(generate_out, go);
  std::fprintf(stderr,
               "penumbra: %zu faces: %d x %d rooms, %zu doors, %zu windows, %zu luminaires, "
               "%zu desks, %zu chairs, %zu laptops, %zu bookcases, %zu books, %zu boards, "
               "a sun; %.2f s; wrote %s\n",
               gs.faces, gs.rooms_x, gs.rooms_z, gs.doors, gs.windows, gs.luminaires, gs.desks,
               gs.chairs, gs.laptops, gs.bookcases, gs.books, gs.boards,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
               generate_out.c_str());
}

}  // namespace

Command add_generate_command(CLI::App& app) {
  auto c = std::make_shared<GenerateCommand>();
  auto* generate_cmd = app.add_subcommand(
      "generate", "write a furnished office interior of about N faces (docs/scene-format.md)");
  generate_cmd->add_option("out", c->generate_out, "scene file to write (.json)")->required();
  generate_cmd->add_option("--faces", c->generate_faces, "face count of the loaded scene, within a few faces")
      ->required()
      ->check(CLI::Range(scene::kMinGeneratedFaces, scene::kMaxGeneratedFaces));
  generate_cmd->add_option("--seed", c->generate_seed, "random seed (same faces and seed: same bytes)");
  generate_cmd->add_option("--format", c->generate_format,
                           "obj: polygons in OUT.obj (+ OUT.mtl) beside OUT.json; inline: in OUT.json")
      ->check(CLI::IsMember({"obj", "inline"}));
  return {generate_cmd, [c] { run(*c); }};
}

}  // namespace penumbra::app
