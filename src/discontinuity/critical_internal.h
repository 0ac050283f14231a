// The parts of the critical curves (critical.h, critical.cpp says how they
// are found) that its three files share: the scene's topology, BVH and
// tolerances, and the tasks, one per emitter and occluder object. Which
// occluders an emitter keeps (those in front of it, significant and not
// hidden from the whole light) is critical_culling.cpp's; the VE and EV
// wedges of a task and their segments critical_wedges.cpp's; gathering the
// tasks and the segments of every kind critical.cpp's. Internal to the
// discontinuity module.
#pragma once

#include <vector>

#include "discontinuity/critical.h"
#include "discontinuity/face_bvh.h"
#include "discontinuity/topology.h"
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity::detail {

// The scene with its topology and face BVH, the sphere around it (centre,
// radius) and the tolerances, absolute (critical.cpp's relative ones times
// the scene diameter).
struct Context {
  const scene::Scene& scene;
  Topology topology;
  FaceBvh bvh;
  Vec3 centre;
  double radius = 0;
  double plane_tolerance = 0, length_tolerance = 0, coplanar_tolerance = 0;
};

// One task: an emitter and the significant faces of one occluder object.
struct Unit {
  int emitter = -1;        // face index, or -(1 + point light index)
  std::vector<int> faces;  // ascending
};

struct UnitResult {
  std::vector<CriticalSegment> segments;
  CriticalStats stats;
};

// ---- The occluders kept for a light (critical_culling.cpp).

// The faces emitting face `emitter` keeps, ascending: those in front of it
// (the BVH's half-space query, then its vertices), less those of
// insignificant effect (options.significance, docs/significance.md) and,
// with options.hidden_culls, those another face hides from the whole
// emitter. Counts the pairs considered and dropped in `stats`
// (candidate_pairs, culled_pairs, hidden_pairs).
std::vector<int> emitter_occluders(const Context& ctx, int emitter, const CriticalOptions& options,
                                   CriticalStats& stats);

// The same for point light `light`: every face is a candidate.
std::vector<int> point_light_occluders(const Context& ctx, int light,
                                       const CriticalOptions& options, CriticalStats& stats);

// ---- The wedges of a task (critical_wedges.cpp).

// Enumerates the unit's wedges (EV and VE, and the face planes of a polygon
// emitter's occluders; EV for a point light), traces them (in parallel: one
// object may hold most of a scene), then appends their segments to `result`
// in enumeration order, the coincident ones of figure 6 united as degree 1.
void trace_unit(const Context& ctx, const Unit& unit, UnitResult& result);

}  // namespace penumbra::discontinuity::detail
