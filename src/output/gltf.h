// The solved mesh as a binary glTF 2.0 file (.glb, written with tinygltf):
// opens in Blender, three.js and most viewers, and carries the radiosity in
// W/m^2 beside the display colour.
#pragma once

#include <filesystem>

#include "pipeline/solution.h"

namespace penumbra::output {

// One mesh of one triangle primitive over the vertices and triangles of
// display_mesh (one vertex per DOF or per constant element's corner, so
// values jump across degree-0 curves), with per-vertex attributes
//   POSITION     float vec3, metres (the scene's own axes);
//   COLOR_0      float vec3, the display colour in linear units: B times
//                `exposure`, clamped to [0, 1] (image.png's values before
//                its sRGB encoding; glTF defines COLOR_0 as linear, so a
//                viewer that encodes its output to sRGB shows image.png's
//                colours);
//   _RADIOSITY   float vec3, B in W/m^2;
//   _IRRADIANCE  float vec3, H in W/m^2;
// and 32-bit indices. Written atomically.
void write_gltf(const std::filesystem::path& path, const pipeline::Solution& s, double exposure);

}  // namespace penumbra::output
