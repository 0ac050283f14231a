// The discontinuity mesher: P. S. Heckbert, "Discontinuity Meshing for
// Radiosity", Third Eurographics Workshop on Rendering, 1992, section 2.3.
// Per face, the critical segments and the face boundary form a planar
// subdivision (the paper's winged-edge structure built by a sweep: here CGAL's
// Arrangement_2 on the exact-constructions kernel, which docs/dependencies.md found
// necessary); its regions are then triangulated by the constrained Delaunay
// refinement of cdt.h, with the arrangement's edges as constraints.
//
// Snapping (the robustness core). Critical segments come from floating-point
// geometry: curves that should coincide (the paper's figure 6: two degree-2
// curves that merge into one degree-1 curve), meet (a shadow edge ending on
// another) or end on the boundary miss each other by rounding, 1e-15 or so.
// Left alone, the exact arrangement turns each miss into a sliver region or a
// stub a few ulps long, which Delaunay refinement then tries to resolve with
// elements of that size. So, with tol = kSnapTolerance * face diameter, the
// arrangement is built, checked, snapped and built again until
//   (I1) no two of its vertices are closer than tol, and
//   (I2) no vertex is closer than tol to an edge it is not an end of.
// Together they bound every region's width from below by tol (the narrowest
// place between two non-adjacent edges is at an end of one of them), away from
// corners where two edges meet at a small angle (a wedge, not a sliver); and
// since rounding the vertices to doubles moves them by far less than tol, the
// rounded edges cross nowhere but at shared vertices, as cdt.h wants.
// Each pass fixes what it finds, as snap rounding does (Hobby 1999; iterated
// snap rounding, Halperin and Packer 2002) but with the arrangement's own
// vertices as the hot points instead of a grid, so that face corners stay
// where they are:
//  - vertices closer than tol form clusters (union-find), each represented by
//    one member: a boundary point given as input (corner, shared boundary
//    split) before a point on the boundary, before an end point of a segment,
//    before a crossing; the other members move to it, and every curve through
//    a member is rerouted through it. Two input boundary points never merge.
//  - a vertex closer than tol to a boundary edge moves onto it (its
//    projection), and the boundary gains that point: the boundary itself
//    never moves by more than rounding.
//  - an edge of critical curves closer than tol to a vertex is rerouted
//    through the vertex (T-junctions that missed, and near-collinear
//    overlapping segments: the longer one is bent through the shorter one's
//    end points, after which the two overlap exactly and the arrangement
//    merges them into one edge carrying both).
// Moves are at most about tol, so curves stay within about tol of their
// input. Only vertices and edges inside the face or within tol of its
// boundary take part: clipped parts farther out do not matter. Rerouting can
// bring an edge near another vertex, hence the passes (one when there is
// nothing to snap, two to four in the tests; at most kMaxSnapRounds, then the
// face is meshed as it is and counted in
// DiscontinuityMeshStats::unsnapped_faces). Of two coinciding segments the
// earlier one in the input stays exactly where it was.
//
// Triangulation: refine_outside_thin_parts (cdt.h, cdt.cpp) with the
// arrangement's vertices and edges; critical edges carry their degree through
// CdtTriangle::segment. Ruppert's refinement to max_edge and 20 degrees,
// except that thin parts of the arrangement are refined for size only:
// strips narrower than about max_edge / 8 between critical curves (or the
// boundary) that are nearly parallel, and the tips of angles under 60
// degrees between them, which Delaunay refinement can fill only with
// elements as small as the strip is wide (a penumbra 3 mm wide under a
// distant light, the shadow strip of a box edge 1 mm above the floor, two
// shadow edges leaving a common point at 0.07 degrees). Their elements are
// long and thin across the strip, which is where the radiosity varies. Should
// refinement reach its Steiner budget anyway, the face is meshed again
// without splitting constraints, which keeps the size bound and gives up the
// angle bound next to them
// (DiscontinuityMeshStats::faces_without_constraint_splitting; no face in
// the tests and benchmarks).
//
// Why 1e-10 of the face diameter: rounding errors of the critical-segment
// computation are about 1e-15 relative (1e-12 at grazing wedges), so misses
// are far below it, and a real feature that thin shows in no lighting, so
// merging it loses nothing. Curves move by less than tol per snap, but
// clusters chain and passes add up: with near-coincident occluders (random
// scenes of the pipeline tests) a 1e-9 tolerance moved curves by up to 1.4
// tolerances; 1e-10 keeps every curve within 1e-9 of its input, the
// coverage mesh.h promises. A feature between tol and a few tol survives,
// and refinement resolves it with elements of about its size.
//
// Conformity between faces of one object: the boundary pre-splits of the
// uniform mesher (boundary_points.h) are boundary points of the arrangement,
// so faces sharing an edge share those vertices to the bit. Points that only
// one face has on a shared edge (ends of its critical segments, boundary
// snaps, and Steiner points where refinement split a boundary edge for angle)
// are not handed to the neighbour: the meshes may meet there in T-junctions.
#include <CGAL/Arr_consolidated_curve_data_traits_2.h>
#include <CGAL/Arr_extended_dcel.h>
#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <queue>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "geometry/polygon.h"
#include "mesh/boundary_points.h"
#include "mesh/cdt.h"
#include "mesh/mesh.h"
#include "util/check.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::mesh {
namespace {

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
// emitter on both sides; measured on the Cornell floor, from 0.118 down to
// 0 across the 22 degrees between a face plane and two EV curves behind the
// tall block), and was measured constant to 0.5% (at 0.1 mm from the apex)
// between two face planes or a plane and the footprint. So each angle at an
// apex that has a degree-2 curve on one side is cut into equal sectors no
// wider than kFanSectorDegrees by rays kFanRadius * max_edge long (at
// most half the shortest degree-0 curve at the apex: in a furnished office,
// rays half a max-edge long from every foot crossed the other legs' grids,
// six times the elements), and kFanRings rings at radii halving from there
// join the rays
// and the angle's sides: a polar grid whose cells have the same shape at
// every radius (a sector's width and a ring's depth both grow as r; cells
// about six times deeper than wide, as the light varies far less along a
// ray than across), so that only the innermost ring's elements touch the
// apex. The grid's edges are constraints of the triangulation and no
// discontinuity (degree kFanDegree, kNoCurve in the mesh): the function
// stays continuous across them.
// Why 5 degrees, a half max-edge and five rings (measured on the Cornell
// box's floor, direct light at 434 points 3 to 12 mm around the blocks'
// feet, RMS error of the quadratic solution relative to the floor's
// brightest value, with the mesh's element count; without fans 2.3% and
// 3,500): sectors of 3, 5 and 8 degrees 0.012%, 0.020% and 0.074% (about
// 6,680, 5,530 and 4,670 elements); four rings instead of five 0.044%; rays a
// quarter of max-edge long, the same, but linear elements 1.5 times the
// error in front of the tall block; a whole max-edge, 0.045%
// (tests/pipeline/discontinuity_pipeline_test.cpp, the blocks' feet).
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
double round_coordinate(const Epeck::FT& x) {
  const std::pair<double, double> i = CGAL::to_interval(x);
  if (i.first == i.second) return i.first;
  return CGAL::to_double(CGAL::exact(x));
}

// A uniform grid of vertex indices over the vertices' bounding box (CSR).
class VertexGrid {
 public:
  VertexGrid(const std::vector<SnapVertex>& vertices, const std::vector<int>& items, double tol) {
    lo = Vec2(INFINITY, INFINITY);
    Vec2 hi(-INFINITY, -INFINITY);
    for (int i : items) {
      lo = Vec2(std::min(lo.x, vertices[i].p.x), std::min(lo.y, vertices[i].p.y));
      hi = Vec2(std::max(hi.x, vertices[i].p.x), std::max(hi.y, vertices[i].p.y));
    }
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, tol});
    // About one vertex per cell, cells at least 4 tol wide (so a tol
    // neighbourhood spans at most 2 x 2 of them), at most 2^11 a side.
    h = std::max(4 * tol, extent / std::sqrt(double(items.size()) + 1));
    nx = std::min(2048, int((hi.x - lo.x) / h) + 1);
    ny = std::min(2048, int((hi.y - lo.y) / h) + 1);
    h = std::max(h, std::max((hi.x - lo.x) / nx, (hi.y - lo.y) / ny) * (1 + 1e-12));
    start.assign(std::size_t(nx) * ny + 1, 0);
    for (int i : items) ++start[cell(vertices[i].p) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    cells.resize(items.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i : items) cells[fill[cell(vertices[i].p)]++] = i;
  }

  int cx(double x) const { return std::clamp(int(std::floor((x - lo.x) / h)), 0, nx - 1); }
  int cy(double y) const { return std::clamp(int(std::floor((y - lo.y) / h)), 0, ny - 1); }

  // Calls visit(i) for the vertices in the cells of column ix, rows iy0..iy1.
  template <typename Visit>
  void visit_column(int ix, int iy0, int iy1, Visit&& visit) const {
    for (int iy = iy0; iy <= iy1; ++iy) {
      const std::size_t c = std::size_t(iy) * nx + ix;
      for (int k = start[c]; k < start[c + 1]; ++k) visit(cells[k]);
    }
  }

  // Calls visit(i) for the vertices in the cells that the segment a-b, grown
  // by r, overlaps (column by column, so a long edge costs its length in
  // cells, not its bounding box's area).
  template <typename Visit>
  void visit_segment(const Vec2& a, const Vec2& b, double r, Visit&& visit) const {
    const double x_min = std::min(a.x, b.x), x_max = std::max(a.x, b.x);
    const int ix0 = cx(x_min - r), ix1 = cx(x_max + r);
    for (int ix = ix0; ix <= ix1; ++ix) {
      double y0, y1;
      if (a.x == b.x) {
        y0 = std::min(a.y, b.y);
        y1 = std::max(a.y, b.y);
      } else {
        // The segment's y over the column's x range, widened by r.
        const double xa = std::max(x_min, lo.x + ix * h - r),
                     xb = std::min(x_max, lo.x + (ix + 1) * h + r);
        const double ta = std::clamp((xa - a.x) / (b.x - a.x), 0.0, 1.0),
                     tb = std::clamp((xb - a.x) / (b.x - a.x), 0.0, 1.0);
        const double ya = a.y + (b.y - a.y) * ta, yb = a.y + (b.y - a.y) * tb;
        y0 = std::min(ya, yb);
        y1 = std::max(ya, yb);
      }
      visit_column(ix, cy(y0 - r), cy(y1 + r), visit);
    }
  }

 private:
  Vec2 lo;
  double h = 1;
  int nx = 1, ny = 1;
  std::vector<int> start, cells;
  std::size_t cell(const Vec2& p) const { return std::size_t(cy(p.y)) * nx + cx(p.x); }
};

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Boundary pieces are at most this long, in units of max_edge (the uniform
// mesher's kPieceLength: refinement for size then never splits them).
constexpr double kPieceLength = 0.70710678118654752;  // 1 / sqrt(2)

// Refinement that works makes no edge far below the arrangement's feature
// size (tol); the guard refuses refinements that would make one under this
// many tol (cdt.h, min_edge_length).
constexpr double kRunawayEdge = 1e-3;

// The Steiner points Delaunay refinement may add to a face (cdt.h,
// max_steiner_points): far more than refinement adds, which is about one per
// max_edge^2 of area for the size bound and under one per input point in the
// benchmark's floors (thin parts are not refined for angle), far fewer than
// the millions a runaway would.
std::size_t steiner_budget(const CdtInput& in) {
  std::size_t points = in.outer.size() + in.interior_points.size();
  for (const std::vector<Vec2>& pts : in.edge_points) points += pts.size();
  const double area = std::abs(signed_area(in.outer));
  return 1000 + 100 * points + std::size_t(20 * area / (in.max_edge * in.max_edge));
}

// The position of edge point `number` (cdt.h numbering).
Vec2 edge_point(const CdtInput& in, int number) {
  int first = int(in.outer.size());
  for (const std::vector<Vec2>& pts : in.edge_points) {
    if (number < first + int(pts.size())) return pts[number - first];
    first += int(pts.size());
  }
  PENUMBRA_CHECK(false);
  return {};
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
             const LightFunction& light)
      : face(face),
        face_index(face_index),
        light(light),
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
  void add_fan_curves() {
    if (max_edge <= 0) return;
    const double near = 16 * tol;  // an end on a curve: snap_to_contacts put it there
    struct Direction {
      double angle;
      Vec2 unit;
      bool degree_two;
    };
    // Apices: a corner of the degree-0 curves (two of them end there and
    // none goes on straight: the contact outline of an object standing on
    // the face turns there, at the foot of its edge) at which two or more
    // curves of degree 1 or 2 end, one of them of degree 2. Where a shadow
    // edge meets a straight degree-0 curve (a T-junction, or the point
    // between two pieces of one line) the light on either side has a
    // limit: no fan. Ends are found through a list sorted by x, so a face
    // with many curves costs O(n log n) here, and one without degree-0
    // curves nothing.
    struct End {
      double x;
      int segment;  // index into segments
      bool first;   // its end a (else b)
    };
    std::vector<End> ends;
    bool any_jump = false;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      any_jump = any_jump || segments[i]->degree == 0;
      ends.push_back({segments[i]->a.x, int(i), true});
      ends.push_back({segments[i]->b.x, int(i), false});
    }
    if (!any_jump) return;
    std::sort(ends.begin(), ends.end(), [](const End& p, const End& q) {
      return p.x < q.x || (p.x == q.x && (p.segment < q.segment || (p.segment == q.segment && p.first > q.first)));
    });
    // Calls visit(segment, its end at p?, the other end) for every segment
    // with an end within `near` of p.
    auto for_each_end_at = [&](const Vec2& p, auto&& visit) {
      auto it = std::lower_bound(ends.begin(), ends.end(), p.x - near,
                                 [](const End& e, double x) { return e.x < x; });
      for (; it != ends.end() && it->x <= p.x + near; ++it) {
        const CriticalSegment* z = segments[std::size_t(it->segment)];
        const Vec2& here = it->first ? z->a : z->b;
        if (length(here - p) <= near) visit(*z, it->first ? z->b : z->a);
      }
    };
    std::vector<Vec2> apices;
    std::vector<double> reaches;  // per apex: its grid's radius
    for (const End& e : ends) {
      const CriticalSegment* s0 = segments[std::size_t(e.segment)];
      if (s0->degree != 0) continue;
      const Vec2 p = e.first ? s0->a : s0->b;
      std::vector<Vec2> jumps;  // unit directions of the degree-0 curves from p
      int ending = 0, ending_two = 0;
      for_each_end_at(p, [&](const CriticalSegment& z, const Vec2& other) {
        const double len = length(other - p);
        if (!(len > near)) return;
        if (z.degree == 0) {
          jumps.push_back((other - p) * (1 / len));
        } else {
          ++ending;
          ending_two += z.degree == 2;
        }
      });
      if (jumps.size() < 2 || ending < 2 || ending_two < 1) continue;
      // The grid stays within half the shortest degree-0 curve from p (the
      // object's own outline), so that it does not reach other objects.
      double reach = kFanRadius * max_edge;
      for_each_end_at(p, [&](const CriticalSegment& z, const Vec2& other) {
        if (z.degree == 0) reach = std::min(reach, 0.5 * length(other - p));
      });
      bool straight = false;
      for (std::size_t i = 0; i < jumps.size(); ++i)
        for (std::size_t j = 0; j < i; ++j) straight = straight || dot(jumps[i], jumps[j]) < -1 + 1e-12;
      if (straight) continue;
      // In order of x: a point found before is among the last ones.
      bool known = false;
      for (auto q = apices.rbegin(); q != apices.rend() && q->x >= p.x - near && !known; ++q)
        known = length(*q - p) <= near;
      if (!known) {
        apices.push_back(p);
        reaches.push_back(reach);
      }
    }
    const double pi = std::acos(-1.0);
    for (std::size_t a = 0; a < apices.size(); ++a) {
      const Vec2& apex = apices[a];
      const double radius = reaches[a];
      std::vector<Direction> dirs;
      auto add = [&](const Vec2& towards, bool degree_two) {
        const Vec2 d = towards - apex;
        const double len = length(d);
        if (!(len > near)) return;
        dirs.push_back({std::atan2(d.y, d.x), d * (1 / len), degree_two});
      };
      for_each_end_at(apex, [&](const CriticalSegment& z, const Vec2& other) { add(other, z.degree == 2); });
      const int n = corner_count();
      for (int k = 0; k < n; ++k) {
        const Vec2 &a = face.local[k], &b = face.local[(k + 1) % n];
        if (distance_to_segment(apex, a, b) > near) continue;
        add(a, false);
        add(b, false);
      }
      if (dirs.size() < 2) continue;
      std::sort(dirs.begin(), dirs.end(),
                [](const Direction& x, const Direction& y) { return x.angle < y.angle; });
      // Coincident curves (to 1e-9 rad): one side, of degree 2 if any is.
      std::vector<Direction> sides;
      for (const Direction& d : dirs) {
        if (!sides.empty() && d.angle - sides.back().angle < 1e-9) {
          sides.back().degree_two = sides.back().degree_two || d.degree_two;
          continue;
        }
        sides.push_back(d);
      }
      if (sides.size() > 1 && sides.front().angle + 2 * pi - sides.back().angle < 1e-9) {
        sides.front().degree_two = sides.front().degree_two || sides.back().degree_two;
        sides.pop_back();
      }
      if (sides.size() < 2) continue;
      for (std::size_t i = 0; i < sides.size(); ++i) {
        const Direction& lo = sides[i];
        const Direction& hi = sides[(i + 1) % sides.size()];
        if (!lo.degree_two && !hi.degree_two) continue;
        double gap = hi.angle - lo.angle;
        if (gap <= 0) gap += 2 * pi;
        if (gap >= pi) continue;  // no fan: a straight curve through the apex on one side
        // Inside the face only (the apex may be on its boundary).
        const Vec2 mid = apex + (lo.unit + hi.unit) * (0.25 * radius / std::max(1e-3, length(lo.unit + hi.unit)));
        if (!point_in_polygon(face.local, mid)) continue;
        const int sectors = int(std::ceil(gap / (kFanSectorDegrees * pi / 180) - 1e-9));
        if (sectors < 2) continue;
        std::vector<Vec2> units{lo.unit};
        for (int j = 1; j < sectors; ++j) {
          const double t = lo.angle + gap * j / sectors;
          units.push_back(Vec2(std::cos(t), std::sin(t)));
        }
        units.push_back(hi.unit);
        // Rays (the sides are curves already), from the innermost ring out.
        for (int j = 1; j < sectors; ++j) {
          Curve c;
          c.degree = kFanDegree;
          c.points.push_back(apex);
          for (int r = kFanRings - 1; r >= 0; --r) c.points.push_back(apex + units[j] * std::ldexp(radius, -r));
          curves.push_back(std::move(c));
        }
        for (int r = 0; r < kFanRings; ++r) {
          Curve c;
          c.degree = kFanDegree;
          for (const Vec2& u : units) c.points.push_back(apex + u * std::ldexp(radius, -r));
          curves.push_back(std::move(c));
        }
      }
    }
  }

  // Builds the arrangement of the curves' pieces, all at once (sweep), and
  // reads it into doubles: vertices, edges with their pieces, which
  // arrangement faces are inside the face.
  Snapshot build() {
    pieces.clear();
    first_piece.assign(curves.size() + 1, 0);
    std::vector<Traits::Curve_2> input;
    for (std::size_t c = 0; c < curves.size(); ++c) {
      first_piece[c] = int(pieces.size());
      const std::vector<Vec2>& pts = curves[c].points;
      for (std::size_t j = 0; j + 1 < pts.size(); ++j) {
        pieces.push_back({int(c), pts[j], pts[j + 1]});
        input.emplace_back(SegmentTraits::Curve_2(Epeck::Point_2(pts[j].x, pts[j].y),
                                                  Epeck::Point_2(pts[j + 1].x, pts[j + 1].y)),
                           int(pieces.size()) - 1);
      }
    }
    first_piece[curves.size()] = int(pieces.size());
    Arrangement arr;
    CGAL::insert(arr, input.begin(), input.end());
    PENUMBRA_DCHECK(arr.is_valid());  // CGAL's own consistency check, debug builds only

    Snapshot s;
    std::unordered_set<Vec2, PointHash> fixed;
    std::unordered_map<Vec2, int, PointHash> end_points;  // -> first curve
    for (std::size_t c = 0; c < curves.size(); ++c)
      for (const Vec2& p : curves[c].points) {
        if (curves[c].edge >= 0)
          fixed.insert(p);
        else
          end_points.emplace(p, int(c));  // curves in order: the first one stays
      }
    for (auto v = arr.vertices_begin(); v != arr.vertices_end(); ++v) {
      v->set_data(int(s.vertices.size()));
      SnapVertex sv;
      sv.p = Vec2(round_coordinate(v->point().x()), round_coordinate(v->point().y()));
      s.vertices.push_back(sv);
    }
    for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
      e->set_data(int(s.edges.size()));
      e->twin()->set_data(int(s.edges.size()));
      SnapEdge se;
      se.a = e->source()->data();
      se.b = e->target()->data();
      for (int piece : e->curve().data()) {
        se.pieces.push_back(piece);
        const Curve& c = curves[pieces[piece].curve];
        if (c.edge >= 0) {
          ++se.boundary_pieces;
          for (int v : {se.a, se.b})
            s.vertices[v].boundary_edge = std::min(s.vertices[v].boundary_edge, c.edge);
        } else {
          se.degree = std::min(se.degree, c.degree);
        }
      }
      std::sort(se.pieces.begin(), se.pieces.end());
      s.edges.push_back(std::move(se));
    }

    // Inside: an odd number of boundary curves crossed on the way from the
    // unbounded face (as mesh_polygon marks its domain).
    for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) f->set_data(-1);
    std::queue<Arrangement::Face_handle> queue;
    arr.unbounded_face()->set_data(0);
    queue.push(arr.unbounded_face());
    auto visit_ccb = [&](Arrangement::Face_handle f, Arrangement::Ccb_halfedge_circulator first) {
      Arrangement::Ccb_halfedge_circulator h = first;
      do {
        const Arrangement::Face_handle g = h->twin()->face();
        if (g->data() < 0) {
          g->set_data(f->data() ^ (s.edges[h->data()].boundary_pieces & 1));
          queue.push(g);
        }
      } while (++h != first);
    };
    while (!queue.empty()) {
      const Arrangement::Face_handle f = queue.front();
      queue.pop();
      for (auto c = f->outer_ccbs_begin(); c != f->outer_ccbs_end(); ++c) visit_ccb(f, *c);
      for (auto c = f->inner_ccbs_begin(); c != f->inner_ccbs_end(); ++c) visit_ccb(f, *c);
    }
    for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
      PENUMBRA_CHECK_GE(f->data(), 0);  // every face reached
      s.regions += f->data() == 1;
    }
    for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
      SnapEdge& se = s.edges[e->data()];
      se.inside = e->face()->data() == 1 || e->twin()->face()->data() == 1;
      if (se.inside) s.vertices[se.a].inside = s.vertices[se.b].inside = true;
    }
    for (SnapVertex& v : s.vertices) {
      v.relevant = v.inside || distance_to_boundary(face.local, v.p) < tol;
      if (fixed.count(v.p)) {
        v.cls = kFixed;
      } else if (v.boundary_edge != INT_MAX) {
        v.cls = kOnBoundary;
      } else if (auto it = end_points.find(v.p); it != end_points.end()) {
        v.cls = kEndPoint;
        v.owner = it->second;
      } else {
        v.cls = kCrossing;
      }
    }
    for (SnapEdge& e : s.edges)
      e.relevant = e.inside || (s.vertices[e.a].relevant && s.vertices[e.b].relevant);
    return s;
  }

  enum class SnapResult {
    kClean,    // (I1) and (I2) hold
    kChanged,  // curves snapped: build again
    kStuck,    // violations found, but snapping them changed nothing
  };

  // One snapping pass (file comment).
  SnapResult snap_once(const Snapshot& s, DiscontinuityMeshStats& stats) {
    const int nv = int(s.vertices.size());
    std::vector<int> relevant;
    for (int i = 0; i < nv; ++i)
      if (s.vertices[i].relevant) relevant.push_back(i);
    if (relevant.empty()) return SnapResult::kClean;
    const VertexGrid grid(s.vertices, relevant, tol);
    auto distance = [&](int i, int j) { return length(s.vertices[i].p - s.vertices[j].p); };

    // (I1): clusters of vertices closer than tol. Two distinct input boundary
    // points are never joined directly (the face's own geometry is not ours
    // to change).
    UnionFind clusters(nv);
    bool any_pair = false;
    for (int i : relevant) {
      const Vec2 p = s.vertices[i].p;
      for (int ix = grid.cx(p.x - tol); ix <= grid.cx(p.x + tol); ++ix)
        grid.visit_column(ix, grid.cy(p.y - tol), grid.cy(p.y + tol), [&](int j) {
          if (j <= i || distance(i, j) >= tol) return;
          if (s.vertices[i].cls == kFixed && s.vertices[j].cls == kFixed &&
              s.vertices[i].p != s.vertices[j].p)
            return;
          clusters.join(i, j);
          any_pair = true;
        });
    }
    std::vector<Vec2> pos(nv);
    std::vector<char> pinned(nv, 0), in_cluster(nv, 0);
    for (int i = 0; i < nv; ++i) pos[i] = s.vertices[i].p;
    std::size_t moved = 0;
    if (any_pair) {
      std::unordered_map<int, std::vector<int>> members;
      for (int i : relevant) members[clusters.find(i)].push_back(i);
      for (int root : relevant) {
        auto it = members.find(root);
        if (it == members.end() || it->second.size() < 2) continue;
        const std::vector<int>& m = it->second;
        std::vector<int> fixed;
        for (int i : m)
          if (s.vertices[i].cls == kFixed) fixed.push_back(i);
        for (int i : m) {
          in_cluster[i] = pinned[i] = 1;
          int to = i;
          if (!fixed.empty()) {
            // To the nearest input boundary point (ties: the first).
            if (s.vertices[i].cls != kFixed)
              for (int f : fixed)
                if (to == i || distance(i, f) < distance(i, to)) to = f;
          } else {
            // By class, then the end point of the earliest segment (so that
            // of two coinciding segments the first one stays as it was), then
            // position.
            for (int j : m) {
              const SnapVertex &a = s.vertices[j], &b = s.vertices[to];
              if (std::tie(a.cls, a.owner, a.p.x, a.p.y) < std::tie(b.cls, b.owner, b.p.x, b.p.y))
                to = j;
            }
          }
          pos[i] = s.vertices[to].p;
          moved += pos[i] != s.vertices[i].p;
        }
      }
    }

    // (I2): vertices closer than tol to an edge they are not an end of, and
    // not within tol of its ends (that is (I1)'s business). Edges with an end
    // in a cluster wait for the next pass, as do vertices in one.
    struct Near {
      int v, e;
      double d;
    };
    std::vector<Near> near;
    {
      std::vector<int> stamp(nv, -1);
      for (int e = 0; e < int(s.edges.size()); ++e) {
        const SnapEdge& se = s.edges[e];
        if (!se.relevant || in_cluster[se.a] || in_cluster[se.b]) continue;
        const Vec2 a = s.vertices[se.a].p, b = s.vertices[se.b].p;
        grid.visit_segment(a, b, tol, [&](int v) {
          if (v == se.a || v == se.b || stamp[v] == e || in_cluster[v]) return;
          stamp[v] = e;
          const Vec2 p = s.vertices[v].p;
          const double d = distance_to_segment(p, a, b);
          if (d < tol && length(p - a) >= tol && length(p - b) >= tol) near.push_back({v, e, d});
        });
      }
    }
    std::vector<std::vector<Vec2>> inserted(s.edges.size());
    // Onto the boundary: the nearest boundary edge of each vertex that is not
    // on the boundary already.
    {
      std::vector<int> best(nv, -1);
      std::vector<double> best_d(nv, INFINITY);
      for (const Near& n : near)
        if (s.edges[n.e].boundary_pieces > 0 && s.vertices[n.v].cls >= kEndPoint &&
            n.d < best_d[n.v]) {
          best[n.v] = n.e;
          best_d[n.v] = n.d;
        }
      for (int v = 0; v < nv; ++v) {
        if (best[v] < 0) continue;
        const SnapEdge& se = s.edges[best[v]];
        const Vec2 a = s.vertices[se.a].p, b = s.vertices[se.b].p, ab = b - a;
        const double t = std::clamp(dot(s.vertices[v].p - a, ab) / dot(ab, ab), 0.0, 1.0);
        pos[v] = a + ab * t;
        pinned[v] = 1;
        inserted[best[v]].push_back(pos[v]);
        ++moved;
      }
    }
    // Critical edges rerouted through the vertices near them.
    std::size_t rerouted = 0;
    for (const Near& n : near)
      if (s.edges[n.e].boundary_pieces == 0) {
        inserted[n.e].push_back(pos[n.v]);
        pinned[n.v] = 1;
        ++rerouted;
      }
    if (moved == 0 && rerouted == 0 && !any_pair) return SnapResult::kClean;

    // New polylines: each piece from its (moved) start to its (moved) end,
    // through the pinned vertices on it and the points inserted into its
    // edges, in order along it.
    std::unordered_map<Vec2, int, PointHash> vertex_at;
    for (int i = 0; i < nv; ++i) vertex_at.emplace(s.vertices[i].p, i);
    auto mapped = [&](const Vec2& p) {
      auto it = vertex_at.find(p);
      return it == vertex_at.end() ? p : pos[it->second];
    };
    std::vector<std::vector<int>> piece_edges(pieces.size());
    for (int e = 0; e < int(s.edges.size()); ++e)
      if (s.edges[e].relevant)
        for (int piece : s.edges[e].pieces) piece_edges[piece].push_back(e);
    bool changed = false;
    for (std::size_t c = 0; c < curves.size(); ++c) {
      std::vector<Vec2> out;
      auto emit = [&](const Vec2& p) {
        if (out.empty() || out.back() != p) out.push_back(p);
      };
      for (int piece = first_piece[c]; piece < first_piece[c + 1]; ++piece) {
        const Piece& pc = pieces[piece];
        const Vec2 dir = pc.b - pc.a;
        auto param = [&](const Vec2& p) { return dot(p - pc.a, dir); };
        std::vector<std::pair<double, Vec2>> items;
        for (int e : piece_edges[piece]) {
          for (int v : {s.edges[e].a, s.edges[e].b})
            if (pinned[v] && s.vertices[v].p != pc.a && s.vertices[v].p != pc.b)
              items.emplace_back(param(s.vertices[v].p), pos[v]);
          for (const Vec2& q : inserted[e]) items.emplace_back(param(q), q);
        }
        std::sort(items.begin(), items.end(), [](const auto& x, const auto& y) {
          return std::tie(x.first, x.second.x, x.second.y) <
                 std::tie(y.first, y.second.x, y.second.y);
        });
        emit(mapped(pc.a));
        for (const auto& item : items) emit(item.second);
        emit(mapped(pc.b));
      }
      if (out.size() < 2) out.clear();  // snapped to a point
      if (out != curves[c].points) {
        changed = true;
        curves[c].points = std::move(out);
      }
    }
    for (int k = 0; k < corner_count(); ++k) PENUMBRA_CHECK(!curves[k].points.empty());
    stats.snapped_points += moved + rerouted;
    return changed ? SnapResult::kChanged : SnapResult::kStuck;
  }

  // The constrained Delaunay refinement of the face with the snapped
  // arrangement's edges as constraints, and the mesh in world coordinates.
  void triangulate(const Snapshot& s, FaceResult& result) const {
    const int n = corner_count();
    const int nv = int(s.vertices.size());
    std::unordered_map<Vec2, int, PointHash> vertex_at;
    for (int i = 0; i < nv; ++i)
      if (s.vertices[i].inside) vertex_at.emplace(s.vertices[i].p, i);
    std::vector<int> number(nv, -1);  // CdtInput point number of each vertex
    CdtInput in;
    in.outer = face.local;
    in.edge_points.resize(n);
    std::vector<Vec3> world;  // per point number
    for (int k = 0; k < n; ++k) {
      auto it = vertex_at.find(face.local[k]);
      PENUMBRA_CHECK(it != vertex_at.end());  // corners never move
      number[it->second] = k;
      world.push_back(face.vertices[k]);
    }
    // Boundary vertices by edge, in order along it.
    std::vector<std::vector<std::pair<double, int>>> on_edge(n);
    for (int i = 0; i < nv; ++i) {
      const SnapVertex& v = s.vertices[i];
      if (!v.inside || number[i] >= 0 || v.boundary_edge == INT_MAX) continue;
      const int k = v.boundary_edge;
      on_edge[k].emplace_back(dot(v.p - face.local[k], face.local[(k + 1) % n] - face.local[k]), i);
    }
    for (int k = 0; k < n; ++k) {
      std::sort(on_edge[k].begin(), on_edge[k].end());
      for (const auto& [t, i] : on_edge[k]) {
        const Vec2 p = s.vertices[i].p;
        number[i] = int(world.size());
        in.edge_points[k].push_back(p);
        auto w = split_world.find(p);
        world.push_back(w != split_world.end() ? w->second : boundary_point_world(face, k, p));
      }
    }
    for (int i = 0; i < nv; ++i)
      if (s.vertices[i].inside && number[i] < 0) {
        number[i] = int(world.size());
        in.interior_points.push_back(s.vertices[i].p);
        world.push_back(face.frame.to_world(s.vertices[i].p));
      }
    // Arrangement edges on critical curves, by degree: where two coincide to
    // rounding (they cross at a tiny angle), mesh_polygon labels an element
    // edge with the lower-numbered one, so the lower degree.
    std::vector<int> curve_degree;                // per such edge: its degree,
    std::vector<std::array<int, 2>> curve_edges;  //   its end points' numbers,
    std::vector<char> curve_on_boundary;          //   whether it lies on the boundary
    for (int d = 0; d <= kFanDegree; ++d)
      for (const SnapEdge& e : s.edges)
        if (e.inside && e.degree == d) {
          curve_edges.push_back({number[e.a], number[e.b]});
          curve_degree.push_back(e.degree);
          curve_on_boundary.push_back(e.boundary_pieces > 0);
        }
    in.segments = curve_edges;
    in.max_edge = max_edge;
    in.min_angle_degrees = 20;
    in.split_constraints = true;
    in.max_steiner_points = steiner_budget(in);
    in.min_edge_length = kRunawayEdge * tol;
    if (light)
      in.light = [this](const Vec2& p) { return light(face_index, face.frame.to_world(p)); };
    RefinementStats refinement;
    CdtMesh cdt = refine_outside_thin_parts(in, &refinement);
    std::vector<int> degree = curve_degree;  // per segment of the input meshed

    // Refinement leaves thin parts (strips between nearly parallel curves,
    // tips of small angles between them) and faces flat to rounding
    // unrefined for angle (cdt.h, refine_outside_thin_parts). The two inputs
    // on which CGAL's Ruppert refinement (mesh_polygon) used to run away now
    // refine with a few dozen Steiner points: constraints nearly parallel
    // over a long stretch but farther apart than tol (regression test
    // NearlyParallelSegmentsFartherApartThanTheTolerance: two segments from
    // one point, 5e-7 apart 0.8 m away), and a segment 1.7 degrees from one
    // edge of a 63-degree corner, where CGAL's clusters and midpoint splits
    // encroached on each other down to edges 1e-81 long (regression test
    // RefinementCascadeNextToACluster).
    //
    // Should refinement still stop at the Steiner budget (steiner_budget),
    // or miss the size bound because the guard refused a split (never seen),
    // the face is meshed again without splitting constrained edges (as the
    // uniform mesher's step 4), its inner critical edges cut beforehand into
    // pieces at most max_edge / sqrt(2) long (boundary pieces are that short
    // already). That keeps the size bound (uniform_mesher.cpp, kPieceLength)
    // and gives up the angle bound next to constraints.
    const bool fall_back = cdt.refinement_stopped || !cdt.size_bound_met;
    if (!fall_back) {
      result.stats.steiner_points += refinement.steiner_points;
      result.stats.layer_points += refinement.layer_points;
      result.stats.layer_rows += refinement.layer_rows;
      result.stats.refused_refinements += refinement.refused;
      result.stats.thin_elements += refinement.thin_triangles;
      result.stats.flat_elements += refinement.flat_triangles;
      result.stats.skinny_elements_elsewhere += refinement.skinny_elsewhere;
      result.stats.min_angle_outside_thin_parts = std::min(
          result.stats.min_angle_outside_thin_parts, refinement.min_angle_outside_thin_parts);
    } else {
      ++result.stats.faces_without_constraint_splitting;
      const std::size_t point_count = world.size();
      for (double piece = kPieceLength * max_edge;; piece *= 0.5) {
        world.resize(point_count);
        CdtInput cut = in;
        cut.segments.clear();
        degree.clear();
        const int first_interior = int(point_count - in.interior_points.size());
        auto local = [&](int number) {
          if (number < n) return in.outer[number];
          if (number < first_interior) return edge_point(in, number);
          return in.interior_points[number - first_interior];
        };
        for (std::size_t i = 0; i < curve_edges.size(); ++i) {
          const auto [na, nb] = curve_edges[i];
          const Vec2 pa = local(na), pb = local(nb);
          const int parts =
              curve_on_boundary[i] ? 1 : std::max(1, int(std::ceil(length(pb - pa) / piece)));
          int prev = na;
          for (int j = 1; j <= parts; ++j) {
            int next = nb;
            if (j < parts) {
              const Vec2 q = pa + (pb - pa) * (double(j) / parts);
              next = int(world.size());
              cut.interior_points.push_back(q);
              world.push_back(face.frame.to_world(q));
            }
            cut.segments.push_back({prev, next});
            degree.push_back(curve_degree[i]);
            prev = next;
          }
        }
        cut.split_constraints = false;
        cdt = mesh_polygon(cut);
        // Never seen to miss the size bound; if it does, shorter pieces.
        if (cdt.size_bound_met || piece < 0.05 * max_edge) break;
      }
    }

    for (const CdtVertex& v : cdt.vertices) {
      Vec3 p;
      if (v.input >= 0)
        p = world[v.input];
      else if (v.outer_edge >= 0)
        p = boundary_point_world(face, v.outer_edge, v.p);
      else
        p = face.frame.to_world(v.p);
      result.vertices.push_back({p, v.p, face_index});
    }
    for (const CdtTriangle& t : cdt.triangles) {
      Element e;
      e.face = face_index;
      for (int k = 0; k < 3; ++k) {
        e.v[k] = t.v[k];
        const int d = t.segment[k] >= 0 ? degree[t.segment[k]] : -1;
        // A fan grid edge (kFanDegree) is a constraint but no curve.
        e.edge_degree[k] = d >= 0 && d < kFanDegree ? std::int8_t(d)
                           : t.outer_edge[k] >= 0   ? kBoundary
                                                    : kNoCurve;
      }
      result.elements.push_back(e);
    }
  }
};
}  // namespace

Mesh discontinuity_mesh(const scene::Scene& scene, const std::vector<CriticalSegment>& segments,
                        double max_edge, DiscontinuityMeshStats* stats,
                        const LightFunction& light) {
  const auto start = std::chrono::steady_clock::now();
  if (!(max_edge > 0) || !std::isfinite(max_edge))
    throw InputError("--max-edge",
                     "the maximum element edge must be a positive number of metres, not " +
                         std::to_string(max_edge));
  const std::size_t face_count = scene.faces.size();
  for (const scene::Face& face : scene.faces) {
    PENUMBRA_CHECK_GE(face.vertices.size(), 3u);
    PENUMBRA_CHECK_EQ(face.local.size(), face.vertices.size());  // finish_face was called
  }

  // Segments by face, in input order; those that cannot reach into the face
  // (bounding boxes apart by more than tol) or are shorter than tol (they
  // would snap to a point) are left out.
  std::vector<std::vector<const CriticalSegment*>> by_face(face_count);
  for (const CriticalSegment& s : segments) {
    PENUMBRA_CHECK(s.face >= 0 && std::size_t(s.face) < face_count);
    PENUMBRA_CHECK(std::isfinite(s.a.x) && std::isfinite(s.a.y) && std::isfinite(s.b.x) &&
                   std::isfinite(s.b.y));
    PENUMBRA_CHECK(s.degree >= 0 && s.degree <= 2);
    by_face[s.face].push_back(&s);
  }
  tbb::parallel_for(std::size_t(0), face_count, [&](std::size_t f) {
    const scene::Face& face = scene.faces[f];
    const double tol = kSnapTolerance * polygon_diameter(face.vertices);
    Vec2 lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
    for (const Vec2& p : face.local) {
      lo = Vec2(std::min(lo.x, p.x), std::min(lo.y, p.y));
      hi = Vec2(std::max(hi.x, p.x), std::max(hi.y, p.y));
    }
    std::erase_if(by_face[f], [&](const CriticalSegment* s) {
      return length(s->b - s->a) <= tol || std::max(s->a.x, s->b.x) < lo.x - tol ||
             std::min(s->a.x, s->b.x) > hi.x + tol || std::max(s->a.y, s->b.y) < lo.y - tol ||
             std::min(s->a.y, s->b.y) > hi.y + tol;
    });
  });

  const std::vector<std::vector<std::vector<Vec3>>> splits =
      shared_boundary_points(scene, max_edge);
  std::vector<FaceResult> results(face_count);
  tbb::parallel_for(std::size_t(0), face_count, [&](std::size_t f) {
    FaceMesher mesher(scene.faces[f], int(f), splits[f], by_face[f], max_edge, light);
    results[f] = mesher.run();
  });

  // Faces in order, so the mesh does not depend on thread scheduling.
  Mesh mesh;
  DiscontinuityMeshStats total;
  total.segments = segments.size();
  for (FaceResult& r : results) {
    const int base = int(mesh.vertices.size());
    mesh.vertices.insert(mesh.vertices.end(), r.vertices.begin(), r.vertices.end());
    for (Element& e : r.elements) {
      for (int& v : e.v) v += base;
      mesh.elements.push_back(e);
    }
    total.arrangement_vertices += r.stats.arrangement_vertices;
    total.arrangement_edges += r.stats.arrangement_edges;
    total.arrangement_faces += r.stats.arrangement_faces;
    total.snapped_points += r.stats.snapped_points;
    total.snap_rounds = std::max(total.snap_rounds, r.stats.snap_rounds);
    total.unsnapped_faces += r.stats.unsnapped_faces;
    total.faces_without_constraint_splitting += r.stats.faces_without_constraint_splitting;
    total.steiner_points += r.stats.steiner_points;
    total.layer_points += r.stats.layer_points;
    total.layer_rows += r.stats.layer_rows;
    total.refused_refinements += r.stats.refused_refinements;
    total.thin_elements += r.stats.thin_elements;
    total.flat_elements += r.stats.flat_elements;
    total.skinny_elements_elsewhere += r.stats.skinny_elements_elsewhere;
    total.min_angle_outside_thin_parts =
        std::min(total.min_angle_outside_thin_parts, r.stats.min_angle_outside_thin_parts);
  }
  finish_mesh(mesh, face_count);
  total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = total;
  return mesh;
}

}  // namespace penumbra::mesh
