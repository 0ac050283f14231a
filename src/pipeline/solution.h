// What a solve hands on (pipeline::run makes it, output reads and writes it):
// the options it ran with, the mesh and critical curves, the DOFs and the
// solved values per unknown, and what each stage cost.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "basis/basis.h"
#include "basis/dofs.h"
#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "pipeline/secondary_sources.h"
#include "solve/solve.h"
#include "transport/transport.h"

namespace penumbra::pipeline {

struct RunOptions {
  // The defaults are the method: discontinuity meshing with linear elements,
  // the best accuracy per CPU second on the Cornell box at the default size
  // (docs/PERFORMANCE.md, "The Cornell box against a path-traced reference").
  std::string mesh = "discontinuity";  // discontinuity | uniform
  basis::Kind basis = basis::Kind::kQuadratic;
  double max_edge = 0;  // 0: mesh::default_max_edge
  discontinuity::CriticalOptions critical;  // mesh "discontinuity" only
  // mesh "discontinuity" with linear elements only: layers across thin
  // strips and refinement where they end, sized by the exact direct light
  // (lit_discontinuity_mesh).
  bool layers = true;
  // mesh "discontinuity" only: the VE and EV events of this many of the
  // strongest reflectors too (secondary_sources.h).
  int secondary_sources = 0;
  // > 0: the interreflection in two passes (Lischinski, Tampieri and
  // Greenberg 1993): solved on a mesh of constant elements of at most this
  // size, graded near surfaces, then gathered once at this run's own collocation points, with
  // their exact direct light (pipeline.cpp, indirect_by_final_gather). 0:
  // solved on this run's mesh itself.
  double indirect_mesh = 0;
  // Two passes: the final gather at a subset of the points, the rest
  // interpolated, each gather trusted within this fraction of the harmonic
  // mean distance of what it sees (gather_cache.h). 0: a gather at every
  // point.
  double gather_accuracy = 0.3;
  transport::TransportOptions transport;
  solve::SolveOptions solver;
  int threads = 0;  // 0: all cores
};

struct Timings {
  double critical = 0;  // critical curves (discontinuity mesh only)
  double mesh = 0, transport = 0, solve = 0, total = 0;
  // Of transport: the direct term at the collocation points, and the
  // interreflection operator (dense matrix or hierarchy's links).
  double direct = 0, interreflection = 0;
};

// The global pass of a two-pass solve (RunOptions::indirect_mesh): the
// global solution's size and cost, and the final gather's.
struct IndirectPass {
  int unknowns = 0;          // elements of the global mesh
  int iterations = 0;        // its solver's sweeps
  std::uint64_t matrix_rays = 0;
  transport::HierarchyStats hierarchy;
  double seconds_solve = 0;   // the whole global solve
  double seconds_gather = 0;  // the gather at this run's collocation points
  std::size_t gathers = 0;    // points gathered (the rest interpolated)
  int gather_levels = 0;      // lattices of the gather cache
};

// What the discontinuity stages did (zero for a uniform mesh).
struct DiscontinuityStats {
  discontinuity::CriticalStats curves;
  std::vector<SecondarySource> secondary;  // the reflectors whose events were added
  mesh::DiscontinuityMeshStats mesh;
};

struct Solution {
  std::string scene_path;
  // scene::content_hash of the scene solved; 0 in a solution file written
  // before the hash was recorded (then only the face count is checked).
  std::uint64_t scene_hash = 0;
  RunOptions options;
  double max_edge = 0;
  mesh::Mesh mesh;
  std::vector<discontinuity::CriticalSegment> critical;  // empty for a uniform mesh
  DiscontinuityStats discontinuity;
  // The DOFs of the basis (basis::dofs_for): P1's for constant, Gouraud
  // (which displays through them) and linear; P2's for quadratic.
  basis::Dofs dofs;
  double collocation_inset = 0;  // the DOFs' min_inset (collocation_inset_for)
  // Per unknown: per element (constant, Gouraud) or per DOF (linear, quadratic).
  std::vector<Rgb> reflected;   // R
  std::vector<Rgb> radiosity;   // B = E + R
  std::vector<Rgb> irradiance;  // H at each collocation point (direct + interreflected)
  std::vector<Rgb> nodal_radiosity;  // B per DOF: Gouraud display values, or the solved B
  int iterations = 0;
  double residual = 0;
  bool converged = true;
  // The operator gathered R + D R (linear elements, basis/mean_correction.h);
  // probe and grid gather a solution the same way.
  bool mean_corrected = false;
  std::vector<double> residual_history;
  std::uint64_t matrix_rays = 0, direct_rays = 0;
  transport::HierarchyStats hierarchy;  // transport kHierarchical
  IndirectPass indirect;                // options.indirect_mesh > 0 only
  Timings seconds;
};

// The unknowns of a solution: their count, face and the area their basis
// function integrates to (element area, or a DOF's support_area: 0 for a P2
// corner, whose function integrates to zero), for totals such as absorbed
// power: sum_i w_i g_i is the exact integral of the function with values g_i
// at the unknowns, in the solution's basis.
int unknown_count(const Solution& s);
int unknown_face(const Solution& s, int i);
double unknown_weight(const Solution& s, int i);

}  // namespace penumbra::pipeline
