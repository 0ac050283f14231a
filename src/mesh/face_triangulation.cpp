// The triangulation of a face's snapped arrangement (discontinuity_mesher.cpp,
// "Triangulation"): refine_outside_thin_parts with the arrangement's edges
// as constraints, and the mesh in world coordinates (FaceMesher::triangulate).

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
#include "mesh/face_mesher_internal.h"
#include "util/check.h"
#include "util/error.h"
#include "util/rng.h"

namespace penumbra::mesh::detail {

namespace {

// The Steiner budget's points per max_edge^2 (mesh/cdt.h, steiner_budget):
// far more than refinement adds, which is about one per max_edge^2 of area
// for the size bound and under one per input point in the benchmark's
// floors (thin parts are not refined for angle).
constexpr double kSteinerPerSquare = 20;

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

}  // namespace

void FaceMesher::triangulate(const Snapshot& s, FaceResult& result) const {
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
  in.max_steiner_points = steiner_budget(in, kSteinerPerSquare);
  in.min_edge_length = kRunawayEdge * tol;
  if (light)
    in.light = [this](const Vec2& p) { return light(face_index, face.frame.to_world(p)); };
  if (light && light_samples)
    in.light_samples = [this](const Vec2* p, std::size_t count, double* out) {
      std::vector<Vec3> x(count);
      for (std::size_t i = 0; i < count; ++i) x[i] = face.frame.to_world(p[i]);
      light_samples(face_index, x.data(), count, out);
    };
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
  // Should refinement still stop at the Steiner budget (steiner_budget:
  // DiscontinuityMesh.StoppedRefinementFallsBackWithoutSplittingConstraints
  // meets it), or miss the size bound because the guard refused a split
  // (never seen), the face is meshed again without splitting constrained
  // edges (as the uniform mesher's step 4), its inner critical edges cut
  // beforehand into pieces at most kPieceLength * max_edge long (boundary
  // pieces are that short already). That keeps the size bound (cdt.h,
  // kPieceLength: checked, a larger edge is a bug) and gives up the angle
  // bound next to constraints.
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
    const double piece = kPieceLength * max_edge;
    CdtInput cut = in;
    cut.segments.clear();
    degree.clear();
    const int first_interior = int(world.size() - in.interior_points.size());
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
    PENUMBRA_CHECK_LE(longest_edge(cdt), max_edge * (1 + kSizeBoundSlack));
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

}  // namespace penumbra::mesh::detail
