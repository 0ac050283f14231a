// The occluders kept for each light (critical_internal.h): the faces in
// front of it, less the insignificant ones (docs/significance.md) and those
// another face hides from the whole light (drop_hidden_faces).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "discontinuity/critical_internal.h"
#include "discontinuity/significance.h"
#include "geometry/polygon2_cgal.h"

namespace penumbra::discontinuity::detail {
namespace {

// The margin by which a face must hide an occluder from a whole light
// (drop_hidden_faces): ten times the coplanarity tolerance, past every
// tolerance of the wedge pass, so that no line the pass would take for
// grazing the hider's edge is counted blocked.
constexpr double kHiddenMarginScale = 10;

// A node is left out of reach only when its power bound is below the
// threshold by this much more than the rounding of the bound of a face
// inside it could move that one's.
constexpr double kReachMargin = 1e-9;

// The mean of the points.
Vec3 vertex_mean(const std::vector<Vec3>& points) {
  Vec3 mean;
  for (const Vec3& p : points) mean += p;
  return mean * (1.0 / double(points.size()));
}

// Drops from `kept` (ascending faces in front of the light) the faces that
// another face hides from the whole light: the polygon `light` (an
// emitter's vertices, or the one point of a point light). Every line from
// the light through such a face meets the hider first, so the segments of
// the wedges of its edges and vertices would all be clipped away by the
// visible-edge pass and its EEE lines found blocked: the output is the same
// without it (an edge it shares with a face that stays is still that
// face's; two faces that share an edge cannot hide each other, the shared
// points lying on the hider's boundary). The hider is looked for among the
// faces whose bounds the segment from the light's centroid to the face's
// centroid passes (FaceBvh::any_on_segment), tested exactly by
// polygon_hidden_by_polygon. Returns the number of faces dropped.
std::size_t drop_hidden_faces(const Context& ctx, int emitter, const std::vector<Vec3>& light,
                              std::vector<int>& kept) {
  const scene::Scene& scene = ctx.scene;
  const Vec3 from = vertex_mean(light);
  const double margin = kHiddenMarginScale * ctx.coplanar_tolerance;
  std::vector<std::uint8_t> hidden(kept.size(), 0);
  tbb::parallel_for(std::size_t(0), kept.size(), [&](std::size_t i) {
    const scene::Face& f = scene.faces[std::size_t(kept[i])];
    hidden[i] =
        ctx.bvh.any_on_segment(from, vertex_mean(f.vertices), ctx.plane_tolerance, [&](int w) {
          if (w == emitter || w == kept[i]) return false;
          const scene::Face& hider = scene.faces[std::size_t(w)];
          return polygon_hidden_by_polygon(light, f.vertices, hider.frame, hider.local, margin);
        });
  });
  const std::size_t before = kept.size();
  std::size_t k = 0;
  std::erase_if(kept, [&](int) { return hidden[k++] != 0; });
  return before - kept.size();
}

}  // namespace

std::vector<int> emitter_occluders(const Context& ctx, int e, const CriticalOptions& options,
                                   CriticalStats& stats) {
  const scene::Scene& scene = ctx.scene;
  const double threshold = options.significance;
  const scene::Face& emitter = scene.faces[std::size_t(e)];
  const double reference = threshold > 0 ? emitter_reference_factor(scene, e, &ctx.bvh) : 0;
  const double patch = options.element_size * options.element_size;  // 0: no power bound
  // Exact test on the vertices (the query tests bounds).
  auto in_front = [&](int f) {
    for (const Vec3& p : scene.faces[std::size_t(f)].vertices)
      if (emitter.frame.height(p) > ctx.plane_tolerance) return true;
    return false;
  };
  // The nodes whose every face the power bound drops are left out whole
  // (out of reach: counted, not looked at), so the pass costs what lies
  // within the light's reach, not the whole scene (docs/significance.md).
  const double limit = threshold * reference * patch;
  const Bounds3 emitter_box = polygon_bounds(emitter.vertices);
  auto reach = [&](const Bounds3& box, double largest_area) {
    return !options.reach_culls || !(limit > 0) ||
           !(emitter_power_bound(emitter.area, emitter_box, largest_area, box) * (1 + kReachMargin) < limit);
  };
  std::vector<int> candidates;
  const std::uint64_t beyond = ctx.bvh.query_half_space(emitter.vertices[0], emitter.normal,
                                                        ctx.plane_tolerance, reach, in_front, candidates);
  stats.candidate_pairs += beyond;
  stats.culled_pairs += beyond;
  stats.out_of_reach_pairs += beyond;
  std::sort(candidates.begin(), candidates.end());
  std::vector<int> kept;
  for (int f : candidates) {
    if (f == e) continue;
    if (!in_front(f)) continue;
    ++stats.candidate_pairs;
    if (threshold > 0 && emitter_pair_bound(scene, e, f) < threshold * reference) {
      ++stats.culled_pairs;
      continue;
    }
    if (threshold > 0 && emitter_power_bound(scene, e, f) < threshold * reference * patch) {
      ++stats.culled_pairs;
      ++stats.power_culled_pairs;
      continue;
    }
    kept.push_back(f);
  }
  if (options.hidden_culls) stats.hidden_pairs += drop_hidden_faces(ctx, e, emitter.vertices, kept);
  return kept;
}

std::vector<int> point_light_occluders(const Context& ctx, int light,
                                       const CriticalOptions& options, CriticalStats& stats) {
  const scene::Scene& scene = ctx.scene;
  const double threshold = options.significance;
  const Vec3 x = scene.point_lights[std::size_t(light)].position;
  const double reference = threshold > 0 ? point_light_reference(scene, x, &ctx.bvh) : 0;
  const double patch = options.element_size * options.element_size;  // 0: no power bound
  // As for emitters: the nodes the power bound drops whole are counted,
  // not looked at.
  const double limit = threshold * reference * patch;
  std::vector<int> faces;
  const std::uint64_t beyond = ctx.bvh.for_each_within(
      [&](const Bounds3& box, double largest_area) {
        return !options.reach_culls || !(limit > 0) ||
               !(point_light_power_bound(x, largest_area, box) * (1 + kReachMargin) < limit);
      },
      [&](int f) { faces.push_back(f); });
  stats.candidate_pairs += beyond;
  stats.culled_pairs += beyond;
  stats.out_of_reach_pairs += beyond;
  std::sort(faces.begin(), faces.end());
  std::vector<int> kept;
  for (const int f : faces) {
    ++stats.candidate_pairs;
    if (threshold > 0 && point_light_pair_bound(scene, x, int(f)) < threshold * reference) {
      ++stats.culled_pairs;
      continue;
    }
    if (threshold > 0 && point_light_power_bound(scene, x, int(f)) < threshold * reference * patch) {
      ++stats.culled_pairs;
      ++stats.power_culled_pairs;
      continue;
    }
    kept.push_back(int(f));
  }
  if (options.hidden_culls) stats.hidden_pairs += drop_hidden_faces(ctx, -1, {x}, kept);
  return kept;
}

}  // namespace penumbra::discontinuity::detail
