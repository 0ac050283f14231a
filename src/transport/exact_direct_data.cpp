// What the exact direct light precomputes (exact_direct_internal.h,
// ExactDirect::Impl): per face its bounds and convex pieces, per face the
// emitter data (the pushed-out hull that bases the culling cone, the sides
// projections are clipped by, the convex polygon of the union umbra test,
// and for an emitting face the faces in front of it), and the face BVH.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include "geometry/polygon.h"
#include "transport/exact_direct_internal.h"

namespace penumbra::transport {
using namespace backprojection;

namespace {

// EmitterData::clip_sides for the emitter's convex hull `hull` (local,
// counter-clockwise, the cone base's vertices in the same order).
std::vector<int> clip_sides_of(const std::vector<Vec2>& hull) {
  const int nb = int(hull.size());
  std::vector<int> all(std::size_t(std::max(nb, 0)));
  std::iota(all.begin(), all.end(), 0);
  if (nb <= kMaxClipSides) return all;
  std::vector<int> some;
  for (int k = 0; k < kMaxClipSides; ++k) some.push_back(int(std::int64_t(k) * nb / kMaxClipSides));
  // The edges' directions turn counter-clockwise; the gap between two chosen
  // sides' outward normals is the turn from one's direction to the next's.
  const auto direction = [&](int i) {
    const Vec2 d = hull[std::size_t((i + 1) % nb)] - hull[std::size_t(i)];
    return std::atan2(d.y, d.x);
  };
  for (std::size_t k = 0; k < some.size(); ++k) {
    double gap = direction(some[(k + 1) % some.size()]) - direction(some[k]);
    while (gap < 0) gap += 2 * kPi;
    if (!(gap < kPi * 150 / 180)) return all;
  }
  return some;
}

std::atomic<std::uint64_t> next_instance_id{1};

}  // namespace

ExactDirect::ExactDirect(const scene::Scene& scene_, const ExactDirectOptions& options_)
    : scene(scene_), options(options_), impl(new Impl) {
  impl->id = next_instance_id.fetch_add(1, std::memory_order_relaxed);
  const int m = int(scene.faces.size());
  impl->faces.resize(m);
  for (int f = 0; f < m; ++f) {
    const scene::Face& face = scene.faces[f];
    FaceData& d = impl->faces[f];
    d.bounds = polygon_bounds(face.vertices);
    for (const Vec3& p : face.vertices)
      impl->scene_extent = std::max(impl->scene_extent, max_abs_coordinate(p));
    if (face.vertices.size() < 3) continue;
    if (is_convex_ccw(face.local) || face.triangles.empty()) {
      d.pieces.push_back(face.vertices);
    } else {
      for (const auto& t : face.triangles)
        d.pieces.push_back({face.vertices[t[0]], face.vertices[t[1]], face.vertices[t[2]]});
    }
    for (const auto& piece : d.pieces) d.piece_planes.push_back(spanning_triangle(piece));
  }
  for (int f = 0; f < m; ++f) {
    if (!scene.material_of(f).emits() || scene.faces[f].vertices.size() < 3) continue;
    emitters.push_back(f);
  }
  // Every face gets the cheap part of the emitter data, so visible_form_factor
  // accepts any face as `emitter`, emitting or not.
  impl->emitters.resize(m);
  for (int e = 0; e < m; ++e) {
    const scene::Face& face = scene.faces[e];
    EmitterData& d = impl->emitters[e];
    d.face = e;
    if (face.vertices.size() < 3) continue;
    d.bounds = polygon_bounds(face.vertices);
    std::vector<Vec2> hull = convex_hull_double(face.local);
    Vec2 lo = face.local[0], hi = face.local[0];
    for (const Vec2& q : face.local) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
    d.lo_x = lo.x, d.lo_y = lo.y, d.hi_x = hi.x, d.hi_y = hi.y;
    d.convex_polygon = exactly_convex_ccw(face.local);
    // As the subtraction in doubles makes its one piece of a convex emitter
    // wholly in front of x (exact_direct.cpp, factor).
    if (!d.convex_polygon.empty()) {
      std::vector<Vec2> p = face.local;
      if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
      if (p.size() >= 3 && signed_area(p) > 0) d.local_ccw = std::move(p);
    }
    Vec2 centre{0, 0};
    for (const Vec2& q : hull) centre = centre + q * (1.0 / double(hull.size()));
    // Push every hull vertex away from the vertex mean: the mean is inside the
    // convex hull, so each hull edge moves outward.
    double size = std::max(hi.x - lo.x, hi.y - lo.y);
    for (const Vec2& q : hull) {
      Vec2 dq = q - centre;
      double len = length(dq);
      Vec2 pushed = len > 0 ? q + dq * (kConeMargin * size / len) : q;
      d.cone_base.push_back(face.frame.to_world(pushed));
    }
    d.clip_sides = clip_sides_of(hull);
    if (!scene.material_of(e).emits()) continue;
    d.has_candidates = true;
    d.is_candidate.assign(std::size_t(m), false);
    for (int f = 0; f < m; ++f) {
      if (f == e) continue;
      bool in_front = false;
      for (const Vec3& p : scene.faces[f].vertices)
        if (face.frame.height(p) > 0) in_front = true;
      if (in_front) d.is_candidate[std::size_t(f)] = true;
    }
  }
  impl->tree.emplace(scene);
}

ExactDirect::~ExactDirect() { delete impl; }

}  // namespace penumbra::transport
