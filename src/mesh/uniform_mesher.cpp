// The uniform mesher (mesh.h: uniform_mesh): every face meshed on its own
// by mesh_polygon (polygon_cdt.cpp) at one max_edge, conforming between the
// faces of one object.
//
// Conformity between the faces of one object: a point on a boundary edge that
// another face of the object shares must be a vertex of both meshes, at the
// same world position to the bit. Four steps give that:
//  1. Breakpoints: each edge is cut at the corners of the object's other faces
//     that lie on it (T-junctions), so two faces sharing part of an edge see
//     that part as pieces with the same world end points.
//  2. Each piece is split into ceil(length / (max_edge / sqrt(2))) equal parts
//     by one function of its end points taken in lexicographic order, so both
//     faces compute bit-identical points. At that length, refinement for size
//     never splits a boundary edge (kPieceLength).
//  3. Refinement for angle still splits boundary edges where the polygon has
//     features smaller than max_edge (narrow strips, reflex corners). Each such
//     point is projected onto its world edge and given, as that exact world
//     point, to its own face and to every face of the object whose boundary it
//     lies on; the faces that gained points are meshed again, until none gains
//     any.
//  4. A face still gaining points after kSplittingRounds rounds (small input
//     angles: Shewchuk's clusters in one face start new ones in its
//     neighbours, without end) is meshed without splitting its boundary
//     (CdtInput::split_constraints false), which ends the rounds; its
//     triangles next to the boundary may then be skinnier than 20 degrees,
//     never larger than max_edge (cdt.h, kPieceLength: checked, a larger one
//     is a bug).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "geometry/polygon.h"
#include "mesh/boundary_points.h"
#include "mesh/cdt.h"
#include "mesh/mesh.h"
#include "util/check.h"
#include "util/error.h"

namespace penumbra::mesh {

namespace {

// Corners of a face sharper than this are meshed by refine_outside_thin_parts
// (UniformMesher::mesh_face).
constexpr double kSliverCornerDegrees = 1;

// The smallest interior angle of a simple polygon's corners (counter-
// clockwise or not), in degrees.
double smallest_corner_degrees(const std::vector<Vec2>& poly) {
  const double orientation = signed_area(poly) >= 0 ? 1 : -1;
  double smallest = 360;
  const std::size_t n = poly.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = poly[(k + n - 1) % n] - poly[k], b = poly[(k + 1) % n] - poly[k];
    double angle = std::atan2(orientation * (b.x * a.y - b.y * a.x), dot(a, b)) * 180 / kPi;
    if (angle < 0) angle += 360;
    smallest = std::min(smallest, angle);
  }
  return smallest;
}

}  // namespace

// ---------------------------------------------------------------------------
// The uniform mesher.

namespace {

// Rounds with Ruppert's boundary splitting (step 3), and all rounds (step 4). The cube and L-prism tests settle in one round, the comb
// prism in up to four with splitting (with three, its last two faces keep
// their boundary in the fourth, at the same 20.3-degree minimum). Around a
// 4-degree cone apex the splits never settle, and after about 30 rounds
// pieces got small enough for CGAL's own assertion (n == zone.fh,
// Refine_edges.h: a rounded midpoint outside both faces of its edge) to fail.
constexpr int kSplittingRounds = 3;

// A constraint's end within this fraction of its face's diameter of a
// corner or an edge is put on it (uniform_mesh's constraints): contact
// segments end on a face's boundary to within the contact tolerance, 1e-6
// of the scene (discontinuity/contact.h); an end left that close inside
// would make Delaunay refinement crowd points into the gap.
constexpr double kConstraintSnap = 1e-6;

// The Steiner budget's points per max_edge^2 for a face with constraints
// (mesh/cdt.h, steiner_budget): twenty times what a size field down to a
// fifth of max_edge would ask over the face's area.
constexpr double kConstraintSteinerPerSquare = 20 * 25;
constexpr int kMaxRounds = 8;

// Boundary pieces are at most kPieceLength * max_edge long (cdt.h), so that
// refinement for size never splits them (a refinement point that encroaches
// a piece comes from a triangle refined for its angle, not its size). That
// keeps the rounds of step 3 few (with pieces of max_edge, cube faces took up
// to 10 rounds to agree and ended with more boundary points than this gives
// in one), and makes meshing without boundary splitting (step 4) keep the
// size bound (20,000 random star polygons met it).

bool lexicographic_less(const Vec3& a, const Vec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

// The i-th of the n-1 points splitting the piece between a and b into n equal
// parts, from the piece's end points in lexicographic order. Out of line so
// that every caller runs the same instructions (no contraction into an FMA in
// one inlined copy and not in another): both faces of a shared piece must get
// the same bits.
[[gnu::noinline]] Vec3 split_point(Vec3 a, Vec3 b, int i, int n) {
  if (lexicographic_less(b, a)) std::swap(a, b);
  return a + (b - a) * (double(i) / double(n));
}

// Parameter of the projection of p on the line a->b (0 at a, 1 at b).
double edge_parameter(const Vec3& p, const Vec3& a, const Vec3& b) {
  return dot(p - a, b - a) / length_squared(b - a);
}

double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double t = std::clamp(edge_parameter(p, a, b), 0.0, 1.0);
  return length(p - (a + (b - a) * t));
}

struct EdgePoint {
  Vec3 world;
  double t;  // along the edge, for ordering
};

// An end of a constraint segment of a face (uniform_mesh's `constraints`):
// a corner, a point on an edge (also one of the edge's points, so that the
// faces sharing the edge have it too), or a point inside.
struct ConstraintEnd {
  int corner = -1;  // corner k
  int edge = -1;    // on edge k (not a corner)
  Vec3 world;       // with edge: the point given to the edge
  Vec2 local;       // inside: the point in the face's frame
};

struct FaceState {
  std::vector<std::vector<EdgePoint>> edge_points;  // per edge, ordered by t
  // Constraint segments (pairs of ends) and their ends.
  std::vector<ConstraintEnd> constraint_ends;
  std::vector<std::array<int, 2>> constraint_segments;
  std::vector<int> neighbors;  // faces of the same object whose boxes touch this one's
  CdtMesh cdt;
  bool dirty = true;           // gained points since it was last meshed
  bool boundary_kept = false;  // last meshed without boundary splitting (step 4)
};

class UniformMesher {
 public:
  UniformMesher(const scene::Scene& scene, double max_edge, const SizeField* size = nullptr,
                const std::vector<discontinuity::CriticalSegment>* constraints = nullptr)
      : scene(scene), max_edge(max_edge), size(size), tol(1e-9 * scene.diameter()),
        state(scene.faces.size()), constraints(constraints) {}

  UniformMeshStats stats;

  // Steps 1 and 2 of the file comment, for every face.
  void split_boundaries() {
    find_neighbors();
    if (constraints) place_constraints();
    for (std::size_t f = 0; f < state.size(); ++f) split_edges(int(f));
  }

  // The boundary points after split_boundaries(): per face, per edge, in order.
  std::vector<std::vector<std::vector<Vec3>>> boundary_points() const {
    std::vector<std::vector<std::vector<Vec3>>> out(state.size());
    for (std::size_t f = 0; f < state.size(); ++f)
      for (const auto& pts : state[f].edge_points) {
        out[f].emplace_back();
        for (const EdgePoint& e : pts) out[f].back().push_back(e.world);
      }
    return out;
  }

  Mesh run() {
    split_boundaries();
    for (int round = 0;; ++round) {
      std::vector<int> dirty;
      for (std::size_t f = 0; f < state.size(); ++f)
        if (state[f].dirty) dirty.push_back(int(f));
      if (dirty.empty()) break;
      // After kSplittingRounds no round adds points, so one more settles;
      // not settling is a bug, or geometry this was not made for.
      PENUMBRA_CHECK_LT(round, kMaxRounds);
      stats.rounds = round + 1;
      const bool split_boundary = round < kSplittingRounds;
      tbb::parallel_for(std::size_t(0), dirty.size(), [&](std::size_t i) {
        FaceState& s = state[dirty[i]];
        s.cdt = mesh_face(dirty[i], split_boundary);
        s.dirty = false;
        s.boundary_kept = !split_boundary;
      });
      // Sequential and in face order, so the points added do not depend on
      // thread scheduling. Every mesh meets the size bound: with boundary
      // splitting always, without it because no boundary piece is longer
      // than kPieceLength * max_edge (cdt.h; up to rounding, kSizeBoundSlack).
      for (int f : dirty) {
        share_steiner_points(f);
        PENUMBRA_CHECK_LE(longest_edge(state[f].cdt), max_edge * (1 + kSizeBoundSlack));
      }
    }
    for (const FaceState& s : state) stats.faces_with_boundary_kept += s.boundary_kept;
    return assemble();
  }

 private:
  const scene::Scene& scene;
  const double max_edge;
  const SizeField* size;  // optional local bound (mesh.h, SizeField)
  const double tol;  // "on an edge" and "the same point", in metres
  std::vector<FaceState> state;
  const std::vector<discontinuity::CriticalSegment>* constraints;  // optional

  const Vec3& corner(int f, int k) const {
    const auto& v = scene.faces[f].vertices;
    return v[(k + v.size()) % v.size()];
  }

  // Faces of the same object whose bounding boxes, grown by tol, overlap: a
  // sweep along x per object.
  void find_neighbors() {
    std::vector<int> order;
    for (std::size_t f = 0; f < scene.faces.size(); ++f) {
      if (scene.faces[f].object >= 0) order.push_back(int(f));
      state[f].edge_points.resize(scene.faces[f].vertices.size());
    }
    std::vector<Bounds3> box(scene.faces.size());
    for (int f : order) box[f] = polygon_bounds(scene.faces[f].vertices);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const int oa = scene.faces[a].object, ob = scene.faces[b].object;
      if (oa != ob) return oa < ob;
      if (box[a].lo.x != box[b].lo.x) return box[a].lo.x < box[b].lo.x;
      return a < b;
    });
    for (std::size_t i = 0; i < order.size(); ++i) {
      const int f = order[i];
      Bounds3 grown = box[f];
      grown.extend(box[f].lo - Vec3(tol, tol, tol));
      grown.extend(box[f].hi + Vec3(tol, tol, tol));
      for (std::size_t j = i + 1; j < order.size(); ++j) {
        const int g = order[j];
        if (scene.faces[g].object != scene.faces[f].object || box[g].lo.x > grown.hi.x) break;
        if (grown.overlaps(box[g])) {
          state[f].neighbors.push_back(g);
          state[g].neighbors.push_back(f);
        }
      }
    }
    for (FaceState& s : state) std::sort(s.neighbors.begin(), s.neighbors.end());
  }

  // True if p lies on edge k of face f, within tol, away from its corners.
  bool on_edge(const Vec3& p, int f, int k) const {
    const Vec3 &a = corner(f, k), &b = corner(f, k + 1);
    return distance_to_segment(p, a, b) <= tol && length(p - a) > tol && length(p - b) > tol;
  }

  // Adds p to edge k of face f unless a point within tol is there already.
  // Returns whether it was added.
  bool add_point(int f, int k, const Vec3& p) {
    std::vector<EdgePoint>& pts = state[f].edge_points[k];
    const Vec3 &a = corner(f, k), &b = corner(f, k + 1);
    if (length(p - a) <= tol || length(p - b) <= tol) return false;
    const double t = edge_parameter(p, a, b);
    auto it = std::lower_bound(pts.begin(), pts.end(), t,
                               [](const EdgePoint& e, double x) { return e.t < x; });
    // Points on the edge are more than tol apart, so only the two neighbours
    // in t can be within tol of p.
    if (it != pts.end() && length(it->world - p) <= tol) return false;
    if (it != pts.begin() && length(std::prev(it)->world - p) <= tol) return false;
    pts.insert(it, {p, t});
    state[f].dirty = true;
    return true;
  }

  // Adds p, a point on edge k of face f, to every edge of a neighbour it lies
  // on, and to f's edge k if it went to any (a point on an edge that no other
  // face shares stays a Steiner point).
  void add_shared_point(int f, int k, const Vec3& p) {
    bool shared = false;
    for (int g : state[f].neighbors)
      for (std::size_t j = 0; j < scene.faces[g].vertices.size(); ++j)
        if (on_edge(p, g, int(j))) {
          add_point(g, int(j), p);
          shared = true;
        }
    if (shared && add_point(f, k, p)) ++stats.shared_points;
  }

  // The points of edge k of face f from corner to corner.
  std::vector<Vec3> edge_chain(int f, int k) const {
    std::vector<Vec3> chain{corner(f, k)};
    for (const EdgePoint& e : state[f].edge_points[k]) chain.push_back(e.world);
    chain.push_back(corner(f, k + 1));
    return chain;
  }

  // Steps 1 and 2 of the file comment.
  void split_edges(int f) {
    const int n = int(scene.faces[f].vertices.size());
    for (int g : state[f].neighbors)
      for (const Vec3& c : scene.faces[g].vertices)
        for (int k = 0; k < n; ++k)
          if (on_edge(c, f, k)) add_point(f, k, c);
    for (int k = 0; k < n; ++k) {
      const std::vector<Vec3> breaks = edge_chain(f, k);
      for (std::size_t j = 0; j + 1 < breaks.size(); ++j) {
        const double len = length(breaks[j + 1] - breaks[j]);
        const int pieces = std::max(1, int(std::ceil(len / (kPieceLength * max_edge))));
        for (int i = 1; i < pieces; ++i)
          add_point(f, k, split_point(breaks[j], breaks[j + 1], i, pieces));
      }
    }
  }

  // The constraint segments, per face: each end snapped to a corner or an
  // edge within kConstraintSnap of the face's diameter (an edge's point is
  // given to the faces of the object that share the edge, as a T-junction
  // is), each segment cut into pieces at most kPieceLength * max_edge long
  // (the pieces stay whole when a face is meshed without splitting its
  // constraints, step 4), pieces shorter than the snap distance dropped.
  void place_constraints() {
    for (const discontinuity::CriticalSegment& c : *constraints) {
      if (c.face < 0 || c.face >= int(state.size())) continue;
      const int f = c.face;
      const scene::Face& face = scene.faces[std::size_t(f)];
      const double snap = kConstraintSnap * polygon_diameter(face.vertices);
      if (!(length(c.b - c.a) > snap)) continue;
      const int n = int(face.vertices.size());
      auto end_at = [&](const Vec2& q) {
        ConstraintEnd e;
        for (int k = 0; k < n; ++k)
          if (length(face.local[std::size_t(k)] - q) <= snap) {
            e.corner = k;
            return e;
          }
        for (int k = 0; k < n; ++k) {
          const Vec2 a = face.local[std::size_t(k)], b = face.local[std::size_t((k + 1) % n)];
          const Vec2 ab = b - a;
          const double t = std::clamp(dot(q - a, ab) / dot(ab, ab), 0.0, 1.0);
          if (length(a + ab * t - q) <= snap) {
            e.edge = k;
            e.world = boundary_point_world(face, k, a + ab * t);
            return e;
          }
        }
        e.local = q;
        return e;
      };
      FaceState& st = state[std::size_t(f)];
      const int pieces = std::max(1, int(std::ceil(length(c.b - c.a) / (kPieceLength * max_edge))));
      int previous = -1;
      for (int i = 0; i <= pieces; ++i) {
        const Vec2 q = c.a + (c.b - c.a) * (double(i) / pieces);
        ConstraintEnd e = (i == 0 || i == pieces) ? end_at(q) : ConstraintEnd{};
        if (i > 0 && i < pieces) e.local = q;
        // One end for points within the snap distance: the corners of a
        // solid's footprint come from its sides' segments apart, and differ
        // by rounding (two points 1e-17 apart made CGAL's refinement crash).
        int id = -1;
        if (e.corner < 0 && e.edge < 0)
          for (std::size_t j = 0; j < st.constraint_ends.size() && id < 0; ++j) {
            const ConstraintEnd& o = st.constraint_ends[j];
            if (o.corner < 0 && o.edge < 0 && length(o.local - e.local) <= snap) id = int(j);
          }
        if (id < 0) {
          st.constraint_ends.push_back(e);
          id = int(st.constraint_ends.size()) - 1;
        }
        if (e.edge >= 0) {
          add_point(f, e.edge, e.world);
          for (int g : st.neighbors)
            for (std::size_t j = 0; j < scene.faces[std::size_t(g)].vertices.size(); ++j)
              if (on_edge(e.world, g, int(j))) add_point(g, int(j), e.world);
        }
        if (previous >= 0 && previous != id) st.constraint_segments.push_back({previous, id});
        previous = id;
      }
    }
  }

  CdtMesh mesh_face(int f, bool split_boundary) const {
    const scene::Face& face = scene.faces[f];
    CdtInput in;
    in.outer = face.local;
    in.edge_points.resize(face.vertices.size());
    for (std::size_t k = 0; k < face.vertices.size(); ++k)
      for (const EdgePoint& e : state[f].edge_points[k])
        in.edge_points[k].push_back(face.frame.to_local(e.world));
    // The constraints: an end on an edge is that edge's point at its
    // position (the nearest, within tol: add_point kept one within tol).
    const FaceState& st = state[f];
    if (!st.constraint_segments.empty()) {
      std::vector<int> number(st.constraint_ends.size(), -1);
      const int interior_base = first_edge_point_number(in, int(face.vertices.size()));
      for (std::size_t i = 0; i < st.constraint_ends.size(); ++i) {
        const ConstraintEnd& e = st.constraint_ends[i];
        if (e.corner >= 0) {
          number[i] = e.corner;
        } else if (e.edge >= 0) {
          const auto& pts = st.edge_points[std::size_t(e.edge)];
          std::size_t best = 0;
          for (std::size_t j = 1; j < pts.size(); ++j)
            if (length(pts[j].world - e.world) < length(pts[best].world - e.world)) best = j;
          PENUMBRA_CHECK(!pts.empty() && length(pts[best].world - e.world) <= tol);
          number[i] = first_edge_point_number(in, e.edge) + int(best);
        } else {
          number[i] = interior_base + int(in.interior_points.size());
          in.interior_points.push_back(e.local);
        }
      }
      for (const auto& sg : st.constraint_segments)
        if (number[std::size_t(sg[0])] != number[std::size_t(sg[1])])
          in.segments.push_back({number[std::size_t(sg[0])], number[std::size_t(sg[1])]});
    }
    in.max_edge = max_edge;
    if (size != nullptr && *size)
      in.size = [this, f, &face](const Vec2& p) { return (*size)(f, face.frame.to_world(p)); };
    in.min_angle_degrees = 20;
    in.split_constraints = split_boundary;
    // A face with a corner sharper than kSliverCornerDegrees (a sliver):
    // CGAL's refinement crowds points into the tip, ever closer to rounding
    // (thinner slivers took ever more elements and time, ran out of memory,
    // or crashed inside CGAL: docs/tolerances.md, "Meshing"). refine_outside_thin_parts
    // leaves the tip, a thin part, unrefined for angle and refines it for
    // size only, as the discontinuity mesher does for thin strips.
    if (smallest_corner_degrees(face.local) < kSliverCornerDegrees) return refine_outside_thin_parts(in);
    if (in.segments.empty()) return mesh_polygon(in);
    // Constraints inside (contact segments: close together where solids
    // stand side by side) can make Ruppert's refinement run towards
    // rounding, where CGAL corrupts its triangulation (polygon_cdt.cpp,
    // RefinementGuard): refined under a Steiner budget and the guard, and
    // meshed again without splitting constraints if it stops (their pieces
    // are short enough for the size bound, place_constraints).
    if (split_boundary) {
      in.max_steiner_points = steiner_budget(in, kConstraintSteinerPerSquare);
      in.min_edge_length = kRunawayEdge * tol;
      CdtMesh cdt = mesh_polygon(in);
      if (!cdt.refinement_stopped && cdt.size_bound_met) return cdt;
      in.split_constraints = false;
      in.max_steiner_points = 0;
      in.min_edge_length = 0;
    }
    return mesh_polygon(in);
  }

  // World position of a Steiner point on edge k of face f: its frame position
  // projected onto the world edge, so that the point handed to the
  // neighbours lies on the edge they share.
  Vec3 boundary_steiner_world(int f, int k, const Vec2& local) const {
    return boundary_point_world(scene.faces[f], k, local);
  }

  // Step 3 of the file comment, for the boundary Steiner points of face f's
  // last mesh.
  void share_steiner_points(int f) {
    for (const CdtVertex& v : state[f].cdt.vertices)
      if (v.input < 0 && v.outer_edge >= 0)
        add_shared_point(f, v.outer_edge, boundary_steiner_world(f, v.outer_edge, v.p));
  }

  Mesh assemble() const {
    Mesh mesh;
    for (std::size_t f = 0; f < state.size(); ++f) {
      const scene::Face& face = scene.faces[f];
      const CdtMesh& cdt = state[f].cdt;
      const int n = int(face.vertices.size());
      std::vector<Vec3> edge_world;  // input points n.. in cdt numbering
      for (const auto& pts : state[f].edge_points)
        for (const EdgePoint& e : pts) edge_world.push_back(e.world);
      const int base = int(mesh.vertices.size());
      for (const CdtVertex& v : cdt.vertices) {
        // Input points take the world position given, identical in every face
        // that shares it; Steiner points on the boundary (on edges no other
        // face shares) lie on the world edge; inside, the frame's position.
        Vec3 p;
        if (v.input >= 0 && v.input < n)
          p = face.vertices[v.input];
        else if (v.input >= n && v.input < n + int(edge_world.size()))
          p = edge_world[v.input - n];
        else if (v.input >= n)
          p = face.frame.to_world(v.p);  // a constraint's point inside the face
        else if (v.outer_edge >= 0)
          p = boundary_steiner_world(int(f), v.outer_edge, v.p);
        else
          p = face.frame.to_world(v.p);
        mesh.vertices.push_back({p, v.p, int(f)});
      }
      for (const CdtTriangle& t : cdt.triangles) {
        Element e;
        e.face = int(f);
        for (int k = 0; k < 3; ++k) {
          e.v[k] = base + t.v[k];
          e.edge_degree[k] = t.outer_edge[k] >= 0 ? kBoundary : t.segment[k] >= 0 ? 0 : kNoCurve;
        }
        mesh.elements.push_back(e);
      }
    }
    finish_mesh(mesh, scene.faces.size());
    return mesh;
  }
};

}  // namespace

Vec3 boundary_point_world(const scene::Face& face, int edge, const Vec2& local) {
  const std::size_t n = face.vertices.size();
  const Vec3 &a = face.vertices[std::size_t(edge) % n],
             &b = face.vertices[std::size_t(edge + 1) % n];
  const Vec3 p = face.frame.to_world(local);
  return a + (b - a) * std::clamp(edge_parameter(p, a, b), 0.0, 1.0);
}

std::vector<std::vector<std::vector<Vec3>>> shared_boundary_points(const scene::Scene& scene,
                                                                   double max_edge) {
  UniformMesher mesher(scene, max_edge);
  mesher.split_boundaries();
  return mesher.boundary_points();
}

Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats) {
  return uniform_mesh(scene, max_edge, stats, SizeField{});
}

Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats,
                  const SizeField& size) {
  return uniform_mesh(scene, max_edge, stats, size, {});
}

Mesh uniform_mesh(const scene::Scene& scene, double max_edge, UniformMeshStats* stats,
                  const SizeField& size,
                  const std::vector<discontinuity::CriticalSegment>& constraints) {
  if (!(max_edge > 0) || !std::isfinite(max_edge))
    throw OptionError("max_edge",
                      "the maximum element edge must be a positive number of metres, not " +
                          std::to_string(max_edge));
  for (const scene::Face& face : scene.faces) {
    PENUMBRA_CHECK_GE(face.vertices.size(), 3u);
    PENUMBRA_CHECK_EQ(face.local.size(), face.vertices.size());  // finish_face was called
  }
  UniformMesher mesher(scene, max_edge, &size, constraints.empty() ? nullptr : &constraints);
  Mesh mesh = mesher.run();
  if (stats) *stats = mesher.stats;
  return mesh;
}

Mesh uniform_mesh(const scene::Scene& scene, double max_edge) {
  return uniform_mesh(scene, max_edge, nullptr);
}

}  // namespace penumbra::mesh
