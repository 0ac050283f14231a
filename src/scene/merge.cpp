// Merging coplanar adjacent faces of one object into single polygons, and the
// canonical form of every face (docs/scene-format.md, "Merging" and "Face
// numbering").
//
// Why merge: docs/conventions.md says the common edge of two coplanar faces casts no
// shadow; left in, it would generate spurious wedges and mesh constraints.
// Why canonicalize: a quad and its two-triangle split must give the same
// Face bit for bit (same first vertex, hence the same frame, local
// coordinates and triangulation), whichever diagonal the split used.
//
// Steps: weld vertices within kWeldTolerance * scene diameter; find edges
// used by two faces in opposite directions; union the two faces if they are
// in one object, have one material and lie in one plane with one
// orientation; for each group, chain the boundary edges into a loop and
// accept it only if it is one simple planar loop covering the members' area.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "geometry/point_welder.h"
#include "geometry/polygon.h"
#include "geometry/polygon2_cgal.h"
#include "scene/loaders.h"

#include "geometry/point_welder.h"
#include "util/union_find.h"

namespace penumbra::scene {
namespace {

bool lexicographic_less(const Vec3& a, const Vec3& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

void rotate_to_smallest(std::vector<Vec3>& v) {
  auto smallest = std::min_element(v.begin(), v.end(), lexicographic_less);
  std::rotate(v.begin(), smallest, v.end());
}

// True if p lies strictly inside the segment [a, b], within `tolerance`.
bool inside_segment(const Vec3& p, const Vec3& a, const Vec3& b, double tolerance) {
  const Vec3 ab = b - a;
  const double len2 = length_squared(ab);
  if (len2 == 0) return false;
  const double t = dot(p - a, ab) / len2;
  if (!(t > 0 && t < 1)) return false;
  return length(p - (a + ab * t)) <= tolerance;
}

struct Plane {
  Vec3 normal;  // unit
  Vec3 point;   // vertex mean, as planarity_deviation uses
};

Plane plane_of(const std::vector<Vec3>& v) {
  Vec3 mean;
  for (const Vec3& p : v) mean += p;
  return {normalize(newell_normal(v)), mean / double(v.size())};
}

double max_distance(const Plane& plane, const std::vector<Vec3>& v) {
  double d = 0;
  for (const Vec3& p : v) d = std::max(d, std::abs(dot(p - plane.point, plane.normal)));
  return d;
}

// Coplanar with the same orientation: each face's vertices within the
// planarity tolerance (relative to the pair's diameter) of the other's plane.
bool coplanar(const std::vector<Vec3>& a, const Plane& pa, const std::vector<Vec3>& b,
              const Plane& pb) {
  if (dot(pa.normal, pb.normal) <= 0) return false;
  std::vector<Vec3> both = a;
  both.insert(both.end(), b.begin(), b.end());
  const double tolerance = kPlanarityTolerance * polygon_diameter(both);
  return max_distance(pa, b) <= tolerance && max_distance(pb, a) <= tolerance;
}

using Edge = std::pair<int, int>;  // welded vertex ids, directed

// The boundary of a group of faces as one loop of vertices, if it is one
// loop; std::nullopt if the group's edges overlap, pinch or form several
// loops (a ring around a hole, two patches touching at a vertex).
std::optional<std::vector<Vec3>> boundary_loop(const std::vector<std::size_t>& members,
                                               const std::vector<Face>& faces,
                                               const std::vector<std::vector<int>>& ids) {
  std::map<Edge, int> count;
  for (std::size_t f : members)
    for (std::size_t k = 0; k < ids[f].size(); ++k)
      ++count[{ids[f][k], ids[f][(k + 1) % ids[f].size()]}];

  struct Next {
    int to;
    Vec3 from_point;
  };
  std::map<int, Next> next;  // boundary edge leaving each vertex
  std::optional<int> start;
  for (std::size_t f : members) {
    for (std::size_t k = 0; k < ids[f].size(); ++k) {
      const Edge e{ids[f][k], ids[f][(k + 1) % ids[f].size()]};
      if (count[e] > 1) return std::nullopt;           // two faces overlap along this edge
      if (count.count({e.second, e.first})) continue;  // interior edge
      if (next.count(e.first)) return std::nullopt;    // pinch vertex: not one simple loop
      next[e.first] = {e.second, faces[f].vertices[k]};
      if (!start) start = e.first;
    }
  }
  if (!start) return std::nullopt;

  std::vector<Vec3> loop;
  int v = *start;
  do {
    auto it = next.find(v);
    if (it == next.end() || loop.size() > next.size()) return std::nullopt;
    loop.push_back(it->second.from_point);
    v = it->second.to;
  } while (v != *start);
  if (loop.size() != next.size()) return std::nullopt;  // several loops
  return loop;
}

// The merged polygon of a group, if it passes the same rules as an input
// polygon and covers exactly the members' area.
std::optional<std::vector<Vec3>> merged_polygon(const std::vector<std::size_t>& members,
                                                const std::vector<Face>& faces,
                                                const std::vector<std::vector<int>>& ids) {
  std::optional<std::vector<Vec3>> loop = boundary_loop(members, faces, ids);
  if (!loop) return std::nullopt;
  std::vector<Vec3> polygon = canonical_polygon(std::move(*loop));
  if (polygon.size() < 3) return std::nullopt;

  const double diameter = polygon_diameter(polygon);
  const double area = polygon_area(polygon);
  if (!(area > kZeroAreaTolerance * diameter * diameter)) return std::nullopt;
  // Pairwise coplanarity can drift along a chain of faces; check the whole.
  if (planarity_deviation(polygon) > kPlanarityTolerance * diameter) return std::nullopt;
  const Vec3 normal = newell_normal(polygon);
  double member_area = 0;
  for (std::size_t f : members) {
    member_area += polygon_area(faces[f].vertices);
    if (dot(normal, newell_normal(faces[f].vertices)) <= 0) return std::nullopt;
  }
  // Overlapping members would cover less than the sum of their areas; 1e-6
  // relative leaves room for rounding and for removed collinear vertices.
  if (std::abs(area - member_area) > 1e-6 * member_area) return std::nullopt;
  for (std::size_t i = 0; i < polygon.size(); ++i)
    for (std::size_t j = i + 1; j < polygon.size(); ++j)
      if (polygon[i] == polygon[j]) return std::nullopt;
  if (!polygon_is_simple(to_local(Frame::of_polygon(polygon), polygon))) return std::nullopt;
  return polygon;
}

}  // namespace

std::vector<Vec3> canonical_polygon(std::vector<Vec3> v) {
  // Relative to the polygon, not the scene, so that a small polygon far from
  // the others keeps its shape. Removing points strictly inside a segment
  // does not change the diameter, so the tolerance is the same for a polygon
  // and for any of its equivalent vertex lists.
  const double tolerance = kWeldTolerance * polygon_diameter(v);
  // Start from a canonical vertex so that removal below sees the same
  // sequence whatever the input's starting vertex.
  rotate_to_smallest(v);
  bool removed = true;
  while (removed && v.size() > 3) {
    removed = false;
    for (std::size_t i = 0; i < v.size() && v.size() > 3;) {
      const std::size_t n = v.size();
      if (inside_segment(v[i], v[(i + n - 1) % n], v[(i + 1) % n], tolerance)) {
        v.erase(v.begin() + std::ptrdiff_t(i));
        removed = true;
      } else {
        ++i;
      }
    }
  }
  rotate_to_smallest(v);
  return v;
}

void merge_coplanar_faces(Scene& scene) {
  std::vector<Face>& faces = scene.faces;
  const std::size_t n = faces.size();
  Bounds3 bounds;
  for (const Face& f : faces) bounds.extend(polygon_bounds(f.vertices));
  const double weld_tolerance = kWeldTolerance * length(bounds.diagonal());

  PointWelder welder(bounds.lo, weld_tolerance);
  std::vector<std::vector<int>> ids(n);
  std::vector<Plane> planes(n);
  std::map<Edge, std::vector<std::size_t>> edge_faces;
  for (std::size_t f = 0; f < n; ++f) {
    for (const Vec3& p : faces[f].vertices) ids[f].push_back(welder.id(p));
    planes[f] = plane_of(faces[f].vertices);
    for (std::size_t k = 0; k < ids[f].size(); ++k)
      edge_faces[{ids[f][k], ids[f][(k + 1) % ids[f].size()]}].push_back(f);
  }

  UnionFind groups(n);
  for (std::size_t f = 0; f < n; ++f) {
    for (std::size_t k = 0; k < ids[f].size(); ++k) {
      const Edge reverse{ids[f][(k + 1) % ids[f].size()], ids[f][k]};
      auto it = edge_faces.find(reverse);
      if (it == edge_faces.end()) continue;
      for (std::size_t g : it->second) {
        if (g <= f || faces[g].object != faces[f].object || faces[g].material != faces[f].material)
          continue;
        if (coplanar(faces[f].vertices, planes[f], faces[g].vertices, planes[g]))
          groups.unite(f, g);
      }
    }
  }

  std::vector<std::vector<std::size_t>> members(n);
  for (std::size_t f = 0; f < n; ++f) members[groups.find(f)].push_back(f);
  std::vector<std::optional<std::vector<Vec3>>> merged(n);
  for (std::size_t f = 0; f < n; ++f)
    if (members[f].size() > 1) merged[f] = merged_polygon(members[f], faces, ids);

  // A merged group takes the place of its first member (its root, the
  // smallest index); a group that does not give one simple polygon keeps its
  // faces as they were.
  std::vector<Face> out;
  out.reserve(n);
  for (std::size_t f = 0; f < n; ++f) {
    const std::size_t root = groups.find(f);
    Face face = std::move(faces[f]);
    if (merged[root]) {
      if (root != f) continue;
      face.vertices = std::move(*merged[root]);
    } else {
      face.vertices = canonical_polygon(std::move(face.vertices));
    }
    finish_face(face);
    out.push_back(std::move(face));
  }
  faces = std::move(out);
}

}  // namespace penumbra::scene
