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
  std::vector<Rgb> reflected;   // R per element
  std::vector<Rgb> radiosity;   // B = E + R per element
  std::vector<Rgb> irradiance;  // H at each collocation point (direct + interreflected)
  std::vector<Rgb> vertex_radiosity;  // Gouraud display values (B averaged to vertices)
  int iterations = 0;
  double residual = 0;
  bool converged = true;
  std::vector<double> residual_history;
  std::uint64_t matrix_rays = 0, direct_rays = 0;
  Timings seconds;
};

Solution run(const scene::Scene& scene, const RunOptions& options);

// Fills B, H and vertex values from R and the transport (used by run and by
// tests that drive the stages themselves).
void finish_solution(const scene::Scene& scene, const transport::Transport& t, Solution& s);

}  // namespace penumbra::solve
