// The element mesh handed from the mesh module to basis and transport: per
// face, triangles in the face's plane. Vertices belong to one face (a vertex
// where two faces meet exists once per face, at the same position), so values
// interpolated on one face never mix with a neighbour across a crease.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "discontinuity/critical.h"
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::mesh {

// Degree of the discontinuity an element edge lies on (-1: none, the edge is
// an ordinary mesh edge; 0, 1, 2: critical curve of that degree). Face
// boundary edges are marked kBoundary.
constexpr std::int8_t kNoCurve = -1;
constexpr std::int8_t kBoundary = -2;

struct Element {
  int face = -1;
  std::array<int, 3> v{};  // vertex indices, counter-clockwise seen from the front
  std::array<std::int8_t, 3> edge_degree{kNoCurve, kNoCurve, kNoCurve};  // edge k = v[k]->v[k+1]
  double area = 0;
  Vec3 centroid;
};

struct Vertex {
  Vec3 position;
  Vec2 local;  // in the face's frame
  int face = -1;
};

struct Mesh {
  std::vector<Vertex> vertices;
  std::vector<Element> elements;
  std::vector<std::vector<int>> face_elements;  // element indices per face
  std::vector<std::vector<int>> face_vertices;  // vertex indices per face
  double min_angle_degrees = 0;                 // smallest triangle angle in the mesh
};

// Fills area and centroid of every element, the per-face index lists and the
// minimum angle from vertices and elements; checks that every element has
// positive area and is counter-clockwise in its face's frame.
void finish_mesh(Mesh& mesh, std::size_t face_count);

// The first way in which vertices and elements break the mesh's rules (a
// face index out of range, a vertex index out of range or on another face,
// an element of no area or turned clockwise, a non-finite position, an edge
// degree outside -2..2, an edge in more than two elements), as
// "element 12: ...", or "" if none. finish_mesh aborts on any (the meshers'
// invariants); a file read back checks it first and reports a damaged file
// as bad input.
std::string mesh_defect(const Mesh& mesh, std::size_t face_count);

// The uniform baseline mesher: every face is triangulated so that no element
// edge is longer than `max_edge` (metres), by constrained Delaunay refinement
// with a 20-degree minimum angle where the polygon allows it (not near corners
// sharper than that, nor on faces whose boundary splits did not settle with
// their neighbours', uniform_mesher.cpp). Faces of one object (object >= 0)
// conform along shared edges and T-junctions: the same points, equal to the
// bit, lie on a shared part in both faces' meshes. Deterministic, whatever the
// thread count. Throws InputError unless max_edge is positive and finite.
Mesh uniform_mesh(const scene::Scene& scene, double max_edge);

// What the uniform mesher did, for statistics and tests.
struct UniformMeshStats {
  int rounds = 0;                            // meshing passes until faces agreed
  std::size_t shared_points = 0;             // boundary splits handed to neighbours
  std::size_t faces_with_boundary_kept = 0;  // meshed at last without boundary splitting
};
Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats);

// A bound on the element edge length at a point x of face `face` (world
// coordinates, metres), at most the mesher's max_edge; thread-safe.
using SizeField = std::function<double(int face, const Vec3& x)>;

// The same with elements graded by `size` (empty: uniform): a triangle
// whose longest edge is longer than the bound at its centroid is refined.
// Where the bound is met only in the interior: faces with a corner under a
// degree, and faces meshed at last without boundary splitting, keep
// max_edge only.
Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats,
                  const SizeField& size);

// The same with constraint segments (each on its `face`, `a` and `b` in the
// face's frame; any kind): every segment lies on element edges, marked
// degree 0. An end within 1e-6 of its face's diameter of the boundary is
// put on it, and a point put on an edge is a vertex of every face of the
// object that shares the edge (the meshes still conform). Two passes give
// the contact segments, so that no global element straddles where a solid
// stands on a face.
Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats,
                  const SizeField& size, const std::vector<discontinuity::CriticalSegment>& constraints);

// A size field graded by proximity: at x on face f, `ratio` times the
// distance from x to the nearest other face that reaches in front of f's
// plane (beyond 1e-9 of the scene's diameter), clamped to [smallest,
// largest]. Faces behind the plane or in it (a box's other faces, the
// floor's neighbours) do not count. Keeps its own face BVH and a
// reference to the scene, which must outlive it.
SizeField proximity_size(const scene::Scene& scene, double largest, double ratio, double smallest);

// Default element size for a scene: its diagonal / 16.
double default_max_edge(const scene::Scene& scene);

// The discontinuity mesher's snap tolerance, relative to each face's diameter
// (its largest vertex distance): critical segments that come closer than this
// to each other, to a vertex or to the face boundary are snapped together
// (discontinuity_mesher.cpp), so no region of a face's arrangement is
// thinner than it. Snapping moves a curve by at most a few tolerances, so
// every critical segment lies on element edges to within 1e-9 of the face
// diameter.
constexpr double kSnapTolerance = 1e-10;

// What the discontinuity mesher did, summed over faces (seconds: wall clock).
struct DiscontinuityMeshStats {
  std::size_t segments = 0;              // critical segments given
  std::size_t arrangement_vertices = 0;  // of the final arrangements, on or inside faces
  std::size_t arrangement_edges = 0;     // on or inside faces
  std::size_t arrangement_faces = 0;     // regions: arrangement faces inside faces
  // Snapping: vertices merged with a nearby one or moved onto the boundary,
  // plus points that an edge passing within the tolerance was rerouted through.
  std::size_t snapped_points = 0;
  int snap_rounds = 0;              // most arrangement passes of one face (1: nothing to snap)
  std::size_t unsnapped_faces = 0;  // faces still violating the tolerance after the last pass
  // Faces meshed again without splitting constraints, after Delaunay
  // refinement reached its Steiner budget (discontinuity_mesher.cpp; none in
  // the benchmarks and shipped scenes since thin parts are left unrefined
  // for angle, one in DiscontinuityMesh.StoppedRefinement*).
  std::size_t faces_without_constraint_splitting = 0;
  // Delaunay refinement of the other faces (mesh/cdt.h,
  // refine_outside_thin_parts): vertices it added; elements in thin parts
  // (strips between nearly parallel curves narrower than about max_edge / 8,
  // tips of angles under 60 degrees), refined for size only; elements flat
  // to rounding, likewise; refinements the guard refused, and elements
  // outside both under 20 degrees, which only those leave (both 0 in the
  // tests and benchmarks); and the smallest angle outside thin parts and flat
  // elements (180: none).
  std::size_t steiner_points = 0;
  // Of the Steiner points, layer points across thin strips, and the
  // constrained rows joining them (mesh/cdt.h, kStripLayerExponent).
  std::size_t layer_points = 0;
  std::size_t layer_rows = 0;
  std::size_t thin_elements = 0;
  std::size_t flat_elements = 0;
  std::size_t refused_refinements = 0;
  std::size_t skinny_elements_elsewhere = 0;
  double min_angle_outside_thin_parts = 180;
  double seconds = 0;
  // The light that sizes the layers (LightFunction): points it was asked
  // at, and the seconds those answers took, summed over threads (0 without
  // layers).
  std::size_t light_queries = 0;
  double seconds_light = 0;
};

// The discontinuity mesher (Heckbert 1992, section 2.3): per face, the
// arrangement of its boundary and its critical segments (CGAL Arrangement_2,
// exact), clipped to the face and snapped at kSnapTolerance, then a
// constrained Delaunay triangulation of its regions with every element edge
// at most `max_edge` long and a 20-degree minimum angle except in thin parts
// of the arrangement: elements whose centroid lies between two critical
// curves (or boundary edges) that pass within max_edge / 16 of it and meet at
// under 60 degrees (strips narrower than about max_edge / 8, tips of small
// angles), and elements flat to rounding, are refined for size only
// (mesh/cdt.h, ThinParts; DiscontinuityMeshStats counts them, and any other
// element under 20 degrees). Every critical segment inside a face is a union
// of element edges; Element::edge_degree holds the lowest degree of the segments on an edge
// (kBoundary on a face boundary edge no segment lies on). Faces of one object
// share their boundary pre-splits (as uniform_mesh does), so they conform
// except at the ends of critical segments on a shared edge and where
// refinement split a shared edge: there they may meet in T-junctions.
// Segments of faces that do not exist are a bug (checked). Deterministic,
// whatever the thread count. Throws InputError unless max_edge is positive and
// finite.
//
// `light`, if given, is the direct light on a face at a point of it (any
// scalar proportional to the irradiance, such as the sum of its channels; it
// must be thread-safe): thin strips get as many layers, and the ends of thin
// parts as much refinement, as the light varies there (mesh/cdt.h,
// CdtInput::light). Without it they are sized as if the light varied across
// each strip as much as anywhere on the face.
// `light_samples`, if given with it, is the same light at several points
// of one face at once (out[i] = light(face, x[i]) to the bit, i < count):
// the mesher asks it for the points across a strip's column place, close
// together, where a light can share work between them (one walk of the
// occluders: transport::ExactDirect's batch).
using LightFunction = std::function<double(int face, const Vec3& x)>;
using LightSamples =
    std::function<void(int face, const Vec3* x, std::size_t count, double* out)>;
Mesh discontinuity_mesh(const scene::Scene& scene,
                        const std::vector<discontinuity::CriticalSegment>& segments,
                        double max_edge, DiscontinuityMeshStats* stats = nullptr,
                        const LightFunction& light = {},
                        const LightSamples& light_samples = {});

}  // namespace penumbra::mesh
