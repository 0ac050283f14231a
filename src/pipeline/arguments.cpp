#include "pipeline/arguments.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "util/error.h"

namespace penumbra::pipeline {

namespace {

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void check_range(double v, double lo, double hi, OptionName name) {
  // Written so that NaN fails too.
  if (!(v >= lo && v <= hi))
    throw OptionError(std::move(name), "value " + format_number(v) + " is not in [" +
                                           format_number(lo) + ", " + format_number(hi) + "]");
}

void check_positive(double v, OptionName name) {
  if (!(v > 0) || !std::isfinite(v))
    throw OptionError(std::move(name), "value " + format_number(v) + " is not a positive number");
}

}  // namespace

RunOptions run_options(const SolveArguments& a) {
  RunOptions o;
  if (a.mesh != "uniform" && a.mesh != "discontinuity")
    throw OptionError("mesh", "unknown mesh '" + a.mesh + "' (expected uniform or discontinuity)");
  o.mesh = a.mesh;
  o.basis = basis::parse_kind(a.basis);
  // 0 stands for the default size, as when max_edge is not given.
  if (a.max_edge != 0) check_positive(a.max_edge, option("max_edge"));
  o.max_edge = a.max_edge;
  check_range(a.significance, kMinSignificance, kMaxSignificance, option("significance"));
  o.critical.significance = a.significance;
  o.critical.contact = a.contact;
  o.critical.eee = a.eee;
  o.layers = a.layers;
  o.transport.mean_correction = a.mean_correction;
  o.transport.receiver_groups = a.receiver_groups;
  if (a.secondary_sources < 0 || a.secondary_sources > kMaxSecondarySources)
    throw OptionError("secondary_sources", "must lie in [0, " + std::to_string(kMaxSecondarySources) + "]");
  o.secondary_sources = a.secondary_sources;
  if (a.threads < 0)
    throw OptionError("threads", "value " + std::to_string(a.threads) + " is negative");
  o.threads = a.threads;
  if (a.direct == "exact")
    o.transport.direct = transport::DirectMode::kExact;
  else if (a.direct == "sampled")
    o.transport.direct = transport::DirectMode::kSampled;
  else
    throw OptionError("direct",
                     "unknown direct light '" + a.direct + "' (expected exact or sampled)");
  o.transport.direct_only = a.direct_only;
  // 0 stands for one pass, as when indirect_mesh is not given.
  if (a.indirect_mesh != 0) check_positive(a.indirect_mesh, option("indirect_mesh"));
  o.indirect_mesh = a.indirect_mesh;
  check_range(a.gather_accuracy, kMinGatherAccuracy, kMaxGatherAccuracy, option("gather_accuracy"));
  o.gather_accuracy = a.gather_accuracy;
  if (a.direct_samples <= 0)
    throw OptionError("direct_samples",
                     "value " + std::to_string(a.direct_samples) + " is not a positive number");
  o.transport.direct_samples = a.direct_samples;
  if (a.visibility_samples < 0)
    throw OptionError("visibility_samples",
                     "value " + std::to_string(a.visibility_samples) + " is negative");
  o.transport.visibility_samples = a.visibility_samples;
  o.transport.seed = a.seed;
  if (a.transport == "hierarchical")
    o.transport.kind = transport::TransportKind::kHierarchical;
  else if (a.transport == "dense")
    o.transport.kind = transport::TransportKind::kDense;
  else
    throw OptionError("transport",
                     "unknown transport '" + a.transport + "' (expected hierarchical or dense)");
  check_range(a.link_tolerance, kMinLinkTolerance, kMaxLinkTolerance, option("link_tolerance"));
  o.transport.link_tolerance = a.link_tolerance;
  // 0 stands for the default limit, as when memory_limit is not given.
  if (a.memory_limit != 0) check_positive(a.memory_limit, option("memory_limit"));
  o.transport.memory_limit_bytes = a.memory_limit * 1e9;
  if (a.solver == "sor")
    o.solver.method = solve::Method::kSor;
  else if (a.solver == "progressive")
    o.solver.method = solve::Method::kProgressive;
  else
    throw OptionError("solver", "unknown solver '" + a.solver + "' (expected sor or progressive)");
  check_range(a.relaxation, kMinRelaxation, kMaxRelaxation, option("relaxation"));
  o.solver.relaxation = a.relaxation;
  check_positive(a.tolerance, option("tolerance"));
  o.solver.tolerance = a.tolerance;
  return o;
}

}  // namespace penumbra::pipeline
