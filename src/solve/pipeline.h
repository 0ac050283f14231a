// The whole solve: scene -> mesh -> transport -> solver -> radiosity on the
// mesh. Each stage is a plain data structure handed to the next.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "basis/basis.h"
#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "scene/scene.h"
#include "solve/solve.h"
#include "transport/transport.h"

namespace penumbra::solve {

struct RunOptions {
  std::string mesh = "uniform";  // uniform | discontinuity
  basis::Kind basis = basis::Kind::kConstant;
  double max_edge = 0;  // 0: mesh::default_max_edge
  discontinuity::CriticalOptions critical;  // --mesh discontinuity only
  transport::TransportOptions transport;
  SolveOptions solver;
  int threads = 0;  // 0: all cores
};

struct Timings {
  double critical = 0;  // critical curves (discontinuity mesh only)
  double mesh = 0, transport = 0, solve = 0, total = 0;
};

// What the discontinuity stages did (zero for a uniform mesh).
struct DiscontinuityStats {
  discontinuity::CriticalStats curves;
  mesh::DiscontinuityMeshStats mesh;
};

struct Solution {
  std::string scene_path;
  RunOptions options;
  double max_edge = 0;
  mesh::Mesh mesh;
  std::vector<discontinuity::CriticalSegment> critical;  // empty for a uniform mesh
  DiscontinuityStats discontinuity;
  basis::Dofs dofs;  // of linear elements (basis/dofs.h); Gouraud displays through them
  // Per unknown: per element (constant, Gouraud) or per DOF (linear).
  std::vector<Rgb> reflected;   // R
  std::vector<Rgb> radiosity;   // B = E + R
  std::vector<Rgb> irradiance;  // H at each collocation point (direct + interreflected)
  std::vector<Rgb> nodal_radiosity;  // B per DOF: Gouraud display values, or linear's B
  int iterations = 0;
  double residual = 0;
  bool converged = true;
  std::vector<double> residual_history;
  std::uint64_t matrix_rays = 0, direct_rays = 0;
  Timings seconds;
};

Solution run(const scene::Scene& scene, const RunOptions& options);

// The unknowns of a solution: their count, face and the area their basis
// function integrates to (element area, or a DOF's support_area), for totals
// such as absorbed power.
int unknown_count(const Solution& s);
int unknown_face(const Solution& s, int i);
double unknown_weight(const Solution& s, int i);

// Fills B, H and the DOF values from R and the transport (used by run, by
// reading a solution back and by tests that drive the stages themselves);
// s.dofs must be built (basis::linear_dofs).
void finish_solution(const scene::Scene& scene, const transport::Transport& t, Solution& s);

}  // namespace penumbra::solve
