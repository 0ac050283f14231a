// EEE events of polygon emitters (Heckbert 1992, 2.1: "edge-edge-edge"
// events; Teller 1992 and Gigus, Canny and Seidel 1991 for the swept
// surface): an emitter edge e and two occluder edges a, b in general
// position (skew to each other and to e). The lines meeting all three sweep
// a ruled quadric; where the lines that touch a and b within their segments
// reach a receiver unoccluded, in the order emitter, a, b, receiver, the
// visible part of the emitter seen from the receiver changes topology
// across the surface: an edge piece of the visible region (part of a's or
// b's image, between the images of the other two edges) shrinks to a point
// and vanishes. The irradiance there has a discontinuity in its second
// derivative (degree 2), like a VE or EV event of an area light. On a
// receiver face the surface draws a conic, emitted as a polyline of
// CriticalSegments (CurveKind::kEEE) whose chords lie within
// eee_deviation_bound of the exact curve at their parameter midpoints.
#pragma once

#include <cstdint>
#include <vector>

#include "discontinuity/critical.h"
#include "discontinuity/face_bvh.h"
#include "discontinuity/topology.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

// The deviation bound of the EEE polylines, relative to the scene diameter
// (the one critical_segments uses, with point lights): 1e-5 of it. Every
// chord's point at the middle of its parameter interval is within this
// distance of the exact conic (adaptive subdivision); it is two orders
// below the smallest elements the mesher makes at its default size
// (max-edge / 32 of about L / 20), so that a sliver between the chord and
// the curve, which sees the other view, is too thin to hold the interior
// sample of any element, and far above the rounding of the evaluation.
constexpr double kEeeDeviation = 1e-5;

// The absolute bound for this scene, in metres.
double eee_deviation_bound(const scene::Scene& scene);

struct EeeTolerances {
  double plane = 0;      // absolute: a point this close to a plane is on it
  double coplanar = 0;   // absolute: edges closer than this to coplanar are not skew
  double length = 0;     // absolute: shorter pieces are dropped
  double deviation = 0;  // absolute: the polylines' deviation bound
};

struct EeeStats {
  std::uint64_t pairs = 0;            // (emitter edge, occluder edge a) pairs queried
  std::uint64_t blocked_pairs = 0;    // of them, with one face across every segment from e to a
                                      // (their triples not looked for)
  std::uint64_t blocked_triples = 0;  // (e, a, b) triples of the others shown blocked all along
  std::uint64_t triples = 0;          // the other triples, traced
  std::uint64_t curves = 0;    // polylines emitted
  std::uint64_t segments = 0;  // their pieces
};

// The EEE critical segments of polygon emitter `emitter` with the occluder
// faces `faces` (ascending: those critical_segments keeps for it, in front
// of it and significant). Appended in order of emitter edge, occluder edge
// a, occluder edge b, then along e; the pieces of one polyline are
// consecutive and share their end points bit for bit. `curve` is numbered
// from `first_curve` on. Deterministic (tbb inside, ordered output).
// `culls`: skip the pairs and triples shown blocked all along (the same
// output, only faster; off, every triple is traced, to check that).
void eee_segments(const scene::Scene& scene, const Topology& topology, const FaceBvh& bvh,
                  int emitter, const std::vector<int>& faces, const EeeTolerances& tolerances,
                  int first_curve, std::vector<CriticalSegment>& out, EeeStats& stats,
                  bool culls = true);

}  // namespace penumbra::discontinuity
