// The contribution weighting's widening of a faint node's link tolerance
// (transport/hierarchical_internal.h, faint_node_reach) against its closed
// form and against the error model it comes from.
#include <gtest/gtest.h>

#include <cmath>

#include "transport/hierarchical_internal.h"

namespace penumbra::transport {
namespace {

using detail::faint_node_reach;
using detail::kMaxReach;

// A link's error grows as its factor (r/D)^2 times the source's R^ times the
// first-order remainder (r/D)^2: as (r/D)^4 R^. A node of R^ = ratio R_ref
// linked at reach times the tolerance keeps the error of a node of R_ref
// linked at the tolerance when reach^4 ratio = 1, wherever the reach is not
// clamped (ratio in [1/16, 1]: reach in [1, 2]). An exponent of -1 (or
// -1/2) instead of -1/4 gives reach^4 ratio = ratio^-3 (ratio^-1), 8 at
// ratio 1/2: the check fails (mutation faint-nodes-reach-exponent-1).
// Tolerance 1e-14: pow and four multiplications, each within an ulp or two
// of 1 (about 2.2e-16 each).
TEST(HierarchicalReach, KeepsTheErrorOfAReferenceNodeWhereUnclamped) {
  for (const double ratio : {1.0, 0.9, 0.75, 0.5, 0.3, 0.25, 0.125, 0.1, 0.0625}) {
    const double reach = faint_node_reach(ratio);
    EXPECT_NEAR(reach * reach * reach * reach * ratio, 1.0, 1e-14) << "ratio " << ratio;
  }
}

// The closed form (1 / ratio)^(1/4), computed as two square roots (not the
// code's pow), clamped to [1, kMaxReach]: nodes as bright as R_ref or
// brighter keep the tolerance, those under R_ref / 16 get twice it, and a
// node that reflects nothing (ratio 0) too. Tolerance 1e-15: pow against
// two square roots and a division, a few ulps of numbers at most 2.
TEST(HierarchicalReach, IsTheFourthRootOfTheInverseRatioClampedToTwice) {
  EXPECT_EQ(kMaxReach, 2.0);
  for (const double ratio : {0.9, 0.5, 0.3, 0.25, 0.2, 0.125, 0.1, 0.07}) {
    const double closed = 1 / std::sqrt(std::sqrt(ratio));
    EXPECT_NEAR(faint_node_reach(ratio), closed, 1e-15) << "ratio " << ratio;
  }
  // 2^(1/4), 2^(1/2) and 10^(1/4) to 16 digits.
  EXPECT_NEAR(faint_node_reach(0.5), 1.189207115002721, 1e-15);
  EXPECT_NEAR(faint_node_reach(0.25), 1.414213562373095, 1e-15);
  EXPECT_NEAR(faint_node_reach(0.1), 1.778279410038923, 1e-15);
  // Clamped below at 1 (as bright or brighter) and above at 2.
  for (const double ratio : {1.0, 1.5, 4.0, 1e6}) EXPECT_EQ(faint_node_reach(ratio), 1.0);
  for (const double ratio : {0.0625, 0.05, 1.0 / 32, 1e-6, 0.0}) EXPECT_EQ(faint_node_reach(ratio), 2.0);
}

}  // namespace
}  // namespace penumbra::transport
