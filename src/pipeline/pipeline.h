// The whole solve: scene -> mesh -> transport -> solver -> radiosity on the
// mesh. Each stage is a plain data structure handed to the next.
#pragma once

#include <vector>

#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "pipeline/solution.h"
#include "scene/scene.h"
#include "transport/transport.h"

namespace penumbra::pipeline {

Solution run(const scene::Scene& scene, const RunOptions& options);

// The discontinuity mesh as run() makes it: its layers across thin strips
// and its refinement where they end sized by the exact direct light
// (transport::ExactDirect, the sum of the channels; mesh/cdt.h,
// CdtInput::light).
// layers false: the mesh without them (as mesh::discontinuity_mesh without
// a light).
mesh::Mesh lit_discontinuity_mesh(const scene::Scene& scene,
                                  const std::vector<discontinuity::CriticalSegment>& segments,
                                  double max_edge, mesh::DiscontinuityMeshStats* stats = nullptr,
                                  bool layers = true);

// The smallest inset of DOF collocation points off face boundaries and
// degree-0 curves (basis/dofs.h): ten times the ray tracer's skipped first
// stretch of a segment, so that no shadow ray starts past a face touching
// the node.
double collocation_inset_for(const scene::Scene& scene);

// Fills B, H and the DOF values from R and the transport (used by run, by
// reading a solution back and by tests that drive the stages themselves);
// s.dofs must be built (basis::dofs_for).
void finish_solution(const scene::Scene& scene, const transport::Transport& t, Solution& s);

}  // namespace penumbra::pipeline
