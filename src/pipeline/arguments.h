// The options of `penumbra solve` as the command line and the Python module
// spell them (names of methods as strings, the memory limit in GB, flags for
// what is on by default), their defaults and ranges, and the one mapping from
// them to RunOptions, so that both front ends solve the same way.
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
// Reflectors given critical curves of their own, at most (each costs a
// pass of the critical curves).
constexpr int kMaxSecondarySources = 64;

struct SolveArguments {
  std::string mesh = "discontinuity";      // --mesh uniform|discontinuity
  std::string basis = "quadratic";         // --basis constant|gouraud|linear|quadratic
  double max_edge = 0;                     // --max-edge (0: scene diagonal / 16)
  double significance = 0;                 // --significance
  bool contact = true;                     // off with --no-contact
  bool eee = true;                         // off with --no-eee
  bool layers = true;                      // off with --no-layers
  bool mean_correction = true;             // off with --no-mean-correction
  bool receiver_groups = true;             // off with --no-receiver-groups
  int secondary_sources = 0;               // --secondary-sources
  bool direct_only = false;                // --direct-only
  std::string direct = "exact";            // --direct exact|sampled
  int direct_samples = 256;                // --direct-samples
  int visibility_samples = 0;              // --visibility-samples (0: adaptive)
  std::string transport = "hierarchical";  // --transport hierarchical|dense
  double link_tolerance = 0.15;            // --link-tolerance
  double memory_limit_gb = 0;              // --memory-limit (0: 3/4 of physical memory)
  std::string solver = "sor";              // --solver sor|progressive
  double relaxation = 1.0;                 // --relaxation
  double tolerance = 1e-6;                 // --tolerance
  std::uint64_t seed = 1;                  // --seed
  int threads = 0;                         // --threads (0: all cores)
};

// The RunOptions the arguments stand for. Throws InputError naming the
// command-line option ("--max-edge: ...") for an unknown name or a value
// out of its range.
RunOptions run_options(const SolveArguments& arguments);

}  // namespace penumbra::pipeline
