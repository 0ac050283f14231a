// The solved mesh as a PLY file with per-vertex colour (opens in MeshLab and
// Blender) and the radiosity itself as float properties.
#pragma once

#include <filesystem>

#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

// The vertices and triangles of display_mesh (display_mesh.h): constant
// elements flat (three vertices of their own per element); Gouraud and
// linear elements with one vertex per DOF (shared, split across degree-0
// curves); quadratic elements as four linear triangles through their six
// nodes. Colour: B times `exposure`, sRGB-encoded as in image.png.
void write_ply(const std::filesystem::path& path, const scene::Scene& scene,
               const pipeline::Solution& s, double exposure);

}  // namespace penumbra::output
