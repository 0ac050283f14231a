// Critical curves of direct illumination: the VE events of every emitter with
// every occluder that can matter (Heckbert, "Discontinuity Meshing for
// Radiosity", Third Eurographics Workshop on Rendering, 1992, sections 2.1-2.3;
// figures 3, 5, 6, 7 and 8).
//
// For each emitter (polygon or point light) the candidate occluders are the
// faces in front of it (a BVH half-space query), less the insignificant ones
// (docs/significance.md). Each (emitter, occluder object) pair is one task:
//   EV wedges: each emitter vertex with each occluder silhouette edge (the
//     edge clipped to the emitter's front); a point light is one vertex;
//   VE wedges: each occluder vertex in front of the emitter with each emitter
//     edge (polygon emitters only).
//   face planes: where an occluder face's plane cuts the emitter, a receiver
//     point in that plane sees the face edge-on: on either side of the plane
//     the face's projection is a sliver along the chord (the plane's trace
//     on the emitter) whose width grows as the distance to the plane, so
//     the visible part of the emitter changes its bounding edge there (a
//     face seen from the front shows its far edge, from behind its near one)
//     and the irradiance has a kink: a degree-1 event (an EV event of the
//     face's own vertex and edge, missing from the paper's list). Measured on
//     the Cornell box floor, where the footprint edges of both blocks run on
//     under the lamp, the slope of H drops across the line
//     (docs/architecture.md, "The discontinuity mesh"). The
//     points of the plane that see the chord through the face are those on
//     the rays from the chord's ends through the face's far edges (EV wedges
//     with the chord's ends as apices) and on the rays from the chord
//     through the face's vertices where they are tangent to it (VE wedges
//     with the chord as generator), past the face.
// Each wedge gathers the faces that may meet it (a BVH query with the wedge's
// planar regions) and runs the 2-D visible-edge pass of wedge.cpp.
//
// Degrees (2.2): point-light shadow edges are degree 0, area-light wedges
// degree 2, except that where an emitter edge and an occluder edge are
// coplanar, the EV wedges of the emitter edge's end vertices with the
// occluder edge and the VE wedges of the occluder edge's end vertices with the
// emitter edge all lie in one plane (figure 6): their segments on each
// receiver are united and emitted once, as degree 1.
//
// EEE events (an emitter edge and two skew occluder edges, eee.h) come from
// eee.cpp, per emitter with the faces kept for it, after the VE and EV
// segments. Contact curves (2.2, degree 0: faces touching or crossing each
// other) come from contact.cpp and are appended, with the same BVH.
//
// The files: this one gathers the tasks and the segments of every kind in
// their order; critical_culling.cpp keeps the occluders of each light (in
// front, significant, not hidden); critical_wedges.cpp makes the VE, EV and
// face-plane wedges of a task and their segments; critical_internal.h holds
// what they share.
#include "discontinuity/critical.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <utility>

#include "discontinuity/contact.h"
#include "discontinuity/critical_internal.h"
#include "discontinuity/eee.h"
#include "discontinuity/face_bvh.h"
#include "discontinuity/topology.h"
#include "util/progress.h"

namespace penumbra::discontinuity {
using namespace detail;

namespace {

// Tolerances, relative to the scene diameter L.
// A vertex within 1e-9 L of a plane is on it: the loader welds vertices at
// the same 1e-9 L (scene/loaders.h kWeldTolerance), so points meant to be
// shared or coplanar are that close, and real geometry is far coarser.
constexpr double kPlaneTolerance = 1e-9;
// Critical segments shorter than 1e-9 L are dropped (zero length).
constexpr double kLengthTolerance = 1e-9;
// An emitter edge and an occluder edge are coplanar (figure 6) if the far
// end of one is within 1e-6 L of the wedge plane through the other: two
// degree-2 curves closer than that are one line to any mesh (an element is
// never smaller than ~1e-4 L), and the loader's planarity rule already lets
// coordinates with 6 significant digits (1e-6 relative) through.
constexpr double kCoplanarTolerance = 1e-6;

}  // namespace

const char* curve_kind_name(CurveKind kind) {
  switch (kind) {
    case CurveKind::kEV: return "EV";
    case CurveKind::kVE: return "VE";
    case CurveKind::kContact: return "contact";
    case CurveKind::kProximity: return "proximity";
    case CurveKind::kPlane: return "plane";
    case CurveKind::kEEE: return "EEE";
  }
  return "contact";
}

bool parse_curve_kind(const std::string& name, CurveKind& kind) {
  for (CurveKind k : {CurveKind::kEV, CurveKind::kVE, CurveKind::kContact, CurveKind::kPlane,
                      CurveKind::kProximity, CurveKind::kEEE})
    if (name == curve_kind_name(k)) {
      kind = k;
      return true;
    }
  return false;
}

std::vector<CriticalSegment> critical_segments(const scene::Scene& scene,
                                               const CriticalOptions& options,
                                               CriticalStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<CriticalSegment> out;
  CriticalStats total;
  if (scene.faces.empty()) {
    if (stats) *stats = total;
    return out;
  }
  const Bounds3 bounds = scene.bounds();
  double diameter = length(bounds.diagonal());
  for (const scene::PointLight& l : scene.point_lights)
    diameter = std::max(diameter, 2 * length(l.position - (bounds.lo + bounds.hi) * 0.5));
  if (!(diameter > 0)) diameter = 1;

  Context ctx{scene,
              build_topology(scene, kPlaneTolerance * diameter),
              FaceBvh(scene),
              {},
              0,
              kPlaneTolerance * diameter,
              kLengthTolerance * diameter,
              kCoplanarTolerance * diameter};
  ctx.centre = (bounds.lo + bounds.hi) * 0.5;
  ctx.radius = 0.5 * length(bounds.diagonal());

  std::vector<Unit> units;
  auto add_units_for = [&](int emitter, const std::vector<int>& faces) {
    // One unit per occluder object, in order of the object's first face.
    std::map<int, std::size_t> unit_of_object;
    for (int f : faces) {
      const int object = scene.faces[std::size_t(f)].object;
      auto [it, fresh] = unit_of_object.try_emplace(object, units.size());
      if (fresh) units.push_back({emitter, {}});
      units[it->second].faces.push_back(f);
    }
  };

  std::vector<std::pair<int, std::vector<int>>> eee_inputs;  // (emitter, kept faces)
  for (std::size_t e = 0; e < scene.faces.size(); ++e) {
    if (!scene.material_of(int(e)).emits()) continue;
    const std::vector<int> kept = emitter_occluders(ctx, int(e), options, total);
    add_units_for(int(e), kept);
    if (options.eee) eee_inputs.push_back({int(e), kept});
  }
  for (std::size_t l = 0; l < scene.point_lights.size(); ++l)
    add_units_for(-1 - int(l), point_light_occluders(ctx, int(l), options, total));

  // Each unit writes only its own result; concatenating them in unit order
  // makes the output independent of the thread count.
  std::vector<UnitResult> results(units.size());
  {
    Progress progress("critical curves", units.size());
    tbb::parallel_for(std::size_t(0), units.size(), [&](std::size_t i) {
      trace_unit(ctx, units[i], results[i]);
      progress.advance();
    });
  }
  for (UnitResult& r : results) {
    total.wedges += r.stats.wedges;
    total.face_visits += r.stats.face_visits;
    out.insert(out.end(), r.segments.begin(), r.segments.end());
  }
  // EEE events: per emitter, its edges with pairs of the edges of the faces
  // kept for it (eee.h); after the VE and EV segments, so that contact
  // snapping moves their ends too.
  {
    EeeStats eee;
    const EeeTolerances tolerances{ctx.plane_tolerance, ctx.coplanar_tolerance, ctx.length_tolerance,
                                   eee_deviation_bound(scene)};
    Progress progress("EEE events", eee_inputs.size());
    for (const auto& [emitter, kept] : eee_inputs) {
      eee_segments(scene, ctx.topology, ctx.bvh, emitter, kept, tolerances, int(eee.curves), out, eee,
                   options.eee_culls);
      progress.advance();
    }
    progress.finish();
    total.eee_pairs = eee.pairs;
    total.eee_blocked_pairs = eee.blocked_pairs;
    total.eee_blocked_triples = eee.blocked_triples;
    total.eee_triples = eee.triples;
    total.eee_curves = eee.curves;
    total.eee_segments = eee.segments;
  }
  if (options.contact) {
    ContactStats contact;
    const double tolerance = contact_tolerance(scene);
    const auto found = contact_segments(scene, ctx.bvh, tolerance, &contact);
    total.contact_pairs = contact.pairs;
    total.contact_segments = contact.segments;
    // Shadow edges that start at a contact line start on it (contact.h).
    // A segment whose two ends went to one point was shorter than the
    // tolerance next to the contact: dropped, as the wedge pass drops
    // segments of no length.
    total.contact_snapped_ends = snap_to_contacts(scene, found, tolerance, out);
    std::erase_if(
        out, [&](const CriticalSegment& c) { return !(length(c.b - c.a) > ctx.length_tolerance); });
    out.insert(out.end(), found.begin(), found.end());
    const auto near = proximity_segments(scene, ctx.bvh, tolerance, &contact);
    total.proximity_segments = contact.segments;
    out.insert(out.end(), near.begin(), near.end());
  }
  std::stable_sort(out.begin(), out.end(), [](const CriticalSegment& a, const CriticalSegment& b) {
    return a.face < b.face;
  });
  total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = total;
  return out;
}

}  // namespace penumbra::discontinuity
