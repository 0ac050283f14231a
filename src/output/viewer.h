// `penumbra view`: a solved run as one self-contained HTML page that orbits
// the solved mesh in a browser (three.js, compiled into the binary:
// output/viewer_script.h), with element edges, critical curves, false colour,
// exposure, and a click that reads B and H at the picked point.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

struct ViewerOptions {
  std::optional<scene::Camera> camera;  // the first view; default: image.png's
  double exposure = 0;                  // multiplier on W/m^2; 0 = automatic
};

// The data the page's script reads (viewer/src/viewer.js), as JSON:
//   format "penumbra-viewer-1", title (the scene's file name), basis,
//   elements, critical_count, exposure, camera {eye, look_at, up, fov},
//   bounds {lo, hi};
//   position, radiosity, irradiance: per vertex of display_mesh (one vertex
//     per DOF, or per corner of a constant element), float32 x 3;
//   triangles: display_mesh's, uint32 x 3; triangle_face: uint32 per triangle;
//   element_nodes (quadratic only): per element its six nodes as display
//     vertices, corners then edge midpoints (basis::Dofs::node), uint32 x 6;
//   element_edges: every element edge once, float32 x 6 (two points);
//   critical, critical_degree: the solution's critical segments in world
//     coordinates, float32 x 6, and their degrees, uint32.
// Arrays are base64 of their little-endian bytes.
std::string viewer_json(const scene::Scene& scene, const pipeline::Solution& s,
                        const ViewerOptions& options);

// The page: the JSON above in <script id="penumbra-solution"
// type="application/json"> (every '<' written as \u003c, so no text of the
// scene can end the element), then the viewer script.
std::string viewer_html(const scene::Scene& scene, const pipeline::Solution& s,
                        const ViewerOptions& options);
void write_viewer(const std::filesystem::path& path, const scene::Scene& scene,
                  const pipeline::Solution& s, const ViewerOptions& options);  // atomic

}  // namespace penumbra::output
