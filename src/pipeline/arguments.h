// The options of a solve as both front ends take them (names of methods as
// strings, the memory limit in GB, switches for what is on by default),
// their defaults and ranges, and the one mapping from them to RunOptions, so
// that the command line and the Python module solve the same way. The
// fields' names are the options' names: the Python keywords, and in errors
// (util/error.h); the command line's flags are spelt from them
// (app/option_flags.h, docs/usage.md).
#pragma once

#include <cstdint>
#include <string>

#include "pipeline/pipeline.h"

namespace penumbra::pipeline {

// Ranges of the numeric options, closed at both ends (the command line checks
// them with CLI11, run_options checks them again for callers that bypass it).
constexpr double kMinSignificance = 0.0, kMaxSignificance = 1.0;
constexpr double kMinLinkTolerance = 1e-3, kMaxLinkTolerance = 0.999;
constexpr double kMinRelaxation = 0.01, kMaxRelaxation = 1.99;
// A record of the gather cache trusted over at most this fraction of the
// distance of what it sees: past it the light changes by its own size.
constexpr double kMinGatherAccuracy = 0.0, kMaxGatherAccuracy = 1.0;
// Reflectors given critical curves of their own, at most (each costs a
// pass of the critical curves).
constexpr int kMaxSecondarySources = 64;

struct SolveArguments {
  std::string mesh = "discontinuity";      // uniform or discontinuity
  std::string basis = "quadratic";         // constant, gouraud, linear or quadratic
  double max_edge = 0;                     // metres (0: scene diagonal / 16)
  double significance = 0;                 // docs/significance.md
  bool contact = true;                     // contact curves
  bool eee = true;                         // EEE curves
  bool layers = true;                      // layers across penumbra strips
  bool mean_correction = true;             // linear elements' mean correction
  bool receiver_groups = true;             // hierarchical: receiver groups
  int secondary_sources = 0;               // reflectors given critical curves
  double indirect_mesh = 0;                // metres (0: interreflection on the mesh itself)
  double gather_accuracy = 0.3;            // two passes: a record's reach / what it sees (0: every point)
  bool direct_only = false;                // first bounce only
  std::string direct = "exact";            // exact or sampled
  int direct_samples = 256;                // shadow rays per emitter triangle (sampled)
  int visibility_samples = 0;              // shadow rays per element pair (0: adaptive)
  std::string transport = "hierarchical";  // hierarchical or dense
  double link_tolerance = 0.15;            // hierarchical: node radius / distance
  double memory_limit = 0;                 // GB (0: 3/4 of physical memory)
  std::string solver = "sor";              // sor or progressive
  double relaxation = 1.0;                 // SOR
  double tolerance = 1e-6;                 // relative residual to stop at
  std::uint64_t seed = 1;
  int threads = 0;                         // 0: all cores
};

// The RunOptions the arguments stand for. Throws OptionError naming the
// field ("max_edge: ...") for an unknown name or a value out of its range.
RunOptions run_options(const SolveArguments& arguments);

}  // namespace penumbra::pipeline
