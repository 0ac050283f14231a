// pipeline::run_options (pipeline/arguments.h), the one mapping from the options
// of `penumbra solve` to RunOptions that the command line and the Python
// module share: the defaults are RunOptions' own, every name maps to its
// enum, and bad names and values are InputErrors naming the option.
#include "pipeline/arguments.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "util/error.h"

namespace penumbra::pipeline {
namespace {

TEST(RunOptionsFromArguments, DefaultsAreTheRunOptionsDefaults) {
  const RunOptions o = run_options(SolveArguments{});
  const RunOptions d;
  EXPECT_EQ(o.mesh, d.mesh);
  EXPECT_EQ(o.basis, d.basis);
  EXPECT_EQ(o.max_edge, d.max_edge);
  EXPECT_EQ(o.critical.significance, d.critical.significance);
  EXPECT_EQ(o.critical.contact, d.critical.contact);
  EXPECT_EQ(o.layers, d.layers);
  EXPECT_EQ(o.transport.direct, d.transport.direct);
  EXPECT_EQ(o.transport.direct_only, d.transport.direct_only);
  EXPECT_EQ(o.transport.direct_samples, d.transport.direct_samples);
  EXPECT_EQ(o.transport.visibility_samples, d.transport.visibility_samples);
  EXPECT_EQ(o.transport.seed, d.transport.seed);
  EXPECT_EQ(o.transport.kind, d.transport.kind);
  EXPECT_EQ(o.transport.link_tolerance, d.transport.link_tolerance);
  EXPECT_EQ(o.transport.memory_limit_bytes, d.transport.memory_limit_bytes);
  EXPECT_EQ(o.solver.method, d.solver.method);
  EXPECT_EQ(o.solver.relaxation, d.solver.relaxation);
  EXPECT_EQ(o.solver.tolerance, d.solver.tolerance);
  EXPECT_EQ(o.threads, d.threads);
  EXPECT_EQ(o.indirect_mesh, d.indirect_mesh);
  EXPECT_EQ(o.gather_accuracy, d.gather_accuracy);
}

TEST(RunOptionsFromArguments, MapsEveryOption) {
  SolveArguments a;
  a.mesh = "discontinuity";
  a.basis = "quadratic";
  a.max_edge = 0.25;
  a.significance = 0.01;
  a.contact = false;
  a.layers = false;
  a.direct_only = true;
  a.direct = "sampled";
  a.direct_samples = 64;
  a.visibility_samples = 16;
  a.transport = "dense";
  a.link_tolerance = 0.3;
  a.memory_limit = 2;
  a.solver = "progressive";
  a.relaxation = 1.5;
  a.tolerance = 1e-4;
  a.seed = 42;
  a.threads = 3;
  a.indirect_mesh = 0.5;
  a.gather_accuracy = 0.2;
  const RunOptions o = run_options(a);
  EXPECT_EQ(o.indirect_mesh, 0.5);
  EXPECT_EQ(o.gather_accuracy, 0.2);
  EXPECT_EQ(o.mesh, "discontinuity");
  EXPECT_EQ(o.basis, basis::Kind::kQuadratic);
  EXPECT_EQ(o.max_edge, 0.25);
  EXPECT_EQ(o.critical.significance, 0.01);
  EXPECT_FALSE(o.critical.contact);
  EXPECT_FALSE(o.layers);
  EXPECT_TRUE(o.transport.direct_only);
  EXPECT_EQ(o.transport.direct, transport::DirectMode::kSampled);
  EXPECT_EQ(o.transport.direct_samples, 64);
  EXPECT_EQ(o.transport.visibility_samples, 16);
  EXPECT_EQ(o.transport.kind, transport::TransportKind::kDense);
  EXPECT_EQ(o.transport.link_tolerance, 0.3);
  EXPECT_EQ(o.transport.memory_limit_bytes, 2e9);
  EXPECT_EQ(o.solver.method, solve::Method::kProgressive);
  EXPECT_EQ(o.solver.relaxation, 1.5);
  EXPECT_EQ(o.solver.tolerance, 1e-4);
  EXPECT_EQ(o.transport.seed, 42u);
  EXPECT_EQ(o.threads, 3);
}

// The message of the OptionError run_options throws for `a`, or "". The
// message starts with the option's field, which the front ends spell their
// way (app/option_flags.h).
std::string error_of(const SolveArguments& a) {
  try {
    run_options(a);
  } catch (const OptionError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(e.option() + ": ", 0), 0u) << m;
    return m;
  }
  return "";
}

TEST(RunOptionsFromArguments, BadValuesNameTheOptionByItsField) {
  SolveArguments a;
  a.mesh = "adaptive";
  EXPECT_EQ(error_of(a), "mesh: unknown mesh 'adaptive' (expected uniform or discontinuity)");
  a = {};
  a.basis = "cubic";
  EXPECT_EQ(error_of(a).rfind("basis: unknown basis 'cubic'", 0), 0u);
  a = {};
  a.max_edge = -1;
  EXPECT_EQ(error_of(a), "max_edge: value -1 is not a positive number");
  a = {};
  a.max_edge = INFINITY;
  EXPECT_EQ(error_of(a), "max_edge: value inf is not a positive number");
  a = {};
  a.link_tolerance = 1;
  EXPECT_EQ(error_of(a), "link_tolerance: value 1 is not in [0.001, 0.999]");
  a = {};
  a.gather_accuracy = -0.1;
  EXPECT_EQ(error_of(a), "gather_accuracy: value -0.1 is not in [0, 1]");
  a = {};
  a.relaxation = NAN;
  EXPECT_EQ(error_of(a), "relaxation: value nan is not in [0.01, 1.99]");
  a = {};
  a.significance = 1.5;
  EXPECT_EQ(error_of(a), "significance: value 1.5 is not in [0, 1]");
  a = {};
  a.tolerance = 0;
  EXPECT_EQ(error_of(a), "tolerance: value 0 is not a positive number");
  a = {};
  a.direct_samples = 0;
  EXPECT_EQ(error_of(a), "direct_samples: value 0 is not a positive number");
  a = {};
  a.visibility_samples = -1;
  EXPECT_EQ(error_of(a), "visibility_samples: value -1 is negative");
  a = {};
  a.secondary_sources = kMaxSecondarySources + 1;
  EXPECT_EQ(error_of(a), "secondary_sources: must lie in [0, 64]");
  a = {};
  a.threads = -1;
  EXPECT_EQ(error_of(a), "threads: value -1 is negative");
  a = {};
  a.memory_limit = -3;
  EXPECT_EQ(error_of(a), "memory_limit: value -3 is not a positive number");
  a = {};
  a.direct = "guessed";
  EXPECT_EQ(error_of(a), "direct: unknown direct light 'guessed' (expected exact or sampled)");
  a = {};
  a.transport = "sparse";
  EXPECT_EQ(error_of(a),
            "transport: unknown transport 'sparse' (expected hierarchical or dense)");
  a = {};
  a.solver = "cg";
  EXPECT_EQ(error_of(a), "solver: unknown solver 'cg' (expected sor or progressive)");
}

}  // namespace
}  // namespace penumbra::pipeline
