// FaceMesher, the discontinuity mesher of one face (discontinuity_mesher.cpp
// says how it works), and the exact arrangement and snapshot types it works
// on. Internal to the mesh module. Its members are defined in four files:
// run and the curves in discontinuity_mesher.cpp; the polar grids at fan
// apices in fan_grids.cpp; building the arrangement and a snapping pass in
// snap_rounding.cpp; the triangulation of the snapped arrangement in
// face_triangulation.cpp.
#pragma once

#include <CGAL/Arr_consolidated_curve_data_traits_2.h>
#include <CGAL/Arr_extended_dcel.h>
#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/vec.h"
#include "mesh/cdt.h"
#include "mesh/mesh.h"
#include "util/check.h"
#include "util/rng.h"

namespace penumbra::mesh::detail {

using discontinuity::CriticalSegment;
using Epeck = CGAL::Exact_predicates_exact_constructions_kernel;
using SegmentTraits = CGAL::Arr_segment_traits_2<Epeck>;
// Curve data: the number of the input piece; overlapping pieces merge into
// one edge whose data lists them all.
using Traits = CGAL::Arr_consolidated_curve_data_traits_2<SegmentTraits, int>;
// Vertex and halfedge data: index into Snapshot; face data: inside (1) or not.
using Dcel = CGAL::Arr_extended_dcel<Traits, int, int, int>;
using Arrangement = CGAL::Arrangement_2<Traits, Dcel>;

constexpr int kMaxSnapRounds = 12;

// Fans (the polar grid at a fan apex; docs/architecture.md, "The
// discontinuity mesh"). At a point where curves of degree 2 end on a corner
// of the degree-0 curves (the foot of a box's vertical edge on the floor:
// the EV wedges of the edge with the emitter's vertices and the planes of
// its two faces all contain the foot), the light has no limit: approached
// along direction theta it tends to f(theta), the light past the edge's
// image through the point straight above. Near the apex the light is
// f(theta) + O(r), so its gradient grows as 1/r and an element touching the
// apex, whose DOF there holds one value (f of its own direction:
// basis/dofs.h), misses f across its whole angle, however small the
// element; elements farther out miss f's curvature across theirs. Between
// two consecutive curves at the apex f varies where one of them is of
// degree 2 (an EV or VE event of the apex's edge: its image crosses the
// emitter on both sides; on the Cornell floor it falls to 0 between a face
// plane and two EV curves behind the tall block), and was measured nearly
// constant between two face planes or a plane and the footprint
// (docs/PERFORMANCE.md, "Fans at the blocks' feet"). So each angle at an
// apex that has a degree-2 curve on one side is cut into equal sectors no
// wider than kFanSectorDegrees by rays kFanRadius * max_edge long (at
// most half the shortest degree-0 curve at the apex: in a furnished office,
// rays half a max-edge long from every foot crossed the other legs' grids
// and multiplied the elements), and kFanRings rings at radii halving from there
// join the rays
// and the angle's sides: a polar grid whose cells have the same shape at
// every radius (a sector's width and a ring's depth both grow as r; cells
// about six times deeper than wide, as the light varies far less along a
// ray than across), so that only the innermost ring's elements touch the
// apex. The grid's edges are constraints of the triangulation and no
// discontinuity (degree kFanDegree, kNoCurve in the mesh): the function
// stays continuous across them.
// Why 5 degrees, a half max-edge and five rings: on the Cornell box's
// floor around the blocks' feet, narrower sectors cost many more elements
// for a smaller gain, wider sectors, fewer rings and longer rays left more
// error, and shorter rays more error for linear elements (docs/tolerances.md,
// "Meshing"; docs/PERFORMANCE.md, "Fans at the blocks' feet";
// tests/pipeline/discontinuity_pipeline_test.cpp, the blocks' feet).
constexpr double kFanSectorDegrees = 5;
constexpr double kFanRadius = 0.5;
constexpr int kFanRings = 5;
// The degree of a fan grid curve: above every critical curve's, so that
// where one coincides with a critical curve the critical degree wins.
constexpr int kFanDegree = 3;

// Vertex classes, in their order of priority to represent a cluster.
enum VertexClass : int {
  kFixed = 0,       // a point of the boundary polyline: corner, shared split, earlier snap
  kOnBoundary = 1,  // on a boundary edge, not a point of its polyline
  kEndPoint = 2,    // a point of a critical curve's polyline
  kCrossing = 3,    // anything else: where curves cross
};

// Hashing doubles by their bits (+0.0 for -0.0, so that equal points agree).
struct PointHash {
  std::size_t operator()(const Vec2& p) const {
    const std::uint64_t x = std::bit_cast<std::uint64_t>(p.x + 0.0),
                        y = std::bit_cast<std::uint64_t>(p.y + 0.0);
    return std::size_t(Rng::mix(x) ^ (y * 0x9e3779b97f4a7c15ULL));
  }
};

// A boundary edge of the face, or a critical segment, as a polyline in the
// face's frame. Snapping inserts points into it.
struct Curve {
  std::vector<Vec2> points;  // consecutive points distinct; empty once snapped to nothing
  int edge = -1;             // boundary curve of face edge `edge`; -1: critical
  int degree = 0;            // of a critical curve
};

struct Piece {
  int curve;
  Vec2 a, b;
};

struct SnapVertex {
  Vec2 p;  // rounded to double
  int cls = kCrossing;
  int owner = INT_MAX;  // kEndPoint: the first critical curve it is a point of
  bool inside = false;  // on an edge with a side inside the face
  // Takes part in snapping: inside, or outside but within tol of the face
  // boundary (the end of a segment that overshoots it, or a segment along
  // the boundary on its outer side).
  bool relevant = false;
  int boundary_edge = INT_MAX;  // smallest face edge whose boundary curve passes through it
};

struct SnapEdge {
  int a = -1, b = -1;  // vertex indices
  std::vector<int> pieces;
  int boundary_pieces = 0;
  int degree = INT_MAX;   // lowest degree of its critical pieces
  bool inside = false;    // a side inside the face
  bool relevant = false;  // inside, or both ends relevant
};

// One pass's arrangement, in doubles.
struct Snapshot {
  std::vector<SnapVertex> vertices;
  std::vector<SnapEdge> edges;
  std::size_t regions = 0;
};

// A coordinate of an arrangement vertex rounded to double, from its exact
// value unless that is a double already. Not from its interval: how tight
// that is depends on what was evaluated exactly before (debug builds'
// checks evaluate more), so the result would too; and CGAL::to_double on the
// lazy kernel accepts intervals 1e-5 wide relative to the value.
inline double round_coordinate(const Epeck::FT& x) {
  const std::pair<double, double> i = CGAL::to_interval(x);
  if (i.first == i.second) return i.first;
  return CGAL::to_double(CGAL::exact(x));
}

// What meshing one face produced, before the faces are put together.
struct FaceResult {
  std::vector<Vertex> vertices;
  std::vector<Element> elements;  // vertex indices local to the face
  DiscontinuityMeshStats stats;
};

class FaceMesher {
 public:
  FaceMesher(const scene::Face& face, int face_index, const std::vector<std::vector<Vec3>>& splits,
             const std::vector<const CriticalSegment*>& segments, double max_edge,
             const LightFunction& light, const LightSamples& light_samples)
      : face(face),
        face_index(face_index),
        light(light),
        light_samples(light_samples),
        splits(splits),
        segments(segments),
        max_edge(max_edge),
        tol(kSnapTolerance * polygon_diameter(face.vertices)) {}

  FaceResult run() {
    FaceResult result;
    result.stats.segments = segments.size();
    make_curves();
    Snapshot snap;
    int round = 0;
    for (;;) {
      snap = build();
      ++round;
      const SnapResult r = snap_once(snap, result.stats);
      if (r == SnapResult::kClean) break;
      if (r == SnapResult::kStuck || round == kMaxSnapRounds) {
        if (r == SnapResult::kChanged) snap = build();
        ++result.stats.unsnapped_faces;
        break;
      }
    }
    result.stats.snap_rounds = round;
    for (const SnapVertex& v : snap.vertices) result.stats.arrangement_vertices += v.inside;
    for (const SnapEdge& e : snap.edges) result.stats.arrangement_edges += e.inside;
    result.stats.arrangement_faces = snap.regions;
    triangulate(snap, result);
    return result;
  }

 private:
  const scene::Face& face;
  const int face_index;
  const LightFunction& light;
  const LightSamples& light_samples;
  const std::vector<std::vector<Vec3>>& splits;
  const std::vector<const CriticalSegment*>& segments;
  const double max_edge;
  const double tol;

  std::vector<Curve> curves;
  std::vector<Piece> pieces;
  std::vector<int> first_piece;  // per curve, its first piece; pieces of a curve are consecutive
  std::unordered_map<Vec2, Vec3, PointHash> split_world;  // shared boundary splits: frame -> world

  int corner_count() const { return int(face.vertices.size()); }

  void make_curves() {
    const int n = corner_count();
    for (int k = 0; k < n; ++k) {
      Curve c;
      c.edge = k;
      c.points.push_back(face.local[k]);
      for (const Vec3& w : splits[k]) {
        const Vec2 p = face.frame.to_local(w);
        if (p != c.points.back()) c.points.push_back(p);
        split_world.emplace(p, w);
      }
      if (face.local[(k + 1) % n] != c.points.back()) c.points.push_back(face.local[(k + 1) % n]);
      curves.push_back(std::move(c));
    }
    for (const CriticalSegment* s : segments) {
      Curve c;
      c.degree = s->degree;
      c.points = {s->a, s->b};
      curves.push_back(std::move(c));
    }
    add_fan_curves();
  }

  // The polar grids at the face's fan apices (kFanSectorDegrees above).
  void add_fan_curves();
  // Where an EEE polyline leaving `apex` with segment `first` is first
  // `radius` from it (fan_grids.cpp).
  Vec2 point_on_polyline(const CriticalSegment& first, const Vec2& apex, double radius) const;

  // Builds the arrangement of the curves' pieces, all at once (sweep), and
  // reads it into doubles: vertices, edges with their pieces, which
  // arrangement faces are inside the face.
  Snapshot build();

  enum class SnapResult {
    kClean,    // (I1) and (I2) hold
    kChanged,  // curves snapped: build again
    kStuck,    // violations found, but snapping them changed nothing
  };

  // One snapping pass (file comment).
  SnapResult snap_once(const Snapshot& s, DiscontinuityMeshStats& stats);

  // The constrained Delaunay refinement of the face with the snapped
  // arrangement's edges as constraints, and the mesh in world coordinates.
  void triangulate(const Snapshot& s, FaceResult& result) const;
};

}  // namespace penumbra::mesh::detail
