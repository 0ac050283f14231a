// Critical curves of direct illumination (Heckbert 1992, sections 2.1-2.3):
// the VE and EV events of every emitter with every occluder that can
// matter, as line segments on the receiving faces, and the EEE events of
// polygon emitters (eee.h) as polylines of segments.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

enum class CurveKind : std::uint8_t {
  kEV,       // wedge of an emitter vertex and an occluder edge
  kVE,       // wedge of an occluder vertex and an emitter edge
  kContact,  // a face touching or crossing another (degree 0)
  kPlane,    // the plane of an occluder face, where the face is seen edge-on (degree 1)
  kProximity,  // the outline of a face hovering close over another, and its rings (degree 1)
  kEEE,        // an emitter edge and two skew occluder edges (eee.h; degree 2)
};

// "EV", "VE", "contact", "plane", "proximity", "EEE": the names lines.json and solution.json use.
const char* curve_kind_name(CurveKind kind);
// The kind of a name curve_kind_name gives; false for any other string.
bool parse_curve_kind(const std::string& name, CurveKind& kind);

// The `emitter` of a contact segment, which no light made: the most negative
// int, which no point light index (-1 - k) can reach. lines.json writes it
// as null.
constexpr int kNoEmitter = std::numeric_limits<int>::min();

// A critical segment on one face, in that face's local 2-D frame (Face::frame).
struct CriticalSegment {
  int face = -1;   // receiver (index in Scene::faces)
  Vec2 a, b;       // end points, face-local
  int degree = 2;  // 0, 1 or 2 (paper 2.2)
  // Emitting face, or -(1 + point light index) for point lights; kNoEmitter
  // for a contact segment.
  int emitter = -1;
  CurveKind kind = CurveKind::kEV;
  // Face whose vertex or edge made the wedge; for a contact segment, the
  // face that touches or crosses the receiver (contact.h).
  int occluder = -1;
  // The wedge's apex vertex and edge: for EV, emitter vertex index and
  // occluder edge index (edge k = vertices k, k+1 of the occluder face); for
  // VE, occluder vertex index and emitter edge index; for a face plane, the
  // face's vertex or edge whose wedge found it (the other -1); -1 for
  // contact.
  // A point light is one vertex, index 0. An occluder edge or vertex shared
  // by several faces of one object is named by its first face (in face
  // order). A degree-1 segment is the union of the coincident wedges of one
  // coplanar (emitter edge, occluder edge) pair on one receiver; it names the
  // first of those wedges.
  int vertex = -1, edge = -1;
  // EEE (eee.h): `occluder` and `edge` name occluder edge a (the one nearer
  // the emitter along the lines), `occluder2` and `edge2` occluder edge b,
  // `emitter_edge` the emitter edge (edge k = vertices k, k+1), and `vertex`
  // is -1. `curve` numbers the polyline the segment is a piece of (its
  // pieces are consecutive, in order along it, and share their ends). All
  // four are -1 for the other kinds.
  int occluder2 = -1, edge2 = -1, emitter_edge = -1, curve = -1;
};

struct CriticalOptions {
  // Drop (emitter, occluder) pairs whose largest possible effect on direct
  // irradiance is below this fraction of the emitter's largest contribution
  // (docs/significance.md), and, with element_size h > 0, those whose
  // shadow can hold, over all receivers together, less light than this
  // fraction of what an h x h patch gets at the emitter's largest
  // contribution. 0 keeps everything.
  double significance = 0;
  // The mesh's element size (its max-edge) for the power bound above; 0
  // leaves the power bound out.
  double element_size = 0;
  // Add the contact and intersection curves of faces touching or crossing
  // each other (contact.h, docs/contact-curves.md).
  bool contact = true;
  // Add the EEE events of polygon emitters (eee.h).
  bool eee = true;
  // Skip the EEE triples shown blocked all along (eee.h; the same output
  // either way, only slower without: off to check that).
  bool eee_culls = true;
  // Leave out the occluders that one other face hides from the whole light
  // (a lamp's view of the rooms behind its room's walls): the same output,
  // fewer wedges (critical_culling.cpp, drop_hidden_faces; off to check that).
  bool hidden_culls = true;
  // With significance and an element size: leave out, a BVH node at a time,
  // the faces the power bound drops (out of the light's reach): the same
  // occluders kept, without a look at every face of the scene per light
  // (critical_culling.cpp; off to check that, and for the benchmark).
  bool reach_culls = true;
};

struct CriticalStats {
  std::uint64_t wedges = 0;           // wedges built
  std::uint64_t candidate_pairs = 0;  // (emitter, occluder) pairs considered
  std::uint64_t culled_pairs = 0;     // dropped by significance
  std::uint64_t power_culled_pairs = 0;  // of those, by the power bound alone, looked at one by one
  // Of the culled: pairs the power bound dropped a whole BVH node of at
  // once (out of the light's reach, not looked at one by one).
  std::uint64_t out_of_reach_pairs = 0;
  // Not in culled_pairs: pairs the power bound would drop, kept as a face
  // sharing a vertex with a kept face of its object (the outline of the
  // kept face's shadow, docs/significance.md).
  std::uint64_t outline_pairs = 0;
  std::uint64_t hidden_pairs = 0;     // dropped: one face hides the occluder from the whole light
  // Faces whose bounds passed a wedge's spatial query and were intersected
  // with its plane, summed over wedges (face_visits / wedges is the cost of
  // the 2-D visibility pass per wedge).
  std::uint64_t face_visits = 0;
  // Contact curves (contact.h): face pairs tested exactly after the BVH
  // query, segments emitted, and end points of EV and VE segments moved
  // onto them (snap_to_contacts).
  std::uint64_t contact_pairs = 0;
  std::uint64_t contact_segments = 0;
  std::uint64_t contact_snapped_ends = 0;
  // Proximity curves (contact.h, proximity_segments): segments emitted.
  std::uint64_t proximity_segments = 0;
  // EEE events (eee.h): (emitter edge, occluder edge) pairs whose shadow
  // region was queried, of them those with one face across their shaft
  // (their triples not looked for), the triples of the others shown blocked
  // all along, the triples traced, polylines and pieces emitted.
  std::uint64_t eee_pairs = 0;
  std::uint64_t eee_blocked_pairs = 0;
  std::uint64_t eee_blocked_triples = 0;
  std::uint64_t eee_triples = 0;
  std::uint64_t eee_curves = 0;
  std::uint64_t eee_segments = 0;
  double seconds = 0;
};

// All critical segments of the scene, sorted by face, then in generation
// order (emitters in face order, then point lights; per emitter, occluder
// objects in order of first face; per pair, EV wedges by emitter vertex and
// occluder edge, then VE wedges by occluder vertex and emitter edge, then the
// united degree-1 segments; then with options.eee the EEE polylines of every
// polygon emitter, in emitter order, eee.h). Deterministic for any thread count (tbb).
// Segments lie on the front of their receiver, where the light reaches it;
// a receiver's back side receives nothing (one-sided faces). With
// options.contact, each face's contact segments (contact.h) follow its
// other segments, sorted as contact_segments sorts them, and the other
// segments' end points within the contact tolerance of a contact segment
// are moved onto it (snap_to_contacts), and its proximity segments follow
// (proximity_segments).
std::vector<CriticalSegment> critical_segments(const scene::Scene& scene,
                                               const CriticalOptions& options,
                                               CriticalStats* stats = nullptr);

}  // namespace penumbra::discontinuity
