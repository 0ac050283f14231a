// The writers of the generated interiors: the scene as one JSON file with its
// polygons inline, or as a JSON file that includes an OBJ (with its MTL).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "scene/generate.h"
#include "scene/interior_geometry.h"
#include "scene/interior_layout.h"

namespace penumbra::scene::interior {

// out.json: the materials used (`used`, by material id), the camera and every
// polygon of `g`, grouped by object.
void write_inline(const Geometry& g, const std::vector<bool>& used, const CameraSpec& camera,
                  GeneratedInterior& out);

// out.obj and out.mtl (named after `stem`, their header naming `seed` and the
// `target` face count) and out.json, which includes the OBJ and holds the
// camera.
void write_obj(const Geometry& g, const std::vector<bool>& used, const CameraSpec& camera,
               const std::string& stem, std::uint64_t seed, std::size_t target,
               GeneratedInterior& out);

}  // namespace penumbra::scene::interior
