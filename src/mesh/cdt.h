// Private to the mesh module: constrained Delaunay triangulation of one face's
// polygon in its local 2-D frame, refined to a maximum edge length and a
// minimum angle. Two refinements share the input and output types:
//  - mesh_polygon: Ruppert's Delaunay refinement as implemented by CGAL's
//    Delaunay_mesher_2 (J. Ruppert, "A Delaunay refinement algorithm for
//    quality 2-dimensional mesh generation", J. Algorithms 18(3), 1995;
//    CGAL's variant with clusters at small input angles follows Shewchuk,
//    "Delaunay refinement algorithms for triangular mesh generation", Comput.
//    Geom. 22, 2002, section 3.6), in polygon_cdt.cpp. The uniform mesher's,
//    and the discontinuity mesher's fallback.
//  - refine_outside_thin_parts: Ruppert's refinement that leaves thin parts
//    of the domain (narrow strips between nearly parallel constraints, tips
//    of small angles) unrefined for angle, in cdt.cpp. The discontinuity
//    mesher's, whose critical curves make such parts.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "geometry/vec.h"

namespace penumbra::mesh {

// Input points are numbered in one sequence: the corners of `outer` first
// (0..n-1), then the points of `edge_points`, edge by edge, then
// `interior_points`. `segments` refer to points by that number.
struct CdtInput {
  // The polygon: simple, counter-clockwise, at least 3 corners. Its boundary
  // is constrained; only the triangles inside it are meshed.
  std::vector<Vec2> outer;
  // Per outer edge k (outer[k] -> outer[k+1]): further boundary points on it,
  // strictly between its ends, ordered from outer[k] to outer[k+1]. Either
  // empty or one list per edge. They become vertices of the mesh, and the
  // boundary between them stays constrained. A point need not be exactly on
  // the edge (it may be a world point mapped to the frame), but must be far
  // closer to it than to anything else.
  std::vector<std::vector<Vec2>> edge_points;
  // Points strictly inside the polygon that must be vertices of the mesh.
  std::vector<Vec2> interior_points;
  // Constraint segments between input points, inside the polygon; they may
  // end on the boundary only at a corner or an edge point. Crossing segments
  // are split at their (exactly computed, then rounded) intersection.
  std::vector<std::array<int, 2>> segments;
  double max_edge = 0;            // every element edge is at most this long; > 0
  // refine_outside_thin_parts only, optional: the direct light at a point of
  // the domain (thread-safe, >= 0). Sizes the layers across thin strips and
  // the refinement where they end by how much it varies there
  // (kStripLayerExponent, kCornerMiss).
  std::function<double(const Vec2&)> light;
  // Optional with it: the light at several points at once, out[i] =
  // light(p[i]) to the bit (mesh.h, LightSamples).
  std::function<void(const Vec2* p, std::size_t count, double* out)> light_samples;
  // mesh_polygon only, optional: a bound on the edge length at a point of
  // the domain, at most max_edge: a triangle whose longest edge exceeds the
  // bound at its centroid is refined (where refinement may split what it
  // meets: next to constraints left unsplit, only max_edge holds). Must be
  // thread-safe.
  std::function<double(const Vec2&)> size;
  double min_angle_degrees = 20;  // in (0, 20.7]: Ruppert's termination bound
  // True: Ruppert's refinement (CGAL Delaunay_mesher_2), which splits
  // constrained edges that refinement points encroach; the size and angle
  // bounds hold (angle: away from small input angles). False: constrained
  // edges are never split (as CGAL's Delaunay_mesher_no_edge_refinement_2,
  // with a fix: KeepConstrainedEdges in polygon_cdt.cpp); a bad triangle
  // whose refinement point would encroach one stays as it is. The
  // caller then keeps the constraints' pieces at most max_edge / sqrt(2) long,
  // which leaves only too-skinny triangles unrefined, not too-large ones (see
  // uniform_mesher.cpp), and checks CdtMesh::size_bound_met.
  bool split_constraints = true;
  // With split_constraints: stop once refinement has added this many Steiner
  // points (0: no limit), and set CdtMesh::refinement_stopped. Between two
  // constraints nearly parallel at a distance d, Ruppert's refinement adds
  // about length / d points (each piece of one is encroached by the other's
  // vertices until it is about d long): a caller that can meet such input
  // sets a budget and meshes again without splitting constraints.
  std::size_t max_steiner_points = 0;
  // With split_constraints: stop as soon as refinement makes an edge shorter
  // than this (0: never), and set CdtMesh::refinement_stopped. Refinement
  // that collapses towards rounding scale would end in CGAL corrupting its
  // triangulation (polygon_cdt.cpp, RefinementGuard).
  double min_edge_length = 0;
};

struct CdtVertex {
  Vec2 p;
  int input = -1;       // input point number, -1 for a Steiner point the refinement added
  int outer_edge = -1;  // the outer edge the vertex lies on (a corner k: k), -1 inside
};

// A triangle, counter-clockwise. Edge k is v[k] -> v[(k + 1) % 3].
struct CdtTriangle {
  std::array<int, 3> v{};
  std::array<int, 3> outer_edge{-1, -1, -1};  // outer edge an edge lies on, or -1
  // Index into CdtInput::segments, or -1. An edge on several segments (that
  // coincide there to rounding) has the lowest-numbered one.
  std::array<int, 3> segment{-1, -1, -1};
};

struct CdtMesh {
  // Input points first (in input order, a point that repeats an earlier one
  // excepted), then Steiner points.
  std::vector<CdtVertex> vertices;
  std::vector<CdtTriangle> triangles;
  std::vector<int> input_vertex;  // vertex index of each input point
  double min_angle_degrees = 0;   // smallest angle of the triangles
  bool size_bound_met = true;     // every edge <= max_edge (always, if split_constraints)
  // max_steiner_points or min_edge_length reached: the bounds may not hold.
  bool refinement_stopped = false;
};

// Triangulates and refines: every triangle edge is at most `max_edge`; every
// angle is at least `min_angle_degrees` except near input angles smaller than
// about 60 degrees, where Delaunay refinement cannot guarantee it (and, with
// split_constraints false, next to constraints). With split_constraints,
// boundary and segments may gain Steiner points (where refinement splits an
// encroached constrained edge). Deterministic: the same input gives the same
// mesh.
CdtMesh mesh_polygon(const CdtInput& input);

// Number of the first point of `edge_points[edge]` in the input numbering.
int first_edge_point_number(const CdtInput& input, int edge);

// Guarded refinement (max_steiner_points, min_edge_length), as the
// discontinuity mesher and the uniform mesher's faces with constraints use
// it. Refinement that works makes no edge far below the mesher's feature
// size (its tolerance, tol); the guard refuses refinements that would make
// one under kRunawayEdge * tol.
constexpr double kRunawayEdge = 1e-3;

// The Steiner points Delaunay refinement of `in` may add: 1000, 100 per
// input point, and `per_square` per max_edge^2 of the polygon's area, far
// fewer than the millions a runaway would add.
std::size_t steiner_budget(const CdtInput& in, double per_square);

// The length of the longest edge of `mesh`'s triangles (frame coordinates):
// what CdtMesh::size_bound_met compares with max_edge.
double longest_edge(const CdtMesh& mesh);

// Meshing without splitting constraints (split_constraints false) whose
// constraint pieces and boundary pieces are all at most kPieceLength *
// max_edge meets the size bound: a refinement point that encroaches a piece
// of length s sees it at 90 degrees or more, so it is within s / sqrt(2) of
// one of its ends; it is the circumcentre of the triangle being refined,
// whose empty circle holds neither end, so that triangle's circumradius is
// at most s / sqrt(2), its longest edge at most sqrt(2) s <= max_edge: it was
// refined for its angle, not its size, and a triangle too large is always
// refined. Up to rounding: the circumcentre and the pieces' ends are
// rounded, which can let an edge exceed max_edge by a few units in the last
// place, so the meshers check the bound (longest_edge) with a relative
// slack of kSizeBoundSlack, 10^3 times that, and take a larger edge for a
// bug (uniform_mesher.cpp, step 4; face_triangulation.cpp, the fallback).
constexpr double kPieceLength = 0.70710678118654752;  // 1 / sqrt(2), in units of max_edge
constexpr double kSizeBoundSlack = 1e-12;

// Thin parts of a refine_outside_thin_parts input, at h = max_edge *
// kThinFraction: a point is in one when two constraints (segments, or
// boundary pieces between consecutive boundary points) both pass within h of
// it, their lines meet at under kThinAngleDegrees (or are parallel), and it
// lies between them, in their acute angle. That is a strip narrower than
// about 2h between nearly parallel constraints, or the tip of an input angle
// under 60 degrees out to where it is about 2h wide (h / sin(angle / 2) from
// the corner). Pieces of one straight curve put a point on the same side of
// both, so they never make a thin part.
//
// Why 1/16: strips narrower than an eighth of the element size are left
// unrefined for angle. On the paper's scenes and the benchmark's floors, 1/8
// gave fewer elements and 1/32 more (docs/PERFORMANCE.md, "What changed";
// docs/tolerances.md, "Meshing").
constexpr double kThinFraction = 1.0 / 16;
// Ruppert's refinement is guaranteed to end only for input angles of at
// least 60 degrees.
constexpr double kThinAngleDegrees = 60;

// Layers across thin strips, sized by the light (CdtInput::light; without
// it there are none). Refinement leaves a thin strip (a penumbra between two
// shadow boundaries, w wide) one triangle across however small max_edge
// gets, so the error of linear elements there would stay where the strip's
// own width puts it. Layer points (ThinParts::layer_columns) fill it with
// rows parallel to its sides, in columns kLayerColumnSpacing * max_edge
// apart, the rows constrained between consecutive columns.
//
// How many. Across a column the light departs from linear by at most `bend`
// (measured at five points: what one linear element across would miss). k
// layers miss about bend / k^2, so the squared L2 error of a strip L long
// is about L w (bend / k^2)^2; the rest of the face, meshed max_edge,
// misses the light by some M, D^2 of it (D: the face's diameter). With L
// about D the two balance at
//   k = (w / D)^(1 - kStripLayerExponent) * sqrt(bend / M).
// M is measured (Refiner::measure_background_miss: the median miss at the
// centroid of max_edge triangles on a 5 x 5 grid over the face), at least
// 1/16 of V max_edge^2 / (4 D^2), the miss on a light that varies by its
// largest value V over D (V: CdtInput::light's largest value seen). M goes
// as max_edge^2, so k doubles as max_edge halves and the size across, w / k,
// halves with it; for M = V max_edge^2 / (4 D^2) and the parabola from 0 to
// V (bend V / 4) it is max_edge (w / D)^kStripLayerExponent, at a cost of
// about (w / D)^(1/4) of a uniform mesh of the face per strip. Under a
// distant light the rest of a floor is far smoother than that, M smaller,
// and the strips get layers sooner. The 3 mm penumbra of a distant light on a 4 m floor (three such
// strips) gets its first layers at max_edge 0.25 (docs/RESULTS.md); a strip that
// is a small part of a wide smooth penumbra (the nearby light of
// scenes/paper_a_square_light.json) or across which the light is linear
// gets none.
constexpr double kStripLayerExponent = 0.75;
// Strips that get layers: between constraints meeting at under
// kThinAngleDegrees, narrower than about 2 kStripFraction max_edge (a
// ThinParts at h = kStripFraction max_edge), wider than thin parts: a strip
// just wider than a thin part would otherwise get Ruppert's one or two
// elements across where a slightly narrower one gets layers.
constexpr double kStripFraction = 0.25;
// Where a strip ends (a corner of a shadow, curves crossing: the end
// regions of ThinParts::Strip) there is no direction across; the light
// varies over a region about w wide. Where linear interpolation misses it by
// m, that region's squared error is about w^2 m^2, which balances the rest's
// (above) at m = M D / w: a triangle at the end of a thin part is refined
// (in every direction, by its circumcentre, down to the layer size
// max_edge (w / D)^kStripLayerExponent) while its miss at the centroid
// exceeds 4 kCornerMiss M D / w. kCornerMiss 1/16, not 1/4, because the
// miss at the centroid understates the triangle's largest (measured on the
// distant-light scene: docs/tolerances.md, "Meshing").
constexpr double kCornerMiss = 1.0 / 16;
// M for a light that varies by V over D: linear elements max_edge long miss
// the parabola V (1 - (2 x / D)^2) by V max_edge^2 / (4 D^2) at a centroid.
inline double assumed_background_miss(double v, double max_edge, double d) {
  return v * max_edge * max_edge / (4 * d * d);
}
constexpr double kLayerColumnSpacing = 0.5;
// Columns graded towards a feature's ends stop this many strip widths from
// the end.
constexpr double kEndColumnAspect = 2;
// Columns graded towards an end stop this fraction of max-edge from it.
constexpr double kGradedColumnFloor = 1e-4;
// A feature end from which another goes on within this angle is no end of a
// strip (ThinParts::Strip::end; no columns graded towards it).
constexpr double kStraightOnDegrees = 1;
// At most this many layers across a strip: a guard against a runaway where
// a wide strip meets a very fine max_edge, not a size the balance reaches
// on the study's scenes (at most 3, 17, 6 layers on the paper scenes at
// max_edge 0.0625, 3 on the Cornell box at 0.04).
constexpr int kMaxLayers = 64;

struct RefinementStats {
  std::size_t steiner_points = 0;     // vertices refinement added
  std::size_t refinement_points = 0;  // of those, circumcentres
  std::size_t segment_splits = 0;     // of those, midpoints of constrained edges
  std::size_t layer_points = 0;       // of those, layer points of thin strips (cdt.h)
  std::size_t layer_rows = 0;         // constrained segments joining them along strips
  // Refinements the guard refused: a constrained edge or a new edge that
  // would be shorter than min_edge_length, a split that would invert a face
  // flat to rounding next to the edge, a circumcentre hidden behind a
  // constrained edge that neither it nor the face encroaches, or a walk to
  // the circumcentre through a vertex from all four starting points. The
  // face stays as it is.
  std::size_t refused = 0;
  // Triangles at the end: flat to rounding (an altitude under 1e-9 of the
  // coordinates' size), in a thin part (by centroid; not flat), and neither
  // but with an angle under the bound (refused refinements only).
  std::size_t flat_triangles = 0;
  std::size_t thin_triangles = 0;
  std::size_t skinny_thin_triangles = 0;  // of the thin ones, with an angle under the bound
  std::size_t skinny_elsewhere = 0;
  double min_angle_outside_thin_parts = 180;  // of triangles neither flat nor thin
};

// Triangulates and refines as mesh_polygon with split_constraints (which it
// ignores: constrained edges are split where refinement needs it), except
// that, with CdtInput::light, thin strips get layers (kStripLayerExponent)
// and the ends of thin parts are refined by the light (kCornerMiss), and
// triangles in thin parts
// (ThinParts, by centroid), triangles with a layer point for a corner and
// triangles flat to rounding are not refined for angle. Every edge is at
// most max_edge (unless refinement stopped, or a split for size was
// refused); every other triangle has angles of at least min_angle_degrees
// unless the guard refused its refinement (stats). max_steiner_points stops refinement and sets
// CdtMesh::refinement_stopped; min_edge_length is the guard's bound.
// Deterministic: the same input gives the same mesh.
CdtMesh refine_outside_thin_parts(const CdtInput& input, RefinementStats* stats = nullptr);

}  // namespace penumbra::mesh
