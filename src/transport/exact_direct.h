// Exact direct illumination by back-projection (after T. Nishita and
// E. Nakamae, "Half-tone representation of 3-D objects illuminated by area
// sources or polyhedron sources", COMPSAC 1983, and G. Drettakis and E. Fiume,
// "A fast shadow algorithm for area light sources using backprojection",
// SIGGRAPH 1994): seen from a point x, every occluder between x and an
// emitter is projected centrally onto the emitter's plane; the projections are
// subtracted from the emitter with an exact 2-D polygon boolean
// (CGAL Boolean_set_operations_2); Lambert's formula integrated over the
// visible part gives the exact unoccluded-part form factor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::transport {

// Shortcuts to the same bits. None of the options changes any result: the
// BVH finds the same occluders as the plain search (a superset of their
// faces, then the same tests on each) and hands them to the same exact
// computation in the same order; the umbra tests return the 0 that
// computation would have returned (exact_direct.cpp, "Culling and the umbra
// tests"). All false is the plain path, kept for the tests and benchmarks
// that check and measure this (bench/transport_bench.cpp, BM_ExactDirect).
struct ExactDirectOptions {
  // Find the candidate occluders of a (point, emitter) pair with a bounding
  // volume hierarchy over the faces, culled by the shaft (the convex hull of
  // the point and the emitter); false: test every face in turn.
  bool bvh_cull = true;
  // Return 0 as soon as the projection of one convex occluder piece provably
  // covers the whole emitter (exact predicates), without the boolean.
  bool umbra_test = true;
  // When no single piece does, return 0 if the union of the pieces' hulls
  // provably covers the emitter (exact convex clipping, before the boolean;
  // convex emitters only).
  bool union_umbra_test = true;
  // Before searching, try the face whose piece last covered this emitter
  // (per thread): if one of its pieces covers the emitter from this point
  // too, the search would reach that face (it passes every test the search
  // prunes by) and end in the same umbra, so the 0 is returned without the
  // search. Points asked one after another lie close together, and a wall
  // between rooms hides the other room's lights from all of them.
  bool hider_cache = true;
  // With umbra_test: an emitter that one convex piece of a face hides from
  // the whole receiver face (from every point within a margin of the face's
  // bounds, exact_direct_search.cpp piece_hides_region) is answered 0 at
  // every later point of that face, without the cone, the cache or the
  // search: each of them would end in the umbra test's 0 at that piece, if
  // not before. Per thread, for the receiver face whose points are being
  // asked (the mesher and the solve ask a face's points one after another).
  bool receiver_cull = true;
  // For irradiance_in_doubles only, and off by default: the same for a
  // concave face as a whole (a wall with a door notch, cut into triangles
  // that hide a light only together), kept per thread from the last
  // subtraction in doubles that left nothing of the emitter, and tested
  // for a point, a batch and the receiver face (polygon_hides_region).
  // Where the whole face hides the emitter with margins, the exact light is
  // 0 and the subtraction in doubles answers 0 or a sliver of rounding
  // along the triangles' shared diagonals (about 1e-17 of the light). And
  // while an emitter's last pair was covered by several faces together,
  // the search subtracts each face's hulls as it meets them and answers 0
  // once nothing is left (the same subtraction in another order). Not
  // the same bits, so for the mesher's layers alone
  // (pipeline::lit_discontinuity_mesh), whose meshes are checked
  // unchanged (docs/PERFORMANCE.md, "Other rooms' lights").
  bool wall_cull = false;
};

// What the queries did, summed over the calls given the same counters (for
// benchmarks; not thread-safe: one per thread).
struct ExactDirectCounters {
  std::uint64_t pairs = 0;           // (point, emitter) pairs that searched for occluders
  std::uint64_t nodes_visited = 0;   // BVH nodes tested against the shaft
  std::uint64_t faces_tested = 0;    // faces given the whole-face tests
  std::uint64_t faces_in_shaft = 0;  // faces passing them: the occluders in the shaft
  std::uint64_t shadows = 0;         // projected pieces overlapping the emitter's bounds
  std::uint64_t umbrae = 0;          // pairs ended by the umbra test (exactly 0)
  std::uint64_t cached_umbrae = 0;   // of them, by the face that last hid the emitter, unsearched
  std::uint64_t receiver_umbrae = 0;  // of them, by a piece that hides the emitter from the whole receiver
  std::uint64_t wall_umbrae = 0;      // pairs answered 0 by a concave face as a whole (wall_cull)
  std::uint64_t union_umbrae = 0;    // pairs ended by the union umbra test (exactly 0)
  std::uint64_t booleans = 0;        // pairs that ran the CGAL boolean
};

class ExactDirect {
 public:
  explicit ExactDirect(const scene::Scene& scene, const ExactDirectOptions& options = {});
  ~ExactDirect();
  ExactDirect(const ExactDirect&) = delete;
  ExactDirect& operator=(const ExactDirect&) = delete;

  // Form factor from the differential area at x (unit normal n, lying on face
  // `receiver`, or -1 if on no face) to the part of emitter face `emitter`
  // visible from x. Every face other than the receiver and the emitter can
  // occlude, from either side (docs/conventions.md: one-sided polygons block light from
  // behind). Thread-safe (each thread its own `counters`, if any).
  double visible_form_factor(const Vec3& x, const Vec3& n, int receiver, int emitter,
                             ExactDirectCounters* counters = nullptr) const;

  // Direct irradiance H (W/m^2 per channel) at x: sum over emitting faces of
  // exitance * visible form factor, plus point lights I cos(theta) / r^2 where
  // the segment to the light is unobstructed (exact segment-polygon tests).
  Rgb irradiance(const Vec3& x, const Vec3& n, int receiver,
                 ExactDirectCounters* counters = nullptr) const;

  // The same back-projection, with the occluders' projections subtracted
  // from the emitter by cutting convex pieces in doubles instead of CGAL's
  // exact boolean (which it falls back to past 512 pieces): many times
  // faster in penumbrae (docs/PERFORMANCE.md, "The lit mesher's light in
  // doubles"), and equal to irradiance() to rounding (1e-12 of
  // the unoccluded light in the tests), but a sliver that rounding opens
  // between two occluders' pieces counts as light here and not there. For
  // the solve's direct term (DirectLight, DirectMode::kExact) and the mesher's
  // layers (pipeline::lit_discontinuity_mesh); the references (penumbra
  // reference, error) keep irradiance(). Umbrae are exactly 0 as in
  // irradiance(); point lights are tested exactly.
  Rgb irradiance_in_doubles(const Vec3& x, const Vec3& n, int receiver,
                            ExactDirectCounters* counters = nullptr) const;

  // irradiance_in_doubles at `count` points of one receiver (normal n),
  // into out[0, count): the same bits as asking them one by one. For
  // points close together (the five across a column place of the lit
  // mesher's strips): for each emitter, the occluders' BVH is walked once
  // for all of them, and each point tests the faces found as its own
  // search would (exact_direct_search.cpp, walk_for_all).
  void irradiance_in_doubles(const Vec3* x, std::size_t count, const Vec3& n, int receiver,
                             Rgb* out) const;

 private:
  struct SharedWalk;
  double factor(const Vec3& x, const Vec3& n, int receiver, int emitter,
                ExactDirectCounters* counters, bool in_doubles,
                SharedWalk* shared = nullptr) const;
  void walk_for_all(SharedWalk& walk) const;
  // Whether the face that last hid `emitter` hides it from all of x[0, count)
  // (exact_direct.cpp, "The cached face in closed form").
  bool cached_hider_hides(const Vec3* x, std::size_t count, const Vec3& n, int receiver,
                          int emitter) const;
  // The same for the concave face kept by wall_cull.
  bool cached_wall_hides(const Vec3* x, std::size_t count, const Vec3& n, int receiver,
                         int emitter) const;
  Rgb irradiance_impl(const Vec3& x, const Vec3& n, int receiver, ExactDirectCounters* counters,
                      bool in_doubles) const;
  void add_point_lights(const Vec3& x, const Vec3& n, int receiver, Rgb& h) const;
  const scene::Scene& scene;
  ExactDirectOptions options;
  std::vector<int> emitters;
  struct Impl;
  Impl* impl = nullptr;
};

}  // namespace penumbra::transport
