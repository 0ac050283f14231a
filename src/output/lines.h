// `penumbra lines`: the critical segments of a scene in world coordinates
// (lines.json) and, per face, a picture of its arrangement and triangulation
// (face_F.svg, after Heckbert's figures 10 and 11).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "scene/scene.h"

namespace penumbra::output {

// {"segments": [{"face": F, "a": [x,y,z], "b": [x,y,z], "degree": D,
//   "emitter": E, "kind": "EV"|"VE"|"contact"|"plane"|"proximity"|"EEE"}],
//  "eee_curves": [{"curve": C, "face": F, "emitter": E, "emitter_edge": J,
//   "occluder_edges": [[F, K], [F, K]], "degree": 2, "bound": B,
//   "points": [[x,y,z], ...]}]}; face and emitter are indices in
// Scene::faces (a point light is emitter -1 - its index; a contact segment,
// which no light made, has emitter null). A VE, EV or plane segment also
// carries occluder, the face whose vertex, edge or plane casts it. An EEE
// segment also carries
// emitter_edge, occluder_edges (face, edge: a, then b) and curve; each
// polyline of eee_curves is the chain of its curve's segments, within
// `bound` metres of the exact conic at its chords' parameter midpoints
// (discontinuity/eee.h).
std::string lines_json(const scene::Scene& scene,
                       const std::vector<discontinuity::CriticalSegment>& segments);

// An SVG of one face in its local frame: boundary in black, element edges in
// grey, critical segments coloured by degree (0 magenta, 1 orange, 2 red;
// EEE polylines blue).
std::string face_svg(const scene::Scene& scene, int face,
                     const std::vector<discontinuity::CriticalSegment>& segments,
                     const mesh::Mesh& mesh);

// Writes lines.json and face_F.svg for every face into `dir` (created), each
// file atomically.
void write_lines(const std::filesystem::path& dir, const scene::Scene& scene,
                 const std::vector<discontinuity::CriticalSegment>& segments,
                 const mesh::Mesh& mesh);

}  // namespace penumbra::output
