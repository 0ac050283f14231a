// Private to the mesh module: constrained Delaunay triangulation of one face's
// polygon in its local 2-D frame, refined to a maximum edge length and a
// minimum angle. Shared by the uniform mesher and the discontinuity mesher
// (which feeds the critical segments of a face's arrangement as constraints).
//
// Algorithm: Ruppert's Delaunay refinement as implemented by CGAL's
// Delaunay_mesher_2 (J. Ruppert, "A Delaunay refinement algorithm for quality
// 2-dimensional mesh generation", J. Algorithms 18(3), 1995; CGAL's variant
// with clusters at small input angles follows Shewchuk, "Delaunay refinement
// algorithms for triangular mesh generation", Comput. Geom. 22, 2002, section
// 3.6). The implementation is in uniform_mesher.cpp, the module's only CGAL
// translation unit.
#pragma once

#include <array>
#include <cstddef>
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
  double min_angle_degrees = 20;  // in (0, 20.7]: Ruppert's termination bound
  // True: Ruppert's refinement (CGAL Delaunay_mesher_2), which splits
  // constrained edges that refinement points encroach; the size and angle
  // bounds hold (angle: away from small input angles). False: constrained
  // edges are never split (as CGAL's Delaunay_mesher_no_edge_refinement_2,
  // with a fix: KeepConstrainedEdges in uniform_mesher.cpp); a bad triangle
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
  // triangulation (uniform_mesher.cpp, RefinementGuard).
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

}  // namespace penumbra::mesh
