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
// the benchmarks, one made for it in the tests).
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
#include "util/progress.h"
#include "util/rng.h"

namespace penumbra::mesh {

using discontinuity::CriticalSegment;

Mesh discontinuity_mesh(const scene::Scene& scene, const std::vector<CriticalSegment>& segments,
                        double max_edge, DiscontinuityMeshStats* stats,
                        const LightFunction& light, const LightSamples& light_samples) {
  const auto start = std::chrono::steady_clock::now();
  if (!(max_edge > 0) || !std::isfinite(max_edge))
    throw OptionError("max_edge",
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
  std::vector<detail::FaceResult> results(face_count);
  // Progress by the faces' critical segments (and one for each face): the
  // floor under a room's furniture takes most of the time.
  std::size_t work = 0;
  for (std::size_t f = 0; f < face_count; ++f) work += by_face[f].size() + 1;
  Progress progress("mesh", work);
  tbb::parallel_for(std::size_t(0), face_count, [&](std::size_t f) {
    detail::FaceMesher mesher(scene.faces[f], int(f), splits[f], by_face[f], max_edge, light,
                               light_samples);
    results[f] = mesher.run();
    progress.advance(by_face[f].size() + 1);
  });
  progress.finish();

  // Faces in order, so the mesh does not depend on thread scheduling.
  Mesh mesh;
  DiscontinuityMeshStats total;
  total.segments = segments.size();
  for (detail::FaceResult& r : results) {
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
