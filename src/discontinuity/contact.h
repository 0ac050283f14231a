// Contact and intersection curves (Heckbert 1992, section 2.2: "touching or
// intersecting surfaces usually yield degree 0 discontinuities along their
// common curve"; D. R. Baum, S. Mann, K. P. Smith and J. M. Winget, "Making
// Radiosity Usable: Automatic Preprocessing and Meshing Techniques for the
// Generation of Accurate Radiosity Solutions", SIGGRAPH 1991, whose mesher
// resolved them; docs/references.bib).
//
// Where a face B touches or crosses the plane of a face A inside A, and B
// reaches into the space in front of A there, the light A receives can jump
// across the common line: on one side B stands in the way (a box resting on
// the floor, seen from under it), on the other it does not. No wedge of a
// light source lies along that line when the contact edge is not a
// silhouette edge for the light, so the line is found here from the geometry
// alone and given to the mesher as a degree-0 critical segment
// (CurveKind::kContact) on A; the same is done with the roles of A and B
// swapped. See docs/contact-curves.md.
#pragma once

#include <cstdint>
#include <vector>

#include "discontinuity/critical.h"
#include "discontinuity/face_bvh.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

// A vertex within this fraction of the diagonal of the faces' bounds from a
// plane is on it, and shorter contact pieces are dropped
// (docs/contact-curves.md, "Tolerance"): coordinates written with six
// significant digits, the precision the loader's planarity rule allows for,
// put a box meant to stand on the floor up to ~1e-6 of the scene's size off
// it; and the sliver of light such a gap lets in under the box is a few
// times narrower than 1e-6 of the scene, far below any element.
constexpr double kContactTolerance = 1e-6;

struct ContactStats {
  // Ordered (receiver, other face) pairs returned by the BVH query and
  // tested exactly.
  std::uint64_t pairs = 0;
  std::uint64_t segments = 0;  // contact segments emitted
};

// The absolute tolerance for `scene`: kContactTolerance times the diagonal
// of its faces' bounds (point lights do not count: contact is about faces).
double contact_tolerance(const scene::Scene& scene);

// The contact segments of every face A of the scene, as CriticalSegments of
// kind kContact, degree 0, emitter kNoEmitter, occluder = the other face B,
// vertex = edge = -1, in A's local frame; sorted by A, then by B, then along
// the contact line. For each pair of non-coplanar faces (A, B) whose bounds
// the BVH finds meeting A's plane inside A's bounds, the segment on A is
//   the part of B's intersection with A's plane where B reaches into the
//   open half-space in front of A (B's vertices within `tolerance` of the
//   plane are on it),
//   inside A's interior (parts on A's boundary are already mesh edges; A's
//   vertices within `tolerance` of B's plane are on it),
// less pieces no longer than `tolerance`. A pair whose faces lie in one
// plane (every vertex of B within `tolerance` of A's plane) gives nothing.
// Faces may be non-convex and have any number of vertices. Deterministic for
// any thread count (tbb).
std::vector<CriticalSegment> contact_segments(const scene::Scene& scene, const FaceBvh& bvh,
                                              double tolerance, ContactStats* stats = nullptr);

// A face B nearly parallel to a receiver A (normals within
// kProximityTiltSine), wholly in front of A, every vertex of B farther from
// A's plane than the contact tolerance (closer it touches, and
// contact_segments takes it) and none farther than kProximityRatio times the
// smaller of the two faces' diameters, hovers over A: light that A reflects
// and receives reaches under B only at grazing angles through a gap that
// narrow, so the light on A falls from its level outside B's outline to
// nearly nothing inside it across a strip a few gaps wide. (The Cornell
// box's lamp, 1 mm under the ceiling, makes such a strip of reflected light
// on it, which elements larger than the gap smear into a dark halo.) No
// wedge of an emitter lies along the outline, since the light that makes the
// step is reflected; so B's outline, projected onto A, and the same outline
// offset kProximityStrip local gaps out and in (B's height over A at each
// vertex: under a tilted B the strip widens along its edges as the gap
// does), are given to the mesher as degree-1 segments (CurveKind::kProximity)
// on A where they lie inside A's interior: the light is continuous but steep
// across the outline, and the rings keep the DOFs of the elements beyond the
// strips off its steep part. docs/contact-curves.md, "Proximity".
constexpr double kProximityRatio = 0.02;
// The strips on either side of the outline, in gaps: at 4 gaps outside a
// long edge of B, B blocks light only below 14 degrees of elevation on its
// side, 1.5% of what a Lambertian receiver gathers from a uniform
// half-space (1 - f(4 g), f below).
constexpr double kProximityStrip = 4;
// Rings also at half and a quarter of the strip (2 and 1 gaps out and in):
// the light across the outline is about that of a half-plane at height g,
// f(x) = (1 + x / sqrt(x^2 + g^2)) / 2 of its level at distance x outside
// (1 - f inside), which goes from 0.5 to 0.85 in the first gap and to 0.95
// in the second; a linear element across the whole strip missed it by up to
// 24% of the level, across these three layers by at most 4.7%
// (docs/contact-curves.md, "Proximity").
constexpr double kProximityInnermostRing = 1;
// The largest tilt of B over A (sine of the angle between their normals,
// 2.9 degrees): across a strip of 4 gaps the gap then changes by at most
// 4 * 0.05 = 20%, so a strip sized by the gap at its own place still holds
// the steep part; and a narrow face standing steeply over A (a sliver whose
// heights stay under the limit only because it is narrow) is left out.
constexpr double kProximityTiltSine = 0.05;

// The proximity segments of every face A, in A's local frame: B's outline
// and the two rings (offset by kProximityStrip times the gap at each of B's
// vertices, mitred; a ring is left out where an offset passes a quarter of
// an edge), clipped to A's open interior, less pieces no longer than
// `tolerance` (the contact tolerance); kind kProximity, degree 1, emitter
// kNoEmitter, occluder = B, vertex = edge = -1; sorted by A, then B, then
// outline, outer ring, inner ring, each in B's edge order. When B's heights
// over A differ by no more than `tolerance`, B's first vertex's height is
// the gap everywhere. stats->pairs counts the faces the BVH query returned,
// stats->segments the segments. Deterministic for any thread count.
std::vector<CriticalSegment> proximity_segments(const scene::Scene& scene, const FaceBvh& bvh,
                                                double tolerance, ContactStats* stats = nullptr);

// Moves the end points of the other critical segments (EV, VE) of each
// face onto the face's contact segments where they are within `tolerance`
// of one: onto its end point if that is within `tolerance`, else onto the
// nearest point of the segment. Shadow edges start at contact lines (the
// shadow of a box standing on the floor starts at its footprint), but the
// wedge pass computes those ends within its own 1e-9 L bands (wedge.cpp),
// while the mesher merges only points closer than 1e-10 of the face's
// diameter (mesh.h kSnapTolerance): left alone, an end 1e-9 L off a contact
// corner is a feature a billionth of the scene wide, which Delaunay
// refinement resolves with a cascade of needle elements. Returns the number
// of end points moved. `contacts` holds contact segments only.
std::size_t snap_to_contacts(const scene::Scene& scene,
                             const std::vector<CriticalSegment>& contacts, double tolerance,
                             std::vector<CriticalSegment>& segments);

}  // namespace penumbra::discontinuity
