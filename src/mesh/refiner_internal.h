// Refiner, the Delaunay refinement behind refine_outside_thin_parts
// (cdt.h; cdt.cpp says how and why it works), and the CGAL triangulation it
// works on. Internal to the mesh module. Its members are defined in three
// files: building the triangulation, marking the domain and the output in
// cdt.cpp; the layer points of thin strips (add_layers,
// measure_background_miss) in strip_layers.cpp; the refinement loop (the bad
// faces' queue, the walk to a circumcentre, splits of constrained edges) in
// refinement_loop.cpp.
#pragma once

#ifndef CGAL_NO_CDT_2_WARNING
#define CGAL_NO_CDT_2_WARNING  // debug builds: no message per constraint intersection
#endif

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <queue>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "geometry/vec.h"
#include "mesh/cdt.h"
#include "mesh/cdt_internal.h"
#include "mesh/thin_parts.h"

namespace penumbra::mesh::detail {

// ---------------------------------------------------------------------------
// The triangulation.

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

struct VertexInfo {
  int id = -1;          // creation order: deterministic keys for edge labels
  int input = -1;       // input point number, -1 for Steiner points
  int outer_edge = -1;  // outer edge the vertex lies on, -1 inside
  int out = -1;         // index in CdtMesh::vertices (+1; 0: used, not numbered yet)
  bool layer = false;   // a layer point of a thin strip (Refiner::add_layers)
  double light = -1;    // CdtInput::light there, once asked (Refiner::light_at)
};
struct FaceInfo {
  int parity = -1;  // boundary edges crossed from the infinite face, mod 2; -1 not reached
  bool in_domain = false;
  // CdtInput::light at the centroid, for the face of these three vertex ids
  // (a flip gives a face object new vertices).
  double light = -1;
  std::array<int, 3> light_of{-1, -1, -1};
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<
    K, CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// Exact_intersections_tag: crossing segments (none after the discontinuity
// mesher's snapping, but the input does not promise it) are split at exactly
// computed intersections.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_intersections_tag>;
using Vh = Cdt::Vertex_handle;
using Fh = Cdt::Face_handle;

inline Vec2 position(Vh v) { return Vec2(v->point().x(), v->point().y()); }
inline K::Point_2 point(const Vec2& p) { return K::Point_2(p.x, p.y); }

// What an edge lies on: an outer edge, an input segment (the lowest-numbered
// one where several coincide), or both.
struct Label {
  int outer_edge = -1;
  int segment = -1;
};

class Refiner {
 public:
  Refiner(const CdtInput& in, double thin_size, RefinementStats& stats)
      : in(in), thin(in, thin_size), strips(in, in.max_edge * kStripFraction), stats(stats) {}

  CdtMesh run() {
    build();
    add_layers();
    refine();
    return output();
  }

 private:
  const CdtInput& in;
  const ThinParts thin;
  // Strips that get layers, and their ends (kStripFraction): with the light
  // only.
  const ThinParts strips;
  RefinementStats& stats;
  Cdt cdt;
  std::vector<Vh> vh;                               // per input point
  std::vector<std::vector<Vh>> chain;               // per outer edge: corner, edge points, corner
  std::unordered_map<std::uint64_t, Label> labels;  // constrained edges, by vertex ids
  int next_id = 0;
  std::size_t input_vertices = 0;
  double eps = 0;
  double max_edge_squared = 0, sine_squared = 0;
  double flat_squared = 0;  // squared altitude under which a face is flat to rounding
  Vec2 lo, hi;              // the input points' bounding box
  double diameter = 0;      // its diagonal (D in cdt.h)
  double light_scale = 0;   // the largest value of CdtInput::light seen before refinement
  // The light's miss at the centroid of linear interpolation on triangles of
  // side max_edge over the face (kStripLayerExponent's background): the
  // median over a 5 x 5 grid of them, of those wholly inside the polygon (a
  // few may straddle a penumbra; the median keeps them out), and at least
  // 1/16 of that of a light of the scale's, V max_edge^2 / (4 D^2). 0 (use
  // the latter) if fewer than 5 fit.
  double background_miss = 0;
  double measure_background_miss() const;
  // Flat to rounding: an altitude under 1e-9 of the coordinates' size.
  bool flat(const Vec2& a, const Vec2& b, const Vec2& c) const {
    const double twice_area = cross(b - a, c - a);
    const double longest2 = std::max({dot(b - a, b - a), dot(c - b, c - b), dot(a - c, a - c)});
    return twice_area * twice_area < flat_squared * longest2;
  }
  double light_at(Vh v) const {
    if (v->info().light < 0) v->info().light = in.light(position(v));
    return v->info().light;
  }

  // Bad faces, worst first (as CGAL's Delaunay_mesher_2 takes them): too
  // large before too skinny, larger before smaller, skinnier before less
  // skinny, then in the order found (the sequence number, for determinism).
  struct Queued {
    Fh f;
    std::array<Vh, 3> v;
    int kind;      // 0: too large, 1: too skinny, 2: missing the light where a strip ends
    // kind 0: minus the longest squared edge; 1: sin^2 of the smallest
    // angle; 2: minus the light's miss at the centroid over the miss allowed
    double value;
    std::uint64_t sequence;
    bool operator>(const Queued& o) const {
      return std::tie(kind, value, sequence) > std::tie(o.kind, o.value, o.sequence);
    }
  };
  std::priority_queue<Queued, std::vector<Queued>, std::greater<Queued>> queue;
  std::uint64_t sequence = 0;

  void number(Vh v) {
    if (v->info().id < 0) v->info().id = next_id++;
  }

  void build();

  // The domain: faces reached from the infinite face across an odd number
  // of boundary edges (as mesh_polygon marks it).
  void mark_domain();

  const Label* label(Fh f, int i) const {
    auto it =
        labels.find(edge_key(f->vertex(Cdt::cw(i))->info().id, f->vertex(Cdt::ccw(i))->info().id));
    return it == labels.end() ? nullptr : &it->second;
  }
  bool on_boundary(Fh f, int i) const {
    const Label* l = label(f, i);
    return l && l->outer_edge >= 0;
  }

  // Badness of an inside face: too large, or too skinny outside thin parts.
  // sin^2 of the smallest angle of the triangle p: the smallest angle is
  // opposite the shortest edge, and sin^2 of it is (2 area)^2 over the
  // product of the other two squared lengths (as CGAL's criteria compute it).
  static double smallest_sine_squared(const Vec2 p[3]) {
    double len2[3];
    for (int k = 0; k < 3; ++k) {
      const Vec2 e = p[(k + 2) % 3] - p[(k + 1) % 3];  // opposite vertex k
      len2[k] = dot(e, e);
    }
    const int s = int(std::min_element(len2, len2 + 3) - len2);
    const double twice_area = cross(p[1] - p[0], p[2] - p[0]);
    return twice_area * twice_area / (len2[(s + 1) % 3] * len2[(s + 2) % 3]);
  }

  enum class Bad { kNo, kSize, kShape, kStripEnd };
  Bad badness(Fh f) const {
    double value;
    return badness(f, value);
  }
  Bad badness(Fh f, double& value) const;

  // Layer points and rows keep this fraction of the gap between a column's
  // points away from other vertices and constraints.
  static constexpr double kLayerClearance = 0.25;
  static bool has_layer_point(Fh f) {
    return f->vertex(0)->info().layer || f->vertex(1)->info().layer || f->vertex(2)->info().layer;
  }

  // Layer points of thin strips (ThinParts::layer_columns), before
  // refinement: each column's feet split the constrained edges they lie on
  // (so that the column is a line of vertices from side to side, and the
  // Delaunay triangulation between two columns is layered instead of fanned
  // out from the sides' own vertices), then its inner points, those strictly
  // inside the domain and off every vertex and constraint.
  void add_layers();

  void push_if_bad(Fh f);
  void push_star(Vh v);
  // The face queued is still there (a face with the same three vertices is
  // the same triangle).
  static bool alive(const Queued& q) {
    for (int k = 0; k < 3; ++k)
      if (q.f->vertex(k) != q.v[std::size_t(k)]) return false;
    return true;
  }

  // Where the straight walk from inside f towards p ends.
  struct Walk {
    enum { kReached, kBlocked, kDegenerate } result = kDegenerate;
    Fh face;        // kReached: the face containing p (closed)
    int edge = -1;  // kBlocked: the constrained edge (face, edge) in the way
  };
  Walk walk(Fh f, const K::Point_2& p) const;

  // Splits the constrained edge (f, i) at its midpoint, unless it is
  // shorter than the guard allows. Returns whether it did.
  bool split(Fh f, int i);
  // Splits the constrained edge (f, i) at x (on it, to rounding), unless a
  // piece would be shorter than the guard allows. Returns the new vertex, or
  // Vh() when it refused.
  Vh split_at(Fh f, int i, const Vec2& x);

  // Whether x lies strictly inside the diametral circle of the edge a-b.
  static bool encroaches(const Vec2& x, Vh a, Vh b) {
    return dot(position(a) - x, position(b) - x) < 0;
  }

  // One bad face: insert its refinement point, or split the constrained
  // edges that point encroaches or is hidden behind. Returns false when the
  // face is left as it is (refused).
  bool refine_face(const Queued& q, Bad bad);

  std::vector<Fh> zone;
  std::vector<Cdt::Edge> boundary;

  void refine();

  bool stopped = false;

  CdtMesh output();
};

}  // namespace penumbra::mesh::detail
