// What `penumbra solve` writes into its output folder, and the scene a solved
// folder is read back with, shared by the command line and the Python module.
#pragma once

#include <filesystem>

#include "output/image.h"
#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

// Writes solution.json, radiosity.ply, radiosity.glb, with `image` also
// image.png and image.exr (512 x 512 from the scene's camera), and
// stats.json, as one folder that replaces `out` whole (util/output_folder.h:
// InputError if `out` holds other files; std::runtime_error, `out` as it
// was, if a write fails).
void write_solve_folder(const std::filesystem::path& out, const scene::Scene& scene,
                        const pipeline::Solution& s, bool image = true);

// A picture of a solution (its own ray scene and radiosity field).
Image render_solution(const scene::Scene& scene, const pipeline::Solution& s, const RenderOptions& options);

// The scene a solution was solved from (Solution::scene_path), loaded again.
// Throws InputError if it cannot be loaded, or if it is not the scene solved
// (check_scene_matches: face count and content hash).
scene::Scene load_solution_scene(const pipeline::Solution& s);

}  // namespace penumbra::output
