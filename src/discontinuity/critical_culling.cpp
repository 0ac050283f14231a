// The occluders kept for each light (critical_internal.h): the faces in
// front of it, less the insignificant ones (docs/significance.md) and those
// another face hides from the whole light (drop_hidden_faces).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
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

// Adds to `kept` (ascending, the faces that passed both significance
// tests) the faces that share a welded vertex with one of them and that
// only the power bound dropped (looked at one by one, or out of reach):
// those `in_front` accepts and `peak_keeps` keeps. The power bound is per
// face, but the edges of a face bound the shadow of the whole solid it is
// part of: the short vertical edges of a laptop lying in the sun are the
// edges of its thin sides, and they close the outline of the shadow its
// top casts, across which the light jumps by the sun's whole share. So the
// faces around a kept face are kept with it, one ring deep: a kept face's
// shadow outline is drawn whole (docs/significance.md, "The outline of a
// kept shadow"). `power_dropped` (ascending) are the faces the power bound
// dropped one by one, for the counts: each face added is taken off
// `culled_pairs` and off `power_culled_pairs` or `out_of_reach_pairs`, and
// counted in `outline_pairs`.
template <class InFront, class PeakKeeps>
void keep_outlines(const Context& ctx, int light_face, const std::vector<int>& power_dropped,
                   InFront&& in_front, PeakKeeps&& peak_keeps, std::vector<int>& kept,
                   CriticalStats& stats) {
  std::vector<int> ring;
  for (const int f : kept)
    for (const int v : ctx.topology.face_vertices[std::size_t(f)])
      for (const int g : ctx.topology.vertices[std::size_t(v)].faces) ring.push_back(g);
  std::sort(ring.begin(), ring.end());
  ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  std::vector<int> added;
  for (const int g : ring) {
    if (g == light_face || std::binary_search(kept.begin(), kept.end(), g)) continue;
    if (!in_front(g) || !peak_keeps(g)) continue;
    added.push_back(g);
    --stats.culled_pairs;
    ++stats.outline_pairs;
    if (std::binary_search(power_dropped.begin(), power_dropped.end(), g))
      --stats.power_culled_pairs;
    else
      --stats.out_of_reach_pairs;
  }
  std::vector<int> merged;
  merged.reserve(kept.size() + added.size());
  std::merge(kept.begin(), kept.end(), added.begin(), added.end(), std::back_inserter(merged));
  kept = std::move(merged);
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
  auto peak_keeps = [&](int f) {
    return !(threshold > 0) || !(emitter_pair_bound(scene, e, f) < threshold * reference);
  };
  std::vector<int> kept, power_dropped;
  for (int f : candidates) {
    if (f == e) continue;
    if (!in_front(f)) continue;
    ++stats.candidate_pairs;
    if (!peak_keeps(f)) {
      ++stats.culled_pairs;
      continue;
    }
    if (threshold > 0 && emitter_power_bound(scene, e, f) < threshold * reference * patch) {
      ++stats.culled_pairs;
      ++stats.power_culled_pairs;
      power_dropped.push_back(f);
      continue;
    }
    kept.push_back(f);
  }
  if (limit > 0) keep_outlines(ctx, e, power_dropped, in_front, peak_keeps, kept, stats);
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
  auto peak_keeps = [&](int f) {
    return !(threshold > 0) || !(point_light_pair_bound(scene, x, f) < threshold * reference);
  };
  std::vector<int> kept, power_dropped;
  for (const int f : faces) {
    ++stats.candidate_pairs;
    if (!peak_keeps(f)) {
      ++stats.culled_pairs;
      continue;
    }
    if (threshold > 0 && point_light_power_bound(scene, x, int(f)) < threshold * reference * patch) {
      ++stats.culled_pairs;
      ++stats.power_culled_pairs;
      power_dropped.push_back(f);
      continue;
    }
    kept.push_back(int(f));
  }
  if (limit > 0) keep_outlines(ctx, -1, power_dropped, [](int) { return true; }, peak_keeps, kept, stats);
  if (options.hidden_culls) stats.hidden_pairs += drop_hidden_faces(ctx, -1, {x}, kept);
  return kept;
}

}  // namespace penumbra::discontinuity::detail
