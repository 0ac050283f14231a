// What the hierarchical transport (hierarchical.cpp) shares with its tests:
// how far the contribution weighting widens a faint node's link tolerance.
// Internal to the transport module.
#pragma once

namespace penumbra::transport::detail {

// The most a faint node's link tolerance is widened.
constexpr double kMaxReach = 2;

// The factor on the link tolerance of a node whose estimated reflected
// radiosity R^ is `ratio` times the scene's reference R_ref
// (hierarchical.cpp, "Contribution-weighted refinement"):
// (R_ref / R^)^(1/4), which keeps the node's error at that of a node of
// R_ref, clamped to [1, kMaxReach]; kMaxReach where it reflects nothing
// (ratio 0).
double faint_node_reach(double ratio);

}  // namespace penumbra::transport::detail
